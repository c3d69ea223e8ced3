"""Where violations sit on a path: the waypoint and leg indices they refer to, for drawing them red.

A `Violation`'s reference is structured (`checks.violation.Ref`), so the view and the profile
picture read the indices straight from it; only references into a planned path count (a mission
route's points are not the path's).
"""

from __future__ import annotations

from typing import Iterable

from .violation import Scope, Violation


def violated_indices(violations: Iterable[Violation]) -> tuple[set[int], set[int]]:
    """(waypoint indices, leg indices) named by the violations; leg i joins waypoints i and i + 1."""
    points: set[int] = set()
    legs: set[int] = set()
    for v in violations:
        if v.at.scope is Scope.PATH:
            (points if v.at.leg is None else legs).add(v.at.waypoint if v.at.leg is None else v.at.leg)
    return points, legs
