"""Replanning in flight (issue 22): how long from "a new zone is known" to "a new route passed the checks".

    python -m benchmarks.bench_replan            # from the repo root; --runs, --seed, --budget (repeatable), --cold

The default scenario's route (planned once, evaluation budget), flown at 10 m/s (ArduPilot's
WPNAV_SPEED default); at a third of its length a 300 m cylinder appears on the remaining route,
about halfway along it. Each run is one `planning.replan.replan_from` call with the 1 s default
budget and its own seed: the decision (the remaining route against every limit), the plan (the
anytime planner, its check of the new route included) and that check alone. The issue's whole
latency, file change seen -> new mission verified, adds the flight side (detect, gate, upload,
verify: `fly --watch`'s), measured on the mocked vehicle in its own section of this file.

Not a timed test: it prints numbers, with the load average they were measured under.
"""

from __future__ import annotations

import argparse
import math
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.items import Mission
from gcs_planner.mission.route import Route, RouteFrame, build_route
from gcs_planner.planning.pipeline import plan_path
from gcs_planner.planning.replan import DEFAULT_BUDGET_S, DEFAULT_LEAD_S, NewRoute, VehicleState, replan_from, warm_up
from gcs_planner.world.loader import load_scenario
from gcs_planner.world.scenario import Scenario, Threats

from .machine import describe

REPO = Path(__file__).resolve().parents[1]
DEFAULT = REPO / "gcs_planner" / "data" / "scenarios" / "default.toml"
SPEED_M_S = 10.0  # ArduPilot Copter WPNAV_SPEED default, 1000 cm/s
FLOWN_FRACTION = 1 / 3  # where the vehicle is when the zone appears
ZONE_FRACTION = 0.5  # where on the route the cylinder's centre sits
ZONE_RADIUS_M = 300.0


@dataclass(frozen=True)
class ReplanCase:
    """The moment a zone appears: the scenario and its mission, the vehicle, its remaining route, the zone."""

    scenario: Scenario
    mission: Mission
    state: VehicleState
    remaining: Route
    zone: Threats


def _along(points: np.ndarray, fraction: float) -> tuple[np.ndarray, int, np.ndarray]:
    """The point `fraction` of the way along a polyline (horizontally), the index of the vertex
    after it, and the direction of its segment."""
    seg = np.hypot(*np.diff(points[:, :2], axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    at = fraction * cum[-1]
    i = int(np.searchsorted(cum, at, side="right"))
    a, b = points[i - 1], points[i]
    return a + (at - cum[i - 1]) / seg[i - 1] * (b - a), i, b - a


def default_case(seed: int = 1) -> ReplanCase:
    """The default scenario's planned route, the vehicle a third of the way along it, a cylinder on what is left."""
    scenario = load_scenario(DEFAULT)
    outcome = plan_path(scenario, seed=seed)
    mission = path_to_mission(scenario, outcome.waypoints)
    frame = RouteFrame.for_scenario(scenario)
    flown = build_route(mission.items, frame)
    cruise = np.array([[p.x, p.y, p.z] for p in flown.cruise])
    here, after, direction = _along(cruise, FLOWN_FRACTION)
    centre, _, _ = _along(cruise, ZONE_FRACTION)
    lat, lon = scenario.georef.to_wgs84(np.array([here[0]]), np.array([here[1]]))
    remaining = build_route(mission.items, frame, home=(flown.home.lat, flown.home.lon, flown.home.z),
                            first_seq=flown.cruise[after].seq, start=(float(lat[0]), float(lon[0]), float(here[2])))
    course = math.degrees(math.atan2(direction[0], direction[1])) % 360.0
    state = VehicleState(float(here[0]), float(here[1]), float(here[2]), course, SPEED_M_S, flown.cruise[after].seq)
    zone = Threats(centers=centre[None, :2].copy(), z=np.zeros(1), radii=np.array([ZONE_RADIUS_M]))
    return ReplanCase(scenario, mission, state, remaining, zone)


def _spread(values: list[float]) -> str:
    return f"{statistics.median(values):7.3f} [{min(values):.3f}-{max(values):.3f}]"


def report_planning(case: ReplanCase, runs: int, seed: int, budget_s: float = DEFAULT_BUDGET_S) -> list[NewRoute]:
    """`runs` replans of the case, one seed each, after one untimed warm-up (numba, caches)."""
    replan_from(case.scenario, case.state, remaining=case.remaining, new_threats=case.zone, budget_s=budget_s, seed=seed)
    decisions, loads = [], []
    for r in range(runs):
        decisions.append(replan_from(case.scenario, case.state, remaining=case.remaining, new_threats=case.zone,
                                     budget_s=budget_s, lead_s=DEFAULT_LEAD_S, seed=seed + r))
        loads.append(os.getloadavg()[0])
    routes = [d for d in decisions if isinstance(d, NewRoute)]
    print(f"\nplanning half: {runs} replans, budget {budget_s:g} s, seeds {seed}..{seed + runs - 1}; "
          f"vehicle at {FLOWN_FRACTION:.2f} of the route, {SPEED_M_S:g} m/s, a {ZONE_RADIUS_M:g} m cylinder at "
          f"{ZONE_FRACTION:.2f}")
    print(f"  new routes that passed the checks: {len(routes)}/{runs}"
          + "".join(f"; run {i}: {type(d).__name__} {getattr(d, 'reason', '')}" for i, d in enumerate(decisions)
                    if not isinstance(d, NewRoute)))
    print("  seconds, median [min-max]:")
    for name in ("decide_s", "plan_s", "gate_s", "total_s"):
        print(f"    {name:9s} {_spread([getattr(d.timings, name) for d in decisions])}")
    if routes:
        print(f"  cost of the new route: {_spread([float(d.cost.total) for d in routes])}")
    print(f"  1-minute load average during the runs: {_spread(loads)}")
    return routes


def _cold_child(case_file: str, warm: bool) -> None:
    """In a fresh process: (optionally `warm_up`, then) one replan; prints what it took."""
    started = time.perf_counter()
    with open(case_file, "rb") as f:
        case = pickle.load(f)
    warm_s = warm_up(case.scenario) if warm else 0.0
    d = replan_from(case.scenario, case.state, remaining=case.remaining, new_threats=case.zone, seed=1)
    print(f"{type(d).__name__} {d.timings.total_s:.3f} {warm_s:.3f} {time.perf_counter() - started:.3f}")


def report_cold(case: ReplanCase, runs: int) -> None:
    """The first replan in a fresh process, without and with `warm_up` before it."""
    print(f"\ncold: the first replan in a fresh process (1 s budget), {runs} processes each")
    with tempfile.TemporaryDirectory() as folder:
        case_file = str(Path(folder) / "case.pkl")
        with open(case_file, "wb") as f:
            pickle.dump(case, f)
        for warm in (False, True):
            lines = [subprocess.run([sys.executable, "-m", "benchmarks.bench_replan", "--cold-child", case_file]
                                    + (["--warm-up"] if warm else []), capture_output=True, text=True, cwd=REPO,
                                    check=True).stdout.split() for _ in range(runs)]
            kinds = [line[0] for line in lines]
            print(f"  {'after warm_up' if warm else 'no warm-up':13s} replan {_spread([float(x[1]) for x in lines])} s; "
                  f"warm_up {_spread([float(x[2]) for x in lines])} s; new routes {kinds.count('NewRoute')}/{runs} "
                  f"(load {os.getloadavg()[0]:.2f})")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=12, help="replans behind each median (at least 10)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--budget", type=float, action="append", help=f"planning budget, s (repeatable; default {DEFAULT_BUDGET_S:g})")
    parser.add_argument("--cold", type=int, default=3, help="fresh processes for the cold first replan (0: skip)")
    parser.add_argument("--cold-child", help=argparse.SUPPRESS)
    parser.add_argument("--warm-up", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.cold_child:
        return _cold_child(args.cold_child, args.warm_up)
    print(describe())
    case = default_case()
    for budget in args.budget or [DEFAULT_BUDGET_S]:
        report_planning(case, args.runs, args.seed, budget)
    if args.cold:
        report_cold(case, args.cold)


if __name__ == "__main__":
    main()
