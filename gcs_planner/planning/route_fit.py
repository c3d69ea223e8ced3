"""A 2-D route made flyable: waypoints placed along it and heights chosen to the limits.

Why: the grid seed (`grid_seed`) finds the way round the keep-outs, but spread evenly at one
height it broke the terrain clearance on most of the suite's scenarios (a hill between two
waypoints 1.7 km apart rises above the leg), so at a short budget, or on a loaded machine, the
search had no time to repair it and `plan` said "no flyable route". Here the route is fitted
to the limits before any evaluation of the cost:

1. **Where the waypoints go.** The route's corners first (they keep it clear of the keep-outs:
   every leg then lies on the route). While some leg cannot keep the clearance even with both
   ends at the band's top, a waypoint goes where that leg passes lowest over the terrain (the
   hill's top, where the band lifts the path). The waypoints left split the longest legs, each
   where both halves still clear the terrain.
2. **Which heights.** A shortest path over the waypoints in order, each at one of a few heights
   in the band (Viterbi): a leg is allowed only if it keeps the terrain clearance at every point
   the checks sample (`cost.geometry.leg_samples`) and its climb under the limit, each with the
   gate's margin and a little more; a waypoint costs b3 per metre off mid-band (F3). So the seed
   is as low as the terrain lets it be, and flyable wherever a fit of this kind exists.

Turns are the route's own (`grid_seed.round_corners` keeps them under the limit; waypoints added
on a leg turn 0°). Where no heights fit, every interior waypoint is set at the band's top, the
seed with the most clearance, and the search repairs what is left.
"""

from __future__ import annotations

import math

import numpy as np

from ..cost.geometry import leg_samples
from ..cost.margin import GATE_MARGIN
from .problem import PathProblem

LEVELS = 8  # heights tried per waypoint, evenly over the band (plus its middle)
CLEARANCE_SLACK_M = 0.5  # kept above the clearance and the gate's margin (bilinear terrain between samples)
CLIMB_SLACK_DEG = 0.1  # kept under the climb limit and the gate's margin


def fit_route(problem: PathProblem, route: np.ndarray) -> np.ndarray:
    """Waypoints (n + 2, 3) along the 2-D `route` (k, 2), start to goal, fitted to the limits."""
    s = problem.scenario
    lim = s.limits
    n = s.n_waypoints
    top = lim.h_max_m - GATE_MARGIN.height_m
    if len(route) - 2 > n:  # more corners than waypoints: by arc length (legs may cut corners)
        from .grid_seed import spread

        points = list(spread(route, n))
    else:
        points = list(np.asarray(route, dtype=float))
        points = _lift_over_hills(problem, points, n - (len(points) - 2), top)
        points = _fill(problem, points, n - (len(points) - 2), top)
    xy = np.array(points)
    heights = _fit_heights(problem, xy)
    W = np.empty((len(xy), 3))
    W[:, :2] = xy
    W[0, 2], W[-1, 2] = s.start[2], s.goal[2]
    W[1:-1, 2] = heights if heights is not None else top
    return W


def _profile(problem: PathProblem, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t, c) along the leg a -> b at the checks' sample points: c(t) = the chord between the end
    points' terrain heights less the terrain, so a leg at heights ha, hb above the ends clears the
    ground by (1 - t)·ha + t·hb + c(t)."""
    s = problem.scenario
    W = np.array([[a[0], a[1], 0.0], [b[0], b[1], 0.0]])
    z = s.terrain.height(W[:, 0], W[:, 1], s.cost.terrain_sampling)
    samples = leg_samples(W, z, s.terrain, s.cost.terrain_sampling)
    return samples.t, samples.z - samples.terrain


def _required_clearance(problem: PathProblem) -> float:
    return problem.scenario.limits.terrain_clearance_m + GATE_MARGIN.clearance_m + CLEARANCE_SLACK_M


def _lift_over_hills(problem: PathProblem, points: list[np.ndarray], spare: int, top: float) -> list[np.ndarray]:
    """Spend up to `spare` waypoints on the legs that cannot clear the terrain even with both
    interior ends at the band's top: one at the leg's lowest pass over the ground, until none is left."""
    s = problem.scenario
    need = _required_clearance(problem)
    profiles = [_profile(problem, a, b) for a, b in zip(points[:-1], points[1:])]
    while spare > 0:
        worst, where = math.inf, None
        for i, (t, c) in enumerate(profiles):
            ha = float(s.start[2]) if i == 0 else top
            hb = float(s.goal[2]) if i + 2 == len(points) else top
            clear = (1 - t) * ha + t * hb + c
            k = int(np.argmin(clear))
            if clear[k] < min(need, worst) and 0.0 < t[k] < 1.0:
                worst, where = float(clear[k]), (i, float(t[k]))
        if where is None:
            break
        i, t = where
        middle = points[i] + t * (points[i + 1] - points[i])
        points.insert(i + 1, middle)
        profiles[i: i + 1] = [_profile(problem, points[i], middle), _profile(problem, middle, points[i + 2])]
        spare -= 1
    return points


def _fill(problem: PathProblem, points: list[np.ndarray], spare: int, top: float) -> list[np.ndarray]:
    """`spare` more waypoints on the legs (the route unchanged): the longest legs cut into equal
    parts where every part still clears the terrain with its interior ends at the band's top; else
    one at a time, each on the longest leg it can split so, at its middle, a quarter or three
    quarters along (a point in a valley beside a hill can sit too low to clear it from there:
    cutting there made `jb_nofly_narrow`'s fit fail)."""
    s = problem.scenario
    need = _required_clearance(problem)
    pts = [np.asarray(p, dtype=float) for p in points]

    def clears(a: np.ndarray, b: np.ndarray, first: bool, last: bool) -> bool:
        t, c = _profile(problem, a, b)
        ha = float(s.start[2]) if first else top
        hb = float(s.goal[2]) if last else top
        return bool(((1 - t) * ha + t * hb + c).min() >= need)

    even = _even(pts, spare)  # the longest legs cut into equal parts, if every part clears
    if all(clears(a, b, k == 0, k + 2 == len(even)) for k, (a, b) in enumerate(zip(even[:-1], even[1:]))):
        return even
    for _ in range(spare):
        lengths = [float(np.hypot(*(b - a))) for a, b in zip(pts[:-1], pts[1:])]
        choice = None
        for i in sorted(range(len(lengths)), key=lambda k: -lengths[k]):
            a, b = pts[i], pts[i + 1]
            for frac in (0.5, 0.25, 0.75):
                m = a + frac * (b - a)
                if clears(a, m, i == 0, False) and clears(m, b, False, i + 2 == len(pts)):
                    choice = (i, m)
                    break
            if choice is not None:
                break
        if choice is None:  # no leg splits cleanly: halve the longest
            i = int(np.argmax(lengths))
            choice = (i, 0.5 * (pts[i] + pts[i + 1]))
        pts.insert(choice[0] + 1, choice[1])
    return pts


def _even(pts: list[np.ndarray], spare: int) -> list[np.ndarray]:
    """`spare` more points, each leg cut into equal parts, the longest parts first."""
    pieces = [1] * (len(pts) - 1)
    lengths = [float(np.hypot(*(b - a))) for a, b in zip(pts[:-1], pts[1:])]
    for _ in range(spare):
        k = max(range(len(pieces)), key=lambda i: lengths[i] / pieces[i])
        pieces[k] += 1
    out = [pts[0]]
    for a, b, m in zip(pts[:-1], pts[1:], pieces):
        out += [a + (b - a) * (q / m) for q in range(1, m)]
        out.append(b)
    return out


def _fit_heights(problem: PathProblem, xy: np.ndarray) -> np.ndarray | None:
    """The interior heights (Viterbi over LEVELS heights per waypoint) that keep every leg's
    clearance and climb within the limits at the least F3; None where no such choice exists."""
    s = problem.scenario
    lim = s.limits
    margin = GATE_MARGIN.height_m
    levels = np.unique(np.append(np.linspace(lim.h_min_m + margin, lim.h_max_m - margin, LEVELS), lim.h_mid_m))
    need = _required_clearance(problem)
    climb_max = math.radians(lim.climb_max_deg - GATE_MARGIN.angle_deg - CLIMB_SLACK_DEG)
    ground = s.terrain.height(xy[:, 0], xy[:, 1], s.cost.terrain_sampling)
    N = len(xy)
    options = [np.array([s.start[2]])] + [levels] * (N - 2) + [np.array([s.goal[2]])]
    b3 = s.cost.weights[2]
    cost = np.zeros(1)  # least F3 so far, per option of the current waypoint
    back: list[np.ndarray] = []
    for i in range(N - 1):
        ha, hb = options[i], options[i + 1]
        t, c = _profile(problem, xy[i], xy[i + 1])
        clear = ((1 - t)[None, None, :] * ha[:, None, None] + t[None, None, :] * hb[None, :, None] + c).min(axis=-1)
        hor = float(np.hypot(*(xy[i + 1] - xy[i])))
        dz = (hb[None, :] + ground[i + 1]) - (ha[:, None] + ground[i])
        climb = np.abs(np.arctan2(dz, hor))
        ok = (clear >= need) & (climb <= climb_max)
        total = np.where(ok, cost[:, None], np.inf)  # (from, to)
        back.append(total.argmin(axis=0))
        cost = total.min(axis=0) + (b3 * np.abs(hb - lim.h_mid_m) if 0 < i + 1 < N - 1 else 0.0)
    if not np.isfinite(cost[0]):
        return None
    choice = [0]
    for arg in reversed(back):
        choice.append(int(arg[choice[-1]]))
    choice = choice[::-1]  # an option index per waypoint, start to goal
    return np.array([options[i][choice[i]] for i in range(1, N - 1)])
