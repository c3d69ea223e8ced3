"""`gcs-planner bench functions`: the paper's Table 2 (and the shifted suite and the ablation)."""

from __future__ import annotations

import argparse

from ..experiments.functions import FUNCTIONS
from ..optim import ABLATION, ALGORITHMS, PAPER_ALGORITHMS
from . import options
from .campaign_options import add_campaign_arguments, campaign_settings, check_campaign_arguments, parse_names


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = "benchmark-function campaign (paper Table 2): B/W/M/Std, Wilcoxon p, convergence PNGs"
    p = bench_sub.add_parser("functions", help=text, description=text)
    add_campaign_arguments(p, what="function", runs=500, pop=30, iters=500, stack=50, out="results/functions")
    p.add_argument("--dim", type=options.bounded_int(1, 10_000), default=30, help="dimension, 1-10000 (paper: 30)")
    p.add_argument("--algos", default=",".join(PAPER_ALGORITHMS), help=f"comma-separated, from: {', '.join(ALGORITHMS)}")
    p.add_argument("--functions", default=",".join(FUNCTIONS), help="comma-separated, from F1 … F10")
    p.add_argument("--shifted", action="store_true", help="also run every function with its optimum shifted")
    p.add_argument("--ablation", action="store_true", help=f"also run the R*WOA ablation: {', '.join(ABLATION)}")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..experiments.functions_campaign import run_functions_campaign

    check_campaign_arguments(args)
    runs_total, wall_s = run_functions_campaign(
        parse_names(args.algos, ALGORITHMS, "--algos"), parse_names(args.functions, FUNCTIONS, "--functions"),
        args.out, dim=args.dim, runs=args.runs, pop_size=args.pop, iters=args.iters, base_seed=args.seed,
        stack=args.stack, shifted=args.shifted, ablation=args.ablation, workers=args.workers,
        scheduler=args.scheduler, settings=campaign_settings(args), quiet=args.quiet)
    print(f"{runs_total} runs in {wall_s:.1f} s; tables and curves in {args.out} (open index.html)")
    return 0
