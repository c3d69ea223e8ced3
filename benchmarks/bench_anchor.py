"""Hybrid vs R*WOA vs the OMPL anchor, side by side on the same seeds (issue 14).

    python -m benchmarks.bench_anchor --runs 30 --workers 2            # maps 1-4 and the default mission
    python -m benchmarks.bench_anchor --runs 5 --scenarios map4         # a quick look

Per scenario and seed, in one process per scenario (so time-budgeted planners meet the same load):

* ``rwoa``: the paper's R*WOA at the paper's budget (pop 500, 200 iterations);
* ``hybrid``: the default planner at the same evaluation budget (500 × 201);
* ``hybrid@T``: the default planner with a wall-clock budget of T seconds (``--time-budget``);
* ``ompl-irrt`` / ``ompl-bitstar``: the flyable OMPL anchor (`planning.ompl_anchor`: every hard
  limit in OMPL's motion validator, turns cut, the scenario's waypoint count) with InformedRRT*
  and BIT* for T seconds.

Reported per planner: mean/best/worst of the paper cost F over the runs (infeasible runs count
in worst and in the rates, never in the mean), the share of runs passing every hard limit
(flyable), the median and maximum wall time per run, and the two-sided Wilcoxon rank-sum
p-value against R*WOA. ``hybrid@T``'s maximum wall time is the measured overshoot of its budget.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEM = REPO.parent / "shared" / "dem" / "ChrismasTerrain.tif"
SCENARIOS = {f"map{k}": REPO / "missions" / "paper" / f"map{k}.toml" for k in (1, 2, 3, 4)}
SCENARIOS["default"] = REPO / "gcs_planner" / "data" / "scenarios" / "default.toml"


def run_scenario(name: str, seeds: list[int], budget_s: float) -> dict[str, list[tuple[float, bool, float]]]:
    """(paper cost, flyable, wall s) per seed for every planner on one scenario."""
    from gcs_planner.checks.path import check_path
    from gcs_planner.optim import make_algorithm, optimize
    from gcs_planner.planning.hybrid import PLAN_SEEDING
    from gcs_planner.planning.ompl_anchor import anytime_routes
    from gcs_planner.planning.problem import PathProblem
    from gcs_planner.world.loader import load_scenario

    path = SCENARIOS[name]
    scenario = load_scenario(path, dem=str(DEM) if name.startswith("map") else None)
    problem = PathProblem(scenario)
    problem.evaluate(problem.lower[None])  # numba's first call: not any planner's time
    out: dict[str, list[tuple[float, bool, float]]] = {}

    def scored(x: np.ndarray) -> tuple[float, bool]:
        total = float(problem.breakdown(x).total)
        return total, math.isfinite(total) and not check_path(scenario, problem.encoding.decode(x))

    planners = {"rwoa": make_algorithm("rwoa"), "hybrid": make_algorithm("hybrid"),
                f"hybrid@{budget_s:g}": make_algorithm("hybrid", time_budget_s=budget_s)}
    for seed in seeds:
        for label, algo in planners.items():
            start = time.perf_counter()
            res = optimize(algo, problem, 500, 200, seed, seeding=PLAN_SEEDING)
            wall = time.perf_counter() - start
            out.setdefault(label, []).append((*scored(res.best_x), wall))
        for planner in ("irrt", "bitstar"):
            for route in anytime_routes(scenario, planner, seed, [budget_s]):
                W = route.waypoints
                total = math.inf if W is None else float(problem.model.evaluate(W).total)
                ok = W is not None and math.isfinite(total) and not check_path(scenario, W)
                out.setdefault(f"ompl-{planner}", []).append((total, ok, route.wall_s))
    return out


def summary_rows(name: str, results: dict[str, list[tuple[float, bool, float]]]) -> list[str]:
    from scipy.stats import ranksums

    ref = [c for c, _, _ in results["rwoa"]]
    rows = []
    for label, runs in results.items():
        costs = [c for c, _, _ in runs]
        finite = [c for c in costs if math.isfinite(c)]
        walls = [w for _, _, w in runs]
        p = "—" if label == "rwoa" else f"{ranksums(ref, costs).pvalue:.2E}"
        mean = f"{statistics.mean(finite):.1f}" if finite else "—"
        best = f"{min(costs):.1f}"
        worst = f"{max(costs):.1f}"
        fly = 100.0 * sum(ok for _, ok, _ in runs) / len(runs)
        rows.append(f"| {name} | {label} | {mean} | {best} | {worst} | {fly:.0f} | {statistics.median(walls):.3f} | "
                    f"{max(walls):.3f} | {p} |")
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30, help="seeds 1 … runs")
    parser.add_argument("--budget", type=float, default=0.5, help="wall time of hybrid@T and of the OMPL planners (s)")
    parser.add_argument("--scenarios", default=",".join(SCENARIOS), help=f"from {', '.join(SCENARIOS)}")
    parser.add_argument("--workers", type=int, default=1, help="scenarios planned in parallel processes")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.scenarios.split(",") if n.strip()]
    seeds = list(range(1, args.runs + 1))
    load_before = os.getloadavg()
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = {n: pool.submit(run_scenario, n, seeds, args.budget) for n in names}
        results = {n: f.result() for n, f in futures.items()}
    elapsed = time.perf_counter() - start
    from .machine import describe

    print(describe())
    print(f"load average before: {', '.join(f'{v:.2f}' for v in load_before)}; {elapsed:.1f} s on {args.workers} worker(s); "
          f"seeds 1-{args.runs}; time budget {args.budget:g} s\n")
    print("| scenario | planner | mean F | best F | worst F | flyable % | median wall (s) | max wall (s) | p vs R*WOA |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in names:
        print("\n".join(summary_rows(n, results[n])))


if __name__ == "__main__":
    main()
