"""The OMPL anchor: what a robotics user gets from OMPL alone on a scenario (issue 14).

InformedRRT* or SORRT* for a wall time in the scenario's workspace (area × altitude band,
threat keep-outs as in the R*WOA seeding, `PathProblem.is_valid`), OMPL's path simplifier,
the result resampled by arc length to the scenario's interior waypoint count, and optionally
every interior waypoint's height set to the band's middle (`hybrid.with_mid_band`).
The path is scored with the scenario's cost model and hard-limit checks like any planner's.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..checks.path import check_path
from ..optim import resample_by_arc_length
from ..optim.ompl_plan import ompl_path
from .hybrid import with_mid_band
from .problem import PathProblem


@dataclass(frozen=True)
class AnchorRun:
    planner: str  # "irrt" or "sorrt"
    mid_band: bool
    seed: int
    total: float  # the paper's cost F (inf: infeasible or no path)
    passes_limits: bool
    wall_s: float  # planning + simplification + scoring
    waypoints: np.ndarray | None


def anchor_paths(problem: PathProblem, planner: str, seed: int, time_s: float) -> tuple[np.ndarray | None, float]:
    """The simplified OMPL path resampled to (n + 2, 3) waypoints (None if OMPL found none) and its wall time."""
    s = problem.scenario
    x_min, x_max, y_min, y_max = s.area
    lower = np.array([x_min, y_min, s.limits.h_min_m])
    upper = np.array([x_max, y_max, s.limits.h_max_m])
    span = float(np.hypot(x_max - x_min, y_max - y_min))
    started = time.perf_counter()
    raw = ompl_path(problem.is_valid, lower, upper, s.start, s.goal, np.random.default_rng(seed),
                    planner=planner, time_s=time_s, resolution=span / 200.0)
    W = None if raw is None else resample_by_arc_length(raw, s.n_waypoints)
    return W, time.perf_counter() - started


def score(problem: PathProblem, W: np.ndarray | None) -> tuple[float, bool]:
    """(paper cost F, passes every hard limit) of waypoints W; (inf, False) for no path."""
    if W is None:
        return math.inf, False
    total = float(problem.breakdown(problem.encoding.encode(W)).total)
    return total, math.isfinite(total) and not check_path(problem.scenario, W)


def anchor_runs(problem: PathProblem, planner: str, seeds: list[int], time_s: float) -> list[AnchorRun]:
    """Each seed planned once; scored as OMPL returned it and with mid-band heights."""
    runs = []
    for seed in seeds:
        W, wall = anchor_paths(problem, planner, seed, time_s)
        for mid in (False, True):
            V = W
            if W is not None and mid:
                V = problem.encoding.decode(with_mid_band(problem, problem.encoding.encode(W)[None]))[0]
            total, ok = score(problem, V)
            runs.append(AnchorRun(planner, mid, seed, total, ok, wall, V))
    return runs
