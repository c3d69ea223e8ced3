"""The optimiser interface shared by every algorithm: problems, budgets, results, stacked runs.

Calling an algorithm::

    from gcs_planner.optim import optimize, optimize_runs, make_algorithm
    res = optimize("rwoa", problem, pop_size=30, iters=500, seed=7)          # one Result
    runs = optimize_runs("woa", problem, 30, 500, seeds=range(100, 600))     # list[Result]
    algo = make_algorithm("rwoa", inertia="falling", epsilon=0.3)            # an Optimizer
    res = optimize(algo, problem, 30, 500, seed=7)

A *problem* is any object with ``lower`` and ``upper`` (arrays (d,)) and
``evaluate(X) -> costs`` taking X of shape (..., d) and returning shape (...): finite,
lower is better. The first population comes from a `seeding.Seeding` handed to the run: an
algorithm configured with ``init="rrt"`` draws from its ``rrt`` sampler (by default an OMPL
RRT* tree in the box, `rrt_init.box_rrt_population`; a path problem passes its own).

*Stacked runs.* `optimize_runs` advances R independent runs together: positions are arrays
(R, P, d) and ``problem.evaluate`` receives (R, P, d), so numpy's per-call overhead is paid
once for all runs instead of R times. Each run owns a ``numpy.random.Generator``
(``default_rng(seed)`` for an int seed) and draws its random numbers from it in the same
order whether it runs alone or in a stack, so run i of a stack is bit-identical to
``optimize(..., seed=seeds[i])`` (tested). A problem with per-run state (the noisy F4) must
index that state by the leading axis; see `benchfuncs`.

*Budget.* Every algorithm gets the same evaluation budget, ``pop_size * (iters + 1)``: the
initial population plus ``iters`` populations. WOA and GA spend exactly ``pop_size`` per
iteration. HHO's rapid dives spend extra evaluations, so HHO iterates only while its
worst-case next iteration still fits in the budget (it stops up to 2·P evaluations short,
never over) and its time variable is the fraction of the budget spent. ``history[k]`` is the
best cost found within the first ``(k + 1) * pop_size`` evaluations (k = 0 … iters), i.e. the
best-so-far per iteration for WOA and GA and the same evaluation axis for HHO.

*Bounds.* Every candidate is clipped to [lower, upper] before it is evaluated.
"""

from __future__ import annotations

import dataclasses
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Protocol, Sequence, runtime_checkable

import numpy as np

from .choices import Init
from .seeding import Seeding

Callback = Callable[[int, Any], None]
SeedLike = int | np.random.Generator


@runtime_checkable
class Problem(Protocol):
    lower: np.ndarray
    upper: np.ndarray

    def evaluate(self, X: np.ndarray) -> np.ndarray: ...


@dataclass
class Result:
    """One run's outcome. ``history`` has iters + 1 entries (index 0: initial population)."""

    best_x: np.ndarray
    best_cost: float
    history: np.ndarray
    evaluations: int
    wall_time_s: float  # for a stacked run: the stack's wall time divided by its size
    algorithm: str
    settings: dict = field(default_factory=dict)


class Tracker:
    """Best-so-far, evaluation counts and the convergence record of a stack of runs."""

    def __init__(self, problem: Problem, runs: int, dim: int):
        self.problem = problem
        self.best_x = np.zeros((runs, dim))
        self.best_f = np.full(runs, np.inf)
        self.evals = np.zeros(runs, dtype=np.int64)
        self._counts: list[np.ndarray] = []
        self._bests: list[np.ndarray] = []

    def evaluate(self, X: np.ndarray, counted: np.ndarray | None = None) -> np.ndarray:
        """Costs of X (R, N, d); only entries where `counted` (R, N) is true count and can win.

        NaN becomes +inf so it can never be a best; +inf itself is allowed.
        """
        f = np.asarray(self.problem.evaluate(X), dtype=float)
        f = np.where(np.isnan(f), np.inf, f)
        if counted is None:
            self.evals += f.shape[1]
            masked = f
        else:
            self.evals += counted.sum(axis=1)
            masked = np.where(counted, f, np.inf)
        idx = np.argmin(masked, axis=1)
        rows = np.arange(f.shape[0])
        better = masked[rows, idx] < self.best_f
        self.best_f = np.where(better, masked[rows, idx], self.best_f)
        self.best_x[better] = X[rows[better], idx[better]]
        return f

    def checkpoint(self) -> None:
        self._counts.append(self.evals.copy())
        self._bests.append(self.best_f.copy())

    def history(self, pop_size: int, iters: int) -> np.ndarray:
        """(R, iters + 1): best cost within the first (k + 1)·pop_size evaluations."""
        counts = np.stack(self._counts, axis=1)
        bests = np.stack(self._bests, axis=1)
        marks = pop_size * np.arange(1, iters + 2)
        out = np.empty((counts.shape[0], iters + 1))
        for r in range(counts.shape[0]):
            last = np.searchsorted(counts[r], marks, side="right") - 1
            out[r] = bests[r, np.maximum(last, 0)]
        return out


@dataclass
class Stack:
    """What an algorithm's search loop sees: the problem, the runs' generators, the budget."""

    problem: Problem
    rngs: Sequence[np.random.Generator]
    pop_size: int
    iters: int
    tracker: Tracker
    callback: Callback | None

    @property
    def lower(self) -> np.ndarray:
        return self.problem.lower

    @property
    def upper(self) -> np.ndarray:
        return self.problem.upper

    @property
    def budget(self) -> int:
        return self.pop_size * (self.iters + 1)

    def uniform(self, *shape: int) -> np.ndarray:
        """U[0, 1) numbers of shape (R, *shape), each run's slice from its own generator."""
        return np.stack([g.random(shape) for g in self.rngs])

    def normal(self, *shape: int) -> np.ndarray:
        return np.stack([g.standard_normal(shape) for g in self.rngs])

    def clip(self, X: np.ndarray) -> np.ndarray:
        return np.clip(X, self.lower, self.upper)

    def end_iteration(self, iteration: int) -> None:
        self.tracker.checkpoint()
        if self.callback is not None:
            self.callback(iteration, self.tracker.best_f.copy())


@dataclass(frozen=True)
class Optimizer(ABC):
    """An algorithm with its parameters. Subclasses implement `_search`.

    ``init``: `Init.UNIFORM` (uniform random in the box) or `Init.RRT` (RRT*-seeded, §3.2.1);
    the strings "uniform" and "rrt" are parsed into them here.
    """

    init: Init = Init.UNIFORM
    name: ClassVar[str] = "optimizer"

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "init", Init(self.init))  # parsed once (frozen dataclass)
        except ValueError:
            raise ValueError(f"init must be 'uniform' or 'rrt', not {self.init!r}") from None

    def settings(self) -> dict:
        return {"algorithm": self.label, **dataclasses.asdict(self)}

    @property
    def label(self) -> str:
        return self.name

    def initial_population(self, problem: Problem, pop_size: int, rng: np.random.Generator,
                           seeding: Seeding) -> np.ndarray:
        return np.asarray(seeding.for_init(self.init).sample(problem, pop_size, rng), dtype=float)

    def run(
        self,
        problem: Problem,
        pop_size: int,
        iters: int,
        rngs: Sequence[np.random.Generator],
        callback: Callback | None = None,
        seeding: Seeding | None = None,
    ) -> list[Result]:
        """Advance len(rngs) independent runs together; one Result per generator."""
        start = time.perf_counter()
        seeding = seeding or Seeding()
        X = np.stack([self.initial_population(problem, pop_size, g, seeding) for g in rngs])
        stack = Stack(problem, rngs, pop_size, iters, Tracker(problem, len(rngs), X.shape[-1]), callback)
        X = stack.clip(X)
        f = stack.tracker.evaluate(X)
        stack.end_iteration(0)
        self._search(stack, X, f)
        wall = (time.perf_counter() - start) / len(rngs)
        tracker = stack.tracker
        history = tracker.history(pop_size, iters)
        settings = {**self.settings(), "pop_size": pop_size, "iters": iters}
        return [
            Result(
                best_x=tracker.best_x[r].copy(),
                best_cost=float(tracker.best_f[r]),
                history=history[r],
                evaluations=int(tracker.evals[r]),
                wall_time_s=wall,
                algorithm=self.label,
                settings=settings,
            )
            for r in range(len(rngs))
        ]

    @abstractmethod
    def _search(self, stack: Stack, X: np.ndarray, f: np.ndarray) -> None:
        """Iterate from population X (R, P, d) with costs f (R, P); record via `stack`."""


def as_generator(seed: SeedLike) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
