"""What the RRT* initialisation buys on the paper's maps: initial populations, random vs RRT*.

For each map and seed, builds the population R*WOA starts from (`PathProblem.rrt_population`)
and the uniform one WOA starts from, and reports the share of individuals that are feasible in
the paper's sense and that pass every hard limit of the search ordering, and the best and
median paper cost of the feasible ones. Run: `python -m benchmarks.bench_init [--seeds 10]`.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from gcs_planner.experiments.maps import map_problem, PAPER_MAPS

from .machine import describe


def population_stats(problem, X: np.ndarray) -> tuple[float, float, float, float]:
    """(feasible share, hard-limit share, best finite total, median finite total)."""
    c = problem.breakdown(X)
    ok_limits = c.feasible & (c.limit_excess == 0)
    finite = c.total[np.isfinite(c.total)]
    best = float(finite.min()) if finite.size else float("inf")
    median = float(np.median(finite)) if finite.size else float("inf")
    return float(c.feasible.mean()), float(ok_limits.mean()), best, median


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--pop", type=int, default=500)
    parser.add_argument("--dem", default=None)
    args = parser.parse_args()
    print(describe())
    print(f"population {args.pop}, seeds 0..{args.seeds - 1}; medians over seeds")
    print("| map | init | feasible % | hard limits % | best total | median total | seconds |")
    print("|---|---|---|---|---|---|---|")
    for k in (1, 2, 3, 4):
        problem = map_problem(str(PAPER_MAPS / f"map{k}.toml"), args.dem)
        for label in ("uniform", "rrt"):
            rows, times = [], []
            for seed in range(args.seeds):
                rng = np.random.default_rng(seed)
                start = time.perf_counter()
                if label == "rrt":
                    X = problem.rrt_population(args.pop, rng)
                else:
                    X = problem.lower + rng.random((args.pop, problem.lower.size)) * (problem.upper - problem.lower)
                times.append(time.perf_counter() - start)
                rows.append(population_stats(problem, X))
            f, lim, best, med = np.median(np.array(rows), axis=0)
            print(f"| Map{k} | {label} | {100 * f:.1f} | {100 * lim:.1f} | {best:.4g} | {med:.4g} | {np.median(times):.3f} |")


if __name__ == "__main__":
    main()
