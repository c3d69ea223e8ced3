"""Terrain-frame legs are checked as ArduPilot flies them: following the terrain, not straight.

ArduCopter's AC_WPNav flies a leg to a terrain-frame waypoint at the height above terrain
interpolated between the leg's ends, plus the terrain under the vehicle (docs/mission-files.md).
On a DEM whose ground is a 60-degree ramp (or a one-cell step) between two flat plateaus, every
expected angle and clearance below is worked by hand from the ramp's geometry: a terrain-frame leg
held 100 m above the ground climbs the ramp's own 60 degrees, though its ends are level above the
terrain and the straight line between them climbs 8.95 degrees; the AMSL leg between the same
two points flies that straight line (and comes within 21.3 m of the ramp's top edge, which breaks a 30 m clearance).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.checks.mission import check_mission
from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.items import AltFrame
from gcs_planner.world.loader import load_scenario

LAT0, LON0 = 47.0, 8.0
CELL = 10.0
TAN60 = math.tan(math.radians(60.0))
RAMP_FROM, RAMP_TO = 1005.0, 1105.0  # cell centres of columns 100 and 110: bilinear is exactly the ramp between them
TOP = (RAMP_TO - RAMP_FROM) * TAN60  # 173.205 m: the upper plateau
A, B = 505.0, 1605.0  # the leg's ends, on the lower and the upper plateau, y = 1500


def ramp_dem(profile) -> np.ndarray:
    """A 301 x 301 grid of 10 m cells whose height depends on x (the cell centre's) only."""
    x = (np.arange(301) + 0.5) * CELL
    return np.tile(profile(x), (301, 1))


def scenario_on(make_scenario, heights: np.ndarray, clearance: float = 30.0):
    def edit(d):
        d["terrain"]["cell_size_m"] = CELL
        d["geo"] = {"origin_lat": LAT0, "origin_lon": LON0}
        d["route"] = {"start": [A, 1500.0, 100.0], "goal": [B, 1500.0, 100.0], "interior_waypoints": 1}
        d["limits"] = {"h_min_m": 50.0, "h_max_m": 200.0, "climb_max_deg": 45.0, "terrain_clearance_m": clearance}
        d["threats"] = []
    return load_scenario(make_scenario(heights, edit=edit))


@pytest.fixture
def ramp(make_scenario):
    return scenario_on(make_scenario, ramp_dem(lambda x: np.clip((x - RAMP_FROM) * TAN60, 0.0, TOP)))


def level_above_terrain(scenario, frame: str, ends=(A, B)):
    """Start and goal 100 m above the ground under each (the same points in either frame)."""
    W = np.array([[ends[0], 1500.0, 100.0], [ends[1], 1500.0, 100.0]])
    return check_mission(path_to_mission(scenario, W, alt_frame=frame), scenario=scenario)


def of(check, kind):
    return [v for v in check.violations if v.kind == kind]


def test_terrain_frame_leg_over_a_60_degree_ramp_breaks_the_climb_limit(ramp):
    """Level 100 m above the ground at both ends, yet it climbs the ramp at 60 degrees."""
    check = level_above_terrain(ramp, "terrain")
    climbs = of(check, "climb")
    assert [v.where for v in climbs] == ["leg item 2 -> item 3"]
    assert climbs[0].value == pytest.approx(60.0, abs=0.01) and climbs[0].limit == 45.0
    assert of(check, "terrain") == []  # 100 m above the ground all along: the straight line's 21.3 m is not flown
    leg = next(leg for leg in check.legs if leg.where == "item 2 -> item 3")
    straight = math.degrees(math.atan2(TOP, B - A))  # 8.95 deg: what the straight-line gate saw
    assert leg.angle_deg == pytest.approx(straight, abs=0.01)
    assert "terrain-frame legs are flown following the terrain" in " ".join(check.assumptions)
    legs = check.to_dict()["legs"]
    flown = next(g for g in legs if g["where"] == "item 2 -> item 3")
    assert flown["follows_terrain"] is True and flown["steepest_deg"] == pytest.approx(60.0, abs=0.01)
    assert flown["least_height_m"] == pytest.approx(100.0, abs=0.01)


def test_descending_the_ramp_breaks_the_limit_as_a_descent(ramp):
    check = level_above_terrain(ramp, "terrain", ends=(B, A))
    climbs = of(check, "climb")
    assert len(climbs) == 1 and climbs[0].value == pytest.approx(-60.0, abs=0.01)
    assert "descent of 60.0 deg" in climbs[0].message


def test_an_amsl_leg_over_the_same_ground_flies_straight(ramp):
    """Same two points in AMSL: the straight line climbs 8.95 deg and passes 21.27 m over the ramp's top edge."""
    check = level_above_terrain(ramp, "amsl")
    assert of(check, "climb") == []
    low = of(check, "terrain")
    z_at_top_edge = 100.0 + TOP * (RAMP_TO - A) / (B - A)  # the line's altitude where the ramp ends
    assert [v.where for v in low] == ["leg item 2 -> item 3"]
    # 21.27 m at the edge itself; the checks sample every half cell (~5 m), so they see it a little higher, never lower
    assert z_at_top_edge - TOP - 1e-6 <= low[0].value < z_at_top_edge - TOP + 1.0
    assert all("follows_terrain" not in g for g in check.to_dict()["legs"])
    assert not any("following the terrain" in a for a in check.assumptions)


def test_relative_frame_is_straight_too(ramp):
    check = level_above_terrain(ramp, "relative")
    assert of(check, "climb") == [] and len(of(check, "terrain")) == 1


def test_a_one_cell_step_is_climbed_at_the_bilinear_slope(make_scenario):
    """A 50 m step between two cell centres 10 m apart: bilinear ground rises atan(50 / 10) = 78.69 deg."""
    step = scenario_on(make_scenario, ramp_dem(lambda x: np.where(x > RAMP_FROM, 50.0, 0.0)))
    climbs = of(level_above_terrain(step, "terrain"), "climb")
    assert len(climbs) == 1 and climbs[0].value == pytest.approx(math.degrees(math.atan2(50.0, CELL)), abs=0.01)


def test_a_gentle_ramp_passes(make_scenario):
    """30 degrees of ground under a level-above-terrain leg: within the 45-degree limit."""
    gentle = scenario_on(make_scenario, ramp_dem(lambda x: np.clip((x - RAMP_FROM) * math.tan(math.radians(30.0)), 0.0, 200.0)))
    check = level_above_terrain(gentle, "terrain")
    assert check.violations == []
    flown = next(g for g in check.to_dict()["legs"] if g["where"] == "item 2 -> item 3")
    assert flown["steepest_deg"] == pytest.approx(30.0, abs=0.01)


def item(seq, x, y, alt, frame: AltFrame, scenario, command=m.CMD_NAV_WAYPOINT):
    lat, lon = scenario.georef.to_wgs84(np.array([x]), np.array([y]))
    return m.MissionItem.at(seq, command, float(lat[0]), float(lon[0]), alt, frame=frame.mav_frame)


def hand_mission(scenario, *rest):
    home = item(0, A, 1500.0, 0.0, AltFrame.AMSL, scenario)
    takeoff = item(1, A, 1500.0, 100.0, AltFrame.RELATIVE, scenario, m.CMD_NAV_TAKEOFF)
    return m.Mission((home, takeoff, *rest))


def test_the_frame_of_the_leg_is_its_destinations(ramp):
    """AC_WPNav: a relative-frame origin to a terrain-frame destination follows the terrain (the
    origin becomes a height above terrain); a terrain-frame origin to a relative destination is straight."""
    to_terrain = hand_mission(ramp, item(2, B, 1500.0, 100.0, AltFrame.TERRAIN, ramp))
    assert [v.value for v in of(check_mission(to_terrain, scenario=ramp), "climb")] == [pytest.approx(60.0, abs=0.01)]
    to_relative = hand_mission(ramp, item(2, A + 10.0, 1500.0, 100.0, AltFrame.TERRAIN, ramp),
                               item(3, B, 1500.0, 100.0 + TOP, AltFrame.RELATIVE, ramp))
    check = check_mission(to_relative, scenario=ramp)
    assert of(check, "climb") == []  # 8.9 degrees, straight
    assert [v.where for v in of(check, "terrain")] == ["leg item 2 -> item 3"]


def test_a_terrain_frame_landing_approach_keeps_its_height_above_terrain(ramp):
    """NAV_LAND flies to its position at the current altitude in its own frame (ModeAuto::shift_alt_to_current_alt):
    100 m above the ground, up the ramp; then it descends the 100 m to the upper plateau."""
    land = item(2, B, 1500.0, 0.0, AltFrame.TERRAIN, ramp, m.CMD_NAV_LAND)
    check = check_mission(hand_mission(ramp, land), scenario=ramp)
    assert [v.value for v in of(check, "climb")] == [pytest.approx(60.0, abs=0.01)]
    assert check.legs[-1].kind == "landing" and check.legs[-1].climb_m == pytest.approx(-100.0, abs=0.01)


def test_the_plans_profile_follows_the_terrain_for_a_terrain_frame_mission(ramp):
    """report.json's tightest clearance and the view's profile: 100 m all along when flown above terrain,
    the straight line's 21.3 m (at the ramp's top edge, sampled) when flown in AMSL or relative."""
    from gcs_planner.checks.profile import altitude_profile, tightest_clearance

    W = np.array([[A, 1500.0, 100.0], [B, 1500.0, 100.0]])
    followed = altitude_profile(ramp, W, follows_terrain=True)
    assert np.allclose(followed.clearance_m, 100.0)
    assert tightest_clearance(ramp, W, follows_terrain=True)["min_m"] == pytest.approx(100.0)
    straight = tightest_clearance(ramp, W)["min_m"]
    assert 100.0 + TOP * (RAMP_TO - A) / (B - A) - TOP - 1e-3 <= straight < 23.0  # min_m is rounded to mm


def test_the_height_above_terrain_is_interpolated_between_the_ends(ramp):
    """150 m above the ground at A, 50 m at B: the height falls 100 m over the leg's 1,100 m, so on
    the ramp the vehicle climbs atan(tan 60 - 100 / 1100) = 58.64 deg, and is 50 m up at the end."""
    W = np.array([[A, 1500.0, 150.0], [B, 1500.0, 50.0]])
    check = check_mission(path_to_mission(ramp, W, alt_frame="terrain"), scenario=ramp)
    expected = math.degrees(math.atan(TAN60 - 100.0 / (B - A)))
    assert [v.value for v in of(check, "climb")] == [pytest.approx(expected, abs=0.01)]
    flown = next(g for g in check.to_dict()["legs"] if g["where"] == "item 2 -> item 3")
    assert flown["least_height_m"] == pytest.approx(50.0, abs=0.01)


@pytest.mark.parametrize("frame, breaks", [(AltFrame.TERRAIN, False), (AltFrame.RELATIVE, True)])
def test_a_terrain_frame_circle_keeps_its_height_above_the_slope(ramp, frame, breaks):
    """LOITER_TURNS of radius 50 m centred mid-ramp (x = 1055, ground 86.6 m), 40 m up: held above the
    ground all round (AC_Circle with a terrain-frame centre) it keeps 40 m; at the centre's altitude,
    126.6 m, its uphill edge (x = 1105, ground 173.2 m) would be 46.6 m underground."""
    centre_x, ground_at_centre = 1055.0, (1055.0 - RAMP_FROM) * TAN60
    h = 40.0 if frame is AltFrame.TERRAIN else ground_at_centre + 40.0  # home is on the ground at 0 m
    loiter = item(2, centre_x, 1500.0, h, frame, ramp, m.CMD_NAV_LOITER_TURNS)
    loiter = dataclasses.replace(loiter, param1=1.0, param3=50.0)  # one turn of 50 m
    check = check_mission(hand_mission(ramp, loiter), scenario=ramp)
    low = [v for v in of(check, "terrain") if v.where == "circle of item 2"]
    if breaks:
        assert len(low) == 1 and low[0].value == pytest.approx(ground_at_centre + 40.0 - TOP, abs=0.5)  # -46.6 m
    else:
        assert low == []
