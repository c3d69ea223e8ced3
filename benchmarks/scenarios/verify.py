"""Shows that every suite scenario is flyable: a route that `gcs-planner check` accepts.

    python -m benchmarks.scenarios.verify [NAME ...] [--seed 1]

Plans each scenario with the default planner at its default budget (the scenario's
population × iterations), writes the route to `routes/NAME.path.json` and runs
`gcs-planner check` on it as a user would, as a path and as the mission `plan` would write
(the upload gate, `--rtl-alt` default). The committed routes are the proof the test suite
re-checks (tests/test_bench_quality.py), without planning.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.files import write_waypoints
from gcs_planner.mission.pathfile import save_path
from gcs_planner.planning.pipeline import plan_path

from . import HERE, SUITE, load

ROUTES = HERE / "routes"


def route_file(name: str) -> Path:
    return ROUTES / f"{name}.path.json"


def check_cli(scenario_file: Path, target: Path) -> subprocess.CompletedProcess:
    """`gcs-planner check SCENARIO TARGET` in a fresh process, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "gcs_planner", "check", str(scenario_file), str(target)],
                          capture_output=True, text=True)


def verify(name: str, seed: int) -> bool:
    scenario = load(name)
    start = time.perf_counter()
    outcome = plan_path(scenario, seed=seed)
    wall = time.perf_counter() - start
    ROUTES.mkdir(exist_ok=True)
    save_path(route_file(name), outcome.waypoints, scenario=SUITE[name].name, seed=seed,
              cost=round(float(outcome.cost.total), 3))
    with tempfile.TemporaryDirectory() as tmp:
        mission_file = Path(tmp) / "mission.waypoints"
        write_waypoints(mission_file, path_to_mission(scenario, outcome.waypoints))
        as_path, as_mission = check_cli(SUITE[name], route_file(name)), check_cli(SUITE[name], mission_file)
    ok = as_path.returncode == 0 and as_mission.returncode == 0
    print(f"{name}: seed {seed}, cost {outcome.cost.total:.1f}, plan {wall:.1f} s; "
          f"check path exit {as_path.returncode}, check mission exit {as_mission.returncode}", flush=True)
    if not ok:
        print(as_path.stdout + as_mission.stdout, flush=True)
    return ok


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=list(SUITE))
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    results = [verify(n, args.seed) for n in args.names]
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
