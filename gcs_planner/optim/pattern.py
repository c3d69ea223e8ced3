"""Batched block pattern search: the local refinement of the hybrid planner (`hybrid`).

Why a pattern search and not CMA-ES or Nelder–Mead: a path's decision vector is a chain of
small blocks (one waypoint's dx, dy, dh) and each block touches only its own two legs, so
moving one block at a time is a well-conditioned search, and **every block's moves can be
tried in one batched call**: with blocks of 3, one poll is n × 26 candidates (each block
moved by ±step along every combination of its axes), evaluated together. Measured on the
paper's map 4 (docs/results-maps.md): from a mid-band RRT* seed, this search goes
4704 → 4661 in ~7,500 evaluations and 12 ms; pycma's CMA-ES from the polished point, at
30,000 more evaluations, found 0.2 more in 4 s (its per-generation Python overhead dominates
at these batch sizes). scipy's pattern/Nelder–Mead methods evaluate one point at a time, which
the batched cost kernel cannot use. So the poll is written here, in ~60 lines, vectorised.

The search is generic: it knows a batched objective, bounds and the block size, nothing of
paths. It is a compass/generalised pattern search (Kolda, Lewis & Torczon 2003) with two
acceptance rules per poll: all blocks that improved move together when that combination is
the best point seen, otherwise the single best move is taken; the step halves when no block
improves. The result is never worse than the starting point.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

Objective = Callable[[np.ndarray], np.ndarray]
# (x, blocks, X) -> costs of X (M, d), each x with only block blocks[k] moved (a problem's
# `evaluate_block_moves`): the same costs as the objective's, found with less work
LocalObjective = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def block_moves(block: int) -> np.ndarray:
    """Every non-zero move of one block with entries in {−1, 0, 1}: shape (3^block − 1, block)."""
    moves = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=block)))
    return moves[np.any(moves != 0.0, axis=1)]


@dataclass
class Budget:
    """Evaluations left and a wall-clock deadline (time.perf_counter); either may be unlimited.

    Against a deadline, a batch is started only if it is expected to end in time: `charge`
    records how long evaluations take (the last batches' seconds per evaluation), and `spent`
    counts that time for the batch asked about (polls only charge it: a handful of whole paths
    costs more per path than a poll's many one-waypoint moves). Why: one poll of a 40-waypoint, 115-km route is
    ~1,000 paths, 30-70 ms on an idle machine and several times that on a loaded one; started
    just before the deadline it overran a 0.5 s budget by half (issue 25). With no deadline
    nothing depends on the clock, so an evaluation budget stays deterministic.
    """

    evaluations: float = np.inf
    deadline: float = np.inf
    seconds_per_evaluation: float = 0.0  # measured by `charge` (0 until the first batch)

    def spent(self, need: int = 1) -> bool:
        """True when `need` more evaluations do not fit or would not end before the deadline."""
        return self.evaluations < need or time.perf_counter() + need * self.seconds_per_evaluation >= self.deadline

    def charge(self, count: int, seconds: float) -> None:
        """`count` evaluations done in `seconds`: taken off what is left, and the rate updated
        (half the last batch's, half the earlier estimate's, so a change of load shows within a few polls)."""
        self.evaluations -= count
        if count > 0:
            rate = seconds / count
            self.seconds_per_evaluation = rate if self.seconds_per_evaluation == 0.0 else 0.5 * (self.seconds_per_evaluation + rate)


def pattern_search(
    objective: Objective,
    x: np.ndarray,
    fx: float,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    block: int,
    scale: np.ndarray | float = 1.0,
    step: float,
    min_step: float,
    budget: Budget,
    local: LocalObjective | None = None,
) -> tuple[np.ndarray, float]:
    """Refine x (d,) with cost fx until the step falls below `min_step` or the budget is spent.

    A move of coordinate k is ±step·scale[k] (`scale`: each coordinate's unit, e.g. the span of
    its bounds). `objective` maps (N, d) to (N,) costs and is charged to `budget.evaluations`.
    Candidates are clipped to [lower, upper]. With `local`, a poll's one-block moves are scored by
    it instead (the same costs, cheaper). Returns the best point and its cost (never worse than x).
    """
    x = np.asarray(x, dtype=float).copy()
    d = x.size
    n = d // block
    unit = np.broadcast_to(np.asarray(scale, dtype=float), (d,)).reshape(n, block)
    moves = block_moves(block)
    m = len(moves)
    moved = np.repeat(np.arange(n), m)  # the block each candidate of a poll moves
    while step >= min_step and not budget.spent(n * m + 1):
        cand = np.broadcast_to(x, (n, m, d)).copy()
        view = cand.reshape(n, m, n, block)
        for i in range(n):
            view[i, :, i, :] += step * moves * unit[i]
        cand = np.clip(cand.reshape(n * m, d), lower, upper)
        began = time.perf_counter()
        fc = (objective(cand) if local is None else local(x, moved, cand)).reshape(n, m)
        budget.charge(n * m, time.perf_counter() - began)
        j = fc.argmin(axis=1)
        fb = fc[np.arange(n), j]
        improved = fb < fx
        if not improved.any():
            step *= 0.5
            continue
        single = int(fb.argmin())
        best_x, best_f = cand.reshape(n, m, d)[single, j[single]], float(fb[single])
        if improved.sum() > 1:
            combined = x.reshape(n, block).copy()
            combined[improved] += step * moves[j[improved]] * unit[improved]
            combined = np.clip(combined.reshape(1, d), lower, upper)
            fcomb = float(objective(combined)[0])
            budget.evaluations -= 1
            if fcomb < best_f:
                best_x, best_f = combined[0], fcomb
        x, fx = best_x.copy(), best_f
    return x, fx
