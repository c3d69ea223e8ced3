"""Optimiser speed (issue 6, items c and d): one run of each optimiser on a 30-D function at the
paper's Table 2 budget (30 whales × 500 iterations), and the whole `bench functions` campaign
at the paper's settings (10 functions × 4 algorithms × 500 runs) on 1 and 2 workers.

    python -m benchmarks.bench_optimizers                 # from the repo root; ~15 min on 2 cores
    python -m benchmarks.bench_optimizers --runs 50       # a 10x smaller campaign
    python -m benchmarks.bench_optimizers --no-campaign   # per-run figures only

Per-run figures are medians over `--repeats` runs, both alone (R = 1) and amortised inside a
stack of 50 runs (how the campaign runs them). Campaign figures are single wall-clock runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from gcs_planner.experiments.functions import FUNCTIONS, benchmark
from gcs_planner.experiments.campaign import ProblemSpec, make_jobs, run_campaign
from gcs_planner.optim import optimize, optimize_runs

ALGOS = ["ga", "woa", "hho", "rwoa"]


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            return next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or "unknown"


def per_run(function: str, repeats: int, stack: int) -> None:
    print(f"\none run on {function} (d = 30, pop 30, 500 iterations), median of {repeats}")
    print(f"{'algorithm':10s} {'alone (s)':>10s} {f'in stack of {stack} (s/run)':>26s}")
    for algo in ALGOS:
        alone = []
        for seed in range(repeats):
            start = time.perf_counter()
            optimize(algo, benchmark(function, 30, seeds=[seed]), 30, 500, seed)
            alone.append(time.perf_counter() - start)
        stacked = []
        for rep in range(max(1, repeats // 5)):
            seeds = list(range(rep * stack, (rep + 1) * stack))
            start = time.perf_counter()
            optimize_runs(algo, benchmark(function, 30, seeds=seeds), 30, 500, seeds)
            stacked.append((time.perf_counter() - start) / stack)
        print(f"{algo:10s} {statistics.median(alone):10.4f} {statistics.median(stacked):26.4f}")


def campaign(runs: int, workers: int) -> float:
    specs = [ProblemSpec(f, benchmark, {"name": f, "dim": 30}, seeded=True) for f in FUNCTIONS]
    jobs = make_jobs(ALGOS, specs, runs, 30, 500)
    start = time.perf_counter()
    run_campaign(jobs, workers=workers)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--function", default="F1", choices=list(FUNCTIONS))
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--stack", type=int, default=50)
    parser.add_argument("--runs", type=int, default=500, help="campaign runs per function and algorithm")
    parser.add_argument("--workers", default="1,2", help="worker counts to time the campaign on")
    parser.add_argument("--no-campaign", action="store_true")
    args = parser.parse_args()
    print(f"numpy {np.__version__}, {cpu_name()}, {os.cpu_count()} CPUs, Python {platform.python_version()}")
    per_run(args.function, args.repeats, args.stack)
    if not args.no_campaign:
        print(f"\nbench functions campaign: 10 functions × 4 algorithms × {args.runs} runs × 500 iterations")
        for workers in (int(w) for w in args.workers.split(",")):
            print(f"  {workers} worker(s): {campaign(args.runs, workers):8.1f} s", flush=True)


if __name__ == "__main__":
    main()
