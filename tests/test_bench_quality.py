"""The benchmark suite (issue 25): every scenario loads and has a known flyable route.

The routes in benchmarks/scenarios/routes/ were planned once by the default planner at its
default budget (`python -m benchmarks.scenarios.verify`); here they are only re-checked, so a
scenario edited into infeasibility (a wall closed, a start inside a threat) fails without
any planning.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.scenarios import SUITE, load
from benchmarks.scenarios.verify import route_file
from gcs_planner.checks.mission import check_mission
from gcs_planner.checks.path import check_path
from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.pathfile import load_path

# what the issue asks the suite to hold, by name: (least straight-line km, least threats, least zones)
EXPECTED = {
    "jb_diag35_t30": (35.0, 30, 0), "jb_wall_gap": (20.0, 18, 0), "jb_ridge_nofly_t10": (19.0, 11, 1),
    "jb_dense_t300": (30.0, 300, 0), "jb_nofly_narrow": (25.0, 0, 4), "jb_valley_low": (20.0, 6, 0),
    "syn_long50_t30": (50.0, 30, 0), "syn_walls60": (59.0, 150, 0), "syn_long115_t300": (100.0, 300, 0),
}


def test_the_suite_is_what_the_issue_asks_for():
    assert set(SUITE) == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_scenario_loads_and_its_route_is_flyable(name):
    scenario = load(name)
    km, threats, zones = EXPECTED[name]
    assert np.hypot(*(scenario.goal[:2] - scenario.start[:2])) >= km * 1000.0
    assert len(scenario.threats.radii) >= threats and len(scenario.keep_outs) >= zones
    W = load_path(route_file(name))
    assert np.allclose(W[0], scenario.start, atol=1e-3) and np.allclose(W[-1], scenario.goal, atol=1e-3)
    assert len(W) == scenario.n_waypoints + 2
    assert check_path(scenario, W) == []
    assert check_mission(path_to_mission(scenario, W), scenario=scenario).violations == []


# ----- the flyable OMPL anchor's checks, on terrain whose answers are known by hand ------------

def _hill_scenario(make_scenario):
    """1 km of flat ground (10 m cells) with a 50 m high ridge at x 455-555 m across the whole
    map, one threat (R 100 m) at (500, 800); band 50-200 m, 30 m clearance, D 2 m."""
    from gcs_planner.world.loader import load_scenario

    heights = np.zeros((101, 101))
    heights[:, 45:56] = 50.0  # cell centres x = 455 ... 555

    def edit(d):
        d["terrain"]["cell_size_m"] = 10.0
        d["route"] = {"start": [20.0, 20.0, 100.0], "goal": [990.0, 20.0, 100.0], "interior_waypoints": 3}
        d["limits"] = {"h_min_m": 50.0, "h_max_m": 200.0, "terrain_clearance_m": 30.0, "drone_size_m": 2.0,
                       "danger_distance_m": 10.0}
        d["threats"] = [{"center": [500.0, 800.0, 0.0], "radius_m": 100.0}]
        d["geo"] = {"origin_lat": 36.5, "origin_lon": -84.2}  # for the mission gate

    return load_scenario(make_scenario(heights, edit))


def test_anchor_motion_validator_refuses_threats_terrain_and_climbs(make_scenario):
    from gcs_planner.checks.path import check_path
    from gcs_planner.planning.ompl_anchor import AnchorValidity

    s = _hill_scenario(make_scenario)
    v = AnchorValidity(s)
    # through the threat's centre; 102.5 m from it (outside R + D = 102, inside the anchor's 1 m margin); 104 m
    assert not v.motion(100, 800, 100, 900, 800, 100)
    assert not v.motion(100, 902.5, 100, 900, 902.5, 100)
    assert check_path(s, np.array([[100, 902.5, 100], [900, 902.5, 100]])) == []  # the gate alone would pass it
    assert v.motion(100, 904, 100, 900, 904, 100)
    # over the ridge at 60 m AMSL: 10 m above its 50 m top, under the 30 m clearance; at 100 m: 50 m above
    assert not v.motion(100, 200, 60, 900, 200, 60)
    assert v.motion(100, 200, 100, 900, 200, 100)
    # climbs: 130 m over 100 m is 52.4 deg (> 44 = 45 less the margin); over 200 m 33.0 deg
    assert not v.motion(100, 100, 60, 200, 100, 190)
    assert v.motion(100, 100, 60, 300, 100, 190)
    # the band at the ends (50 + 1 margin ... 200 - 1)
    assert not v.point(100, 100, 50.5) and v.point(100, 100, 51.5) and not v.point(100, 100, 199.5)


def test_anchor_cuts_corners_to_the_turn_limit_and_fits_the_count(make_scenario):
    from gcs_planner.checks.path import check_path
    from gcs_planner.planning.ompl_anchor import AnchorValidity, _turns, fit_count, limit_turns

    s = _hill_scenario(make_scenario)
    v = AnchorValidity(s)
    corner = np.array([[100.0, 100.0, 100.0], [400.0, 100.0, 100.0], [400.0, 400.0, 100.0]])  # a 90 deg turn
    W = limit_turns(corner, v, 45.0)
    assert _turns(W).max() <= 44.0 and len(W) > 3
    np.testing.assert_allclose(W[[0, -1]], corner[[0, -1]])
    assert v.path(W) and check_path(s, W) == []
    straight = np.array([[100.0, 100.0, 100.0], [900.0, 100.0, 100.0]])
    np.testing.assert_allclose(fit_count(straight, v, 5)[:, 0], [100.0, 300.0, 500.0, 700.0, 900.0])


def test_anchor_plans_a_flyable_route(make_scenario):
    """A short anchor run on the hill map: a route around the threat and over the ridge the gate accepts."""
    from benchmarks.bench_quality import gate
    from gcs_planner.planning.ompl_anchor import anytime_routes

    s = _hill_scenario(make_scenario)
    (route,) = anytime_routes(s, "bitstar", 1, [1.0])
    assert route.waypoints is not None and len(route.waypoints) == s.n_waypoints + 2
    assert gate(s, route.waypoints) == []


# ----- bench_quality's judgement is `gcs-planner check`'s ----------------------------------------

def _cli_check(scenario_file, target) -> int:
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "gcs_planner", "check", str(scenario_file), str(target)],
                          capture_output=True).returncode


@pytest.mark.parametrize("name,broken", [("jb_valley_low", False), ("jb_wall_gap", True)])
def test_gate_agrees_with_gcs_planner_check(name, broken, tmp_path):
    """The committed route passes; the straight line through the wall of threats does not."""
    from benchmarks.bench_quality import gate
    from gcs_planner.mission.files import write_waypoints
    from gcs_planner.mission.pathfile import save_path

    scenario = load(name)
    W = load_path(route_file(name))
    if broken:
        W = np.linspace(scenario.start, scenario.goal, scenario.n_waypoints + 2)
    save_path(tmp_path / "path.json", W)
    write_waypoints(tmp_path / "mission.waypoints", path_to_mission(scenario, W))
    kinds = gate(scenario, W)
    assert (kinds != []) is broken and ("threat" in kinds) is broken
    assert _cli_check(SUITE[name], tmp_path / "path.json") == (1 if broken else 0)
    assert _cli_check(SUITE[name], tmp_path / "mission.waypoints") == (1 if broken else 0)
