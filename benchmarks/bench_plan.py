"""One `plan` at the paper's budget (issue 6, item b): RRT* initialisation, optimisation, output.

    python -m benchmarks.bench_plan            # from the repo root

Warm figures are medians over repeated plans in one process (numba loaded, DEM read); the cold
figure is a fresh `gcs-planner plan` process, the way a user runs it, imports and numba's
first-use cost included. Map 4 is the paper's scenario; the default scenario adds bilinear
terrain and the leg terrain check.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gcs_planner.outputs.plan_files import write_outputs
from gcs_planner.planning.pipeline import plan_path
from gcs_planner.world.loader import load_scenario

from .machine import describe, repeats_and_seed_main

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = {"map4": REPO / "missions" / "paper" / "map4.toml", "default": REPO / "gcs_planner" / "data" / "scenarios" / "default.toml"}
STAGES = ("rrt_init", "optimise", "check", "output", "total")


def warm_plan(path: Path, seed: int) -> dict[str, float]:
    """Stage times of one plan (pop 500, 200 iterations) and of writing its files."""
    outcome = plan_path(load_scenario(path), algorithm="rwoa", pop_size=500, iters=200, seed=seed)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        write_outputs(outcome, Path(out) / "plan", alt_frame="relative", finish="land")
        output = time.perf_counter() - start
    t = outcome.timings_s
    return {"rrt_init": t["rrt_init"], "optimise": t["optimise"], "check": t["check"], "output": output,
            "total": t["total"] + output}


def cold_plan(path: Path, seed: int) -> float:
    """Wall time of a fresh `gcs-planner plan` process writing its files (--force: time, not gate)."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "plan", str(path), "--seed", str(seed),
                        "--out", str(Path(out) / "plan"), "--force"], check=False, capture_output=True, cwd=REPO)
        return time.perf_counter() - start


def report(repeats: int, seed: int) -> None:
    print(describe())
    print(f"\n(b) one rwoa plan, pop 500, 200 iterations (map4: 10 waypoints, default: 12); median of {repeats} in one process (s)")
    print(f"{'scenario':9s} " + " ".join(f"{s:>9s}" for s in STAGES) + f" {'cold CLI':>9s}")
    for name, path in SCENARIOS.items():
        warm_plan(path, seed)  # untimed: loads the DEM cache, numba, matplotlib
        runs = [warm_plan(path, seed + r) for r in range(repeats)]
        medians = [statistics.median(r[s] for r in runs) for s in STAGES]
        cold = cold_plan(path, seed)
        print(f"{name:9s} " + " ".join(f"{m:9.3f}" for m in medians) + f" {cold:9.2f}")


def main(argv: list[str] | None = None) -> None:
    repeats_and_seed_main(__doc__, report, 5, argv)


if __name__ == "__main__":
    main()
