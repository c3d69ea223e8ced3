"""The optimisers' choices as enums: which algorithm, which kind of first population, which
inertia weight (issue 19 item 4).

`StrEnum`s, so the names scenario files, the CLI and callers pass ("rwoa", "hybrid", "rrt",
"rising") still work and compare equal, and settings written as JSON read as before. Each is
parsed once where it enters: `make_algorithm` for the algorithm, the optimiser's own
``__post_init__`` for its parameters.
"""

from __future__ import annotations

from enum import StrEnum


class Algorithm(StrEnum):
    """The registered optimisers (`optim.ALGORITHMS`), with the R*WOA ablation variants."""

    RWOA = "rwoa"  # the paper's R*WOA
    WOA = "woa"
    HHO = "hho"
    GA = "ga"
    WOA_RRT = "woa+rrt"
    WOA_COS = "woa+cos"
    WOA_W_RISING = "woa+w_rising"
    WOA_W_FALLING = "woa+w_falling"
    RWOA_FALLING = "rwoa_falling"
    HYBRID = "hybrid"  # the product default (issue 14)


class Init(StrEnum):
    """The kind of first population an algorithm asks its `Seeding` for."""

    UNIFORM = "uniform"
    RRT = "rrt"


class Inertia(StrEnum):
    """R*WOA's inertia weight (eq. 30): as written, mirrored, or none (w = 1)."""

    RISING = "rising"
    FALLING = "falling"
    NONE = "none"
