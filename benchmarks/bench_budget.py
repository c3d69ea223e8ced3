"""Does `--time-budget S` hold in a fresh process, where the user waits? (issue 25 item 4)

    python -m benchmarks.bench_budget                      # the suite, budgets 0.5, 1, 2 s, seeds 1-2
    python -m benchmarks.bench_budget --scenarios jb_dense_t300 --budgets 0.5 --seeds 3

Every run is its own process, as `gcs-planner plan --time-budget S` is: Python starts, imports
the package, loads the scenario, and calls `plan_path(scenario, seed=k, time_budget_s=S)`. The
budget's clock is `plan_path`'s own (`timings_s["total"]`: the scenario loaded to the route
returned); beside it the call's whole wall time, which adds numba's one-time load in a fresh
process (`cost.kernels.warm_up`, made before the clock starts), and the process's start-up
(interpreter, imports, scenario). *Holds* = total within 10 % or 50 ms of S, the issue's rule.
Prints a Markdown table with the load average; not a timed test.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

POINT = """
import json, sys, time
t0 = time.perf_counter()
from benchmarks.scenarios import load
from benchmarks.bench_quality import gate
from gcs_planner.planning.pipeline import plan_path
scenario = load(sys.argv[1])
t1 = time.perf_counter()
out = plan_path(scenario, seed=int(sys.argv[3]), time_budget_s=float(sys.argv[2]))
t2 = time.perf_counter()
print(json.dumps({"total": out.timings_s["total"], "call": t2 - t1, "startup": t1 - t0,
                  "passes": not gate(scenario, out.waypoints), "cost": float(out.cost.total), "timings": out.timings_s}))
"""


def holds(total: float, budget: float) -> bool:
    return total <= budget + max(0.1 * budget, 0.05)


def main(argv: list[str] | None = None) -> None:
    from benchmarks.scenarios import SUITE

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default=",".join(SUITE))
    parser.add_argument("--budgets", default="0.5,1,2")
    parser.add_argument("--seeds", type=int, default=2, help="seeds 1 … N")
    args = parser.parse_args(argv)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    rows = []
    loads = []
    for name in args.scenarios.split(","):
        for budget in args.budgets.split(","):
            runs = []
            for seed in range(1, args.seeds + 1):
                loads.append(os.getloadavg()[0])
                r = subprocess.run([sys.executable, "-c", POINT, name, budget, str(seed)], cwd=REPO, env=env,
                                   capture_output=True, text=True, timeout=600)
                runs.append(json.loads(r.stdout.strip().splitlines()[-1]))
            b = float(budget)
            totals = [x["total"] for x in runs]
            rows.append(f"| {name} | {budget} | {sum(x['passes'] for x in runs)}/{len(runs)} | "
                        f"{statistics.median(totals):.3f} | {max(totals):.3f} | {sum(holds(t, b) for t in totals)}/{len(runs)} | "
                        f"{statistics.median(x['call'] for x in runs):.2f} | {statistics.median(x['startup'] for x in runs):.2f} |")
            print(rows[-1], flush=True)
    print(f"\nload average (1 min) at the runs' starts: median {statistics.median(loads):.1f}, "
          f"range {min(loads):.1f}-{max(loads):.1f}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")
    print("| scenario | budget (s) | pass | median total (s) | max total (s) | holds | median call incl. numba load (s) | median start-up (s) |")
    print("|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
