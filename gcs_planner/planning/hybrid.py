"""The scenario-aware half of the hybrid planner (`optim.hybrid`): its seeds.

Why mid-band heights: the altitude term F3 = Σ|h − h_mid| costs b3 = 10 per metre off the
band's middle while a metre of path costs b1 = 5, so on the paper's maps the best paths fly
at h ≈ h_mid almost everywhere. RRT* samples h uniformly in the band, and its paths wander
in h: setting every interior waypoint of an RRT* path to h_mid took the best of 8 seeds on
map 4 from 5881 to 4704 (measured, docs/results-maps.md). Both variants are offered to the
search, which keeps whichever polishes better (the raw heights can win where terrain
clearance along legs matters, as on missions/default.toml).

`PLAN_SEEDING` is `problem.PATH_SEEDING` with a sampler that also offers the hybrid its
candidates: R*WOA and the baselines draw exactly the populations they drew before.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..optim import CandidateSampling, Seeding, resample_by_arc_length, rrt_star_paths
from ..cost.margin import GATE_MARGIN
from .grid_seed import grid_candidates
from .problem import RRT_ITERATIONS, PathProblem, WorkspaceRRTSampling

RRT_GIVE_UP = 2  # RRT* plans in a row that found no path after which seeding stops
MANY_THREATS = 24  # above this many threats the exact tests run as numpy array operations (`_vector_tests`)
PointTest = Callable[[float, float, float], bool]
MotionTest = Callable[[float, float, float, float, float, float], bool]


def with_mid_band(problem: PathProblem, X: np.ndarray) -> np.ndarray:
    """Decision vectors X (k, d) with every interior waypoint's height set to the band's middle."""
    W = problem.encoding.decode(X)
    W[..., 1:-1, 2] = problem.scenario.limits.h_mid_m
    return problem.encoding.encode(W)


def exact_tests(problem: PathProblem) -> tuple[PointTest, MotionTest] | None:
    """`PathProblem.is_valid` as exact tests on plain floats, for OMPL's callbacks; None (use the
    sampled checks) for a scenario with no-fly polygons or inclusion fences, which it does not model.

    The area and the band are boxes, so a segment with valid ends stays in them; a cylinder's
    keep-out is left iff the 2-D segment's closest point to the centre is farther than the
    radius. Pure Python on a handful of threats: RRT* seeding of map 4 went from 0.62 s to
    0.12 s for 8 paths (docs/performance.md) against densifying every motion into a numpy batch.
    """
    s = problem.scenario
    if s.keep_outs or s.inclusions:
        return None
    x_min, x_max, y_min, y_max = (float(v) for v in s.area)
    h_min, h_max = float(s.limits.h_min_m), float(s.limits.h_max_m)
    if len(s.threats) > MANY_THREATS:
        return _vector_tests(problem)
    circles = [(float(c[0]), float(c[1]), float(r2)) for c, r2 in zip(s.threats.centers, problem._keep_out_sq)]

    def point(x: float, y: float, h: float) -> bool:
        if not (x_min <= x <= x_max and y_min <= y <= y_max and h_min <= h <= h_max):
            return False
        return all((x - cx) ** 2 + (y - cy) ** 2 > r2 for cx, cy, r2 in circles)

    def motion(ax: float, ay: float, ah: float, bx: float, by: float, bh: float) -> bool:
        if not (point(ax, ay, ah) and point(bx, by, bh)):
            return False
        dx, dy = bx - ax, by - ay
        seg2 = dx * dx + dy * dy
        for cx, cy, r2 in circles:
            t = 0.0 if seg2 == 0.0 else min(1.0, max(0.0, ((cx - ax) * dx + (cy - ay) * dy) / seg2))
            px, py = ax + t * dx - cx, ay + t * dy - cy
            if px * px + py * py <= r2:
                return False
        return True

    return point, motion


def _vector_tests(problem: PathProblem) -> tuple[PointTest, MotionTest]:
    """`exact_tests` with the threats as numpy arrays: the same arithmetic in the same order on
    each threat (so the same answers), one array operation over all of them instead of a Python
    loop. Above MANY_THREATS a loop costs more than numpy's per-call overhead (300 threats: RRT*
    seeding of a 100-km route 4.6 s -> see docs/algorithms.md)."""
    s = problem.scenario
    x_min, x_max, y_min, y_max = (float(v) for v in s.area)
    h_min, h_max = float(s.limits.h_min_m), float(s.limits.h_max_m)
    cx, cy = (np.ascontiguousarray(s.threats.centers[:, i], dtype=float) for i in (0, 1))
    r2 = np.asarray(problem._keep_out_sq, dtype=float)

    def point(x: float, y: float, h: float) -> bool:
        if not (x_min <= x <= x_max and y_min <= y <= y_max and h_min <= h <= h_max):
            return False
        return bool(((x - cx) ** 2 + (y - cy) ** 2 > r2).all())

    def motion(ax: float, ay: float, ah: float, bx: float, by: float, bh: float) -> bool:
        if not (point(ax, ay, ah) and point(bx, by, bh)):
            return False
        dx, dy = bx - ax, by - ay
        seg2 = dx * dx + dy * dy
        t = np.zeros_like(cx) if seg2 == 0.0 else np.minimum(1.0, np.maximum(0.0, ((cx - ax) * dx + (cy - ay) * dy) / seg2))
        px, py = ax + t * dx - cx, ay + t * dy - cy
        return bool((px * px + py * py > r2).all())

    return point, motion


def straight_candidates(problem: PathProblem) -> np.ndarray:
    """The straight start->goal line with every interior waypoint at the band's middle, and at
    its top (the most terrain clearance): what the search starts from when neither the grid nor RRT* found a way round."""
    s = problem.scenario
    frac = np.linspace(0.0, 1.0, s.n_waypoints + 2)[:, None]
    W = np.repeat((s.start + frac * (s.goal - s.start))[None], 2, axis=0)
    W[0, 1:-1, 2] = s.limits.h_mid_m
    W[1, 1:-1, 2] = s.limits.h_max_m - GATE_MARGIN.height_m  # the top, inside the gate's margin (cost/margin.py)
    return np.clip(problem.encoding.encode(W), problem.lower, problem.upper)


def seed_candidates(problem: PathProblem, max_paths: int, rng: np.random.Generator,
                    deadline: float = math.inf) -> np.ndarray:
    """The grid route fitted to the limits, then RRT* paths each raw and at mid-band: (k, d).

    First the shortest route round the keep-outs on a grid, its waypoints and heights fitted to
    the terrain clearance and the climb limit (`grid_seed.grid_candidates`): tens of
    milliseconds, and flyable wherever such a fit exists, so that a route the gate accepts is in
    hand before RRT* starts, at any budget and any load. Then RRT* paths (as R*WOA's seeding
    plans them, with the exact tests), other ways round the keep-outs, one at a time until
    `max_paths` exist or `deadline` (time.perf_counter) has passed, every plan capped by the
    deadline too, so a time budget holds even where RRT* is slow; with the grid's route in hand,
    also at the first plan that hits its 2 s cap (the chicane at the default budget: 12 s of
    six capped plans, four of them without a path). Where neither finds a way
    round, the straight line (`straight_candidates`): the search repairs it as far as the time allows.
    """
    started = time.perf_counter()
    s = problem.scenario
    x_min, x_max, y_min, y_max = s.area
    lower = np.array([x_min, y_min, s.limits.h_min_m])
    upper = np.array([x_max, y_max, s.limits.h_max_m])
    span = float(np.hypot(x_max - x_min, y_max - y_min))
    parts = []
    if started < deadline:
        X = grid_candidates(problem)
        if X is not None:
            parts.append(X)
    tests = exact_tests(problem)
    seeds: list[np.ndarray] = []
    misses = 0  # RRT* plans in a row without a path
    for _ in range(3 * max_paths):
        if len(seeds) == max_paths or time.perf_counter() >= deadline or misses >= RRT_GIVE_UP:
            break  # (RRT* keeps hitting its cap without a path: a narrow passage, the grid's job)
        failed, capped = problem.rrt_stats.failed, problem.rrt_stats.capped
        found = rrt_star_paths(problem.is_valid, lower, upper, s.start, s.goal, 1, rng, time_per_path_s=2.0,
                               resolution=span / 200.0, iterations=RRT_ITERATIONS, max_attempts=1, exact=tests,
                               deadline=deadline, stats=problem.rrt_stats)
        seeds += [problem.encoding.encode(resample_by_arc_length(p, s.n_waypoints)) for p in found]
        if parts and problem.rrt_stats.capped > capped:
            break  # with the grid's route in hand, RRT* slow enough to hit its cap is not worth more tries
        misses = misses + 1 if problem.rrt_stats.failed > failed else 0
    if seeds:
        X = np.stack(seeds)
        parts += [X, with_mid_band(problem, X)]
    problem.rrt_time_s += time.perf_counter() - started
    problem.found_way_round = bool(parts)
    return np.concatenate(parts) if parts else straight_candidates(problem)


@dataclass(frozen=True)
class HybridWorkspaceSampling(WorkspaceRRTSampling, CandidateSampling):
    """R*WOA's workspace RRT* population (`sample`, unchanged) plus the hybrid's `candidates`."""

    def candidates(self, problem: PathProblem, max_count: int, rng: np.random.Generator,
                   deadline: float = math.inf) -> np.ndarray:
        return seed_candidates(problem, max_count, rng, deadline)


# How every optimiser is seeded on a path problem (plain data, so it travels to workers).
PLAN_SEEDING = Seeding(rrt=HybridWorkspaceSampling())
