"""A fresh `gcs-planner plan` process, files and pictures included: median of N (issue 14, item 4).

    python -m benchmarks.bench_plan_cold                       # this tree: hybrid and rwoa
    git archive main | tar -x -C /tmp/base                     # a baseline tree, e.g. main
    python -m benchmarks.bench_plan_cold --baseline /tmp/base  # the same commands on it, interleaved

Each command runs as a new process (``python -m gcs_planner plan …``), the way a user runs it:
imports, DEM read, numba's first call, planning, mission files, report and three PNGs. One
untimed run of each command first fills numba's on-disk cache. Runs of the compared commands
are interleaved, so a burst of load on the shared machine hits them alike; the 1-minute load
average is printed before and after.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEM = REPO.parent / "shared" / "dem" / "ChrismasTerrain.tif"
SCENARIOS = {"map4": (Path("missions/paper/map4.toml"), ["--dem", str(DEM)]),  # relative to the tree timed
             "default": (Path("gcs_planner/data/scenarios/default.toml"), [])}


def fresh_plan(tree: Path, scenario: str, algo: str | None, seed: int) -> float:
    """Wall time of one `plan` process importing gcs_planner from `tree`."""
    path, extra = SCENARIOS[scenario]
    # bytecode cached as an installed wheel has it (pip compiles it); a shell that sets
    # PYTHONDONTWRITEBYTECODE would otherwise recompile every module in every process (~0.1 s)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"} | {"PYTHONPATH": str(tree)}
    cmd = [sys.executable, "-m", "gcs_planner", "--quiet", "plan", str(tree / path), "--seed", str(seed), "--force", *extra]
    cmd += ["--algo", algo] if algo else []
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        done = subprocess.run([*cmd, "--out", str(Path(out) / "plan")], capture_output=True, cwd=tree, env=env)
        wall = time.perf_counter() - start
        if done.returncode not in (0, 1) or not (Path(out) / "plan" / "view3d.png").exists():
            raise RuntimeError(f"{' '.join(cmd)} failed: {done.stderr.decode()[-2000:]}")
    return wall


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--baseline", type=Path, help="another source tree to time beside this one (e.g. main)")
    parser.add_argument("--scenarios", default="map4,default")
    args = parser.parse_args(argv)
    cases = []
    for scenario in args.scenarios.split(","):
        cases += [("this", REPO, scenario, None), ("this", REPO, scenario, "rwoa")]
        if args.baseline:
            cases.append(("baseline", args.baseline, scenario, None))
    for _, tree, scenario, algo in cases:
        fresh_plan(tree, scenario, algo, args.seed)  # untimed: numba's cache, the OS file cache
    load_before = os.getloadavg()
    times: dict[int, list[float]] = {i: [] for i in range(len(cases))}
    for _ in range(args.repeats):
        for i, (_, tree, scenario, algo) in enumerate(cases):
            times[i].append(fresh_plan(tree, scenario, algo, args.seed))
    load_after = os.getloadavg()
    print(f"load average before {', '.join(f'{v:.2f}' for v in load_before)}, "
          f"after {', '.join(f'{v:.2f}' for v in load_after)}; {os.cpu_count()} CPUs; seed {args.seed}")
    print("| tree | scenario | algorithm | median (s) | min (s) | max (s) | runs |")
    print("|---|---|---|---|---|---|---|")
    for i, (label, _, scenario, algo) in enumerate(cases):
        t = times[i]
        print(f"| {label} | {scenario} | {algo or 'scenario default'} | {statistics.median(t):.2f} | {min(t):.2f} | "
              f"{max(t):.2f} | {len(t)} |")


if __name__ == "__main__":
    main()
