"""Hard-limit checks on one path: each violation names where, the value and the limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.checks.path import check_path
from gcs_planner.world.loader import load_scenario


def kinds(violations):
    return [(v.kind, v.where) for v in violations]


def test_clean_path_passes(make_scenario):
    s = load_scenario(make_scenario())
    assert check_path(s, np.array([[10, 10, 150], [110, 10, 150], [210, 10, 150]])) == []


def test_turn_limit(make_scenario):
    s = load_scenario(make_scenario())
    ok = np.array([[10, 10, 150], [110, 10, 150], [210, 110, 150]])  # exactly 45 deg
    assert check_path(s, ok) == []
    v = check_path(s, np.array([[10, 10, 150], [110, 10, 150], [180, 120, 150]]))
    assert kinds(v) == [("turn", "waypoint 1")]
    assert v[0].value == pytest.approx(math.degrees(math.atan2(110, 70))) and v[0].limit == 45.0


def test_climb_limit_per_leg(make_scenario):
    s = load_scenario(make_scenario())
    # the interior point climbs 50 m over 40 m of ground: 51.3 deg; the next leg descends gently
    v = check_path(s, np.array([[10, 10, 150], [50, 10, 200], [210, 10, 150]]))
    assert kinds(v) == [("climb", "leg 0 (waypoints 0-1)")]
    assert v[0].value == pytest.approx(math.degrees(math.atan2(50, 40)))


def test_altitude_band(make_scenario):
    s = load_scenario(make_scenario())
    v = check_path(s, np.array([[10, 10, 150], [110, 10, 99], [210, 10, 150]]))
    assert kinds(v) == [("altitude", "waypoint 1")] and v[0].limit == 100.0


def test_threat_clearance(make_scenario):
    def edit(d):
        d["threats"] = [{"center": [160.0, 15.0, 0.0], "radius_m": 10.0}]

    s = load_scenario(make_scenario(edit=edit))
    v = check_path(s, np.array([[10, 10, 150], [110, 10, 150], [210, 10, 150]]))
    assert kinds(v) == [("threat", "leg 1 (waypoints 1-2)")]
    assert v[0].value == pytest.approx(5.0) and v[0].limit == 11.0


def test_terrain_clearance_between_waypoints(make_scenario):
    # a 1-cell-wide wall 200 m high at x = 60.5 m: waypoints are fine, the leg crosses it
    terrain = np.zeros((301, 301))
    terrain[:, 60] = 200.0

    def edit(d):
        d["limits"]["terrain_clearance_m"] = 10.0

    s = load_scenario(make_scenario(terrain=terrain, edit=edit))
    v = check_path(s, np.array([[10, 10, 150], [110, 10, 150], [210, 10, 150]]))
    assert kinds(v) == [("terrain", "leg 0 (waypoints 0-1)")]
    assert v[0].value == pytest.approx(-50.0) and v[0].limit == 10.0
