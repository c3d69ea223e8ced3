"""Every hard-limit violation, value, limit and sentence exactly, on one path that breaks them
all (flat ground, a 200 m wall at x = 60.5 m, a threat of radius 10 at (160, 15), D = 1).
The values are worked out by hand in the comments; the gate and the report print these."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.checks.path import Violation, check_path
from gcs_planner.checks.violation import Kind, Ref, Scope
from gcs_planner.world.loader import load_scenario


def shown(violations):
    """Each violation as the CLI and report.json show it: kind, where, value, limit, sentence."""
    return [(v.kind, v.where, v.value, v.limit, v.message) for v in violations]


def V(kind, where, value, limit, message):
    return (kind, where, value, limit, message)


@pytest.fixture
def scenario(make_scenario):
    terrain = np.zeros((301, 301))
    terrain[:, 60] = 200.0

    def edit(d):
        d["limits"]["terrain_clearance_m"] = 10.0
        d["threats"] = [{"center": [160.0, 15.0, 0.0], "radius_m": 10.0}]

    return load_scenario(make_scenario(terrain=terrain, edit=edit))


def test_every_kind_exactly(scenario):
    W = np.array([[10, 10, 150], [110, 10, 150], [210, 10, 150], [250, -3, 99], [290, 310, 205]], float)
    turn = math.degrees(math.atan2(313, 40) + math.atan2(13, 40))  # legs (40, -13) then (40, 313): 100.72
    descent = -math.degrees(math.atan2(51, math.hypot(40, 13)))  # 150 -> 99 m over 42.06 m: -50.49
    assert shown(check_path(scenario, W)) == [
        V("area", "waypoint 3", -3.0, 0.5,
                  "waypoint 3 at (250.0, -3.0) is outside the flight area (y -3.0 not in [0.5, 300.5])"),
        V("area", "waypoint 4", 310.0, 300.5,
                  "waypoint 4 at (290.0, 310.0) is outside the flight area (y 310.0 not in [0.5, 300.5])"),
        V("turn", "waypoint 3", pytest.approx(turn), 45.0, "turn of 100.7 deg at waypoint 3 exceeds 45 deg"),
        V("climb", "leg 2 (waypoints 2-3)", pytest.approx(descent), 45.0,
                  "descent of 50.5 deg on leg 2 (waypoints 2-3) exceeds 45 deg"),
        V("altitude", "waypoint 3", 99.0, 100.0,
                  "height 99.0 m above terrain at waypoint 3 is outside [100, 200] m"),
        V("altitude", "waypoint 4", 205.0, 200.0,
                  "height 205.0 m above terrain at waypoint 4 is outside [100, 200] m"),
        V("threat", "leg 1 (waypoints 1-2)", pytest.approx(5.0), 11.0,
                  "leg 1 (waypoints 1-2) passes 5.0 m from threat 0's centre, within radius + drone size 11 m"),
        V("terrain", "leg 0 (waypoints 0-1)", pytest.approx(-50.0), 10.0,
                  "leg 0 (waypoints 0-1) comes within -50.0 m of the terrain (clearance 10 m)"),
    ]


def test_area_in_x_and_climb_wording(scenario):
    W = np.array([[250, 150, 150], [301, 150, 150], [290, 200, 150], [295, 210, 190]], float)
    v = check_path(scenario, W)
    assert shown(v[:1])[0] == V("area", "waypoint 1", 301.0, 300.5,
                             "waypoint 1 at (301.0, 150.0) is outside the flight area (x 301.0 not in [0.5, 300.5])")
    climb = [x for x in v if x.kind == "climb"]  # +40 m over 11.18 m: 74.4 deg, a climb
    assert [(x.where, x.message) for x in climb] == [
        ("leg 2 (waypoints 2-3)", "climb of 74.4 deg on leg 2 (waypoints 2-3) exceeds 45 deg")]
    assert climb[0].value == pytest.approx(math.degrees(math.atan2(40, math.hypot(5, 10))))


def test_limits_are_inclusive(scenario):
    """Exactly 45 deg turn and climb, heights on the band's edges, nothing else: no violation."""
    W = np.array([[100, 100, 100], [200, 100, 200], [250, 150, 200]], float)  # climb 45 deg, turn 45 deg
    assert shown(check_path(scenario, W)) == []
    outside = Violation(Kind.AREA, Ref(Scope.PATH, waypoint=3), 1.0, 0.5, bounds=(0.5, 300.5), axis=0, position=(1.0, 5.0))
    assert outside.to_dict() == {"kind": "area", "where": "waypoint 3", "value": 1.0, "limit": 0.5,
                                 "message": "waypoint 3 at (1.0, 5.0) is outside the flight area (x 1.0 not in [0.5, 300.5])"}


def test_boundaries_are_where_the_limits_say(scenario):
    """On the area's edge, at exactly the threat's keep-out distance (11 m: a violation, the
    planner's `d <= R + D`) and exactly at the terrain clearance (10 m: allowed)."""
    edge = np.array([[0.5, 0.5, 150], [100, 100, 150], [300.5, 300.5, 150]], float)
    assert [v.kind for v in check_path(scenario, edge) if v.kind == "area"] == []
    touching = np.array([[110, 26, 150], [210, 26, 150]], float)  # 11 m north of the threat's centre
    assert [(v.kind, v.value) for v in check_path(scenario, touching)] == [("threat", pytest.approx(11.0))]
    # the 200 m wall under a leg at h = 210 above flat ground: exactly 10 m over it
    over = np.array([[10, 100, 210], [110, 100, 210]], float)
    assert [v for v in check_path(scenario, over) if v.kind != "altitude"] == []
