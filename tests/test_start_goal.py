"""A route that does not run from the scenario's start to its goal (reviewer bug 1).

`check` and the API's path check are a safety gate, "may this route be flown for this
scenario?": a path whose first point is not the start or last not the goal leaves the leg from
the start, or to the goal, unchecked, and is refused as an `endpoint` violation (exit 1) naming
the end, the distance and the tolerance. The mission gate (`check` on a mission, `upload`)
holds the first and last places a mission's navigation items fly to likewise; a takeoff at home
(Copter climbs where it stands) and an RTL after the goal are legitimate. `evaluate` (research
scoring) still scores any path and says so in one line.

Expected distances are worked out by hand on the unit scenario: start (10, 10), goal (210, 10).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

import gcs_planner as gp
from gcs_planner import mission as m
from gcs_planner.api.gate import HardLimitsBroken
from gcs_planner.api.vehicle import gate_upload
from gcs_planner.checks.violation import ENDPOINT_TOLERANCE_M, End, Kind
from gcs_planner.cli import main
from gcs_planner.mission.build import path_to_mission
from gcs_planner.world.loader import load_scenario

MIDDLE = [110.0, 10.0, 150.0]
TOLERANCE_LINE = ("more than the tolerance 1 m (a mission file's 1e-7-degree positions and frame conversions move a "
                  "point by about a centimetre; ArduPilot counts a waypoint reached within 2 m, its default radius): "
                  "the route must run from the start to the goal")


@pytest.fixture
def scenario_file(make_scenario):
    return make_scenario(edit=lambda d: d.update(geo={"origin_lat": 47.0, "origin_lon": 8.0}))


def path_file(tmp_path, *points, name="p.json"):
    path = tmp_path / name
    path.write_text(json.dumps({"waypoints": [list(p) for p in points]}))
    return path


def run(capsys, *argv) -> tuple[int, list[str]]:
    capsys.readouterr()
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().out.strip().splitlines()


def test_the_tolerance_is_a_metre():
    assert ENDPOINT_TOLERANCE_M == 1.0


@pytest.mark.parametrize("points, line", [
    # first waypoint 1.5 m east of the start
    ([[11.5, 10.0, 150.0], MIDDLE, [210.0, 10.0, 150.0]],
     "  endpoint: waypoint 0 at (11.5, 10.0) is 1.5 m from the scenario's start (10.0, 10.0), " + TOLERANCE_LINE),
    # last waypoint 3 m north and 4 m west of the goal: 5 m
    ([[10.0, 10.0, 150.0], MIDDLE, [206.0, 13.0, 150.0]],
     "  endpoint: waypoint 2 at (206.0, 13.0) is 5.0 m from the scenario's goal (210.0, 10.0), " + TOLERANCE_LINE),
])
def test_check_refuses_a_path_off_the_start_or_goal_naming_the_end_and_the_distance(scenario_file, tmp_path, capsys,
                                                                                      points, line):
    code, out = run(capsys, "check", scenario_file, path_file(tmp_path, *points))
    assert code == 1
    assert out[-2:] == ["1 hard-limit violation(s):", line]


def test_check_refuses_both_ends_and_json_says_which(scenario_file, tmp_path, capsys):
    path = path_file(tmp_path, [10.0, 40.0, 150.0], MIDDLE, [110.0, 10.0, 150.0])  # 30 m off the start, stops 100 m short
    code, out = run(capsys, "check", scenario_file, path, "--json")
    body = json.loads(out[0])
    assert code == 1
    assert [(v["kind"], v["where"], v["value"], v["limit"]) for v in body["violations"]] == [
        ("endpoint", "waypoint 0", 30.0, 1.0), ("endpoint", "waypoint 2", 100.0, 1.0)]
    assert "from the scenario's start" in body["violations"][0]["message"]
    assert "from the scenario's goal" in body["violations"][1]["message"]


@pytest.mark.parametrize("start, goal", [
    ([10.0, 11.0, 150.0], [210.0, 10.0, 150.0]),  # 1.0 m off the start: the tolerance itself
    ([10.0, 10.0, 150.0], [209.7, 10.4, 150.0]),  # 0.5 m off the goal
    ([10.0, 10.0, 190.0], [210.0, 10.0, 110.0]),  # at both, at other heights (the band holds heights)
])
def test_a_path_within_the_tolerance_passes(scenario_file, tmp_path, capsys, start, goal):
    code, out = run(capsys, "check", scenario_file, path_file(tmp_path, start, MIDDLE, goal))
    assert (code, out[-1]) == (0, "hard limits: all pass")


def test_evaluate_still_scores_a_path_off_the_start_and_says_so_in_one_line(scenario_file, tmp_path, capsys):
    off = path_file(tmp_path, [10.0, 40.0, 150.0], MIDDLE, [210.0, 10.0, 150.0])
    code, out = run(capsys, "evaluate", scenario_file, off)
    # F1: the path length, 2-d (the band holds h constant): hypot(100, 30) + 100
    assert code == 0 and out[0] == f"F1     {math.hypot(100.0, 30.0) + 100.0:.4f}"
    assert out[-2:] == ["hard limits: all pass",
                        "start -> goal: no: waypoint 0 is 30.0 m from the start (tolerance 1 m); "
                        "scored as given, `check` refuses it"]
    code, checked = run(capsys, "check", scenario_file, off)
    assert code == 1 and checked[:6] == out[:6]  # the same scores
    code, out = run(capsys, "evaluate", scenario_file, off, "--json")
    body = json.loads(out[0])
    assert code == 0 and body["violations"] == [] and body["F1"] == pytest.approx(math.hypot(100.0, 30.0) + 100.0)
    assert [(e["kind"], e["where"], e["value"]) for e in body["endpoints"]] == [("endpoint", "waypoint 0", 30.0)]


def test_evaluate_of_a_start_to_goal_path_prints_what_it_did(scenario_file, tmp_path, capsys):
    good = path_file(tmp_path, [10.0, 10.0, 150.0], MIDDLE, [210.0, 10.0, 150.0])
    code, out = run(capsys, "evaluate", scenario_file, good)
    assert code == 0 and out == ["F1     200.0000", "F2     0.0000", "F3     0.0000", "F4     0.0000",
                                 "total  1000.0000", "feasible yes", "hard limits: all pass"]
    code, out = run(capsys, "evaluate", scenario_file, good, "--json")
    assert set(json.loads(out[0])) == {"F1", "F2", "F3", "F4", "total", "feasible", "violations"}


def test_the_api_path_check_refuses_it_too(scenario_file):
    s = gp.load_scenario(scenario_file)
    check = gp.check_path(s, np.array([[10.0, 10.0, 150.0], MIDDLE, [210.0, 12.0, 150.0]]))
    assert not check.passed and check.along_path == []
    [v] = check.endpoints
    assert (v.kind, v.end, v.where, v.value, v.target) == (Kind.ENDPOINT, End.GOAL, "waypoint 2", 2.0, (210.0, 10.0))
    assert gp.check_path(s, np.array([[10.0, 10.0, 150.0], MIDDLE, [210.0, 10.0, 150.0]])).passed


# ----------------------------------------------------------------------------- the mission gate


def _mission(s, *points_xy, finish=m.CMD_NAV_LAND, takeoff_at=None):
    """Home on the ground under (10, 10), a takeoff (its lat/lon where `takeoff_at` says), a
    waypoint 150 m up at each point, then NAV_LAND at the last point or RTL."""
    def at(seq, command, x, y, z):
        lat, lon = s.georef.to_wgs84(np.array([float(x)]), np.array([float(y)]))
        return m.MissionItem.at(seq, command, float(lat[0]), float(lon[0]), z)

    items = [at(0, m.CMD_NAV_WAYPOINT, 10.0, 10.0, 0.0), at(1, m.CMD_NAV_TAKEOFF, *(takeoff_at or (10.0, 10.0)), 150.0)]
    items += [at(2 + k, m.CMD_NAV_WAYPOINT, x, y, 150.0) for k, (x, y) in enumerate(points_xy)]
    if finish == m.CMD_NAV_LAND:
        items.append(at(len(items), m.CMD_NAV_LAND, *points_xy[-1], 0.0))
    else:
        items.append(m.MissionItem(seq=len(items), frame=m.FRAME_MISSION, command=m.CMD_NAV_RETURN_TO_LAUNCH))
    return m.Mission(tuple(items))


@pytest.mark.parametrize("finish", [m.CMD_NAV_LAND, m.CMD_NAV_RETURN_TO_LAUNCH])
def test_the_planners_missions_pass_the_gate(scenario_file, finish):
    s = load_scenario(scenario_file)
    W = np.array([[10.0, 10.0, 150.0], MIDDLE, [210.0, 10.0, 150.0]])
    built = path_to_mission(s, W, finish="land" if finish == m.CMD_NAV_LAND else "rtl")
    assert gp.check_mission(built, scenario=s).passed
    # a takeoff whose lat/lon is elsewhere is still flown at home (Copter climbs where it stands)
    assert gp.check_mission(_mission(s, (10.0, 10.0), (110.0, 10.0), (210.0, 10.0), finish=finish,
                                     takeoff_at=(150.0, 150.0)), scenario=s).passed


def test_the_gate_refuses_a_mission_whose_first_place_is_not_the_start(scenario_file, tmp_path, capsys):
    s = load_scenario(scenario_file)
    mission = _mission(s, (30.0, 10.0), (110.0, 10.0), (210.0, 10.0))  # item 2 is 20 m east of the start
    check = gp.check_mission(mission, scenario=s)
    [v] = check.violations
    assert (v.kind, v.end, v.where, v.at.seq) == (Kind.ENDPOINT, End.START, "item 2", 2)
    assert v.value == pytest.approx(20.0, abs=0.01)
    path = tmp_path / "m.waypoints"
    m.write_waypoints(path, mission)
    code, out = run(capsys, "check", scenario_file, path)
    assert code == 1 and out[-1].startswith("  endpoint: item 2 at (30.0, 10.0) is 20.0 m from the scenario's start")
    with pytest.raises(HardLimitsBroken, match="item 2 at .* is 20.0 m from the scenario's start"):
        gate_upload(path, scenario=s)
    assert gate_upload(path, scenario=s, force=True).check.violations == check.violations


def test_the_gate_refuses_a_mission_that_lands_or_returns_short_of_the_goal(scenario_file):
    s = load_scenario(scenario_file)
    landed = gp.check_mission(_mission(s, (10.0, 10.0), (110.0, 10.0), (170.0, 10.0)), scenario=s)
    assert [(v.end, v.where, round(v.value, 1)) for v in landed.violations] == [(End.GOAL, "item 4", 40.0)]
    rtl = gp.check_mission(_mission(s, (10.0, 10.0), (110.0, 10.0), (170.0, 10.0), finish=m.CMD_NAV_RETURN_TO_LAUNCH),
                           scenario=s)
    assert [(v.end, v.where, round(v.value, 1)) for v in rtl.violations] == [(End.GOAL, "item 4", 40.0)]
    # a land item flown on to the goal from the last waypoint: its approach is the goal, and passes
    def at(seq, command, x, y, z):
        lat, lon = s.georef.to_wgs84(np.array([x]), np.array([y]))
        return m.MissionItem.at(seq, command, float(lat[0]), float(lon[0]), z)
    on = _mission(s, (10.0, 10.0), (110.0, 10.0), (170.0, 10.0))
    on = m.Mission((*on.items[:-1], at(5, m.CMD_NAV_LAND, 210.0, 10.0, 0.0)))
    assert gp.check_mission(on, scenario=s).passed


def test_without_a_scenario_the_gate_has_no_start_or_goal_to_hold(scenario_file):
    s = load_scenario(scenario_file)
    assert gp.check_mission(_mission(s, (50.0, 10.0), (90.0, 10.0))).passed


# ----------------------------------------------------------------------------- replanned in flight: the approach point


def test_with_an_approach_a_path_may_fly_in_from_it_to_the_start(scenario_file):
    """`Scenario.approach` (the point a vehicle in the air flies from into the start): the planner's
    path is approach -> start -> ... -> goal, which passes; a path from the approach to anywhere but
    the start is refused at its second point, and one from a point that is neither, at its first."""
    s = replace(gp.load_scenario(scenario_file), approach=np.array([4.0, 10.0, 150.0]))
    assert gp.check_path(s, np.array([[4.0, 10.0, 150.0], [10.0, 10.0, 150.0], MIDDLE, [210.0, 10.0, 150.0]])).passed
    assert gp.check_path(s, np.array([[10.0, 10.0, 150.0], MIDDLE, [210.0, 10.0, 150.0]])).passed
    astray = gp.check_path(s, np.array([[4.0, 10.0, 150.0], [10.0, 30.0, 150.0], MIDDLE, [210.0, 10.0, 150.0]]))
    assert [(v.end, v.where, v.value) for v in astray.endpoints] == [(End.START, "waypoint 1", 20.0)]
    elsewhere = gp.check_path(s, np.array([[50.0, 60.0, 150.0], [10.0, 10.0, 150.0], MIDDLE, [210.0, 10.0, 150.0]]))
    assert [(v.end, v.where) for v in elsewhere.endpoints] == [(End.START, "waypoint 0")]
    assert elsewhere.endpoints[0].value == pytest.approx(math.hypot(40.0, 50.0))


def test_with_an_approach_a_spliced_mission_joins_at_the_start(scenario_file):
    """A mission replanned in flight is the items flown before the junction, then the new route from
    the replan's start (the lead point): gated against the replan's scenario (start = lead point,
    with an approach) it passes; against one without an approach its first place is not the start."""
    s = load_scenario(scenario_file)
    spliced = _mission(s, (10.0, 10.0), (60.0, 10.0), (110.0, 10.0), (160.0, 10.0), (210.0, 10.0))
    replanned = replace(s, start=np.array([110.0, 10.0, 150.0]), approach=np.array([60.0, 10.0, 150.0]))
    assert gp.check_mission(spliced, scenario=replanned).passed
    [v] = gp.check_mission(spliced, scenario=replace(replanned, approach=None)).violations
    assert (v.end, v.where, round(v.value, 1)) == (End.START, "item 2", 100.0)
    # joining is at the start: a mission that never reaches it is refused at its first place
    [v] = gp.check_mission(_mission(s, (10.0, 10.0), (60.0, 10.0), (210.0, 10.0)), scenario=replanned).violations
    assert (v.end, v.where, round(v.value, 1)) == (End.START, "item 2", 100.0)
