"""interior_waypoints = "auto" (issue 25 item 5): the count from the route's length and the keep-outs on it."""

from __future__ import annotations

from gcs_planner.planning.pipeline import plan_path
from gcs_planner.planning.waypoints import AUTO_MIN, auto_waypoints
from gcs_planner.world.loader import load_scenario
from gcs_planner.world.scenario import AUTO_MAX_WAYPOINTS


def long_route(d):
    """28 km across 30 km of flat terrain (100 m cells), three threats on the line, one beside it."""
    d["terrain"]["cell_size_m"] = 100.0
    d["route"] = {"start": [1000.0, 15000.0, 150.0], "goal": [29000.0, 15000.0, 150.0], "interior_waypoints": "auto"}
    d["threats"] = [
        {"center": [8000.0, 15000.0 + 15.0, 0.0], "radius_m": 10.0},  # R + D + S = 21 reaches the line
        {"center": [15000.0, 15000.0 - 20.9, 0.0], "radius_m": 10.0},  # 20.9 <= 21: on it, in the danger band
        {"center": [22000.0, 15000.0, 0.0], "radius_m": 300.0},
        {"center": [12000.0, 15000.0 + 21.5, 0.0], "radius_m": 10.0},  # 21.5 > 21: beside it
    ]


def test_auto_is_read_and_chosen_from_length_and_keep_outs(make_scenario):
    s = load_scenario(make_scenario(edit=long_route))
    assert s.waypoints_auto and s.n_waypoints == AUTO_MAX_WAYPOINTS  # an upper bound until planning chooses
    # ceil(28 km / 2.5 km) = 12, plus ceil(3 keep-outs on the line / 2) = 2
    assert auto_waypoints(s) == 14
    out = plan_path(s, pop_size=10, iters=2, seed=1)
    assert out.scenario.n_waypoints == 14 and not out.scenario.waypoints_auto
    assert out.waypoints.shape == (16, 3) and out.result.best_x.shape == (42,)


def test_auto_keeps_at_least_the_minimum_and_a_fixed_count_stays(make_scenario):
    short = load_scenario(make_scenario(edit=lambda d: d["route"].update(interior_waypoints="auto")))
    assert auto_waypoints(short) == AUTO_MIN  # 200 m, nothing on the line
    fixed = load_scenario(make_scenario(edit=lambda d: d["route"].update(interior_waypoints=3)))
    assert not fixed.waypoints_auto and plan_path(fixed, pop_size=10, iters=2).waypoints.shape == (5, 3)
