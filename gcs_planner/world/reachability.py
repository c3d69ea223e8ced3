"""Can the goal be reached at all? Free-space connectivity in 2-D, before any planning.

A ring of threats around the goal used to cost 53 s of optimisation and end in "turn of 154.1
deg" (issue 21): the planner searched for a route that cannot exist and blamed the turn. Threat
cylinders are infinitely tall and no-fly polygons have no ceiling, so in the horizontal plane
the keep-outs are exact: the disks of radius R + D and the polygons grown by D. Every waypoint
lies in the search box and every leg inside it (the box is convex), and inside every inclusion
fence. If start and goal lie in different connected pieces of

    (search box ∩ inclusion fences) − (threat disks ∪ grown polygons)

no route exists, whatever the optimiser does: `check_reachable` raises `GoalUnreachable`, naming
the end that is cut off and the zones that close the ring.

The disks and grown polygons are shapely's inscribed approximations (chords inside the arcs), a
little smaller than the true keep-outs, so the free space computed here is a little larger than
the true one: the check may miss a gap narrower than the approximation's error, but never
refuses a route that exists. Turn, climb and altitude limits are not considered here (the
optimiser and the checks see those).
"""

from __future__ import annotations

import numpy as np

from ..errors import GoalUnreachable
from .scenario import Scenario

DISK_QUAD_SEGMENTS = 8  # 32-gon disks: within 0.5 % of the radius, inscribed (a gap that narrow is missed)


def check_reachable(scenario: Scenario) -> None:
    """Raise `GoalUnreachable` when no horizontal route joins start and goal in free space."""
    import shapely
    from shapely.geometry import Point, Polygon, box

    lim = scenario.limits
    x0, x1, y0, y1 = scenario.area
    free = box(x0, y0, x1, y1)
    for ring in scenario.inclusions:
        free = free.intersection(Polygon(ring))
    centers, radii = scenario.threats.centers, scenario.threats.radii
    disks = shapely.buffer(shapely.points(centers), radii + lim.drone_size_m, quad_segs=DISK_QUAD_SEGMENTS) \
        if len(radii) else np.empty(0, dtype=object)
    polygons = [Polygon(r).buffer(lim.drone_size_m, quad_segs=DISK_QUAD_SEGMENTS) if lim.drone_size_m > 0 else Polygon(r)
                for r in scenario.keep_outs]
    obstacles = [*disks, *polygons]
    if obstacles:
        free = free.difference(shapely.union_all(obstacles))
    start, goal = Point(*scenario.start[:2]), Point(*scenario.goal[:2])
    pieces = list(getattr(free, "geoms", [free]))
    near = 1e-9 * max(x1 - x0, y1 - y0, 1.0)
    at_start = [p for p in pieces if p.distance(start) <= near]
    if any(p.distance(goal) <= near for p in at_start):
        return
    at_goal = [p for p in pieces if p.distance(goal) <= near]
    if not at_start or not at_goal:  # an end on no piece: numerically unsure, so no refusal
        return
    # the cut-off end: the one in the smaller piece (the goal when the ring is around it)
    start_area = sum(p.area for p in at_start)
    goal_area = sum(p.area for p in at_goal)
    end, piece = ("route.goal", at_goal) if goal_area <= start_area else ("route.start", at_start)
    threats, zones = _enclosing(piece, disks, polygons, near)
    raise GoalUnreachable(end, threats, zones, _touches_edge(piece, free, (x0, x1, y0, y1), near, bool(scenario.inclusions)))


def _enclosing(piece: list, disks, polygons: list, near: float) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The threats and no-fly polygons whose keep-outs bound the cut-off piece (a spatial index:
    thousands of threats are looked up, not scanned)."""
    import shapely
    from shapely import STRtree

    if not piece:
        return (), ()
    region = shapely.union_all(piece)
    geoms = [*disks, *polygons]
    if not geoms:
        return (), ()
    hits = sorted(int(i) for i in STRtree(geoms).query(region, predicate="dwithin", distance=10 * near))
    n = len(disks)
    return tuple(i for i in hits if i < n), tuple(i - n for i in hits if i >= n)


def _touches_edge(piece: list, free, area: tuple[float, float, float, float], near: float, fenced: bool) -> bool:
    """Whether the search box's edge (or an inclusion fence) closes part of the ring."""
    from shapely.geometry import box

    if fenced:
        return True
    x0, x1, y0, y1 = area
    edge = box(x0, y0, x1, y1).exterior
    return any(p.distance(edge) <= 10 * near for p in piece)
