"""`gcs-planner bench functions`: the paper's Table 2 (and the shifted suite and the ablation)."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ..experiments.functions import FUNCTIONS, benchmark
from ..errors import InputError
from ..experiments.campaign import (ProblemSpec, add_campaign_arguments, check_campaign_arguments,
                                    make_jobs, run_campaign, write_suite)
from ..fsutil import atomic_directory
from ..optim import ABLATION, ALGORITHMS


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = "benchmark-function campaign (paper Table 2): B/W/M/Std, Wilcoxon p, convergence PNGs"
    p = bench_sub.add_parser("functions", help=text, description=text)
    add_campaign_arguments(p, what="function", runs=500, pop=30, iters=500, stack=50, out="results/functions")
    p.add_argument("--dim", type=int, default=30, help="dimension (paper: 30)")
    p.add_argument("--algos", default="ga,woa,hho,rwoa", help=f"comma-separated, from: {', '.join(ALGORITHMS)}")
    p.add_argument("--functions", default=",".join(FUNCTIONS), help="comma-separated, from F1 … F10")
    p.add_argument("--shifted", action="store_true", help="also run every function with its optimum shifted")
    p.add_argument("--ablation", action="store_true", help=f"also run the R*WOA ablation: {', '.join(ABLATION)}")
    p.set_defaults(func=run)


def _names(value: str, known: dict, flag: str) -> list[str]:
    names = [v.strip() for v in value.split(",") if v.strip()]
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise InputError(None, flag, f"unknown {unknown or 'empty list'}; choose from {', '.join(known)}")
    return names


def run(args: argparse.Namespace) -> int:
    check_campaign_arguments(args)
    if args.dim < 1:
        raise InputError(None, "--dim", f"must be at least 1, got {args.dim}")
    algos = _names(args.algos, ALGORITHMS, "--algos")
    functions = _names(args.functions, FUNCTIONS, "--functions")
    suites = [("table2", False, algos)]
    if args.shifted:
        suites.append(("table2_shifted", True, algos))
    if args.ablation:
        suites += [("ablation", False, list(ABLATION))] + ([("ablation_shifted", True, list(ABLATION))] if args.shifted else [])

    jobs = []
    labels: dict[bool, set[str]] = {}
    for shifted in dict.fromkeys(s for _, s, _ in suites):
        members = list(dict.fromkeys(a for _, s, names in suites if s == shifted for a in names))
        specs = [
            ProblemSpec(f"{f}s" if shifted else f, benchmark, {"name": f, "dim": args.dim, "shifted": shifted}, True)
            for f in functions
        ]
        labels[shifted] = {spec.name for spec in specs}
        jobs += make_jobs(members, specs, args.runs, args.pop, args.iters, args.seed, args.stack)
    start = time.perf_counter()
    records = run_campaign(jobs, workers=args.workers, scheduler=args.scheduler, desc="bench functions")
    elapsed = time.perf_counter() - start

    with atomic_directory(args.out) as staging:
        for name, shifted, names in suites:
            mine = [r for r in records if r.problem in labels[shifted]]
            write_suite(staging, name, mine, names)
        settings = {k: v for k, v in vars(args).items() if k != "func"}
        settings |= {"campaign_wall_s": round(elapsed, 2), "numpy": np.__version__, "runs_total": len(records)}
        (staging / "settings.json").write_text(json.dumps(settings, indent=2) + "\n")
    print(f"{len(records)} runs in {elapsed:.1f} s; tables and curves in {args.out}")
    return 0
