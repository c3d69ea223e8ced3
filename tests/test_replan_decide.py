"""Replanning in flight, the decision (issue 22 item 2) and what is refused before planning, on
the flat scenario of tests/replan_case.py (vehicle at x = 600 flying east at 10 m/s, item 4 current)."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.mission.route import Stop
from gcs_planner.planning.replan import (NoRoute, NoRouteCause, Unchanged, VehicleState, lead_point,
                                         replan_from)
from replan_case import cylinder, east, flat, remaining_from, square  # noqa: F401 (flat: the fixture)


def test_the_remaining_route_starts_at_the_vehicle_as_a_checked_point(flat):
    route = remaining_from(flat)
    assert route.cruise[0].stop is Stop.POSITION
    assert [round(p.x) for p in route.checked_points()] == [600, 820, 1180, 1540, 1900]


def test_a_zone_off_the_route_changes_nothing(flat):
    # 400 m north of the line: far beyond radius + drone size (52 m) of every leg
    decision = replan_from(flat, east(), remaining=remaining_from(flat), new_threats=cylinder(1000.0, 900.0, 50.0))
    assert isinstance(decision, Unchanged)
    assert decision.reason == "remaining route clear of the new zones"


def test_a_polygon_off_the_route_changes_nothing(flat):
    decision = replan_from(flat, east(), remaining=remaining_from(flat), new_keep_outs=(square(1000.0, 800.0, 100.0),))
    assert isinstance(decision, Unchanged)


def test_a_zone_on_the_leg_being_flown_is_seen(flat):
    """A cylinder at x = 700 lies only on the leg from the vehicle (600) to item 4 (820): the
    vehicle's own position must be a point of the checked route, not dropped like home."""
    decision = replan_from(flat, east(), remaining=remaining_from(flat), new_threats=cylinder(700.0, 500.0, 20.0),
                           iterations=40)
    assert not isinstance(decision, Unchanged)
    assert decision.blocked_by[0].kind == "threat"


def test_the_band_is_not_held_at_the_vehicle_itself(flat):
    """Between two waypoints a gated leg may be outside the band (over a valley); the vehicle at
    90 m (band 100-200) with a zone off the route flies on: its position is not a waypoint."""
    low = (600.0, 500.0, 90.0)
    decision = replan_from(flat, east(low), remaining=remaining_from(flat, low), new_threats=cylinder(1000.0, 900.0, 50.0))
    assert isinstance(decision, Unchanged)


def test_a_zone_around_the_goal_is_no_route_before_planning(flat):
    decision = replan_from(flat, east(), remaining=remaining_from(flat), new_threats=cylinder(1850.0, 500.0, 100.0))
    assert isinstance(decision, NoRoute)
    assert decision.cause is NoRouteCause.GOAL_IN_ZONE
    # 50 m from the goal, inside radius + drone size 102 m
    assert decision.reason == "goal inside threat 0's keep-out (distance 50.0 m <= radius + drone size 102.0 m)"
    assert decision.timings.plan_s == 0.0


def test_a_polygon_around_the_goal_is_no_route(flat):
    decision = replan_from(flat, east(), remaining=remaining_from(flat), new_keep_outs=(square(1900.0, 500.0, 50.0),))
    assert isinstance(decision, NoRoute) and decision.cause is NoRouteCause.GOAL_IN_ZONE
    assert decision.reason.startswith("goal inside no-fly polygon 0's keep-out (distance 0.0 m")


def test_a_zone_before_the_lead_point_is_no_route(flat):
    """At 10 m/s with a 1 s budget and 1 s lead the vehicle flies to x = 620 before a new route can
    be current; a cylinder of 5 m at x = 612 (keep-out 7 m) lies on that stretch: nothing avoids it."""
    decision = replan_from(flat, east(), remaining=remaining_from(flat), new_threats=cylinder(612.0, 500.0, 5.0),
                           budget_s=1.0, lead_s=1.0)
    assert isinstance(decision, NoRoute)
    assert decision.cause is NoRouteCause.LEAD_IN_ZONE


def test_the_lead_point_along_the_route_by_hand(flat):
    # 10 m/s x (1 + 1) s = 20 m east of x = 600 on the leg to item 4
    lead = lead_point(east(), remaining_from(flat), 2.0)
    assert lead.xy == pytest.approx([620.0, 500.0], abs=0.02)
    assert lead.alt_amsl_m == pytest.approx(150.0)
    assert lead.approach == pytest.approx([600.0, 500.0, 150.0], abs=0.02)
    assert lead.seq == 4  # still flying to item 4: the new route joins the mission there
    # 30 m/s x 10 s = 300 m: past item 4 (220 m on) and 80 m along the next leg, which it flies from item 4
    far = lead_point(east(speed=30.0), remaining_from(flat), 10.0)
    assert far.xy == pytest.approx([900.0, 500.0], abs=0.05)
    assert far.approach == pytest.approx([820.0, 500.0, 150.0], abs=0.05)
    assert far.seq == 5 and len(far.stretch) == 3  # here, item 4, the lead point on the leg to item 5


def test_the_lead_point_without_a_route_follows_the_course():
    state = VehicleState(100.0, 200.0, 300.0, course_deg=30.0, ground_speed_m_s=4.0, seq=2)
    lead = lead_point(state, None, 5.0)  # 20 m at 30 deg from north: (10, 17.32) on
    assert lead.xy == pytest.approx([110.0, 200.0 + 20.0 * np.sqrt(3) / 2])
    assert lead.approach == pytest.approx([100.0, 200.0, 300.0])
    assert lead.seq == 2  # MISSION_CURRENT


def test_a_hovering_vehicle_has_no_approach():
    lead = lead_point(VehicleState(100.0, 200.0, 300.0, 30.0, 0.1, 2), None, 5.0)
    assert lead.approach is None and lead.xy == pytest.approx([100.0, 200.0])


def test_a_route_ending_before_the_lead_point_is_no_route(flat):
    # 1300 m to the goal; 100 m/s x 2 s = 200 m is fine, 100 m/s x 20 s is past the end
    decision = replan_from(flat, east(speed=100.0), remaining=remaining_from(flat), new_threats=cylinder(1200.0, 500.0, 50.0),
                           budget_s=1.0, lead_s=19.0)
    assert isinstance(decision, NoRoute) and decision.cause is NoRouteCause.LEAD_PAST_ROUTE


def test_a_lead_point_outside_the_area_is_no_route(flat):
    """Flying north at 10 m/s from y = 990: 20 m on is y = 1010, beyond the area's edge (1000)."""
    state = VehicleState(1000.0, 990.0, 150.0, course_deg=0.0, ground_speed_m_s=10.0, seq=4)
    decision = replan_from(flat, state, remaining=None, new_threats=cylinder(1500.0, 500.0, 20.0))
    assert isinstance(decision, NoRoute) and decision.cause is NoRouteCause.LEAD_OUTSIDE_AREA
    assert decision.reason.startswith("the vehicle will be at (1000.0, 1010.0)")
