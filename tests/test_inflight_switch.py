"""The switch (issue 22 item 4): when the new mission is on board, may it be made current with the
vehicle where its record says it is? (`api.inflight.junction_refusal`.) By hand geometry: the
vehicle flies east (course 90 deg) on the leg to item 4 (x = 820, y = 500); the lead point, where
the new route joins, is at (620, 500), 20 m on from the approach (600, 500); turn limit 45 deg."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.api.inflight import junction_refusal
from gcs_planner.planning.replan import LeadPoint, VehicleState

LEAD = LeadPoint(np.array([[600.0, 500.0, 150.0], [620.0, 500.0, 150.0]]), seq=4)


def _at(x, y, seq=4, speed=10.0):
    return VehicleState(x, y, 150.0, course_deg=90.0, ground_speed_m_s=speed, seq=seq)


def _refusal(here):
    return junction_refusal(here.seq, LEAD, here, 45.0)


def test_short_of_the_lead_point_on_its_track_it_switches():
    assert _refusal(_at(610.0, 500.0)) is None  # 10 m short, straight on: turn 0 deg


def test_on_an_item_before_the_junction_it_switches():
    assert _refusal(_at(450.0, 520.0, seq=3)) is None  # the same leg, made current again


def test_past_the_junction_item_it_does_not():
    assert _refusal(_at(830.0, 500.0, seq=5)) == ("the vehicle passed item 4, where the new route joins, before the new "
                                                  "mission was on board (planning and upload took longer than the lead)")


@pytest.mark.parametrize("x, y, past_m", [(630.0, 500.0, 10.0), (621.0, 525.0, 1.0)])
def test_past_the_lead_point_along_its_leg_it_does_not(x, y, past_m):
    """Past x = 620 on the leg, whatever the offset across it: the lead point is behind, the turn
    back to it 180 deg on the track, 92.3 deg at (621, 525) (atan2(-1, -25) from north). At (621,
    525) the vehicle is 200.6 m from item 4 (hypot(199, 25)), farther than the lead point's 200 m:
    a check of the distance to the item let it switch and turn back."""
    assert _refusal(_at(x, y)) == (f"the vehicle passed the new route's first point (on the leg to item 4, {past_m:.1f} m "
                                   "past it) before the new mission was on board (planning and upload took longer "
                                   "than the lead)")


def test_short_of_the_lead_point_but_a_turn_over_the_limit_away_it_does_not():
    """At (610, 520), 10 m short and 20 m across: the lead point bears atan2(10, -20) = 153.4 deg,
    a turn of 63.4 deg from the course 90 deg, over the 45 deg limit."""
    assert _refusal(_at(610.0, 520.0)) == ("the turn from the vehicle's course to the new route's first point (on the "
                                           "leg to item 4) would be 63.4 deg, over the 45 deg limit")


def test_within_the_acceptance_radius_short_of_it_it_counts_as_there():
    """At (619, 501.5), 1.80 m from the lead point (inside WPNAV_RADIUS, 2 m): reached, whatever
    the bearing (146.3 deg, 56.3 deg off the course)."""
    assert _refusal(_at(619.0, 501.5)) is None


def test_a_vehicle_that_hovered_has_no_leg_to_pass():
    """Hovering when the route was planned (no approach: the lead point is where it was), still
    hovering: made current."""
    hovered = LeadPoint(np.array([[620.0, 500.0, 150.0]]), seq=4)
    here = _at(620.5, 500.0, speed=0.2)
    assert junction_refusal(4, hovered, here, 45.0) is None
