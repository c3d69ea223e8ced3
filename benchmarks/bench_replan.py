"""Replanning in flight (issue 22): how long from "a new zone is known" to "a new route passed the checks".

    python -m benchmarks.bench_replan            # from the repo root; --runs, --seed, --budget (repeatable), --cold
    python -m benchmarks.bench_replan --flight   # and the flight half: fly --watch on the mocked vehicle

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


# ---------------------------------------------------------------------------- the flight half (replan-fly)

FLIGHT_SPEEDUP = 40.0  # the mocked vehicle's simulated time, as tests/test_inflight_flight.py flies it


def fly_once(scenario: Scenario, mission: Mission, workdir: Path, zone_xy: np.ndarray) -> dict | None:
    """One `fly --watch` on the mocked vehicle, through the API: the default mission flown in AUTO,
    a zone file written once the vehicle has flown `FLOWN_FRACTION` of the route; the decision's
    timings (flight.json's `replanning.decisions[0]`), or None when no new route was made current."""
    import gcs_planner as gp
    from gcs_planner.api.inflight import InflightFlight, InflightKind, ReplanOptions
    from gcs_planner.mavlink.flight import EventKind
    from gcs_planner.outputs.flight_report import ground_amsl
    from gcs_planner.sim.flight_sim import FlightModel
    from gcs_planner.sim.vehicle import MockVehicle

    frame = RouteFrame.for_scenario(scenario)
    cruise = np.array([[p.x, p.y] for p in build_route(mission.items, frame).cruise])
    seg = np.hypot(*np.diff(cruise, axis=0).T)
    zone_file = workdir / "zones.geojson"
    lat, lon = scenario.georef.to_wgs84(np.array([zone_xy[0]]), np.array([zone_xy[1]]))
    zone = ('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"radius_m": %g}, '
            '"geometry": {"type": "Point", "coordinates": [%.8f, %.8f]}}]}' % (ZONE_RADIUS_M, lon[0], lat[0]))
    sim = FlightModel(speedup=FLIGHT_SPEEDUP, ground=ground_amsl(scenario))
    with MockVehicle(sim=sim) as mock, gp.connect(mock.url, item_timeout_s=0.2, retries=10) as vehicle:
        record = gp.flight_record(vehicle.upload(gp.gate_upload(mission, scenario=scenario), verify=True))
        flight = InflightFlight(vehicle, record, scenario, watch=[zone_file], options=ReplanOptions(speedup=FLIGHT_SPEEDUP))
        vehicle.start_mission()
        written = False
        for event in flight.follow(deadline=time.monotonic() + 300):
            if event.kind == EventKind.SAMPLE and not written:
                x, y = scenario.georef.from_wgs84(np.array([event.sample.lat]), np.array([event.sample.lon]))
                k = int(np.argmin(np.hypot(cruise[:, 0] - x[0], cruise[:, 1] - y[0])))
                if seg[:k].sum() >= FLOWN_FRACTION * seg.sum():
                    aside = zone_file.with_suffix(".tmp")
                    aside.write_text(zone)
                    os.replace(aside, zone_file)  # atomically, as the tools that save zone files do
                    written = True
            if event.kind in (InflightKind.SWITCHED, InflightKind.FAIL_SAFE):
                break
    done = [d for d in record.decisions if d.outcome == "new route"]
    return None if not done else {"detect": done[0].detect_s, "plan": done[0].planning_s, "gate": done[0].gate_s,
                                  "upload": done[0].phases_s["upload"], "verify": done[0].phases_s["verify"],
                                  "latency": done[0].latency_s, "set current": done[0].phases_s.get("set current")}


def report_flight(runs: int) -> list[dict]:
    """The issue's latency, file change seen -> new mission verified, on the mocked vehicle flying the
    default plan: `runs` flights, each with its parts (detect, plan, gate, upload, verify), and the load."""
    case = default_case()
    centre, _, _ = _along(np.array([[p.x, p.y, p.z] for p in build_route(case.mission.items,
                                   RouteFrame.for_scenario(case.scenario)).cruise]), ZONE_FRACTION)
    results, loads = [], []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as work:
            results.append(fly_once(case.scenario, case.mission, Path(work), centre[:2]))
        loads.append(os.getloadavg()[0])
    done = [r for r in results if r is not None]
    print(f"\nflight half: {runs} flights of the default plan on the mocked vehicle at {FLIGHT_SPEEDUP:g}x, a "
          f"{ZONE_RADIUS_M:g} m cylinder written at {ZONE_FRACTION:.2f} of the route when the vehicle has flown "
          f"{FLOWN_FRACTION:.2f}; file change seen -> new mission verified on board")
    print(f"  new missions verified and current: {len(done)}/{runs}")
    if done:
        print("  seconds, median [min-max]:")
        for name in ("detect", "plan", "gate", "upload", "verify", "latency", "set current"):
            print(f"    {name:11s} {_spread([r[name] for r in done])}")
    print(f"  1-minute load average during the runs: {_spread(loads)}")
    return done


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
    parser.add_argument("--flight", action="store_true", help="also the flight half: fly --watch on the mocked vehicle")
    parser.add_argument("--flight-only", action="store_true", help="only the flight half")
    args = parser.parse_args(argv)
    if args.cold_child:
        return _cold_child(args.cold_child, args.warm_up)
    print(describe())
    if not args.flight_only:
        case = default_case()
        for budget in args.budget or [DEFAULT_BUDGET_S]:
            report_planning(case, args.runs, args.seed, budget)
        if args.cold:
            report_cold(case, args.cold)
    if args.flight or args.flight_only:
        report_flight(args.runs)


if __name__ == "__main__":
    main()
