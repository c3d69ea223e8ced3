"""Polygon keep-outs in the cost model: a no-fly polygon is a hard zone, like a threat's D + R.

A leg is infeasible when it comes within D (the drone size) of a polygon, or enters it. The
ordering an optimiser sees needs a measure that shrinks as a path moves out, so each
(leg, polygon) pair contributes an intrusion of

* D - d where the leg stays outside, d being its distance to the polygon's boundary (> 0 only
  within D), and
* D + the length of the leg inside the polygon where it enters,

which is continuous as a leg slides in. `kernel_numba._polygon_terms` is the same arithmetic
per leg; `tests/test_keepout.py` holds the two equal.
"""

from __future__ import annotations

import numpy as np


def polygon_edges(rings: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
    """All polygons' edges as one (E, 4) array of (x0, y0, x1, y1), and each polygon's first edge
    (P + 1,) so polygon p owns edges starts[p]:starts[p + 1]."""
    edges = [np.column_stack([r, np.roll(r, -1, axis=0)]) for r in rings]
    starts = np.concatenate([[0], np.cumsum([len(r) for r in rings])]).astype(np.int64)
    flat = np.concatenate(edges) if edges else np.empty((0, 4))
    return np.ascontiguousarray(flat, dtype=float), starts


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


def _point_segment(px, py, x0, y0, x1, y1):
    """Distance from points to segments (broadcast), the projection clamped to the segment."""
    sx, sy = x1 - x0, y1 - y0
    den = sx * sx + sy * sy
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(den > 0, ((px - x0) * sx + (py - y0) * sy) / np.where(den > 0, den, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.hypot(px - x0 - t * sx, py - y0 - t * sy)


def polygon_intrusion(W: np.ndarray, edges: np.ndarray, starts: np.ndarray, drone: float) -> tuple[np.ndarray, np.ndarray]:
    """(intrusion summed over legs and polygons, hit) for paths W (..., N, 3); shapes (...,)."""
    lead = W.shape[:-2]
    intrusion = np.zeros(lead)
    hit = np.zeros(lead, dtype=bool)
    ax, ay = W[..., :-1, 0, None], W[..., :-1, 1, None]  # (..., L, 1)
    bx, by = W[..., 1:, 0, None], W[..., 1:, 1, None]
    rx, ry = bx - ax, by - ay
    length = np.hypot(rx, ry)[..., 0]
    for p in range(len(starts) - 1):
        e = edges[starts[p]: starts[p + 1]]
        cx, cy, dx, dy = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
        sx, sy = dx - cx, dy - cy
        qx, qy = cx - ax, cy - ay
        den = _cross(rx, ry, sx, sy)
        ok = den != 0
        safe = np.where(ok, den, 1.0)
        t = _cross(qx, qy, sx, sy) / safe
        u = _cross(qx, qy, rx, ry) / safe
        crosses = ok & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
        dist = np.minimum(
            np.minimum(_point_segment(ax, ay, cx, cy, dx, dy), _point_segment(bx, by, cx, cy, dx, dy)),
            np.minimum(_point_segment(cx, cy, ax, ay, bx, by), _point_segment(dx, dy, ax, ay, bx, by)),
        )
        d = np.where(crosses, 0.0, dist).min(axis=-1)  # (..., L)
        # A inside (even-odd ray to +x), then the crossings along the leg toggle in/out
        straddle = (cy > ay) != (dy > ay)
        with np.errstate(invalid="ignore", divide="ignore"):
            x_at = cx + (ay - cy) * sx / np.where(straddle, sy, 1.0)
        inside = (np.count_nonzero(straddle & (ax < x_at), axis=-1) % 2) == 1
        ts = np.sort(np.where(crosses, t, np.inf), axis=-1)
        ts = np.minimum(ts, 1.0)
        bounds = np.concatenate([np.zeros(ts.shape[:-1] + (1,)), ts, np.ones(ts.shape[:-1] + (1,))], axis=-1)
        gaps = np.diff(bounds, axis=-1)
        state = (np.arange(gaps.shape[-1]) % 2 == 1) != inside[..., None]
        inside_len = (gaps * state).sum(axis=-1) * length
        entering = inside_len > 0
        intrusion += np.where(entering, drone + inside_len, np.maximum(drone - d, 0.0)).sum(axis=-1)
        hit |= (entering | (d <= drone)).any(axis=-1)
    return intrusion, hit
