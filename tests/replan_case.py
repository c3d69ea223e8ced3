"""The replanning tests' shared moment (tests/test_replan_*.py), known by construction.

A flat 2 km x 1 km scenario (ground 0 m AMSL, so height above terrain = AMSL): the original route
is the straight line y = 500 from x = 100 to x = 1900 at 150 m, six waypoints 360 m apart (mission
items 2..7 after home and the takeoff). The vehicle flies east (course 90 deg) at 10 m/s and is at
x = 600, between waypoints 460 (item 3) and 820 (item 4): MISSION_CURRENT is 4.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import to_toml
from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.route import RouteFrame, build_route
from gcs_planner.planning.replan import VehicleState
from gcs_planner.world.loader import load_scenario
from gcs_planner.world.scenario import Threats

ROUTE_X = [100.0, 460.0, 820.0, 1180.0, 1540.0, 1900.0]
CURRENT_SEQ = 4  # items: 0 home, 1 takeoff, 2..7 the waypoints (x = 100 ... 1900), 8 land
HERE = (600.0, 500.0, 150.0)

SCENARIO = {
    "name": "replan",
    "terrain": {"file": "flat.npy", "frame": "metric", "cell_size_m": 10.0, "sampling": "bilinear"},
    "geo": {"origin_lat": 47.0, "origin_lon": 8.0},
    "route": {"start": [100.0, 500.0, 150.0], "goal": [1900.0, 500.0, 150.0], "interior_waypoints": 4},
    "limits": {"h_min_m": 100.0, "h_max_m": 200.0, "drone_size_m": 2.0, "danger_distance_m": 20.0,
               "turn_max_deg": 45.0, "climb_max_deg": 45.0},
    "optimizer": {"population": 60, "iterations": 40, "seed": 3},
}


@pytest.fixture(scope="module")
def flat(tmp_path_factory):
    folder = tmp_path_factory.mktemp("replan")
    np.save(folder / "flat.npy", np.zeros((101, 201)))  # 10 m cells: x 0..2000, y 0..1000
    (folder / "replan.toml").write_text(to_toml(SCENARIO))
    return load_scenario(folder / "replan.toml")


def straight_route(scenario) -> np.ndarray:
    return np.array([[x, 500.0, 150.0] for x in ROUTE_X])


def remaining_from(scenario, here=HERE, seq=CURRENT_SEQ):
    """The route as flown from `here` (x, y, AMSL) through item `seq` on."""
    mission = path_to_mission(scenario, straight_route(scenario))
    lat, lon = scenario.georef.to_wgs84(np.array([here[0]]), np.array([here[1]]))
    home = mission.items[0]
    return build_route(mission.items, RouteFrame.for_scenario(scenario), home=(home.lat, home.lon, home.z),
                       first_seq=seq, start=(float(lat[0]), float(lon[0]), here[2]))


def east(here=HERE, speed=10.0) -> VehicleState:
    return VehicleState(here[0], here[1], here[2], course_deg=90.0, ground_speed_m_s=speed, seq=CURRENT_SEQ)


def cylinder(x, y, r) -> Threats:
    return Threats(centers=np.array([[x, y]]), z=np.zeros(1), radii=np.array([r]))


def square(cx, cy, half) -> np.ndarray:
    return np.array([[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half], [cx - half, cy + half]])


ITERATIONS = 40  # a fixed evaluation budget: the same route on any machine (replan_from's `iterations`)


def point_segment_distance(p, a, b) -> float:
    """Distance from point p to segment ab in the plane, by projection."""
    p, a, b = (np.asarray(v, dtype=float)[:2] for v in (p, a, b))
    ab = b - a
    t = 0.0 if not ab.any() else min(1.0, max(0.0, float((p - a) @ ab / (ab @ ab))))
    return float(np.hypot(*(a + t * ab - p)))


def heading_change_deg(course_deg: float, a, b) -> float:
    """Angle between a course (degrees clockwise from +y) and the direction a -> b."""
    d = np.asarray(b, dtype=float)[:2] - np.asarray(a, dtype=float)[:2]
    leg = math.degrees(math.atan2(d[0], d[1]))
    return abs((leg - course_deg + 180.0) % 360.0 - 180.0)
