"""The planning pipeline: scenario -> optimised path -> checks, with timings for every stage.

Pure computation: it writes nothing. `cli/cmd_plan.py` turns a `PlanOutcome` into files.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..checks.path import Violation, check_path
from ..cost.model import CostBreakdown
from ..errors import InputError
from ..optim import ALGORITHMS, Result, make_algorithm, optimize
from .hybrid import PLAN_SEEDING
from .problem import PathProblem
from .stored import as_stored
from ..world.scenario import Scenario



@dataclass(frozen=True)
class PlanOutcome:
    scenario: Scenario
    algorithm: str
    settings: dict
    seed: int
    waypoints: np.ndarray  # (N, 3) x, y, h
    cost: CostBreakdown  # of the best path (scalars)
    violations: list[Violation]
    result: Result
    timings_s: dict[str, float]  # "rrt_init", "optimise", "check", "total"


def plan_path(scenario: Scenario, *, algorithm: str | None = None, pop_size: int | None = None,
              iters: int | None = None, seed: int | None = None, callback=None,
              kernel: str = "auto", time_budget_s: float | None = None) -> PlanOutcome:
    """Optimise the scenario's path; arguments left as None come from the scenario's [optimizer].

    `time_budget_s` (hybrid only) replaces the evaluation budget by a wall-clock one: anytime.
    """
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
        if not time_budget_s > 0:
            raise InputError(None, "time_budget_s", f"must be positive, got {time_budget_s}")
        algo = make_algorithm(algo, time_budget_s=time_budget_s)
    pop_size = pop_size or opt.population
    iters = iters or opt.iterations
    seed = opt.seed if seed is None else seed
    if seed < 0:
        raise InputError(None, "seed", f"must not be negative, got {seed}")

    t0 = time.perf_counter()
    problem = PathProblem(scenario, kernel)
    result = optimize(algo, problem, pop_size, iters, seed=seed, callback=callback, seeding=PLAN_SEEDING)
    t1 = time.perf_counter()
    W = as_stored(scenario, problem.encoding.decode(result.best_x))  # the path its mission flies
    cost = problem.model.evaluate(W)
    violations = check_path(scenario, W)
    t2 = time.perf_counter()
    init = problem.rrt_time_s
    timings = {"rrt_init": init, "optimise": t1 - t0 - init, "check": t2 - t1, "total": t2 - t0}
    return PlanOutcome(scenario, algo.label, result.settings, seed, W, cost, violations, result, timings)
