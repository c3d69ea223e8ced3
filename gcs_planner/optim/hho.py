"""Harris Hawks Optimisation (Heidari et al. 2019), batched over runs and hawks.

Per hawk and iteration: E = 2E0(1 − τ) with E0 ∈ U(−1, 1); J = 2(1 − r5).

* |E| ≥ 1, exploration (eq. 1): q ≥ 0.5 → X_rand − r1|X_rand − 2r2 X|, else
  (X_rabbit − X_m) − r3(lb + r4(ub − lb)), X_m the mean position of the hawks.
* |E| < 1 and r ≥ 0.5: soft besiege (|E| ≥ 0.5, eq. 4) ΔX − E|J X_rabbit − X| with
  ΔX = X_rabbit − X, or hard besiege (eq. 6) X_rabbit − E|ΔX|.
* |E| < 1 and r < 0.5: progressive rapid dives (eq. 7-11): Y = X_rabbit − E|J X_rabbit − B|
  with B = X (soft) or X_m (hard); Z = Y + S × LF(d), S ∈ U(0, 1)^d, Lévy flight
  LF = 0.01 u σ / |v|^{1/β}, β = 1.5. The hawk moves to Y if Y beats X, else to Z if Z beats
  X, else stays.

Batched differences from the sequential reference code, all deliberate: X_m is the mean at
the start of the iteration (the reference code updates hawks in place, so later hawks see a
partially updated mean); Y and Z are clipped to the bounds before evaluation like every
candidate; a hawk whose position did not change is not re-evaluated.

Evaluations, made fair (see `base`): each hawk costs one evaluation per iteration, a diving
hawk a second one for Z when Y did not improve. In vectorised form Y (and the non-diving
moves) are evaluated in one call and Z in a second; only the evaluations the sequential
algorithm would make are counted. τ, the reference's t/T, is the fraction of the common
evaluation budget spent, and a run stops before an iteration that could exceed the budget.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gamma, pi, sin
from typing import ClassVar

import numpy as np

from .base import Optimizer, Stack


def levy_sigma(beta: float) -> float:
    """Mantegna's σ_u for Lévy-stable steps of index β."""
    return (gamma(1 + beta) * sin(pi * beta / 2) / (gamma((1 + beta) / 2) * beta * 2 ** ((beta - 1) / 2))) ** (
        1 / beta
    )


@dataclass(frozen=True)
class HHO(Optimizer):
    """``beta``: Lévy index (Heidari: 1.5); ``levy_scale``: LF's factor (Heidari's eq. 9: 0.01)."""

    beta: float = 1.5
    levy_scale: float = 0.01
    name: ClassVar[str] = "hho"

    def _levy_steps(self, stack: Stack, counts: np.ndarray, dim: int, sigma: float) -> np.ndarray:
        """S × LF(d) for each diving hawk, run by run (rows in `Z[dive]` order).

        Drawn only for the hawks that dive, from their own run's generator, so a run's
        random stream still depends on that run alone.
        """
        rows = []
        for g, k in zip(stack.rngs, counts):
            s = g.random((k, dim))
            n = g.standard_normal((2, k, dim))
            rows.append(s * self.levy_scale * n[0] * sigma / np.abs(n[1]) ** (1.0 / self.beta))
        return np.concatenate(rows)

    def _search(self, stack: Stack, X: np.ndarray, f: np.ndarray) -> None:
        tracker = stack.tracker
        pop, dim = X.shape[1], X.shape[2]
        lower, upper = stack.lower, stack.upper
        sigma = levy_sigma(self.beta)
        iteration = 0
        while True:
            active = tracker.evals + 2 * pop <= stack.budget
            if not active.any():
                break
            iteration += 1
            tau = (tracker.evals / stack.budget)[:, None, None]
            u = stack.uniform(pop, 9)
            E = 2.0 * (2.0 * u[..., 0:1] - 1.0) * (1.0 - tau)
            member = np.minimum((u[..., 2] * pop).astype(np.intp), pop - 1)
            X_rand = np.take_along_axis(X, member[..., None], axis=1)
            rabbit = tracker.best_x[:, None, :]
            mean = X.mean(axis=1, keepdims=True)
            J = 2.0 * (1.0 - u[..., 8:9])

            explore = np.abs(E) >= 1.0
            soft = np.abs(E) >= 0.5
            dive = ~explore & (u[..., 7:8] < 0.5)
            perch = np.where(
                u[..., 1:2] >= 0.5,
                X_rand - u[..., 3:4] * np.abs(X_rand - 2.0 * u[..., 4:5] * X),
                (rabbit - mean) - u[..., 5:6] * (lower + u[..., 6:7] * (upper - lower)),
            )
            besiege = np.where(soft, (rabbit - X) - E * np.abs(J * rabbit - X), rabbit - E * np.abs(rabbit - X))
            Y = rabbit - E * np.abs(J * rabbit - np.where(soft, X, mean))
            dive = dive[..., 0]
            Z = Y.copy()
            Z[dive] += self._levy_steps(stack, dive.sum(axis=1), dim, sigma)
            Z = stack.clip(Z)

            first = stack.clip(np.where(dive[..., None], Y, np.where(explore, perch, besiege)))
            first = np.where(active[:, None, None], first, X)
            moving = np.broadcast_to(active[:, None], f.shape)
            f_first = tracker.evaluate(first, moving)
            need_z = moving & dive & ~(f_first < f)
            f_z = tracker.evaluate(Z, need_z)

            take_first = moving & (~dive | (f_first < f))
            take_z = need_z & (f_z < f)
            X = np.where(take_first[..., None], first, np.where(take_z[..., None], Z, X))
            f = np.where(take_first, f_first, np.where(take_z, f_z, f))
            stack.end_iteration(iteration)
