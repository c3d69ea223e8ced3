"""A standard real-coded genetic algorithm, batched over runs.

One generation: binary tournament selection (``tournament`` contestants, lowest cost wins)
picks P parents; consecutive parents pair up and, with probability ``crossover_prob``, undergo
simulated binary crossover (Deb & Agrawal 1995; distribution index ``eta_c``, each variable
exchanged with probability 0.5, as in pymoo's SBX); every gene of every child then mutates
with probability ``mutation_prob`` (default 1/d) by polynomial mutation (Deb & Goyal 1996,
index ``eta_m``, step scaled by the range ub − lb). Children are clipped and evaluated (P
evaluations per generation, the same budget as WOA), and elitism copies the ``elites`` best
parents over the worst children. Defaults: tournament 2, p_c = 0.9, η_c = 15, p_m = 1/d,
η_m = 20, 2 elites — pymoo's GA defaults for SBX/PM with Deb's usual p_c.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import Optimizer, Stack


def sbx_beta(u: np.ndarray, eta: float) -> np.ndarray:
    """SBX spread factor β for uniforms u (Deb & Agrawal 1995, eq. 5)."""
    return np.where(u <= 0.5, 2.0 * u, 0.5 / (1.0 - u)) ** (1.0 / (eta + 1.0))


def polynomial_delta(u: np.ndarray, eta: float) -> np.ndarray:
    """Polynomial mutation's normalised step δ ∈ (−1, 1) for uniforms u (Deb & Goyal 1996)."""
    low = u < 0.5
    root = np.where(low, 2.0 * u, 2.0 * (1.0 - u)) ** (1.0 / (eta + 1.0))
    return np.where(low, root - 1.0, 1.0 - root)


@dataclass(frozen=True)
class GA(Optimizer):
    tournament: int = 2
    crossover_prob: float = 0.9
    eta_c: float = 15.0
    mutation_prob: float | None = None
    eta_m: float = 20.0
    elites: int = 2
    name: ClassVar[str] = "ga"

    def _search(self, stack: Stack, X: np.ndarray, f: np.ndarray) -> None:
        runs, pop, dim = X.shape
        pairs = (pop + 1) // 2
        p_m = self.mutation_prob if self.mutation_prob is not None else 1.0 / dim
        rows = np.arange(runs)[:, None]
        for t in range(1, stack.iters + 1):
            contestants = np.minimum((stack.uniform(2 * pairs, self.tournament) * pop).astype(np.intp), pop - 1)
            winners = np.take_along_axis(
                contestants, np.argmin(f[rows[..., None], contestants], axis=-1)[..., None], axis=-1
            )[..., 0]
            parents = X[rows, winners].reshape(runs, pairs, 2, dim)
            p1, p2 = parents[:, :, 0], parents[:, :, 1]
            u = stack.uniform(pairs, 2 * dim + 1)
            beta = sbx_beta(u[..., :dim], self.eta_c)
            crosses = (u[..., dim : 2 * dim] < 0.5) & (u[..., 2 * dim :] < self.crossover_prob)
            beta = np.where(crosses, beta, 1.0)
            c1 = 0.5 * ((1.0 + beta) * p1 + (1.0 - beta) * p2)
            c2 = 0.5 * ((1.0 - beta) * p1 + (1.0 + beta) * p2)
            children = np.stack([c1, c2], axis=2).reshape(runs, 2 * pairs, dim)[:, :pop]
            m = stack.uniform(pop, 2 * dim)
            mutate = m[..., :dim] < p_m  # ~1 gene per child: compute the step only there
            span = np.broadcast_to(stack.upper - stack.lower, children.shape)
            children[mutate] += polynomial_delta(m[..., dim:][mutate], self.eta_m) * span[mutate]
            children = stack.clip(children)
            f_children = stack.tracker.evaluate(children)
            if self.elites:
                best = np.argsort(f, axis=1)[:, : self.elites]
                worst = np.argsort(f_children, axis=1)[:, ::-1][:, : self.elites]
                children[rows, worst] = X[rows, best]
                f_children[rows, worst] = f[rows, best]
            X, f = children, f_children
            stack.end_iteration(t)
