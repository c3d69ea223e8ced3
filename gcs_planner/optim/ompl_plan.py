"""One OMPL planner run with path simplification: what a robotics user gets from OMPL alone.

The benchmark anchor of issue 14 (`planning_ompl`): InformedRRT* or SORRT* minimising path
length in a box with the caller's batched validity test, for a wall-clock time, then OMPL's
`PathSimplifier.simplifyMax` (shortcutting, vertex reduction, smoothing). Generic: nothing
here knows terrain or threats. Seeded like `rrt_init` (OMPL's global seed from the caller's
generator right before the planner exists), but a planner budgeted by wall time samples as
far as the machine lets it, so its path depends on load as well as on the seed.
"""

from __future__ import annotations

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from .rrt_init import Validity, _rrt_star, _seeded_setup, _set_up, _values, segment_validity

PLANNERS = {"irrt": og.InformedRRTstar, "sorrt": og.SORRTstar, "rrtstar": og.RRTstar}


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
    """The planner's exact start→goal path (k, 3) after `time_s` seconds, simplified; None if none.

    `planner` is "irrt" (InformedRRT*), "sorrt" (SORRT*) or "rrtstar". The objective is path
    length in the box's own units; every motion is checked by `is_valid` on points
    `resolution` apart (one batched call per motion).
    """
    if planner not in PLANNERS:
        raise ValueError(f"planner must be one of {', '.join(PLANNERS)}, not {planner!r}")
    lower, upper, start, goal = (np.asarray(v, dtype=float) for v in (lower, upper, start, goal))
    with _seeded_setup(rng, lower, upper) as setup:
        si = setup.getSpaceInformation()
        algo = _rrt_star(setup, start, goal, segment_validity(is_valid, resolution), PLANNERS[planner])
        pdef = setup.getProblemDefinition()
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        _set_up(setup, algo)
        algo.solve(float(time_s))
        if not pdef.hasExactSolution():
            return None
        path = pdef.getSolutionPath()
        if simplify:
            og.PathSimplifier(si).simplifyMax(path)
        return np.array([_values(path.getState(i), 3) for i in range(path.getStateCount())])
