"""The planning pipeline: scenario -> optimised path -> checks, with timings for every stage.

Pure computation: it writes nothing. `cli/cmd_plan.py` turns a `PlanOutcome` into files.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..checks.path import Violation, check_path
from ..cost import kernels
from ..cost.model import CostBreakdown
from ..errors import InputError
from ..optim import ALGORITHMS, Result, RRTStats, make_algorithm, optimize
from . import grid_astar
from .hybrid import PLAN_SEEDING
from .problem import PathProblem
from .stored import as_stored
from .waypoints import resolve_waypoints
from ..world.reachability import check_reachable
from ..world.scenario import Scenario

# Wall time kept back from a time budget for what follows the search: storing the path as its
# mission does, scoring and checking it (measured: 2-30 ms, 20-40 waypoints, up to 100 km, on an
# idle machine). On a loaded one it takes longer in proportion, as building the problem did, so
# the reserve is the larger of this and the set-up's own wall time.
CHECK_RESERVE_S = 0.03


@dataclass(frozen=True)
class NoFlyableRoute:
    """Why a plan came back without a route that passes every hard limit: the data behind
    `message`, the one line `plan` prints when it refuses (exit 1)."""

    time_budget_s: float | None  # the wall-time budget, or None for an evaluation budget
    evaluations: int
    violations: tuple[Violation, ...]  # of the best route found (at least one)
    found_way_round: bool  # False: neither the grid nor RRT* found a route round the keep-outs; the search began on the straight line

    @property
    def message(self) -> str:
        spent = f"{self.time_budget_s:g} s" if self.time_budget_s is not None else f"{self.evaluations} evaluations"
        more = f" (and {len(self.violations) - 1} more)" if len(self.violations) > 1 else ""
        start = "" if self.found_way_round else "; no way round the keep-outs was found, the search began on the straight line"
        return f"no flyable route found in {spent}: {self.violations[0].message}{more}{start}"


@dataclass(frozen=True)
class PlanOutcome:
    scenario: Scenario
    algorithm: str
    settings: dict
    seed: int
    waypoints: np.ndarray  # (N, 3) x, y, h, as the mission stores them (`stored.as_stored`)
    cost: CostBreakdown  # of the best path (scalars)
    violations: list[Violation]
    result: Result
    timings_s: dict[str, float]  # "setup", "rrt_init", "optimise", "check", "total" (plan_path's wall time)
    rrt: RRTStats  # RRT* plans run, stopped by their wall-time cap (not reproducible), failed
    no_route: NoFlyableRoute | None = None  # set exactly when `violations` is not empty


def plan_path(scenario: Scenario, *, algorithm: str | None = None, pop_size: int | None = None,
              iters: int | None = None, seed: int | None = None, callback=None,
              kernel: str = "auto", time_budget_s: float | None = None) -> PlanOutcome:
    """Optimise the scenario's path; arguments left as None come from the scenario's [optimizer].
    With `interior_waypoints = "auto"` the count is chosen first (`waypoints.auto_waypoints`), and
    the outcome's scenario holds it.

    `time_budget_s` (hybrid only) replaces the evaluation budget by a wall-clock one: anytime. It
    bounds this call's wall time, RRT* seeding and the final check included: the search gets
    what is left of it after the problem is built, less a reserve for the end (`CHECK_RESERVE_S`).
    Only numba's one-time loads in a fresh process (`cost.kernels.warm_up`, `grid_astar.warm_up`)
    come before the clock.
    """
    if time_budget_s is not None:  # numba's one-time loads in a fresh process: start-up, before the clock
        kernels.warm_up(kernel)
        grid_astar.warm_up()
    t0 = time.perf_counter()
    opt = scenario.optimizer
    name = algorithm or opt.algorithm
    if name not in ALGORITHMS:
        raise InputError(scenario.source, "optimizer.algorithm", f"unknown algorithm {name!r}; expected one of {', '.join(ALGORITHMS)}")
    try:
        algo = make_algorithm(name, **opt.params) if opt.params and name == opt.algorithm else make_algorithm(name)
    except TypeError as exc:  # an unknown keyword
        raise InputError(scenario.source, "optimizer.params", f"not a parameter of {name}: {exc}") from None
    except ValueError as exc:  # a known parameter with a value the algorithm refuses
        raise InputError(scenario.source, "optimizer.params", str(exc)) from None
    if time_budget_s is not None:
        if algo.name != "hybrid":
            raise InputError(None, "time_budget_s", f"a time budget needs the hybrid planner, not {name}")
        if not (time_budget_s > 0 and math.isfinite(time_budget_s)):
            raise InputError(None, "time_budget_s", f"must be positive, got {time_budget_s}")
    pop_size = pop_size or opt.population
    iters = iters or opt.iterations
    seed = opt.seed if seed is None else seed
    if seed < 0:
        raise InputError(None, "seed", f"must not be negative, got {seed}")

    check_reachable(scenario)  # a goal ringed by keep-outs: said now, not after a search that cannot succeed
    scenario = resolve_waypoints(scenario)  # interior_waypoints = "auto": the count for this route
    problem = PathProblem(scenario, kernel)
    t_setup = time.perf_counter()
    if time_budget_s is not None:  # what is left for seeding and search
        reserve = max(CHECK_RESERVE_S, t_setup - t0)
        algo = make_algorithm(algo, time_budget_s=max(time_budget_s - (t_setup - t0) - reserve, 1e-3))
    result = optimize(algo, problem, pop_size, iters, seed=seed, callback=callback, seeding=PLAN_SEEDING)
    t1 = time.perf_counter()
    W = as_stored(scenario, problem.encoding.decode(result.best_x))  # the path its mission flies
    cost = problem.model.evaluate(W)
    violations = check_path(scenario, W)
    t2 = time.perf_counter()
    init = problem.rrt_time_s
    timings = {"setup": t_setup - t0, "rrt_init": init, "optimise": t1 - t_setup - init, "check": t2 - t1,
               "total": t2 - t0}
    no_route = None if not violations else NoFlyableRoute(time_budget_s, result.evaluations, tuple(violations),
                                                          problem.found_way_round or problem.rrt_stats.plans > problem.rrt_stats.failed)
    return PlanOutcome(scenario, algo.label, result.settings, seed, W, cost, violations, result, timings,
                       problem.rrt_stats, no_route)
