"""Replanning in flight, the new route (issue 22 item 3): from the lead point, through the junction
with the leg being flown, clear of the new zone, to the original goal. Expected values by hand
geometry on the flat scenario of tests/replan_case.py (ground 0 m AMSL, route y = 500)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.checks.path import check_path
from gcs_planner.planning.replan import NewRoute, NoRoute, NoRouteCause, VehicleState, replan_from
from replan_case import ITERATIONS, cylinder, east, flat, heading_change_deg, point_segment_distance, remaining_from  # noqa: F401


@pytest.fixture(scope="module")
def detour(flat):
    """A cylinder of 100 m on the remaining route at x = 1200, 20 m past item 5 (x = 1180)."""
    return replan_from(flat, east(), remaining=remaining_from(flat), new_threats=cylinder(1200.0, 500.0, 100.0),
                       budget_s=1.0, lead_s=1.0, seed=5, iterations=ITERATIONS)


def test_a_cylinder_on_the_route_gives_a_new_route(detour):
    assert isinstance(detour, NewRoute)
    # the leg into item 5 ends 20 m from the centre, the leg out of it starts there: two violations
    assert detour.reason == ("remaining route: leg item 4 -> item 5 passes 20.0 m from threat 0's centre, "
                             "within radius + drone size 102 m (and 1 more)")


def test_every_leg_clears_the_new_keep_out(detour):
    W = detour.waypoints
    keep_out = 100.0 + 2.0  # R + D
    distances = [point_segment_distance((1200.0, 500.0), a, b) for a, b in zip(W, W[1:])]
    assert min(distances) > keep_out


def test_the_new_route_starts_at_the_lead_point_and_ends_at_the_goal(detour):
    # 10 m/s x (1 s budget + 1 s lead) = 20 m east of x = 600 along the leg being flown
    assert detour.waypoints[0] == pytest.approx([620.0, 500.0, 150.0], abs=0.02)
    assert detour.approach == pytest.approx([600.0, 500.0, 150.0], abs=0.02)
    assert detour.waypoints[-1] == pytest.approx([1900.0, 500.0, 150.0], abs=0.02)
    assert detour.lead.seq == 4 and detour.lead.xy == pytest.approx(detour.waypoints[0][:2], abs=0.02)  # as stored: mm


def test_the_first_leg_turns_at_most_45_degrees_from_the_course(detour):
    W = detour.waypoints
    assert heading_change_deg(90.0, W[0], W[1]) <= 45.0


def test_the_planned_path_with_its_junction_passes_the_checks(detour):
    assert check_path(detour.scenario, np.vstack([detour.approach, detour.waypoints])) == []
    assert detour.outcome.waypoints.shape[0] == detour.waypoints.shape[0] + 1  # the approach is row 0


def test_the_junction_turn_holds_where_the_goal_is_square_to_the_course(flat):
    """Flying north (course 0) at (1000, 200), no route given: the goal (1900, 500) lies 71.6 deg
    to the right of the course from the lead point (1000, 220) (atan2(900, 280)). Planned from
    the lead point alone, the first leg would head for it; with the junction it may turn 45 deg."""
    state = VehicleState(1000.0, 200.0, 150.0, course_deg=0.0, ground_speed_m_s=10.0, seq=4)
    decision = replan_from(flat, state, remaining=None, new_threats=cylinder(1500.0, 900.0, 20.0), seed=2,
                           iterations=ITERATIONS)
    assert isinstance(decision, NewRoute)
    W = decision.waypoints
    assert W[0] == pytest.approx([1000.0, 220.0, 150.0], abs=0.02)
    assert math.degrees(math.atan2(900.0, 280.0)) == pytest.approx(72.72, abs=0.01)
    assert heading_change_deg(0.0, W[0], W[1]) <= 45.0


def test_the_same_seed_gives_the_same_route(flat):
    runs = [replan_from(flat, east(), remaining=remaining_from(flat), new_threats=cylinder(1200.0, 500.0, 100.0),
                        seed=9, iterations=ITERATIONS) for _ in range(2)]
    assert all(isinstance(r, NewRoute) for r in runs)
    assert np.array_equal(runs[0].waypoints, runs[1].waypoints)
    assert runs[0].cost.total == runs[1].cost.total


def test_a_vehicle_below_the_band_starts_its_new_route_inside_it(flat):
    """At 90 m (band 100-200, a gated leg over a dip) the lead point's waypoint (at x = 620 the leg
    is at 90 + 20/220 x 60 = 95.45 m) is put at the band's floor plus the 2 m acceptance radius
    (tests/test_replan_lead_height.py), and the approach, which the planner only flies from, at
    the floor plus the gate's 0.01 m margin: the band bounds the points a plan chooses, and the
    vehicle's own height is not one (planned at 90 m the start would break the band and no route
    would ever be found)."""
    low = (600.0, 500.0, 90.0)
    decision = replan_from(flat, east(low), remaining=remaining_from(flat, low), new_threats=cylinder(1200.0, 500.0, 100.0),
                           seed=5, iterations=ITERATIONS)
    assert isinstance(decision, NewRoute)
    assert decision.waypoints[0][2] == pytest.approx(102.0)
    assert decision.approach[2] == pytest.approx(100.01)


def test_keep_outs_that_wall_the_goal_off_are_no_route(flat):
    wall = np.array([[1300.0, -10.0], [1320.0, -10.0], [1320.0, 1010.0], [1300.0, 1010.0]])
    decision = replan_from(flat, east(), remaining=remaining_from(flat), new_keep_outs=(wall,), iterations=ITERATIONS)
    assert isinstance(decision, NoRoute) and decision.cause is NoRouteCause.UNREACHABLE
    assert "route.goal is unreachable" in decision.reason


def test_a_junction_no_route_can_keep_is_no_route(flat):
    """Flying north at 2.5 m/s, 5 m from the area's north edge (y = 1000): the lead point is on the
    edge (2.5 x 2 s), and every first leg within 45 deg of north leaves the area."""
    state = VehicleState(1000.0, 995.0, 150.0, course_deg=0.0, ground_speed_m_s=2.5, seq=4)
    decision = replan_from(flat, state, remaining=None, new_threats=cylinder(1500.0, 500.0, 20.0), iterations=ITERATIONS)
    assert isinstance(decision, NoRoute) and decision.cause is NoRouteCause.NO_FLYABLE_ROUTE
    assert decision.reason.startswith("no flyable route found in")
