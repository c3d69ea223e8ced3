"""Where violations sit on a path: the waypoint and leg indices they name, for drawing them red.

A `Violation` locates itself in words ("waypoint 3", "leg 4 (waypoints 4-5)") because that is
what an operator reads; the view and the profile picture need the indices back. One parser,
here beside the checks that write those words.
"""

from __future__ import annotations

import re
from typing import Iterable

from .path import Violation

_WHERE = re.compile(r"(waypoint|leg) (\d+)")


def violated_indices(violations: Iterable[Violation]) -> tuple[set[int], set[int]]:
    """(waypoint indices, leg indices) named by the violations; leg i joins waypoints i and i + 1."""
    points: set[int] = set()
    legs: set[int] = set()
    for v in violations:
        m = _WHERE.match(v.where)
        if m:
            (points if m.group(1) == "waypoint" else legs).add(int(m.group(2)))
    return points, legs
