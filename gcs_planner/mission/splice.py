"""A mission replanned in flight: the items already flown kept as they are, the new route after.

Why the prefix is kept item for item: ArduPilot writes an uploaded mission into its storage as the
items arrive and reads the next navigation command from storage when the current one completes
(`AP_Mission::advance_current_nav_cmd`, see `sim.inflight`). A vehicle that finishes an item while
the upload runs must find the same item at the same seq, old or new: so every item before the
junction is sent unchanged, and the junction item (the first of the new route, on the leg being
flown) is the only place the two missions differ before the vehicle gets there. The mission gate
then checks the whole spliced mission as the vehicle will have flown it, home to landing.
"""

from __future__ import annotations

from typing import Sequence

from ..errors import InputError
from .items import CMD_NAV_WAYPOINT, MissionItem, renumber


def finish_items(items: Sequence[MissionItem], after: int) -> tuple[MissionItem, ...]:
    """What the mission does after its last NAV_WAYPOINT at or after seq `after` (the goal): its
    landing or return. InputError when no waypoint is left there (nothing to replan to)."""
    goal = next((it.seq for it in reversed(items) if it.command == CMD_NAV_WAYPOINT and it.seq >= after), None)
    if goal is None:
        raise InputError(None, "mission", f"no waypoint at or after item {after}: nothing is left to replan")
    return tuple(items[goal + 1:])


def splice_mission(items: Sequence[MissionItem], junction: int, route: Sequence[MissionItem]) -> tuple[MissionItem, ...]:
    """`items[:junction]` unchanged, then `route` (the new waypoints, the junction point first and
    the goal last), then the old mission's finish (its landing or RTL after its goal waypoint),
    renumbered: the new route's first item has seq `junction`."""
    if not 0 < junction < len(items):
        raise InputError(None, "junction", f"item {junction} is not in the {len(items)}-item mission")
    if not route or any(it.command != CMD_NAV_WAYPOINT for it in route):
        raise InputError(None, "route", "must be NAV_WAYPOINT items, the junction point first and the goal last")
    spliced = [*items[:junction], *route, *finish_items(items, junction)]
    return renumber(spliced, items[0].mission_type)
