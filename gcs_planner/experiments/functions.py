"""The paper's Table 1 benchmark functions F1-F10, vectorised over (..., d), and shifted twins.

Each function is written exactly as Table 1 prints it, on the listed range (including F8's
±32.678, which is how the paper prints Ackley's usual ±32.768). Two of them do not have
their optimum at the origin, as printed:

* F2 (Rosenbrock) is minimal (0) at x = (1, …, 1);
* F5, Σ(x_i + 0.5)², is minimal (0) at x = (−0.5, …, −0.5). (Yao's original is the step
  function Σ⌊x_i + 0.5⌋², whose minimum 0 is flat over [−0.5, 0.5)^d; the paper's exact
  0.00E+00 entries for F5 look like that function, but the table prints this one.)
* F10 (Schwefel, 418.9829·n − Σ x_i sin√|x_i|) is minimal at x_i = 420.9687, where its value
  is n·1.27e-5 ≈ 3.8e-4 for n = 30, not 0 (the paper's best F10 entries are that value).
* F4 adds one U[0, 1) draw per evaluated point ("rand"), so its minimum value at x = 0 is
  the noise itself; its *noiseless* minimum is 0. The noise comes from a numpy Generator per
  run (see `BenchmarkProblem.noise_rngs`) so runs are reproducible and stacking-invariant.

*Shifted variants* (``shifted=True``) evaluate f(x − s) on the same box, moving the optimum
from x* to x* + s. The shift is 15 % of the range per coordinate, s_i = ±0.15·(ub − lb),
with signs alternating (+, −, +, …) and a sign flipped where x*_i + s_i would leave the box
(this happens only for F10, whose shifted optimum is 420.97 − 150 = 270.97 in every
coordinate). "Optimum" below always means the pair (point, value) of the function as
evaluated, so `optimum(name, d, shifted)` returns x* + s and the same value as unshifted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

SHIFT_FRACTION = 0.15
SCHWEFEL_ARGMIN = 420.968746
NOISE_STREAM = 0xF4  # second SeedSequence word: F4's noise never shares the optimiser's stream


def _index(x: np.ndarray) -> np.ndarray:
    return np.arange(1, x.shape[-1] + 1)


def sphere(x: np.ndarray) -> np.ndarray:
    return np.sum(x**2, axis=-1)


def rosenbrock(x: np.ndarray) -> np.ndarray:
    return np.sum(100.0 * (x[..., 1:] - x[..., :-1] ** 2) ** 2 + (x[..., :-1] - 1.0) ** 2, axis=-1)


def weighted_sphere(x: np.ndarray) -> np.ndarray:
    return np.sum(_index(x) * x**2, axis=-1)


def quartic(x: np.ndarray) -> np.ndarray:
    """F4 without its noise term."""
    return np.sum(_index(x) * x**4, axis=-1)


def shifted_half_sphere(x: np.ndarray) -> np.ndarray:
    return np.sum((x + 0.5) ** 2, axis=-1)


def zakharov(x: np.ndarray) -> np.ndarray:
    s = np.sum(0.5 * _index(x) * x, axis=-1)
    return np.sum(x**2, axis=-1) + s**2 + s**4


def rastrigin(x: np.ndarray) -> np.ndarray:
    return 10.0 * x.shape[-1] + np.sum(x**2 - 10.0 * np.cos(2.0 * np.pi * x), axis=-1)


def ackley(x: np.ndarray) -> np.ndarray:
    n = x.shape[-1]
    return (
        -20.0 * np.exp(-0.2 * np.sqrt(np.sum(x**2, axis=-1) / n))
        - np.exp(np.sum(np.cos(2.0 * np.pi * x), axis=-1) / n)
        + 20.0
        + np.e
    )


def griewank(x: np.ndarray) -> np.ndarray:
    return np.sum(x**2, axis=-1) / 4000.0 - np.prod(np.cos(x / np.sqrt(_index(x))), axis=-1) + 1.0


def schwefel(x: np.ndarray) -> np.ndarray:
    return 418.9829 * x.shape[-1] - np.sum(x * np.sin(np.sqrt(np.abs(x))), axis=-1)


@dataclass(frozen=True)
class FunctionSpec:
    """One Table 1 row: the function, its range (same for every coordinate), its minimiser."""

    fn: Callable[[np.ndarray], np.ndarray]
    low: float
    high: float
    argmin: float = 0.0  # every coordinate of the minimiser
    noisy: bool = False


FUNCTIONS: dict[str, FunctionSpec] = {
    "F1": FunctionSpec(sphere, -100.0, 100.0),
    "F2": FunctionSpec(rosenbrock, -30.0, 30.0, argmin=1.0),
    "F3": FunctionSpec(weighted_sphere, -10.0, 10.0),
    "F4": FunctionSpec(quartic, -1.28, 1.28, noisy=True),
    "F5": FunctionSpec(shifted_half_sphere, -100.0, 100.0, argmin=-0.5),
    "F6": FunctionSpec(zakharov, -5.0, 10.0),
    "F7": FunctionSpec(rastrigin, -5.12, 5.12),
    "F8": FunctionSpec(ackley, -32.678, 32.678),
    "F9": FunctionSpec(griewank, -600.0, 600.0),
    "F10": FunctionSpec(schwefel, -500.0, 500.0, argmin=SCHWEFEL_ARGMIN),
}


def shift_vector(name: str, dim: int) -> np.ndarray:
    """The shift s of the shifted variant (see the module docstring for the rule)."""
    spec = FUNCTIONS[name]
    step = SHIFT_FRACTION * (spec.high - spec.low)
    signs = np.where(np.arange(dim) % 2 == 0, 1.0, -1.0)
    moved = spec.argmin + signs * step
    signs = np.where((moved < spec.low) | (moved > spec.high), -signs, signs)
    return signs * step


@dataclass
class BenchmarkProblem:
    """A Table 1 function as an optimiser problem (see `gcs_planner.optim.base`).

    ``noise_rngs``: for F4, one Generator per run. ``evaluate`` on X of shape (R, P, d) draws
    row r's noise from ``noise_rngs[r]``; on (P, d) or (d,) it needs exactly one Generator.
    """

    name: str
    dim: int
    shifted: bool = False
    noise_rngs: Sequence[np.random.Generator] | None = None
    lower: np.ndarray = field(init=False)
    upper: np.ndarray = field(init=False)
    shift: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        spec = FUNCTIONS[self.name]
        self.lower = np.full(self.dim, spec.low)
        self.upper = np.full(self.dim, spec.high)
        self.shift = shift_vector(self.name, self.dim) if self.shifted else np.zeros(self.dim)
        if spec.noisy and not self.noise_rngs:
            raise ValueError(f"{self.name} is noisy: pass noise_rngs (one Generator per run)")

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        value = FUNCTIONS[self.name].fn(X - self.shift)
        if not FUNCTIONS[self.name].noisy:
            return value
        rngs = self.noise_rngs
        if X.ndim == 3 and len(rngs) == X.shape[0]:
            return value + np.stack([g.random(X.shape[1]) for g in rngs])
        if len(rngs) != 1 or X.ndim > 2:
            raise ValueError(f"{len(rngs)} noise generators for points of shape {X.shape}")
        return value + rngs[0].random(value.shape)


def benchmark(name: str, dim: int = 30, shifted: bool = False, seeds: Sequence[int] = (0,)) -> BenchmarkProblem:
    """The problem for runs with these seeds (F4's noise streams derive from them)."""
    if name not in FUNCTIONS:
        raise ValueError(f"unknown function {name!r}; known: {', '.join(FUNCTIONS)}")
    rngs = [np.random.default_rng([int(s), NOISE_STREAM]) for s in seeds] if FUNCTIONS[name].noisy else None
    return BenchmarkProblem(name, dim, shifted, rngs)


def optimum(name: str, dim: int = 30, shifted: bool = False) -> tuple[np.ndarray, float]:
    """(minimiser, noiseless minimum value) of the function as evaluated."""
    spec = FUNCTIONS[name]
    x = np.full(dim, spec.argmin) + (shift_vector(name, dim) if shifted else 0.0)
    return x, float(spec.fn(np.full(dim, spec.argmin)))
