"""`gcs-planner bench functions`: the paper's Table 2 (and the shifted suite and the ablation)."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ..benchfuncs import FUNCTIONS, benchmark
from ..errors import InputError
from ..experiments import ProblemSpec, make_jobs, run_campaign, write_suite
from ..fsutil import atomic_directory
from ..optim import ABLATION, ALGORITHMS


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = "benchmark-function campaign (paper Table 2): B/W/M/Std, Wilcoxon p, convergence PNGs"
    p = bench_sub.add_parser("functions", help=text, description=text)
    p.add_argument("--runs", type=int, default=500, help="independent runs per function and algorithm (paper: 500)")
    p.add_argument("--iters", type=int, default=500, help="iterations per run (paper: 500)")
    p.add_argument("--pop", type=int, default=30, help="population size (paper: 30)")
    p.add_argument("--dim", type=int, default=30, help="dimension (paper: 30)")
    p.add_argument("--algos", default="ga,woa,hho,rwoa", help=f"comma-separated, from: {', '.join(ALGORITHMS)}")
    p.add_argument("--functions", default=",".join(FUNCTIONS), help="comma-separated, from F1 … F10")
    p.add_argument("--shifted", action="store_true", help="also run every function with its optimum shifted")
    p.add_argument("--ablation", action="store_true", help=f"also run the R*WOA ablation: {', '.join(ABLATION)}")
    p.add_argument("--workers", type=int, default=1, help="local worker processes")
    p.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786) instead of local workers")
    p.add_argument("--seed", type=int, default=0, help="run i uses seed SEED + i")
    p.add_argument("--stack", type=int, default=50, help="runs advanced together in one job")
    p.add_argument("--out", default="results/functions", help="output directory")
    p.set_defaults(func=run)


def _names(value: str, known: dict, flag: str) -> list[str]:
    names = [v.strip() for v in value.split(",") if v.strip()]
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise InputError(None, flag, f"unknown {unknown or 'empty list'}; choose from {', '.join(known)}")
    return names


def _check_positive(args: argparse.Namespace) -> None:
    for flag in ("runs", "iters", "pop", "dim", "workers", "stack"):
        if getattr(args, flag) < 1:
            raise InputError(None, f"--{flag}", "must be at least 1")
    if args.pop < 2:
        raise InputError(None, "--pop", "a population needs at least 2 members")


def run(args: argparse.Namespace) -> int:
    _check_positive(args)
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
