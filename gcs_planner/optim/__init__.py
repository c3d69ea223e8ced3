"""Optimisers behind one batched interface (see `base` for the contract).

`ALGORITHMS` maps a name to an `Optimizer` with its default parameters; the comparison set
of the paper is "rwoa", "woa", "hho", "ga", and `ABLATION` lists the R*WOA ablation variants
(each is also in `ALGORITHMS`). `make_algorithm(name, **overrides)` changes parameters.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

from .base import Callback, Optimizer, Problem, Result, SeedLike, as_generator
from .choices import Algorithm, Inertia, Init
from .ga import GA
from .hho import HHO
from .hybrid import CandidateSampling, Hybrid
from .rrt_init import RRTStats, box_rrt_population, resample_by_arc_length, rrt_star_paths
from .rwoa import RWOA
from .seeding import BoxRRTSampling, GivenSampling, Sampling, Seeding, UniformSampling
from .woa import WOA

ABLATION: dict[Algorithm, Optimizer] = {
    Algorithm.WOA: WOA(),
    Algorithm.WOA_RRT: RWOA(init=Init.RRT, cosine=False, inertia=Inertia.NONE),
    Algorithm.WOA_COS: RWOA(init=Init.UNIFORM, cosine=True, inertia=Inertia.NONE),
    Algorithm.WOA_W_RISING: RWOA(init=Init.UNIFORM, cosine=False, inertia=Inertia.RISING),
    Algorithm.WOA_W_FALLING: RWOA(init=Init.UNIFORM, cosine=False, inertia=Inertia.FALLING),
    Algorithm.RWOA: RWOA(),
}

# The paper's comparison set (Tables 2 and 5), in the paper's column order.
PAPER_ALGORITHMS = (Algorithm.GA, Algorithm.WOA, Algorithm.HHO, Algorithm.RWOA)

# Keyed by `Algorithm`: a StrEnum, so ALGORITHMS["rwoa"] and "rwoa" in ALGORITHMS work as before.
ALGORITHMS: dict[Algorithm, Optimizer] = {
    Algorithm.RWOA: RWOA(),
    Algorithm.WOA: WOA(),
    Algorithm.HHO: HHO(),
    Algorithm.GA: GA(),
    **ABLATION,
    Algorithm.RWOA_FALLING: RWOA(inertia=Inertia.FALLING),
    Algorithm.HYBRID: Hybrid(),  # the product default (issue 14): RRT* seeds + batched pattern search
}


def make_algorithm(algorithm: Algorithm | str | Optimizer, **overrides: object) -> Optimizer:
    """The registered optimiser `algorithm` (an `Algorithm` or its name, or the given one) with
    parameters replaced."""
    if isinstance(algorithm, Optimizer):
        base = algorithm
    else:
        try:
            base = ALGORITHMS[Algorithm(algorithm)]
        except ValueError:
            raise ValueError(f"unknown algorithm {algorithm!r}; known: {', '.join(ALGORITHMS)}") from None
    return dataclasses.replace(base, **overrides) if overrides else base


def optimize_runs(
    algorithm: str | Optimizer,
    problem: Problem,
    pop_size: int,
    iters: int,
    seeds: Sequence[SeedLike],
    callback: Callback | None = None,
    seeding: Seeding | None = None,
    **params: object,
) -> list[Result]:
    """Independent runs, one per seed, advanced together; callback(t, best (R,)).

    `seeding` draws the first populations (default: uniform or RRT* in the box, per the
    algorithm's ``init``)."""
    rngs = [as_generator(s) for s in seeds]
    return make_algorithm(algorithm, **params).run(problem, pop_size, iters, rngs, callback, seeding)


def optimize(
    algorithm: str | Optimizer,
    problem: Problem,
    pop_size: int,
    iters: int,
    seed: SeedLike,
    callback: Callback | None = None,
    seeding: Seeding | None = None,
    **params: object,
) -> Result:
    """One run; callback(t, best_cost: float) after every iteration t = 0 … iters."""
    single = None if callback is None else (lambda t, best: callback(t, float(best[0])))
    return optimize_runs(algorithm, problem, pop_size, iters, [seed], single, seeding, **params)[0]


__all__ = [
    "ABLATION",
    "ALGORITHMS",
    "Algorithm",
    "Inertia",
    "Init",
    "CandidateSampling",
    "Hybrid",
    "PAPER_ALGORITHMS",
    "Optimizer",
    "Problem",
    "Result",
    "RRTStats",
    "Sampling",
    "Seeding",
    "UniformSampling",
    "BoxRRTSampling",
    "GivenSampling",
    "box_rrt_population",
    "make_algorithm",
    "optimize",
    "optimize_runs",
    "resample_by_arc_length",
    "rrt_star_paths",
]
