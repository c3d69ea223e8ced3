"""The mission gate (checks.mission): angles from the items' own positions, the RTL leg, the doors.

Expected angles come from pyproj's geodesic (`Geod.inv`), not from the gate's projection, and
expected distances from the synthetic scenario's geometry worked by hand.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pyproj import Geod

from gcs_planner import mission as m
from gcs_planner.checks.mission import check_mission
from gcs_planner.cli import main
from gcs_planner.mission.build import path_to_mission
from gcs_planner.world.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]
GEOD = Geod(ellps="WGS84")
LAT0, LON0, HOME_AMSL = 47.0, 8.0, 400.0


def wp(seq: int, lat: float, lon: float, alt: float) -> m.MissionItem:
    return m.MissionItem.at(seq, m.CMD_NAV_WAYPOINT, lat, lon, alt)


def route(*points: tuple[float, float, float], finish: str = "land") -> m.Mission:
    items = [m.home_item(LAT0, LON0, HOME_AMSL), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, LAT0, LON0, points[0][2])]
    items += [wp(len(items) + k, *p) for k, p in enumerate(points)]
    last = items[-1]
    if finish == "land":
        items.append(m.MissionItem.at(len(items), m.CMD_NAV_LAND, last.lat, last.lon, 0.0))
    else:
        items.append(m.MissionItem(len(items), m.FRAME_GLOBAL_RELATIVE_ALT_INT, m.CMD_NAV_RETURN_TO_LAUNCH))
    return m.Mission(tuple(items))


def test_hand_edited_60_degree_climb_is_caught():
    """Item 3 raised so that its leg climbs 60 degrees: the gate names the leg and the angle."""
    _, _, d = GEOD.inv(LON0, LAT0 + 0.01, LON0, LAT0 + 0.02)  # metres between items 2 and 3
    rise = d * math.tan(math.radians(60.0))
    check = check_mission(route((LAT0, LON0, 50.0), (LAT0 + 0.01, LON0, 50.0), (LAT0 + 0.02, LON0, 50.0 + rise)))
    climbs = [v for v in check.violations if v.kind == "climb"]
    assert len(climbs) == 1 and climbs[0].where == "leg item 3 -> item 4"
    assert climbs[0].value == pytest.approx(60.0, abs=0.05)  # projection vs geodesic: < 0.05 deg here
    # the legs the report shows: vertical takeoff, then cruise, then vertical landing
    assert [leg.kind for leg in check.legs] == ["takeoff", "cruise", "cruise", "cruise", "landing"]
    assert check.legs[0].climb_m == 50.0 and check.legs[-1].climb_m == pytest.approx(-(50.0 + rise))


def test_turns_from_the_items_positions():
    """A right-angle corner (north then east) is a 90-degree turn at the corner item."""
    _, _, north = GEOD.inv(LON0, LAT0, LON0, LAT0 + 0.01)
    east_deg = north / GEOD.inv(LON0, LAT0 + 0.01, LON0 + 0.01, LAT0 + 0.01)[2] * 0.01  # same length east
    check = check_mission(route((LAT0, LON0, 50.0), (LAT0 + 0.01, LON0, 50.0), (LAT0 + 0.01, LON0 + east_deg, 50.0)))
    turns = [v for v in check.violations if v.kind == "turn"]
    assert [t.where for t in turns] == ["item 3"] and turns[0].value == pytest.approx(90.0, abs=0.2)
    gentle = check_mission(route((LAT0, LON0, 50.0), (LAT0 + 0.01, LON0, 50.0), (LAT0 + 0.02, LON0 + 0.002, 52.0)))
    assert gentle.violations == []


@pytest.fixture
def rtl_scenario(make_scenario):
    """Flat terrain 3 km square; a threat right on the goal -> home line but off the planned path."""
    def edit(d):
        d["terrain"]["cell_size_m"] = 10.0
        d["geo"] = {"origin_lat": LAT0, "origin_lon": LON0}
        d["route"] = {"start": [100.0, 1000.0, 150.0], "goal": [2100.0, 1000.0, 150.0], "interior_waypoints": 1}
        d["threats"] = [{"center": [1100.0, 1000.0, 0.0], "radius_m": 100.0}]
    return load_scenario(make_scenario(edit=edit))


def test_rtl_leg_crossing_a_threat_fails_the_gate(rtl_scenario):
    """The path bends 300 m north around the threat; the straight return passes over its centre."""
    W = np.array([[100.0, 1000.0, 150.0], [1100.0, 1300.0, 150.0], [2100.0, 1000.0, 150.0]])
    landed = check_mission(path_to_mission(rtl_scenario, W, finish="land"), scenario=rtl_scenario)
    assert landed.violations == []
    rtl = check_mission(path_to_mission(rtl_scenario, W, finish="rtl"), scenario=rtl_scenario, rtl_alt_m=15.0)
    assert [v.kind for v in rtl.violations] == ["threat"]
    v = rtl.violations[0]
    assert v.where == "leg RTL (item 5) from item 4 -> home" and v.value == pytest.approx(0.0, abs=0.05)
    assert v.limit == 101.0  # radius 100 + drone size 1
    leg = next(leg for leg in rtl.legs if leg.kind == "rtl")
    assert leg.horizontal_m == pytest.approx(2000.0, abs=0.05) and leg.climb_m == pytest.approx(0.0, abs=1e-6)
    assert any("RTL_ALT" in a for a in rtl.assumptions)


def test_rtl_altitude_assumption_and_terrain(make_scenario):
    """RTL flies at max(current, RTL_ALT above home): over a 200 m wall between goal and home, a
    return at 150 m hits it; raised to 250 m (--rtl-alt) it clears the wall by 50 m (clearance 30)."""
    terrain = np.zeros((301, 301))
    terrain[:, 140:161] = 200.0  # a north-south wall at x 1400..1600 m (cell 10 m)
    def edit(d):
        d["terrain"]["cell_size_m"] = 10.0
        d["geo"] = {"origin_lat": LAT0, "origin_lon": LON0}
        d["limits"].update(h_max_m=400.0, terrain_clearance_m=30.0)
        d["route"] = {"start": [2100.0, 1000.0, 150.0], "goal": [2500.0, 1000.0, 150.0], "interior_waypoints": 1}
        d["threats"] = [{"center": [100.0, 100.0, 0.0], "radius_m": 10.0}]
    s = load_scenario(make_scenario(terrain=terrain, edit=edit))
    W = np.array([[2100.0, 1000.0, 150.0], [2300.0, 1000.0, 150.0], [2500.0, 1000.0, 150.0]])
    mission = path_to_mission(s, W, finish="rtl")
    # home is the ground under the start: the wall is not between goal and home here
    assert check_mission(mission, scenario=s).violations == []
    # move home west of the wall: the return must cross it
    home = m.home_item(*(float(v[0]) for v in s.georef.to_wgs84(np.array([1000.0]), np.array([1000.0]))), 0.0)
    far = m.Mission((home, *mission.items[1:]))
    low = check_mission(far, scenario=s, rtl_alt_m=15.0).violations
    assert [(v.kind, round(v.value, 1)) for v in low if v.where.startswith("leg RTL")] == [("terrain", -50.0)]
    high = check_mission(far, scenario=s, rtl_alt_m=250.0).violations
    assert not [v for v in high if v.where.startswith("leg RTL")]


def test_plan_finish_rtl_on_the_default_scenario_names_the_rtl_leg(tmp_path, capsys):
    """Issue 15's finding: the straight return passes 277 m from threat 0 (keep-out 902 m) and
    139 m from threat 1: `plan --finish rtl` refuses, naming the RTL leg; nothing is written."""
    out = tmp_path / "rtl"
    code = main(["--quiet", "plan", "--finish", "rtl", "--pop", "60", "--iters", "20", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and not out.exists(), err
    # the return flies goal -> home in a straight line: its distance to each centre, by hand
    scenario = load_scenario(REPO / "gcs_planner/data/scenarios/default.toml")
    a, b = scenario.goal[:2], scenario.start[:2]
    for k in (0, 1):
        c = scenario.threats.centers[k]
        t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        d = float(np.hypot(*(a + t * (b - a) - c)))
        assert d < scenario.threats.radii[k]  # (the WGS84 default: 280.6 m and 141.4 m)
        assert f"leg RTL (item 16) from item 15 -> home passes {d:.1f} m from threat {k}'s centre" in err[0]
    # landing at the goal instead passes, and the report lists every leg the vehicle flies
    assert main(["--quiet", "plan", "--pop", "60", "--iters", "20", "--out", str(out)]) == 0
    legs = __import__("json").loads((out / "report.json").read_text())["mission"]["gate"]["legs"]
    assert legs[0]["kind"] == "takeoff" and legs[-1]["kind"] == "landing"
    assert main(["check", str(REPO / "gcs_planner/data/scenarios/default.toml"), str(out)]) == 0  # the same gate on the file
