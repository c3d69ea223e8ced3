"""Turning a flying vehicle towards where it must go: fixed waypoints after the lead point that
turn it within the turn limit, before the planner takes over.

Why: the planner's seeds (RRT*, the grid, the straight line) run from start to goal and know
nothing of the heading the vehicle arrives with. Where the way on lies more than the turn limit
off that heading, every seed breaks the limit at the junction and the search must repair a sharp
turn there; in a 1 s budget it often ended a few degrees over the limit. Two cases, measured on
the flat 2 km test scenario (tests/replan_case.py):

* the goal behind or beside the vehicle (heading west or south-west, goal east): 10 of 18 runs
  found a route; with turning in, 18 of 18;
* a zone just ahead whose tangent is beyond the limit: a 250-330 m cylinder 380 m ahead of the
  lead point, 8 of 18, with turning in past it 18 of 18; a 400-600 m square 380 m ahead (wall
  budget, seeds 1-3), 3 of 9, then 9 of 9.

The target heading is the goal's, or the tangent past the first keep-out on the straight line to
it: a threat cylinder's wide keep-out R + D + S (the hard one R + D from inside the wide one), a
no-fly polygon's vertices grown by D + S (by D from inside that). Turning in costs a few legs of
detour and leaves the planner a start whose heading points within the limit of the way on, the
case it solves.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..checks.path import check_path
from ..world.scenario import Scenario
from .stored import as_stored

TURN_IN_MARGIN_DEG = 10.0  # each turn-in step turns the limit less this (the gate's own margin is far smaller)
TURN_IN_LEG_FRACTION = 0.1  # a turn-in leg is this share of the lead point's distance to the goal ...
TURN_IN_LEG_MAX_M = 300.0  # ... at most this long
TURN_IN_LEG_MIN_M = 10.0  # five times ArduPilot's WPNAV_RADIUS (2 m): a nearer waypoint is "reached" at once, its turn not flown
TURN_IN_MAX_STEPS = 12  # enough for a full circle at a 30 degree step


def _heading(v: np.ndarray) -> float:
    """Direction of a planar vector, radians anticlockwise from +x."""
    return math.atan2(float(v[1]), float(v[0]))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _circle_in_the_way(scenario: Scenario, here: np.ndarray) -> tuple[float, float, tuple[float, float] | None] | None:
    """The first threat cylinder the straight line from `here` to the goal passes within its wide
    keep-out (R + D + S, where the threat costs nothing); see `_in_the_way`."""
    goal, threats, lim = scenario.goal[:2], scenario.threats, scenario.limits
    if not len(threats):
        return None
    d = goal - here[:2]
    t = np.clip(((threats.centers - here[:2]) @ d) / float(d @ d), 0.0, 1.0)
    miss = np.hypot(*(here[:2] + t[:, None] * d - threats.centers).T)
    inner = threats.radii + lim.drone_size_m
    hit = np.flatnonzero(miss <= inner + lim.danger_distance_m)
    if not hit.size:
        return None
    k = int(hit[np.argmin(t[hit])])
    dist = float(np.hypot(*(threats.centers[k] - here[:2])))
    radius = inner[k] + lim.danger_distance_m if dist > inner[k] + lim.danger_distance_m else inner[k]
    if dist <= radius:
        return float(t[k]) * float(np.hypot(*d)), 0.0, None
    to_centre, half = _heading(threats.centers[k] - here[:2]), math.asin(radius / dist)
    return float(t[k]) * float(np.hypot(*d)), dist - float(inner[k]), (to_centre + half, to_centre - half)


def _polygon_in_the_way(scenario: Scenario, here: np.ndarray) -> tuple[float, float, tuple[float, float] | None] | None:
    """The first no-fly polygon the straight line from `here` to the goal passes within D + S of;
    see `_in_the_way`. Its tangents are the extreme directions of its vertices, grown by D + S (by
    D from inside that)."""
    if not scenario.keep_outs:
        return None
    from shapely.geometry import LineString, Point, Polygon
    from shapely.ops import nearest_points

    lim = scenario.limits
    p = Point(float(here[0]), float(here[1]))
    line = LineString([tuple(here[:2]), tuple(scenario.goal[:2])])
    found = None
    for ring in scenario.keep_outs:
        zone = Polygon(ring)
        if line.distance(zone) > lim.drone_size_m + lim.danger_distance_m:
            continue
        along = line.project(nearest_points(line, zone)[0])
        if found is not None and along >= found[0]:
            continue
        grown = zone.buffer(lim.drone_size_m + lim.danger_distance_m, quad_segs=4)
        if grown.contains(p):
            grown = zone.buffer(lim.drone_size_m, quad_segs=4)
        if grown.contains(p):
            found = (along, 0.0, None)
            continue
        vertices = np.asarray(grown.exterior.coords)[:-1]
        ref = _heading(np.asarray(grown.centroid.coords[0]) - here[:2])
        offsets = [_wrap(_heading(v - here[:2]) - ref) for v in vertices]
        found = (along, float(zone.distance(p)) - lim.drone_size_m, (ref + max(offsets), ref + min(offsets)))
    return found


def _in_the_way(scenario: Scenario, here: np.ndarray) -> tuple[float, tuple[float, float] | None] | None:
    """The first keep-out met on the straight line from `here` to the goal (a threat cylinder or a
    no-fly polygon): how far `here` is from its hard keep-out, and the headings of its two tangents
    (left of it, right of it) to its wide keep-out, or to the hard one from inside the wide one;
    no tangents when `here` is inside the hard one. None when the line is clear."""
    found = [f for f in (_circle_in_the_way(scenario, here), _polygon_in_the_way(scenario, here)) if f is not None]
    if not found:
        return None
    _, clearance, tangents = min(found, key=lambda f: f[0])
    return clearance, tangents


def _target(scenario: Scenario, here: np.ndarray, side: float) -> float:
    """The heading to fly from `here`: to the goal, or past the first keep-out in the way along its
    tangent on `side` (+1: turning left of it, leaving it on the right)."""
    in_the_way = _in_the_way(scenario, here)
    if in_the_way is None or in_the_way[1] is None:
        return _heading(scenario.goal[:2] - here[:2])
    return in_the_way[1][0 if side > 0 else 1]


def _steps(scenario: Scenario, approach: np.ndarray, start: np.ndarray, side: float) -> np.ndarray | None:
    """Points after `start`, turning by one step to `side` (+1 left, -1 right) at each, until the
    target heading (`_target`) lies within a step of the heading; None if that takes more than
    TURN_IN_MAX_STEPS. Legs are shorter near a keep-out in the way: half the way to it, but not
    under TURN_IN_LEG_MIN_M."""
    step = math.radians(scenario.limits.turn_max_deg - TURN_IN_MARGIN_DEG)
    goal = scenario.goal
    length = min(TURN_IN_LEG_FRACTION * float(np.hypot(*(goal[:2] - start[:2]))), TURN_IN_LEG_MAX_M)
    in_the_way = _in_the_way(scenario, start)
    if in_the_way is not None:
        length = min(length, max(0.5 * in_the_way[0], TURN_IN_LEG_MIN_M))
    heading = _heading(start[:2] - approach[:2])
    here, points = start, []
    for _ in range(TURN_IN_MAX_STEPS):
        if abs(_wrap(_target(scenario, here, side) - heading)) <= step:
            return np.array(points).reshape(-1, 3)
        heading += side * step
        here = np.array([here[0] + length * math.cos(heading), here[1] + length * math.sin(heading), start[2]])
        points.append(here)
    return None


def turn_in(scenario: Scenario, approach: np.ndarray, start: np.ndarray) -> np.ndarray | None:
    """(k, 3) fixed points after `start`, at start's height, as their mission items store them:
    k = 0 when the target heading (the goal, or the tangent past the first keep-out in the way that
    turns less) lies within the turn limit of the heading approach -> start (so on either side it
    lies beyond a step, and each side turns at least once). Else turning towards
    that side first, the other side next; the first whose legs pass `check_path` with the junction
    (area, band, turns, climbs, every zone and the terrain). None when neither side does: the
    planner then tries from `start` itself."""
    limit = math.radians(scenario.limits.turn_max_deg)
    heading = _heading(start[:2] - approach[:2])
    offs = [_wrap(_target(scenario, start, side) - heading) for side in (1.0, -1.0)]
    off = min(offs, key=abs)
    if abs(off) <= limit:
        return np.zeros((0, 3))
    checked = replace(scenario, start=start, approach=approach)
    for side in (math.copysign(1.0, off), -math.copysign(1.0, off)):
        points = _steps(scenario, approach, start, side)
        if points is None:
            continue
        points = as_stored(scenario, points)  # checked as the mission will hold them
        if not check_path(checked, np.vstack([approach, start, points])):
            return points
    return None
