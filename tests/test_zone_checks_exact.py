"""No-fly polygons and inclusion fences, exactly: the check's every violation (value, limit,
sentence) and the fence items the mission carries for them (order, command, param1, frame,
position). Expected values by hand: a 40 m square no-fly zone with legs inside it, across it,
and passing it at exactly D = 1 m and D ± 1 mm; inclusion fences that a leg leaves by a known
length; vertex positions from the azimuthal-equidistant origin's local radii of curvature."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gcs_planner.checks.path import check_path, clearance_violations, zone_violations
from gcs_planner.mission.build import fence_items_from_scenario, polygon_fence_items
from gcs_planner.mission.items import MissionItem
from gcs_planner.world.georef import GeoReference
from gcs_planner.world.loader import load_scenario


def shown(violations):
    """Each violation as the CLI and report.json show it: kind, where, value, limit, sentence."""
    return [(v.kind, v.where, v.value, v.limit, v.message) for v in violations]


def V(kind, where, value, limit, message):
    return (kind, where, value, limit, message)

SQUARE = np.array([[100.0, 100.0], [140.0, 100.0], [140.0, 140.0], [100.0, 140.0]])  # no-fly 0
TRIANGLE = np.array([[200.0, 200.0], [240.0, 200.0], [220.0, 240.0]])  # no-fly 1
MSG = "(must stay more than drone size 1 m away)"  # D = 1 m (tests/conftest.py BASE)


def _leg(i: int) -> str:
    return f"leg {i} (waypoints {i}-{i + 1})"


def _path(*xy) -> np.ndarray:
    return np.array([[x, y, 150.0] for x, y in xy])


@pytest.fixture
def base(make_scenario):
    def edit(d):
        d["threats"] = [{"center": [150.0, 250.0, 150.0], "radius_m": 10.0},
                        {"center": [250.0, 150.0, 150.0], "radius_m": 5.0}]

    return load_scenario(make_scenario(edit=edit))


@pytest.fixture
def zones(base):
    return dataclasses.replace(base, keep_outs=(SQUARE, TRIANGLE))


def test_no_zones_no_violations(base):
    assert shown(zone_violations(base, _path((110, 110), (130, 130)))) == []


@pytest.mark.parametrize("W, expected", [
    # inside the square: distance 0, "enters"
    (_path((110, 110), (130, 130)), [V("no-fly", _leg(0), 0.0, 1.0, f"{_leg(0)} enters no-fly polygon 0 {MSG}")]),
    # across it from outside to outside, along y = 120 (only x changes)
    (_path((90, 120), (150, 120)), [V("no-fly", _leg(0), 0.0, 1.0, f"{_leg(0)} enters no-fly polygon 0 {MSG}")]),
    # 1 m above the top edge y = 140: exactly D is a violation (the planner's d <= D)
    (_path((90, 141), (150, 141)), [V("no-fly", _leg(0), 1.0, 1.0, f"{_leg(0)} passes 1.0 m from no-fly polygon 0 {MSG}")]),
    # D - 1 mm: a violation; D + 1 mm: none
    (_path((90, 140.999), (150, 140.999)),
     [V("no-fly", _leg(0), pytest.approx(0.999, abs=1e-9), 1.0, f"{_leg(0)} passes 1.0 m from no-fly polygon 0 {MSG}")]),
    (_path((90, 141.001), (150, 141.001)), []),
    # only leg 1 enters; leg 0 ends 10 m west of the square
    (_path((60, 120), (90, 120), (120, 120)), [V("no-fly", _leg(1), 0.0, 1.0, f"{_leg(1)} enters no-fly polygon 0 {MSG}")]),
    # a zero-length leg (repeated waypoint) 1 m east of the square's east edge x = 140: exactly D
    (_path((141, 120), (141, 120)), [V("no-fly", _leg(0), 1.0, 1.0, f"{_leg(0)} passes 1.0 m from no-fly polygon 0 {MSG}")]),
    # a repeated waypoint, then a real leg into the square: only leg 1, measured as a leg, not as a point
    (_path((60, 120), (60, 120), (120, 120)), [V("no-fly", _leg(1), 0.0, 1.0, f"{_leg(1)} enters no-fly polygon 0 {MSG}")]),
    # the same 1 m west of the west edge x = 100: still a point, it does not reach the square
    (_path((99, 120), (99, 120)),
     [V("no-fly", _leg(0), pytest.approx(1.0, abs=1e-8), 1.0, f"{_leg(0)} passes 1.0 m from no-fly polygon 0 {MSG}")]),
    # leg 0 inside the square; leg 1 leaves it and ends inside the triangle: polygon by polygon
    (_path((110, 110), (130, 130), (220, 210)), [
        V("no-fly", _leg(0), 0.0, 1.0, f"{_leg(0)} enters no-fly polygon 0 {MSG}"),
        V("no-fly", _leg(1), 0.0, 1.0, f"{_leg(1)} enters no-fly polygon 0 {MSG}"),
        V("no-fly", _leg(1), 0.0, 1.0, f"{_leg(1)} enters no-fly polygon 1 {MSG}")]),
    # 5 m south of the triangle's base y = 200
    (_path((190, 195), (250, 195)), []),
    (_path((190, 199.5), (250, 199.5)),
     [V("no-fly", _leg(0), pytest.approx(0.5), 1.0, f"{_leg(0)} passes 0.5 m from no-fly polygon 1 {MSG}")]),
])
def test_keep_out_violations_by_hand(zones, W, expected):
    assert shown(zone_violations(zones, W)) == expected


def test_zone_violations_name_legs_by_the_callers_labels(zones):
    W = _path((60, 120), (120, 120))
    expected = [V("no-fly", "leg item 3 -> item 4", 0.0, 1.0, f"leg item 3 -> item 4 enters no-fly polygon 0 {MSG}")]
    assert shown(zone_violations(zones, W, ["item 3", "item 4"])) == expected
    # and the mission gate's clearance check (threats, zones, terrain) passes them on
    assert shown(clearance_violations(zones, W, ["item 3", "item 4"])) == expected


def test_check_path_names_every_kind_by_the_callers_labels(zones):
    """The mission gate's labels reach the area/altitude, angle and clearance messages alike."""
    W = np.array([[60, 120, 150], [120, 120, 150], [130, 200, 205]], float)
    turn = math.degrees(math.atan2(80, 10))  # leg (60, 0) then (10, 80): 82.87 deg
    assert shown(check_path(zones, W, ["item 2", "item 3", "item 4"])) == [
        V("turn", "item 3", pytest.approx(turn), 45.0, "turn of 82.9 deg at item 3 exceeds 45 deg"),
        V("altitude", "item 4", 205.0, 200.0, "height 205.0 m above terrain at item 4 is outside [100, 200] m"),
        V("no-fly", "leg item 2 -> item 3", 0.0, 1.0, f"leg item 2 -> item 3 enters no-fly polygon 0 {MSG}"),
        V("no-fly", "leg item 3 -> item 4", 0.0, 1.0, f"leg item 3 -> item 4 enters no-fly polygon 0 {MSG}"),
    ]


def test_terrain_clearance_uses_the_scenarios_sampling(make_scenario):
    """A 100 m step at column 10 (x >= 9.5 m); a leg along x = 10.4 m (column 9.9): the nearest
    cell is the step's (100 m), bilinear would say 90 m. With `nearest`, a leg 120 m above the
    waypoints' ground clears 115 m; at 110 m it does not, by exactly 110 m."""
    terrain = np.zeros((301, 301))
    terrain[:, 10:] = 100.0

    def edit(d):
        d["terrain"]["sampling"] = "nearest"
        d["limits"]["terrain_clearance_m"] = 115.0

    s = load_scenario(make_scenario(terrain=terrain, edit=edit))
    assert shown(clearance_violations(s, np.array([[10.4, 50, 120], [10.4, 60, 120]]))) == []
    assert shown(clearance_violations(s, np.array([[10.4, 50, 110], [10.4, 60, 110]]))) == [
        V("terrain", _leg(0), 110.0, 115.0, f"{_leg(0)} comes within 110.0 m of the terrain (clearance 115 m)")]


FENCE_A = np.array([[0.0, 0.0], [200.0, 0.0], [200.0, 200.0], [0.0, 200.0]])  # inclusion 0
FENCE_B = np.array([[100.0, 0.0], [300.0, 0.0], [300.0, 100.0], [100.0, 100.0]])  # inclusion 1


def test_inclusion_fences_by_hand(base):
    s = dataclasses.replace(base, inclusions=(FENCE_A, FENCE_B))
    # along y = 50: leg 0 (40 -> 150) is outside B for x < 100 (60 m), leg 1 (150 -> 230) outside A for x > 200 (30 m)
    W = _path((40, 50), (150, 50), (230, 50))
    assert shown(zone_violations(s, W)) == [
        V("fence", _leg(1), pytest.approx(30.0), 0.0, f"{_leg(1)} leaves inclusion fence 0"),
        V("fence", _leg(0), pytest.approx(60.0), 0.0, f"{_leg(0)} leaves inclusion fence 1"),
    ]
    assert shown(zone_violations(s, _path((120, 20), (180, 80)))) == []  # inside both


def test_keep_outs_come_before_fences(base):
    s = dataclasses.replace(base, keep_outs=(SQUARE,), inclusions=(FENCE_B,))
    W = _path((120, 50), (120, 120))  # inside B up to y = 100, then 20 m outside it and into the square
    assert shown(zone_violations(s, W)) == [
        V("no-fly", _leg(0), 0.0, 1.0, f"{_leg(0)} enters no-fly polygon 0 {MSG}"),
        V("fence", _leg(0), pytest.approx(20.0), 0.0, f"{_leg(0)} leaves inclusion fence 0"),
    ]


# WGS84, and the radii of curvature at the origin latitude: for the few hundred metres here the
# azimuthal-equidistant frame is east/north metres on them (the neglected terms are < 5 mm)
_A, _F = 6378137.0, 1 / 298.257223563
_E2 = _F * (2 - _F)
LAT0, LON0 = 45.0, 7.0
_S2 = math.sin(math.radians(LAT0)) ** 2
M_NORTH = _A * (1 - _E2) / (1 - _E2 * _S2) ** 1.5  # 6 367 381.8 m
N_EAST = _A / math.sqrt(1 - _E2 * _S2) * math.cos(math.radians(LAT0))  # 4 517 590.9 m


def _lat_lon(x: float, y: float) -> tuple[float, float]:
    return LAT0 + math.degrees(y / M_NORTH), LON0 + math.degrees(x / N_EAST)


def _vertex(seq: int, command: int, n: int, x: float, y: float) -> tuple:
    lat, lon = _lat_lon(x, y)
    return seq, 0, command, 0, 1, (float(n), 0.0, 0.0, 0.0), lat, lon, 0.0, 1  # frame 0 = MAV_FRAME_GLOBAL


def _fields(it: MissionItem) -> tuple:
    return (it.seq, it.frame, it.command, it.current, it.autocontinue, it.params,
            pytest.approx(it.x / 1e7, abs=2e-7), pytest.approx(it.y / 1e7, abs=2e-7), it.z, it.mission_type)


def test_polygon_fence_items_by_hand(base):
    s = dataclasses.replace(base, georef=GeoReference.from_origin(LAT0, LON0), inclusions=(FENCE_B,),
                            keep_outs=(SQUARE, TRIANGLE))
    # inclusions first (5001), then each no-fly polygon (5002), vertices in ring order, param1 = the ring's count
    expected = ([_vertex(i, 5001, 4, x, y) for i, (x, y) in enumerate(FENCE_B)]
                + [_vertex(4 + i, 5002, 4, x, y) for i, (x, y) in enumerate(SQUARE)]
                + [_vertex(8 + i, 5002, 3, x, y) for i, (x, y) in enumerate(TRIANGLE)])
    items = polygon_fence_items(s, s.georef)
    assert [_fields(it) for it in items] == expected
    # then the threat circles (5004, radius R + D in param1), numbered after the polygons
    circles = [(11, 0, 5004, 0, 1, (11.0, 0.0, 0.0, 0.0), *_lat_lon(150, 250), 0.0, 1),
               (12, 0, 5004, 0, 1, (6.0, 0.0, 0.0, 0.0), *_lat_lon(250, 150), 0.0, 1)]
    assert [_fields(it) for it in fence_items_from_scenario(s)] == expected + circles
