"""OMPL's optimising planners on a wall-clock budget, with path simplification: the benchmark anchor.

What a robotics user gets from OMPL alone (issues 14 and 25): RRT*, InformedRRT*, SORRT* or
BIT* minimising path length in a box, the caller's validity tests installed as OMPL's
state validity checker and motion validator, and after planning `PathSimplifier.simplify`
(shortcutting, vertex reduction, smoothing) on a time limit. Generic: nothing here knows
terrain or threats; the scenario-aware checks and post-processing are
`planning.ompl_anchor`'s. AIT* is compiled into OMPL 2.0.1's library but its Python bindings
do not expose it, so it is not offered.

Anytime: one planner run answers several budgets. The planner is solved until the budget less
a reserve for post-processing has passed (the clock starts before OMPL's set-up; the reserve is
`POST_SHARE` of the first budget, then 1.5 × the last post-processing time plus 2 % of the
budget), its best path is copied, simplified for at most half the reserve and handed to
`finish`, then solving resumes on the same tree for the next budget. Each checkpoint's wall time counts the set-up, all planning so far and its own
post-processing, not earlier checkpoints' post-processing: what one run with that budget
would have cost. Seeded like `rrt_init`, but a planner stopped by the clock samples as far as
the machine lets it, so its path depends on load as well as on the seed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from .rrt_init import (MotionTest, PointTest, Validity, _ExactMotionValidator, _rrt_star, _seeded_setup, _set_up,
                       _values, densify)

# AORRTC is bound too, but its solve() crashed the interpreter (SIGSEGV) on a 3-D box here
PLANNERS = {"rrtstar": og.RRTstar, "irrt": og.InformedRRTstar, "sorrt": og.SORRTstar, "bitstar": og.BITstar}
POST_SHARE = 0.2  # of a budget kept for simplifying and finishing the path, until one has been timed


@dataclass(frozen=True)
class Checkpoint:
    """The anchor's answer at one budget."""

    budget_s: float
    path: np.ndarray | None  # (k, 3) after simplification and `finish`; None if OMPL had no exact solution yet
    wall_s: float  # set-up + planning up to this budget's stop + this path's post-processing


def anytime_paths(
    point: PointTest,
    motion: MotionTest,
    lower: np.ndarray,
    upper: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    rng: np.random.Generator,
    budgets_s: Sequence[float],
    *,
    planner: str = "irrt",
    finish: Callable[[np.ndarray], np.ndarray] | None = None,
    simplify: bool = True,
    step: float | None = None,
) -> list[Checkpoint]:
    """One `planner` run from `start` to `goal`, answered at every budget in `budgets_s` (seconds).

    Every state is checked by `point(x, y, z)` and every motion by `motion(ax, ay, az, bx, by, bz)`
    (the simplifier too goes through them); `finish` post-processes each checkpoint's path.
    `step` is the RRT* family's extension range (OMPL's default: a fifth of the box's extent);
    BIT* has none.
    """
    if planner not in PLANNERS:
        raise ValueError(f"planner must be one of {', '.join(PLANNERS)}, not {planner!r}")
    lower, upper, start, goal = (np.asarray(v, dtype=float) for v in (lower, upper, start, goal))
    t0 = time.perf_counter()

    def configure(si: ob.SpaceInformation) -> None:
        si.setStateValidityChecker(lambda s: bool(point(s[0], s[1], s[2])))
        si.setMotionValidator(_ExactMotionValidator(si, motion))

    out: list[Checkpoint] = []
    with _seeded_setup(rng, lower, upper) as setup:
        si = setup.getSpaceInformation()
        algo = _rrt_star(setup, start, goal, configure, PLANNERS[planner])
        if step is not None and hasattr(algo, "setRange"):
            algo.setRange(float(step))
        pdef = setup.getProblemDefinition()
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        _set_up(setup, algo)
        finishing = 0.0  # spent post-processing earlier checkpoints: no single run would spend it
        last_post = None
        for budget in sorted(budgets_s):
            reserve = POST_SHARE * budget if last_post is None else min(POST_SHARE * budget, 1.5 * last_post + 0.02 * budget)
            stop = t0 + finishing + budget - reserve
            if time.perf_counter() < stop:
                algo.solve(ob.PlannerTerminationCondition(lambda: time.perf_counter() >= stop))
            began = time.perf_counter()
            path = None
            if pdef.hasExactSolution():
                geometric = og.PathGeometric(pdef.getSolutionPath())
                if simplify:
                    og.PathSimplifier(si).simplify(geometric, reserve / 2)
                path = np.array([_values(geometric.getState(i), 3) for i in range(geometric.getStateCount())])
                if finish is not None:
                    path = finish(path)
            done = time.perf_counter()
            out.append(Checkpoint(float(budget), path, done - t0 - finishing))
            finishing += done - began
            if path is not None:
                last_post = done - began
    return out


def ompl_path(
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    rng: np.random.Generator,
    *,
    planner: str = "irrt",
    time_s: float = 0.5,
    resolution: float = 5.0,
    simplify: bool = True,
) -> np.ndarray | None:
    """The planner's exact start→goal path (k, 3) after about `time_s` seconds, simplified; None if none.

    The batched form: `is_valid` maps points (M, 3) to bools; a motion is valid when every
    point `resolution` apart along it is.
    """
    def point(x: float, y: float, z: float) -> bool:
        return bool(is_valid(np.array([[x, y, z]]))[0])

    def motion(ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> bool:
        return bool(np.all(is_valid(densify(np.array([[ax, ay, az], [bx, by, bz]]), resolution))))

    return anytime_paths(point, motion, lower, upper, start, goal, rng, [time_s], planner=planner,
                         simplify=simplify)[0].path
