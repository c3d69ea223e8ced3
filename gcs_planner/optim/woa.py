"""Whale Optimisation Algorithm (Mirjalili & Lewis 2016), batched over runs and whales.

Per whale and iteration four scalars are drawn: r1, r2 (A = 2a·r1 − a, C = 2·r2), p and
l ∈ [−1, 1], plus the index of a random population member. With p < 0.5 the whale encircles
a leader, x' = L − A·|C·L − x|, where L is the best-so-far x* when |A| < 1 and the random
member when |A| ≥ 1 (eq. 18 with eq. 19's typo fixed: D = |C·x_rand − x|). With p ≥ 0.5 it
spirals, x' = x* + |x* − x|·e^{bl}·cos(2πl), b = 1. The spiral's sign follows Mirjalili's
eq. 2.5 and reference code; the paper's eq. 15/32 write "x* − D·…", which we do not follow.

`WOA` exposes two hooks, the convergence factor a(t) and the inertia weight w(t) that
multiplies x* in the encircling and spiral moves; plain WOA uses eq. 14 (a = 2 − 2t/T) and
w = 1. `rwoa.RWOA` overrides them with eq. 28 and eq. 30.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import Optimizer, Stack


@dataclass(frozen=True)
class WOA(Optimizer):
    """Mirjalili's WOA. ``b``: logarithmic spiral shape constant (Mirjalili: 1)."""

    b: float = 1.0
    name: ClassVar[str] = "woa"

    def convergence_factor(self, t: int, iters: int) -> float:
        """Eq. 14: a = 2 − 2t/T for iterations t = 1 … T."""
        return 2.0 - 2.0 * t / iters

    def inertia_weight(self, t: int, iters: int) -> float:
        return 1.0

    def _search(self, stack: Stack, X: np.ndarray, f: np.ndarray) -> None:
        pop = stack.pop_size
        for t in range(1, stack.iters + 1):
            a = self.convergence_factor(t, stack.iters)
            w = self.inertia_weight(t, stack.iters)
            u = stack.uniform(pop, 5)
            A = 2.0 * a * u[..., 0:1] - a
            C = 2.0 * u[..., 1:2]
            spiral = u[..., 2:3] >= 0.5
            l = 2.0 * u[..., 3:4] - 1.0
            member = np.minimum((u[..., 4] * pop).astype(np.intp), pop - 1)
            best = stack.tracker.best_x[:, None, :]
            explore = np.abs(A) >= 1.0
            leader = np.where(explore, np.take_along_axis(X, member[..., None], axis=1), best)
            encircle = np.where(explore, leader, w * best) - A * np.abs(C * leader - X)
            bubble = w * best + np.abs(best - X) * np.exp(self.b * l) * np.cos(2.0 * np.pi * l)
            X = stack.clip(np.where(spiral, bubble, encircle))
            stack.tracker.evaluate(X)
            stack.end_iteration(t)
