"""How an optimiser's first population is drawn: strategy objects handed to the optimiser.

An algorithm names the *kind* of start it wants (`Optimizer.init`: "uniform" or "rrt", part of
its published definition: R*WOA starts from RRT*); a `Seeding` says how each kind is drawn for
the problem at hand. The defaults know only the box (uniform points, or an OMPL RRT* tree in the
box, `rrt_init.box_rrt_population`); a path problem hands in its own RRT* workspace sampler
(`planning.problem.WorkspaceRRTSampling`), and tests hand in a fixed population. Modelled on
pymoo's `Sampling` (`do(problem, n)`), with each run's generator passed in for reproducibility.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .rrt_init import box_rrt_population


class Sampling(Protocol):
    """Draws `size` decision vectors (size, d) inside the problem's bounds from `rng`."""

    def sample(self, problem: Any, size: int, rng: np.random.Generator) -> np.ndarray: ...


@dataclass(frozen=True)
class UniformSampling:
    """Uniform random points in the box [lower, upper]."""

    def sample(self, problem: Any, size: int, rng: np.random.Generator) -> np.ndarray:
        lower = np.asarray(problem.lower, dtype=float)
        upper = np.asarray(problem.upper, dtype=float)
        return lower + rng.random((size, lower.size)) * (upper - lower)


@dataclass(frozen=True)
class BoxRRTSampling:
    """The vertices of an OMPL RRT* tree grown in the box (paper §3.2.1, for benchmark functions)."""

    step_fraction: float = 0.1

    def sample(self, problem: Any, size: int, rng: np.random.Generator) -> np.ndarray:
        return box_rrt_population(np.asarray(problem.lower, dtype=float), np.asarray(problem.upper, dtype=float),
                                  size, rng, self.step_fraction)


@dataclass(frozen=True)
class GivenSampling:
    """A fixed population (size, d): a warm start, or a test's known points. Draws nothing."""

    population: np.ndarray

    def sample(self, problem: Any, size: int, rng: np.random.Generator) -> np.ndarray:
        X = np.asarray(self.population, dtype=float)
        if X.shape[0] != size:
            raise ValueError(f"the given population has {X.shape[0]} members, the run asks for {size}")
        return X.copy()


@dataclass(frozen=True)
class Seeding:
    """The sampler for each kind of start an algorithm may ask for."""

    uniform: Sampling = field(default_factory=UniformSampling)
    rrt: Sampling = field(default_factory=BoxRRTSampling)

    def for_init(self, init: str) -> Sampling:
        return {"uniform": self.uniform, "rrt": self.rrt}[init]
