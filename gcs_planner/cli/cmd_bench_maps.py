"""`gcs-planner bench maps`: the paper's Table 5 on its four DEM maps, with our numbers beside its."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ..errors import InputError
from ..experiments.campaign import add_campaign_arguments, check_campaign_arguments
from ..optim import ABLATION, ALGORITHMS
from ..world.scenario import ENCODINGS


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = "DEM-map campaign (paper Table 5): B/W/M/Std of the paper cost, feasible rates, times, Wilcoxon p, curves"
    p = bench_sub.add_parser("maps", help=text, description=text)
    add_campaign_arguments(p, what="map", runs=30, pop=500, iters=200, stack=10, out="results/maps")
    p.add_argument("--algos", default="ga,woa,hho,rwoa", help=f"comma-separated, from: {', '.join(ALGORITHMS)}")
    p.add_argument("--ablation", action="store_true", help=f"run the R*WOA ablation instead: {', '.join(ABLATION)}")
    p.add_argument("--encoding", choices=ENCODINGS, help="replace the maps' decision-vector encoding")
    p.add_argument("--paper-objective", action="store_true",
                   help="optimise the paper's cost alone (no hard-limit penalties in the search)")
    p.add_argument("--maps", default="1,2,3,4", help="comma-separated map numbers (paper Table 3)")
    p.add_argument("--dem", help="the paper's DEM (default: the maps' own path, ../shared/dem/ChrismasTerrain.tif)")
    p.set_defaults(func=run)


def _parse(args: argparse.Namespace) -> tuple[list[str], list[int]]:
    check_campaign_arguments(args)
    algos = list(ABLATION) if args.ablation else [a.strip() for a in args.algos.split(",") if a.strip()]
    bad = [a for a in algos if a not in ALGORITHMS]
    if bad or not algos:
        raise InputError(None, "--algos", f"unknown {bad or 'empty list'}; choose from {', '.join(ALGORITHMS)}")
    try:
        maps = [int(m) for m in args.maps.split(",") if m.strip()]
    except ValueError:
        raise InputError(None, "--maps", f"expected map numbers like 1,2,3,4, got {args.maps!r}") from None
    if not maps or any(m not in (1, 2, 3, 4) for m in maps):
        raise InputError(None, "--maps", f"maps are 1 to 4, got {args.maps!r}")
    return algos, maps


def run(args: argparse.Namespace) -> int:
    # heavy imports (scipy.stats, matplotlib) only when the campaign runs
    from ..experiments.campaign import (DISPLAY, make_jobs, mean_convergence, rows_markdown, run_campaign,
                                        runs_csv)
    from ..fsutil import atomic_directory
    from ..experiments.maps import best_paths, build_problems, map_specs, rows_csv, score_runs, table5_rows
    from ..plots.convergence import plot_convergence
    from ..plots.scene import plot_3d, plot_top

    algos, maps = _parse(args)
    specs = map_specs(maps, args.dem, args.encoding, args.paper_objective)
    problems = build_problems(specs)  # fails fast, in this process, on a missing DEM or a bad scenario
    jobs = make_jobs(algos, specs, args.runs, args.pop, args.iters, args.seed, args.stack)
    start = time.perf_counter()
    records = run_campaign(jobs, workers=args.workers, scheduler=args.scheduler, desc="bench maps")
    elapsed = time.perf_counter() - start
    runs = score_runs(records, problems)
    rows = table5_rows(runs, algos)
    curves = mean_convergence(records)
    paths = best_paths(runs, problems)
    with atomic_directory(args.out) as stage:
        (stage / "table5.md").write_text(rows_markdown(rows))
        (stage / "table5.csv").write_text(rows_csv(rows))
        (stage / "table5_runs.csv").write_text(runs_csv([m.record for m in runs]))
        for spec in specs:
            name = spec.name
            lines = {DISPLAY.get(a, a): curves[(name, a)] for a in algos if (name, a) in curves}
            plot_convergence(lines, stage / f"convergence_{name}.png", title=f"{name}: mean best cost over runs",
                             ylabel="mean best cost (penalised while infeasible)")
            scenario = problems[name].scenario
            plot_3d(scenario, paths.get(name, {}), stage / f"view3d_{name}.png", title=f"{name}: best path per algorithm")
            plot_top(scenario, paths.get(name, {}), stage / f"topview_{name}.png", title=f"{name}: best path per algorithm")
        settings = {k: v for k, v in vars(args).items() if k != "func"}
        settings |= {"campaign_wall_s": round(elapsed, 2), "numpy": np.__version__, "runs_total": len(records)}
        (stage / "settings.json").write_text(json.dumps(settings, indent=2) + "\n")
    print(rows_markdown(rows))
    print(f"{len(records)} runs in {elapsed:.1f} s; tables, curves and pictures in {args.out}")
    return 0
