"""The lead point's height when the vehicle is outside the altitude band or at its edge: held
inside the band by the waypoint acceptance radius (2 m), and the climb into it held to the climb
limit. Flat scenario of tests/replan_case.py: ground 0 m AMSL (height above terrain = AMSL), band
[100, 200] m, climb limit 45 deg; the vehicle at x = 600 flies east at 10 m/s, so with a 1 s
budget and a 1 s lead the lead point is 20 m on (x = 620), and the approach is the vehicle's own
position. No remaining route: the vehicle flies on level along its course (on its route:
tests/test_replan_route.py, a vehicle below the band)."""

from __future__ import annotations

import math

import pytest

from gcs_planner.checks.path import check_path
from gcs_planner.planning.replan import NewRoute, NoRoute, NoRouteCause, replan_from
from replan_case import ITERATIONS, cylinder, east, flat  # noqa: F401

ZONE = cylinder(1200.0, 500.0, 100.0)  # on the remaining route: a new route is planned


def _replan(flat, alt_m):
    return replan_from(flat, east((600.0, 500.0, alt_m)), remaining=None,
                       new_threats=ZONE, budget_s=1.0, lead_s=1.0, seed=5, iterations=ITERATIONS)


@pytest.mark.parametrize("alt_m, lead_h", [(99.5, 102.0), (100.0, 102.0), (101.0, 102.0), (200.5, 198.0)])
def test_the_lead_point_is_held_inside_the_band_by_the_acceptance_radius(flat, alt_m, lead_h):
    """At 99.5 m the lead item is held 2 m inside the floor (100 + 2 = 102 m), not 0.01 m, so a
    vehicle counted as at it anywhere within its 2 m acceptance radius is at 100 m or more: inside
    the band. Likewise at the floor, 1 m inside it, and over the ceiling (200 - 2 = 198 m)."""
    decision = _replan(flat, alt_m)
    assert isinstance(decision, NewRoute)
    assert decision.waypoints[0] == pytest.approx([620.0, 500.0, lead_h], abs=0.02)
    assert 100.0 <= decision.waypoints[0][2] - 2.0 and decision.waypoints[0][2] + 2.0 <= 200.0


def test_a_vehicle_inside_the_band_keeps_its_height_at_the_lead_point(flat):
    """At 150 m the lead point is at 150 m: nothing is held."""
    assert _replan(flat, 150.0).waypoints[0][2] == pytest.approx(150.0, abs=0.01)


def test_a_climb_into_the_band_steeper_than_the_limit_is_no_route(flat):
    """At 60 m, 40 m under the floor: the leg into the lead point climbs from 60 m at x = 600 to
    102 m at x = 620, atan(42 / 20) = 64.5 deg > 45 deg. No route (the flight side holds), with
    the reason; planning from it would have asked for that climb."""
    decision = _replan(flat, 60.0)
    assert isinstance(decision, NoRoute) and decision.cause is NoRouteCause.LEAD_CLIMB
    assert decision.reason == ("the vehicle at 60.0 m above terrain cannot reach the band at the lead point (102.0 m) "
                               f"within the climb limit: {math.degrees(math.atan2(42.0, 20.0)):.1f} deg > 45 deg")
    assert decision.timings.plan_s == 0.0  # said before any planning


def test_a_climb_into_the_band_within_the_limit_is_planned_and_checked(flat):
    """At 85 m: from 85 m at x = 600 to 102 m at x = 620, atan(17 / 20) = 40.4 deg <= 45 deg, a
    route, whose leg into the lead point from the vehicle's real height keeps the climb limit."""
    decision = _replan(flat, 85.0)
    assert isinstance(decision, NewRoute)
    start = decision.waypoints[0]
    assert math.degrees(math.atan2(start[2] - 85.0, start[0] - 600.0)) == pytest.approx(40.36, abs=0.05)
    assert check_path(decision.scenario, decision.waypoints) == []
