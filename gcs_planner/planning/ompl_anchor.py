"""The flyable OMPL anchor: what a robotics user builds from OMPL for this problem (issue 25).

OMPL plans in a state space over (x, y, h), h the height above terrain, the box being the
flight area × the altitude band. Its state validity checker and motion validator
(`AnchorValidity`) enforce every hard limit a leg can break, on the leg as it is flown (a
straight line between the two waypoints' altitudes above sea level, as `check_path` and the
mission gate see it): the threat keep-outs (R + D), the no-fly polygons (farther than D) and
inclusion fences, the band at both ends, the terrain clearance along the leg (at the checks'
own terrain samples) and the climb limit, each with a small safety margin (`MARGIN`). The
turn limit, a property of two legs, is met by post-processing (`limit_turns`: a corner over
the limit is cut by two new waypoints, each turning half as much, while the new legs stay
valid); the path is then given the scenario's waypoint count (`fit_count`: the longest legs
split, where the new waypoint's height keeps to the band and both halves stay valid), so that
its cost, which sums over waypoints, compares with the planner's.

RRT*, InformedRRT*, SORRT* and BIT* (`optim.ompl_plan.PLANNERS`; AIT* has no Python binding in
OMPL 2.0.1) run on one wall clock that starts before OMPL's set-up and ends when the finished
path is returned, answered at several budgets by one anytime run (`anytime_routes`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..cost.geometry import leg_terrain_margin, path_geometry, segment_distances
from ..optim.ompl_plan import anytime_paths
from ..world.scenario import Scenario

MARGIN = 1.0  # metres kept beyond every distance limit and above every height limit, degrees below the climb limit
ROUNDS = 8  # corner cuts tried per path before it is returned as it is
STEP_CELLS = 20  # the RRT* family's extension range, in DEM cells: a leg much longer than a few ridges
# rarely keeps its clearance inside the band, so OMPL's default (a fifth of the area) finds nothing


@dataclass(frozen=True)
class AnchorRoute:
    budget_s: float
    waypoints: np.ndarray | None  # (N, 3) of (x, y, h); None when OMPL had no path by then
    wall_s: float


class AnchorValidity:
    """The hard limits of a scenario as OMPL's point and motion checks, on plain floats."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        lim = scenario.limits
        self.area = tuple(float(v) for v in scenario.area)
        self.band = (lim.h_min_m + MARGIN, lim.h_max_m - MARGIN)
        self.centers = np.asarray(scenario.threats.centers, dtype=float).reshape(-1, 2)
        self.keep_out = np.asarray(scenario.threats.radii, dtype=float) + lim.drone_size_m + MARGIN
        self.clearance = lim.terrain_clearance_m + MARGIN
        self.climb_max_deg = lim.climb_max_deg - MARGIN
        self.zones = None
        if scenario.keep_outs or scenario.inclusions:
            import shapely

            keep_outs = [shapely.Polygon(r) for r in scenario.keep_outs]
            fences = [shapely.Polygon(r) for r in scenario.inclusions]
            for p in keep_outs + fences:
                shapely.prepare(p)
            self.zones = (keep_outs, fences, lim.drone_size_m + MARGIN)

    def point(self, x: float, y: float, h: float) -> bool:
        x_min, x_max, y_min, y_max = self.area
        if not (x_min <= x <= x_max and y_min <= y <= y_max and self.band[0] <= h <= self.band[1]):
            return False
        if len(self.keep_out) and not bool((np.hypot(self.centers[:, 0] - x, self.centers[:, 1] - y) > self.keep_out).all()):
            return False
        return self.zones is None or self._zones_clear(np.array([[x, y]]))

    def motion(self, ax: float, ay: float, ah: float, bx: float, by: float, bh: float) -> bool:
        """The leg from a to b, as flown, breaks no hard limit (turns aside); cheapest tests first."""
        if not (self.point(ax, ay, ah) and self.point(bx, by, bh)):
            return False
        W = np.array([[ax, ay, ah], [bx, by, bh]])
        if len(self.keep_out) and not bool((segment_distances(W, self.centers)[0] > self.keep_out).all()):
            return False
        if self.zones is not None and not self._zones_clear(W[:, :2]):
            return False
        terrain, sampling = self.scenario.terrain, self.scenario.cost.terrain_sampling
        geo = path_geometry(W, terrain, sampling)
        if abs(float(geo.leg_climb_deg[0])) > self.climb_max_deg:
            return False
        return float(leg_terrain_margin(W, geo.z_abs, terrain, sampling)[0]) >= self.clearance

    def _zones_clear(self, xy: np.ndarray) -> bool:
        import shapely

        keep_outs, fences, distance = self.zones
        line = shapely.Point(xy[0]) if len(xy) == 1 or np.array_equal(xy[0], xy[-1]) else shapely.LineString(xy)
        return all(zone.distance(line) > distance for zone in keep_outs) and all(f.covers(line) for f in fences)

    def path(self, W: np.ndarray) -> bool:
        return all(self.motion(*W[i], *W[i + 1]) for i in range(len(W) - 1))


def _turns(W: np.ndarray) -> np.ndarray:
    """Horizontal turn at every interior point, degrees (the checks' formula, terrain-free)."""
    legs = np.diff(W[:, :2], axis=0)
    cross = legs[:-1, 0] * legs[1:, 1] - legs[:-1, 1] * legs[1:, 0]
    dot = (legs[:-1] * legs[1:]).sum(axis=1)
    return np.degrees(np.arctan2(np.abs(cross), dot))


def limit_turns(W: np.ndarray, validity: AnchorValidity, turn_max_deg: float) -> np.ndarray:
    """W with every corner over `turn_max_deg` cut: the corner replaced by two points at the same
    distance before and after it on its legs (each then turns half the angle), the distance
    halved until the three new legs are valid. Up to `ROUNDS` cuts per corner; a corner that
    cannot be cut is left (the gate will refuse the route)."""
    W = np.asarray(W, dtype=float)
    limit = turn_max_deg - MARGIN
    for _ in range(ROUNDS * max(1, len(W))):
        turns = _turns(W)
        over = np.flatnonzero(turns > limit)
        if not len(over):
            return W
        cut = False
        for i in over + 1:  # the corner's index in W
            prev, corner, nxt = W[i - 1], W[i], W[i + 1]
            shorter = min(np.hypot(*(corner - prev)[:2]), np.hypot(*(nxt - corner)[:2]))
            for fraction in (0.45, 0.3, 0.2, 0.1, 0.05, 0.02):
                d = fraction * shorter
                a = corner + (prev - corner) * d / np.hypot(*(prev - corner)[:2])
                b = corner + (nxt - corner) * d / np.hypot(*(nxt - corner)[:2])
                if validity.motion(*prev, *a) and validity.motion(*a, *b) and validity.motion(*b, *nxt):
                    W = np.vstack([W[:i], a, b, W[i + 1:]])
                    cut = True
                    break
            if cut:
                break
        if not cut:
            return W
    return W


def fit_count(W: np.ndarray, validity: AnchorValidity, n_points: int) -> np.ndarray:
    """W with `n_points` points where it can be done: the longest legs split at their middle, the
    new waypoint's height interpolated as OMPL interpolates states (in band by construction),
    kept only where both halves are valid legs. A path with more points is returned as it is."""
    W = np.asarray(W, dtype=float)
    refused: set[tuple[float, ...]] = set()
    while len(W) < n_points:
        lengths = np.hypot(*np.diff(W[:, :2], axis=0).T)
        for i in np.argsort(-lengths):
            key = tuple(np.round(np.concatenate([W[i], W[i + 1]]), 6))
            if key in refused:
                continue
            mid = (W[i] + W[i + 1]) / 2
            if validity.motion(*W[i], *mid) and validity.motion(*mid, *W[i + 1]):
                W = np.vstack([W[: i + 1], mid, W[i + 1:]])
                break
            refused.add(key)
        else:
            return W
    return W


def finished(W: np.ndarray, validity: AnchorValidity) -> np.ndarray:
    """OMPL's path made a route: turns cut to the limit, then the scenario's waypoint count."""
    s = validity.scenario
    return fit_count(limit_turns(W, validity, s.limits.turn_max_deg), validity, s.n_waypoints + 2)


def anytime_routes(scenario: Scenario, planner: str, seed: int, budgets_s: Sequence[float]) -> list[AnchorRoute]:
    """One anchor run of `planner`, answered at every budget: routes (N, 3) with their wall times.

    The clock includes building the checks, OMPL's set-up, planning, simplification and
    post-processing.
    """
    started = time.perf_counter()
    validity = AnchorValidity(scenario)
    x_min, x_max, y_min, y_max = scenario.area
    lower = np.array([x_min, y_min, validity.band[0]])
    upper = np.array([x_max, y_max, validity.band[1]])
    built = time.perf_counter() - started
    points = anytime_paths(validity.point, validity.motion, lower, upper, scenario.start, scenario.goal,
                           np.random.default_rng(seed), [b - built for b in budgets_s], planner=planner,
                           finish=lambda W: finished(W, validity), step=STEP_CELLS * 2 * scenario.terrain.sample_step())
    return [AnchorRoute(b, c.path, c.wall_s + built) for b, c in zip(sorted(budgets_s), points)]
