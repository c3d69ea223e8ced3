"""The hybrid planner: global seeds, then batched pattern search with perturbation restarts.

Why: R*WOA's whales find the right *shape* of a path but leave it a few tens of cost units
above the local optimum (docs/results-maps.md); a local search from good seeds closes that gap
for a fraction of the evaluations. The hybrid spends the same evaluation budget as every
other algorithm (``pop_size * (iters + 1)``), or a wall-clock budget (``time_budget_s``,
anytime: the best point so far when time runs out), in three phases:

1. **Seeds.** When the sampler the `Seeding` hands out for ``init`` is a `CandidateSampling`,
   its ``candidates(problem, max_seeds, rng, deadline)``: a handful of good starting points
   (on a path problem, RRT* paths each also with the scenario's height heuristic,
   `planning.hybrid`); otherwise the usual initial population (`Optimizer.initial_population`).
2. **Polish.** The `polish` best distinct seeds are each refined by `pattern.pattern_search`
   down to the smallest step; the best result is the incumbent.
3. **Iterated local search.** Until the budget is spent: perturb a random window of blocks
   of the incumbent, polish again from a middle step, keep the result if it is better.

Only a Problem is known here (lower, upper, evaluate) and the samplers it is handed. Every
random number comes from the run's generator, so with an evaluation budget a seed gives the
same path every time; with a time budget the result depends on how far the search got.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import ClassVar, Sequence

import numpy as np

from .base import Callback, Optimizer, Problem, Result, Stack
from .choices import Init
from .pattern import Budget, pattern_search
from .seeding import Seeding


class CandidateSampling:
    """A sampler that can also offer a few good starting points, for a local search.

    Mixed into a `seeding.Sampling`: its ``sample`` still draws a whole population (for the
    other algorithms), ``candidates`` the hybrid's seeds, stopping at `deadline`
    (time.perf_counter) once it has at least one.
    """

    def candidates(self, problem: Problem, max_count: int, rng: np.random.Generator,
                   deadline: float = math.inf) -> np.ndarray:
        raise NotImplementedError


class _Recorder:
    """Counts evaluations, keeps the best point, and records the convergence history."""

    def __init__(self, problem: Problem, pop_size: int, iters: int, callback: Callback | None):
        self.problem = problem
        self.pop_size = pop_size
        self.iters = iters
        self.callback = callback
        self.evals = 0
        self.best_x: np.ndarray | None = None
        self.best_f = np.inf
        self.history: list[float] = []

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self._record(X, self.problem.evaluate(X))

    def moves(self, x: np.ndarray, blocks: np.ndarray, X: np.ndarray) -> np.ndarray:
        """`__call__` for a poll's one-block moves of x, by the problem's `evaluate_block_moves`."""
        return self._record(X, self.problem.evaluate_block_moves(x, blocks, X))

    def _record(self, X: np.ndarray, f: np.ndarray) -> np.ndarray:
        f = np.asarray(f, dtype=float)
        f = np.where(np.isnan(f), np.inf, f)
        before_evals, before_f = self.evals, self.best_f
        k = int(f.argmin())
        if f[k] < self.best_f:
            self.best_f, self.best_x = float(f[k]), np.array(X[k], dtype=float)
        self.evals += len(f)
        # history[t]: the best within the first (t + 1) * pop_size evaluations (base.Tracker's axis)
        while len(self.history) <= self.iters and self.evals >= (len(self.history) + 1) * self.pop_size:
            prefix = (len(self.history) + 1) * self.pop_size - before_evals
            self.history.append(min(before_f, float(f[:prefix].min())))
            if self.callback is not None:
                self.callback(len(self.history) - 1, np.array([self.history[-1]]))
        return f

    def final_history(self) -> np.ndarray:
        """The record padded to iters + 1 entries (a time-budgeted run may stop early)."""
        h = list(self.history) or [self.best_f]
        h += [self.best_f] * (self.iters + 1 - len(h))
        return np.minimum.accumulate(np.array(h[: self.iters + 1]))


@dataclass(frozen=True)
class Hybrid(Optimizer):
    """Seeds → pattern-search polish → perturbation restarts (module docstring).

    ``max_seeds``: RRT* paths asked of the problem. ``polish``: seeds refined before the
    restarts. ``step`` / ``min_step``: the pattern step as a fraction of each coordinate's
    span, first and last. ``restart_step``: the step a restart's polish starts from.
    ``perturb``: std of a restart's kick, as a fraction of the span; ``window``: the most
    consecutive blocks it moves. ``patience``: restarts in a row without a gain after which
    the smallest step shrinks 16-fold and the incumbent is refined again. ``block``:
    coordinates per block (a waypoint's 3; 1 when the dimension is not a multiple).
    ``time_budget_s``: wall-clock budget of one run instead of the evaluation budget, from the
    start of seeding; ``seed_share``: the part of it seeding may use.
    """

    init: Init = Init.RRT
    max_seeds: int = 8
    polish: int = 4
    step: float = 0.008
    min_step: float = 0.0005
    restart_step: float = 0.004
    perturb: float = 0.01
    window: int = 3
    patience: int = 16
    block: int = 3
    time_budget_s: float | None = None
    seed_share: float = 0.4
    name: ClassVar[str] = "hybrid"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.time_budget_s is not None and not self.time_budget_s > 0:
            raise ValueError(f"time_budget_s must be positive, got {self.time_budget_s}")
        if not 0.0 < self.seed_share < 1.0:
            raise ValueError(f"seed_share must lie in (0, 1), got {self.seed_share}")
        if self.polish < 1 or self.max_seeds < 1:
            raise ValueError("max_seeds and polish must be at least 1")

    def run(
        self,
        problem: Problem,
        pop_size: int,
        iters: int,
        rngs: Sequence[np.random.Generator],
        callback: Callback | None = None,
        seeding: Seeding | None = None,
    ) -> list[Result]:
        """One run per generator, one after another (each run's batches are already large)."""
        seeding = seeding or Seeding()
        single = callback if len(rngs) == 1 else None
        return [self._one_run(problem, pop_size, iters, rng, single, seeding) for rng in rngs]

    def _seeds(self, problem: Problem, pop_size: int, rng: np.random.Generator, deadline: float,
               seeding: Seeding) -> np.ndarray:
        sampler = seeding.for_init(self.init)
        if isinstance(sampler, CandidateSampling):
            return np.asarray(sampler.candidates(problem, self.max_seeds, rng, deadline), dtype=float)
        return self.initial_population(problem, pop_size, rng, seeding)

    def _one_run(self, problem: Problem, pop_size: int, iters: int, rng: np.random.Generator,
                 callback: Callback | None, seeding: Seeding) -> Result:
        start = time.perf_counter()
        lower = np.asarray(problem.lower, dtype=float)
        upper = np.asarray(problem.upper, dtype=float)
        span = upper - lower
        if self.time_budget_s is None:
            budget = Budget(evaluations=pop_size * (iters + 1))
            seed_deadline = np.inf
        else:
            budget = Budget(deadline=start + self.time_budget_s)
            seed_deadline = start + self.seed_share * self.time_budget_s
        rec = _Recorder(problem, pop_size, iters, callback)
        X = np.clip(self._seeds(problem, pop_size, rng, seed_deadline, seeding), lower, upper)
        f = rec(X)
        budget.evaluations -= len(f)  # (not a poll: its time per path says nothing of a poll's, `Budget.charge`)

        block = self.block if lower.size % self.block == 0 else 1  # a generic box: coordinate search
        floor = self.min_step

        # a problem that scores one-waypoint moves for less (a path problem) is asked to
        local = rec.moves if block == self.block and hasattr(problem, "evaluate_block_moves") else None

        def refine(x: np.ndarray, fx: float, step: float) -> None:
            pattern_search(rec, x, fx, lower, upper, block=block, scale=span, step=step, min_step=floor, budget=budget,
                           local=local)

        for k in self._distinct_best(X, f, span):
            if budget.spent():
                break
            refine(X[k], float(f[k]), self.step)
        n_blocks = lower.size // block
        fails = 0
        while not budget.spent(n_blocks * 3**block) and rec.best_x is not None:
            if fails >= self.patience:  # restarts stopped paying: refine the incumbent on a finer grid
                floor, fails = floor / 16.0, 0
                refine(rec.best_x.copy(), rec.best_f, 8.0 * floor)
                continue
            before = rec.best_f
            x = rec.best_x.copy().reshape(n_blocks, block)
            width = int(rng.integers(1, min(self.window, n_blocks) + 1))
            first = int(rng.integers(0, n_blocks - width + 1))
            kick = rng.standard_normal((width, block)) * (self.perturb * span.reshape(n_blocks, block)[first:first + width])
            x[first:first + width] += kick
            x = np.clip(x.reshape(-1), lower, upper)
            fx = float(rec(x[None])[0])
            budget.evaluations -= 1
            refine(x, fx, self.restart_step)
            fails = 0 if rec.best_f < before else fails + 1
        wall = time.perf_counter() - start
        settings = {**self.settings(), "pop_size": pop_size, "iters": iters}
        best_x = rec.best_x if rec.best_x is not None else X[0]
        return Result(best_x=best_x.copy(), best_cost=float(rec.best_f), history=rec.final_history(),
                      evaluations=rec.evals, wall_time_s=wall, algorithm=self.label, settings=settings)

    def _distinct_best(self, X: np.ndarray, f: np.ndarray, span: np.ndarray) -> list[int]:
        """Indices of the `polish` best candidates, skipping near-duplicates of earlier picks."""
        picked: list[int] = []
        for k in np.argsort(f, kind="stable"):
            if len(picked) == self.polish:
                break
            if all(np.abs((X[k] - X[j]) / span).max() > 1e-3 for j in picked):
                picked.append(int(k))
        return picked

    def _search(self, stack: Stack, X: np.ndarray, f: np.ndarray) -> None:  # pragma: no cover
        raise NotImplementedError("Hybrid overrides run(); it has no stacked WOA-style loop")
