"""What the in-flight replanning tests share: the default plan on the mocked vehicle, the zone file
they write, and the .tlog read back with pymavlink (the expected values' independent source)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.mavlink.wire import mavutil
from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.pathfile import load_path, save_path
from gcs_planner.mission.route import RouteFrame, build_route
from gcs_planner.world.loader import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "gcs_planner" / "data" / "scenarios" / "default.toml"
PINNED = ROOT / "tests" / "data" / "default_plan_path.json"
SPEEDUP = 40.0  # 14 km at 10 m/s in ~40 s of wall time; the lead (budget + upload) is ~800 m of flight
ZONE_RADIUS_M = 300.0
ZONE_FRACTION = 0.5  # where on the route the cylinder is centred: half way, as benchmarks/bench_replan.py puts it
FLOWN_FRACTION = 1 / 3  # the zone is written once the vehicle has flown this much of the route
FAST = ["--item-timeout", "0.2", "--retries", "10"]


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    """The scenario, its mission from the pinned default path, the plan folder, and the route's
    cruise points (planning frame) with their seqs."""
    scenario = load_scenario(SCENARIO)
    W = load_path(PINNED)
    mission = path_to_mission(scenario, W, with_fence=False)
    folder = tmp_path_factory.mktemp("default-plan")
    m.write_plan(folder / "mission.plan", mission)
    save_path(folder / "path.json", W, scenario=str(SCENARIO))
    route = build_route(mission.items, RouteFrame.for_scenario(scenario))
    return scenario, mission, folder, route


def along(route, fraction: float) -> tuple[np.ndarray, int]:
    """The point `fraction` of the way along the cruise (horizontally) and the seq of the item after it."""
    P = np.array([[p.x, p.y] for p in route.cruise])
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P, axis=0).T))])
    i = int(np.searchsorted(cum, fraction * cum[-1], side="right"))
    t = (fraction * cum[-1] - cum[i - 1]) / (cum[i] - cum[i - 1])
    return P[i - 1] + t * (P[i] - P[i - 1]), route.cruise[i].seq


def flown_fraction(route, scenario, lat: float, lon: float) -> float:
    """How far along the cruise (horizontally, 0 to 1) the point nearest to (lat, lon) lies."""
    P = np.array([[p.x, p.y] for p in route.cruise])
    x, y = scenario.georef.from_wgs84(np.array([lat]), np.array([lon]))
    q = np.array([float(x[0]), float(y[0])])
    seg = np.diff(P, axis=0)
    length = np.hypot(*seg.T)
    t = np.clip(np.einsum("ij,ij->i", q - P[:-1], seg) / np.maximum(length, 1e-9) ** 2, 0.0, 1.0)
    k = int(np.argmin(np.hypot(*(P[:-1] + t[:, None] * seg - q).T)))
    return float((length[:k].sum() + t[k] * length[k]) / length.sum())


def write_zone(path: Path, scenario, xy: np.ndarray, radius_m: float = ZONE_RADIUS_M) -> None:
    """A GeoJSON cylinder at planning-frame `xy`, atomically replaced (write aside, rename over)."""
    lat, lon = scenario.georef.to_wgs84(np.array([xy[0]]), np.array([xy[1]]))
    doc = {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"radius_m": radius_m},
           "geometry": {"type": "Point", "coordinates": [float(lon[0]), float(lat[0])]}}]}
    aside = path.with_suffix(".tmp")
    aside.write_text(json.dumps(doc))
    os.replace(aside, path)


def tlog_track(tlog: Path, scenario) -> tuple[np.ndarray, list[tuple[bool, str]]]:
    """Planning-frame (x, y) of every GLOBAL_POSITION_INT in the .tlog, and (armed, mode) of every
    vehicle HEARTBEAT, read back with pymavlink."""
    log = mavutil.mavlink_connection(str(tlog))
    lat, lon, beats = [], [], []
    while (msg := log.recv_match(type=["GLOBAL_POSITION_INT", "HEARTBEAT"])) is not None:
        if msg.get_type() == "GLOBAL_POSITION_INT":
            lat.append(msg.lat / 1e7)
            lon.append(msg.lon / 1e7)
        elif msg.get_srcSystem() == 1:
            beats.append((bool(msg.base_mode & 128), mavutil.mode_string_v10(msg)))
    x, y = scenario.georef.from_wgs84(np.array(lat), np.array(lon))
    return np.column_stack([x, y]), beats


def said(events) -> list[str]:
    """The replanner's events, for a failing assertion's message."""
    return [e.text for e in events if isinstance(e.kind, InflightKind)]


def count_in_tlog(tlog: Path, kind: str) -> int:
    log = mavutil.mavlink_connection(str(tlog))
    n = 0
    while log.recv_match(type=kind) is not None:
        n += 1
    return n


TOLERANCE_M = 5.0  # the flight model (and SITL) cut corners by ~3 m and accept a waypoint within 2 m


def assert_exit_matches_the_flight(returncode: int, report: dict, scenario) -> None:
    """Exit 0, or 1 exactly when a limit was broken in flight: as for the default plan flown without
    a zone (sitl_tests/test_flight.py), the one a flight can break is the terrain clearance, on a leg
    the plan (here the new route) put within the tracking tolerance of it."""
    assert returncode == (1 if report["violations"] else 0), report["violations"]
    assert all(v.startswith("came within") and "of the terrain" in v for v in report["violations"]), report["violations"]
    if report["violations"]:
        clearance = scenario.limits.terrain_clearance_m
        assert min(g["planned_terrain_min_m"] for g in report["legs"] if "planned_terrain_min_m" in g) < clearance + TOLERANCE_M
