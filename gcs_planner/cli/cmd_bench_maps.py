"""`gcs-planner bench maps`: the paper's Table 5 on its four DEM maps, with our numbers beside its."""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..optim import ABLATION, ALGORITHMS, PAPER_ALGORITHMS
from ..world.choices import Encoding
from .environment import kernel_from_environment
from .campaign_options import add_campaign_arguments, campaign_settings, check_campaign_arguments, parse_names


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = "DEM-map campaign (paper Table 5): B/W/M/Std of the paper cost, feasible rates, times, Wilcoxon p, curves"
    p = bench_sub.add_parser("maps", help=text, description=text)
    add_campaign_arguments(p, what="map", runs=30, pop=500, iters=200, stack=10, out="results/maps")
    p.add_argument("--algos", default=",".join(PAPER_ALGORITHMS), help=f"comma-separated, from: {', '.join(ALGORITHMS)}")
    p.add_argument("--ablation", action="store_true", help=f"run the R*WOA ablation instead: {', '.join(ABLATION)}")
    p.add_argument("--encoding", choices=tuple(Encoding), help="replace the maps' decision-vector encoding")
    p.add_argument("--paper-objective", action="store_true",
                   help="optimise the paper's cost alone (no hard-limit penalties in the search)")
    p.add_argument("--maps", default="1,2,3,4", help="comma-separated map numbers (paper Table 3)")
    p.add_argument("--dem", help="the paper's DEM (default: the maps' own path, ../shared/dem/ChrismasTerrain.tif)")
    p.set_defaults(func=run)


def _maps(value: str) -> list[int]:
    try:
        maps = [int(m) for m in value.split(",") if m.strip()]
    except ValueError:
        raise InputError(None, "--maps", f"expected map numbers like 1,2,3,4, got {value!r}") from None
    if not maps or any(m not in (1, 2, 3, 4) for m in maps):
        raise InputError(None, "--maps", f"maps are 1 to 4, got {value!r}")
    return maps


def run(args: argparse.Namespace) -> int:
    from ..experiments.campaign import rows_markdown  # heavy imports only when the campaign runs
    from ..experiments.maps import run_maps_campaign

    check_campaign_arguments(args)
    algos = list(ABLATION) if args.ablation else parse_names(args.algos, ALGORITHMS, "--algos")
    result = run_maps_campaign(algos, _maps(args.maps), args.out, dem=args.dem, runs=args.runs, pop_size=args.pop,
                               iters=args.iters, base_seed=args.seed, stack=args.stack, workers=args.workers,
                               scheduler=args.scheduler, encoding=args.encoding, paper_objective=args.paper_objective,
                               kernel=kernel_from_environment(), settings=campaign_settings(args), quiet=args.quiet)
    print(rows_markdown(result.rows))
    print(f"{result.runs_total} runs in {result.wall_s:.1f} s; tables, curves and pictures in {args.out} (open index.html)")
    return 0
