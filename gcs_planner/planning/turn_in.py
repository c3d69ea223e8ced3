"""Turning a flying vehicle towards its goal: fixed waypoints after the lead point that turn it
round within the turn limit, before the planner takes over.

Why: the planner's seeds (RRT*, the grid, the straight line) run from start to goal and know
nothing of the heading the vehicle arrives with. Where the goal lies more than the turn limit off
that heading, every seed breaks the limit at the junction and the search must repair a turn of up
to 180 degrees; in a 1 s budget it often ends a degree or two over the limit (measured on the flat
2 km test scenario, vehicle heading west with its goal east: 2 of 3 seeds refused at 4 and at 10
interior waypoints). Turning in first costs a few legs of detour and leaves the planner a start
whose heading points within the limit of the goal, the case it solves.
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
TURN_IN_MAX_STEPS = 12  # enough for a full circle at a 30 degree step


def _heading(v: np.ndarray) -> float:
    """Direction of a planar vector, radians anticlockwise from +x."""
    return math.atan2(float(v[1]), float(v[0]))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _steps(scenario: Scenario, approach: np.ndarray, start: np.ndarray, side: float) -> np.ndarray | None:
    """Points after `start`, turning by one step to `side` (+1 left, -1 right) at each, until the goal
    lies within a step of the heading; None if that takes more than TURN_IN_MAX_STEPS."""
    step = math.radians(scenario.limits.turn_max_deg - TURN_IN_MARGIN_DEG)
    goal = scenario.goal
    length = min(TURN_IN_LEG_FRACTION * float(np.hypot(*(goal[:2] - start[:2]))), TURN_IN_LEG_MAX_M)
    heading = _heading(start[:2] - approach[:2])
    here, points = start, []
    for _ in range(TURN_IN_MAX_STEPS):
        if abs(_wrap(_heading(goal[:2] - here[:2]) - heading)) <= step:
            return np.array(points).reshape(-1, 3)
        heading += side * step
        here = np.array([here[0] + length * math.cos(heading), here[1] + length * math.sin(heading), start[2]])
        points.append(here)
    return None


def turn_in(scenario: Scenario, approach: np.ndarray, start: np.ndarray) -> np.ndarray | None:
    """(k, 3) fixed points after `start` (k = 0 when the goal already lies within the turn limit of
    the heading approach -> start), at start's height, as their mission items store them, turning towards the goal's side first, the
    other side next; the first whose legs pass `check_path` with the junction (area, band, turns,
    climbs, every zone and the terrain). None when neither side does: the planner then tries from
    `start` itself."""
    limit = math.radians(scenario.limits.turn_max_deg)
    off = _wrap(_heading(scenario.goal[:2] - start[:2]) - _heading(start[:2] - approach[:2]))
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
