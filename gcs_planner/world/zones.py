"""The zones a flight can meet: threats and no-fly polygons cut down to what the search area holds.

Why here, when the scenario is built: every later stage (the cost model's every evaluation, RRT*,
the checks, the mission's fence) pays per threat and per polygon edge, so a zone no leg can reach
must cost nothing once, not something a million times (issue 21: a 100,000-vertex polygon 10 km
off the route did not plan in 180 s; 2,000 identical cylinders took 89 s). Three reductions,
none of which lets a leg closer to any zone than the original allowed:

* **prune**: a leg lies inside the search box (start, goal and every waypoint do, and the box is
  convex), so a threat farther than R + D + S from the box (it adds no cost and bounds no leg) and
  a polygon farther than D from it are dropped;
* **deduplicate**: identical cylinders (same centre, same radius) are one;
* **simplify**: a polygon with more vertices than needed is simplified within a tolerance t
  (Douglas-Peucker, topology preserved) and then grown outward by t, so the simplified zone
  *contains* the original (checked, not assumed: else the original is kept). t is
  `SIMPLIFY_MIN_TOLERANCE_M`, or 1 % of the zone's distance from the straight start-goal line
  where that is larger (a zone 10 km away grows by at most 200 m, which no route near the line
  notices). A polygon whose simplification drops no vertex is kept exactly as drawn.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .scenario import Scenario, Threats

SIMPLIFY_MIN_TOLERANCE_M = 1.0  # below any GNSS fix's error; a keep-out grows by at most ~twice this
SIMPLIFY_DISTANCE_FRACTION = 0.01  # farther zones: 1 % of their distance from the start-goal line


def _box_distance(px: np.ndarray, py: np.ndarray, area: tuple[float, float, float, float]) -> np.ndarray:
    """Distance from points to the box (0 inside it)."""
    x0, x1, y0, y1 = area
    return np.hypot(np.maximum(np.maximum(x0 - px, px - x1), 0.0), np.maximum(np.maximum(y0 - py, py - y1), 0.0))


def threats_kept(centers: np.ndarray, radii: np.ndarray, area: tuple[float, float, float, float],
                 reach_m: float) -> tuple[np.ndarray, int, int]:
    """Indices (in order) of the threats a leg in `area` can meet, the first of identical ones;
    and how many were pruned and how many were duplicates. `reach_m` = D + S."""
    if len(radii) == 0:
        return np.arange(0), 0, 0
    near = _box_distance(centers[:, 0], centers[:, 1], area) <= radii + reach_m
    keys = np.column_stack([centers, radii])
    _, first = np.unique(keys, axis=0, return_index=True)
    unique = np.zeros(len(radii), dtype=bool)
    unique[first] = True
    keep = np.flatnonzero(near & unique)
    return keep, int((~near).sum()), int((near & ~unique).sum())


def keep_outs_kept(rings: list[np.ndarray], area: tuple[float, float, float, float], drone_m: float,
                   start: np.ndarray, goal: np.ndarray) -> list[np.ndarray]:
    """The polygons a leg in `area` can come within D of, each simplified (never shrunk)."""
    import shapely
    from shapely.geometry import LineString, Polygon, box

    x0, x1, y0, y1 = area
    search = box(x0, y0, x1, y1)
    line = LineString([tuple(start[:2]), tuple(goal[:2])])
    kept = []
    for ring in rings:
        poly = Polygon(ring)
        if search.distance(poly) > drone_m:
            continue
        tolerance = max(SIMPLIFY_MIN_TOLERANCE_M, SIMPLIFY_DISTANCE_FRACTION * line.distance(poly))
        kept.append(_simplified(poly, ring, tolerance, shapely))
    return kept


def _simplified(poly, ring: np.ndarray, tolerance: float, shapely) -> np.ndarray:
    """`ring` simplified within `tolerance` and grown by it, when that drops vertices and the
    result contains the original polygon and is a simple ring; else `ring` itself.

    Grown with round joins whose arcs (16-gons) circumscribe the true circle of radius
    `tolerance` (radius t / cos(pi/16)): the result holds every point within t of the simplified
    ring, so all of the original, and lies within 1.02 t of the simplified ring (a mitre join
    could reach out four times as far at a sharp corner)."""
    simple = poly.simplify(tolerance, preserve_topology=True)
    if len(simple.exterior.coords) - 1 >= len(ring):
        return ring
    grown = simple.buffer(tolerance / np.cos(np.pi / 16), join_style="round", quad_segs=4)
    if (grown.geom_type != "Polygon" or len(grown.interiors) or not grown.is_valid
            or len(grown.exterior.coords) - 1 >= len(ring) or not shapely.contains(grown, poly)):
        return ring
    out = np.asarray(grown.exterior.coords)[:-1].copy()
    out.setflags(write=False)
    return out


def with_zones(scenario: Scenario, threats: Threats, keep_outs: tuple[np.ndarray, ...] = ()) -> Scenario:
    """`scenario` with more threat cylinders and no-fly polygons (planning frame), cut down as the
    loader cuts the scenario's own: what no leg in the area can meet is dropped, polygons simplified
    without shrinking. Nothing is checked about start and goal: a new zone may cover them, which is
    the caller's to say (`planning.replan`)."""
    lim = scenario.limits
    keep, _, _ = threats_kept(threats.centers, threats.radii, scenario.area, lim.drone_size_m + lim.danger_distance_m)
    rings = keep_outs_kept(list(keep_outs), scenario.area, lim.drone_size_m, scenario.start, scenario.goal)
    old = scenario.threats
    merged = Threats(centers=np.concatenate([old.centers, threats.centers[keep]]).reshape(-1, 2),
                     z=np.concatenate([old.z, threats.z[keep]]), radii=np.concatenate([old.radii, threats.radii[keep]]))
    return replace(scenario, threats=merged, keep_outs=scenario.keep_outs + tuple(rings))
