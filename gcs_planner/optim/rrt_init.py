"""RRT* (through OMPL) as the source of initial populations (paper §3.2.1, eq. 20-27).

Two modes, both generic (nothing here knows about terrain or threats):

* **Box mode** (`box_rrt_population`): for benchmark functions. An RRT* tree grows in the
  d-dimensional search box from a uniformly drawn root; every vertex the tree adds is one
  individual (eq. 26-27). Every state is valid (the box is the only constraint, eq. 23 with
  no obstacles), the goal bias is 0 so samples are uniform in the box (eq. 20), and the
  extension step is σ = `step_fraction` × the box diagonal (eq. 22; default 0.1). In 30-D
  the diagonal of [-100, 100]^30 is 1095, so σ ≈ 110: the tree reaches a good part of the
  box in 30 vertices while staying a connected tree (a vertex is never farther than σ from
  its parent), which is what makes the population differ from uniform random points.
* **Workspace mode** (`rrt_star_paths`): for path problems. RRT* plans start→goal in a 3-D box
  with the caller's batched validity test, several times with different seeds, and returns
  the distinct exact solutions; `resample_by_arc_length` turns each into n interior
  waypoints.

Reproducibility (measured on OMPL 2.0.1): `ompl.util.RNG.setSeed(s)` re-seeds OMPL's global
seed generator even after planners have existed (it only logs an error saying sampling
"will not be deterministic"); every RNG created afterwards (the planner's, its state
sampler's, its nearest-neighbour structure's) takes its seed from that generator in a fixed
order. So calling `setSeed` immediately before building a planner makes the planner's
random stream a function of that seed alone, whatever ran earlier in the process (tested
in-process and across processes). We draw that seed from the caller's numpy Generator and
silence OMPL's log around the call. Planners are budgeted by iterations through a
`PlannerTerminationCondition`, not by wall time, so results do not depend on machine load;
the wall-time cap in `rrt_star_paths` is only a safety valve (if it fires, that path is not
reproducible, and the caller's `RRTStats` counts it: data for the outcome, not a warning on stderr). Not thread-safe: another thread creating OMPL RNGs
between `setSeed` and planner setup would interleave seeds; parallelise with processes.
"""

from __future__ import annotations

import math
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Callable, Iterator

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

Validity = Callable[[np.ndarray], np.ndarray]
# optional exact tests on plain floats, for callers that can write them (no numpy per call):
PointTest = Callable[[float, float, float], bool]  # (x, y, h) -> valid?
MotionTest = Callable[[float, float, float, float, float, float], bool]  # segment a -> b valid?


_OMPL_LOCK = threading.RLock()


@dataclass
class RRTStats:
    """What RRT* planning did, for the caller to report: plans run, plans stopped by their
    wall-time cap (those paths depend on machine load, not only on the seed), plans with no
    exact solution, and the wall time spent."""

    plans: int = 0
    capped: int = 0
    failed: int = 0
    seconds: float = 0.0


@contextmanager
def _seeded_setup(rng: np.random.Generator, lower: np.ndarray, upper: np.ndarray) -> Iterator[og.SimpleSetup]:
    """An OMPL SimpleSetup on the box [lower, upper], with OMPL seeded from `rng` and its log quiet.

    Every OMPL RNG created inside (the space's random projection, the planner's, its
    sampler's) takes its seed from ours, in creation order. The seed and the log level are process-global, so the whole block holds a lock: runs in
    threads (a threaded Dask worker) then plan one at a time, each from its own seed, and stay
    reproducible. Nothing is lost, since OMPL's solve() holds the GIL anyway.
    """
    with _OMPL_LOCK:
        level = ou.getLogLevel()
        ou.setLogLevel(ou.LOG_NONE)
        try:
            ou.RNG.setSeed(int(rng.integers(1, 2**31 - 1)))
            yield og.SimpleSetup(_box_space(lower, upper))
        finally:
            ou.setLogLevel(level)


def _box_space(lower: np.ndarray, upper: np.ndarray) -> ob.RealVectorStateSpace:
    space = ob.RealVectorStateSpace(len(lower))
    bounds = ob.RealVectorBounds(len(lower))
    for i, (lo, hi) in enumerate(zip(lower, upper)):
        bounds.setLow(i, float(lo))
        bounds.setHigh(i, float(hi))
    space.setBounds(bounds)
    return space


def _state(space: ob.RealVectorStateSpace, values: np.ndarray) -> ob.State:
    state = space.allocState()
    space.copyFromReals(state, [float(v) for v in values])
    return state


def _values(state: ob.State, dim: int) -> list[float]:
    return [state[i] for i in range(dim)]


def _rrt_star(setup: og.SimpleSetup, start: np.ndarray, goal: np.ndarray,
              configure: Callable[[ob.SpaceInformation], None], planner_class: Any = og.RRTstar) -> Any:
    """The one place OMPL is wired: validity (`configure`), start and goal, an RRT* planner
    (or another of OMPL's, `planner_class`, for the benchmark anchor `ompl_plan`).

    The caller tunes the returned planner, then calls `_set_up` and solves it directly, by
    iterations (`_solve_iterations`), so results never depend on wall time.
    """
    space = setup.getStateSpace()
    configure(setup.getSpaceInformation())
    # Set up the space now: states can only be filled once it is (copyFromReals), and its random
    # projection must take its OMPL seed here, before the planner's, as it always has.
    setup.getSpaceInformation().setup()
    setup.setStartAndGoalStates(_state(space, start), _state(space, goal))
    planner = planner_class(setup.getSpaceInformation())
    setup.setPlanner(planner)
    return planner


def segment_validity(is_valid: Validity, resolution: float) -> Callable[[ob.SpaceInformation], None]:
    """Install `is_valid` as the state checker and, for motions, one batched call on points
    `resolution` apart (`_SegmentValidator`)."""
    def configure(si: ob.SpaceInformation) -> None:
        si.setStateValidityChecker(lambda s: bool(is_valid(np.array([_values(s, 3)]))[0]))
        si.setMotionValidator(_SegmentValidator(si, is_valid, resolution))

    return configure


def _set_up(setup: og.SimpleSetup, planner: og.RRTstar) -> None:
    """What `SimpleSetup.setup()` does for us, minus building its path simplifier: that simplifier's
    RNG would take a seed from OMPL's global generator after the planner's and before its
    sampler's, and so change every seeded RRT* path (and the paper's populations). We never
    simplify, and solve the planner directly, by iterations (`_solve_iterations`)."""
    planner.setProblemDefinition(setup.getProblemDefinition())
    planner.setup()


def _solve_iterations(planner: og.RRTstar, iterations: int, deadline: float = np.inf) -> None:
    """Run `planner` until it has done `iterations` iterations in total (or the deadline)."""
    planner.solve(
        ob.PlannerTerminationCondition(
            lambda: planner.numIterations() >= iterations or time.perf_counter() > deadline
        )
    )


def box_rrt_population(
    lower: np.ndarray,
    upper: np.ndarray,
    size: int,
    rng: np.random.Generator,
    step_fraction: float = 0.1,
) -> np.ndarray:
    """`size` RRT* tree vertices in the box [lower, upper] (excluding the root), shape (size, d).

    The root is drawn uniformly from `rng`; the goal (a second uniform point) only exists
    because OMPL needs one — with goal bias 0 it never steers the tree.
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    dim = lower.size
    root, goal = lower + rng.random((2, dim)) * (upper - lower)
    with _seeded_setup(rng, lower, upper) as setup:
        planner = _rrt_star(setup, root, goal,
                            lambda si: si.setStateValidityChecker(ob.AllValidStateValidityChecker(si)))
        planner.setRange(step_fraction * float(np.linalg.norm(upper - lower)))
        planner.setGoalBias(0.0)
        _set_up(setup, planner)
        si = setup.getSpaceInformation()
        data = ob.PlannerData(si)
        budget = size
        while True:
            _solve_iterations(planner, budget)
            data.clear()
            planner.getPlannerData(data)
            new = [i for i in range(data.numVertices()) if not data.isStartVertex(i)]
            if len(new) >= size:
                break
            budget += size - len(new)
        points = [_values(data.getVertex(i).getState(), dim) for i in new[:size]]
    return np.clip(np.array(points), lower, upper)


class _SegmentValidator(ob.MotionValidator):
    """Checks a whole motion with one batched `is_valid` call on points `resolution` apart.

    OMPL's default validator would call back into Python once per intermediate state.
    """

    def __init__(self, si: ob.SpaceInformation, is_valid: Validity, resolution: float):
        super().__init__(si)
        self._is_valid = is_valid
        self._resolution = resolution

    def checkMotion(self, s1: ob.State, s2: ob.State, *_: object) -> bool:
        a = np.array(_values(s1, 3))
        b = np.array(_values(s2, 3))
        return bool(np.all(self._is_valid(densify(np.stack([a, b]), self._resolution))))


class _ExactMotionValidator(ob.MotionValidator):
    """Checks a motion with the caller's exact segment test: one call on six floats."""

    def __init__(self, si: ob.SpaceInformation, motion: MotionTest):
        super().__init__(si)
        self._motion = motion

    def checkMotion(self, s1: ob.State, s2: ob.State, *_: object) -> bool:
        return bool(self._motion(s1[0], s1[1], s1[2], s2[0], s2[1], s2[2]))


def densify(path: np.ndarray, resolution: float) -> np.ndarray:
    """Points along the polyline `path` (k, 3), no two consecutive farther than `resolution`."""
    path = np.asarray(path, dtype=float)
    seg = np.diff(path, axis=0)
    counts = np.maximum(1, np.ceil(np.linalg.norm(seg, axis=1) / resolution).astype(int))
    t = np.concatenate([np.arange(n) / n for n in counts])
    owner = np.repeat(np.arange(len(seg)), counts)
    return np.vstack([path[owner] + t[:, None] * seg[owner], path[-1:]])


def resample_by_arc_length(path: np.ndarray, n_interior: int) -> np.ndarray:
    """`n_interior` points equally spaced by arc length between the ends of `path`, plus the ends.

    Returns shape (n_interior + 2, 3). Points lie on the polyline; the chords between them
    can cut the polyline's corners, so a caller that needs valid chords must check them.
    """
    path = np.asarray(path, dtype=float)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    targets = np.linspace(0.0, cum[-1], n_interior + 2)
    return np.column_stack([np.interp(targets, cum, path[:, j]) for j in range(path.shape[1])])


def _distinct(candidate: np.ndarray, paths: list[np.ndarray], tolerance: float) -> bool:
    probe = resample_by_arc_length(candidate, 32)
    return all(np.abs(probe - resample_by_arc_length(p, 32)).max() > tolerance for p in paths)


def _plan_once(
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    rng: np.random.Generator,
    iterations: int,
    time_cap_s: float,
    resolution: float,
    exact: tuple[PointTest, MotionTest] | None,
    stats: RRTStats,
) -> np.ndarray | None:
    """One seeded RRT* plan; the exact solution path (k, 3) or None. Counted in `stats`."""
    def exact_validity(si: ob.SpaceInformation) -> None:
        point, motion = exact
        si.setStateValidityChecker(lambda s: bool(point(s[0], s[1], s[2])))
        si.setMotionValidator(_ExactMotionValidator(si, motion))

    validity = segment_validity(is_valid, resolution) if exact is None else exact_validity
    with _seeded_setup(rng, lower, upper) as setup:
        planner = _rrt_star(setup, start, goal, validity)
        _set_up(setup, planner)
        pdef = setup.getProblemDefinition()
        started = time.perf_counter()
        deadline = started + time_cap_s
        budget = iterations
        # An exact solution may need more than one budget: extend by whole budgets so the
        # result still depends on the seed only.
        while not pdef.hasExactSolution() and time.perf_counter() < deadline:
            _solve_iterations(planner, budget, deadline)
            budget += iterations
        stats.plans += 1
        stats.capped += time.perf_counter() >= deadline
        stats.seconds += time.perf_counter() - started
        if not pdef.hasExactSolution():
            stats.failed += 1
            return None
        path = pdef.getSolutionPath()
        return np.array([_values(path.getState(i), 3) for i in range(path.getStateCount())])


def rrt_star_paths(
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    n_paths: int,
    rng: np.random.Generator,
    time_per_path_s: float = 1.0,
    resolution: float = 5.0,
    iterations: int = 500,
    max_attempts: int | None = None,
    exact: tuple[PointTest, MotionTest] | None = None,
    deadline: float = math.inf,
    stats: RRTStats | None = None,
) -> list[np.ndarray]:
    """Up to `n_paths` distinct exact RRT* start→goal paths, each an array (k, 3) of (x, y, h).

    `is_valid` maps points (M, 3) to bools (M,); every returned vertex is valid and every leg,
    sampled every `resolution` units, is valid. Each plan runs `iterations` RRT* iterations
    (extended by further blocks of `iterations` until an exact solution exists, up to the
    wall-time cap `time_per_path_s`). Paths whose arc-length resamplings differ nowhere by
    more than `resolution` from an earlier one are dropped as duplicates. Tries at most
    `max_attempts` (default 3 × n_paths) seeds, so fewer than `n_paths` paths may come back
    in a cramped workspace; the list is empty only if RRT* never found a path.

    `exact` = (point test, segment test) on plain floats replaces the sampled checks inside
    the planner (`is_valid` still checks the ends): OMPL calls a motion check thousands of
    times per tree, and one exact test on six floats costs a fraction of densifying and
    testing a numpy batch. Without it the behaviour is the sampled one, unchanged.

    `deadline` (time.perf_counter) caps every plan's wall time as well as `time_per_path_s`, and
    no plan starts after it; `stats` (an `RRTStats`) counts what was planned, capped and failed.
    """
    lower, upper, start, goal = (np.asarray(v, dtype=float) for v in (lower, upper, start, goal))
    ends = np.stack([start, goal])
    if not np.all(is_valid(ends)) or np.any(ends < lower) or np.any(ends > upper):
        raise ValueError("start and goal must be valid points inside the bounds")
    stats = RRTStats() if stats is None else stats
    paths: list[np.ndarray] = []
    for _ in range(max_attempts or 3 * n_paths):
        left = deadline - time.perf_counter()
        if len(paths) == n_paths or left <= 0:
            break
        path = _plan_once(is_valid, lower, upper, start, goal, rng, iterations, min(time_per_path_s, left), resolution, exact,
                          stats)
        if path is not None and _distinct(path, paths, resolution):
            paths.append(path)
    return paths
