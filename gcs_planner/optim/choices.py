"""The optimisers' choices as enums: which algorithm, which kind of first population, which
inertia weight (issue 19 item 4).

`StrEnum`s, so the names scenario files, the CLI and callers pass ("rwoa", "hybrid", "rrt",
"rising") still work and compare equal, and settings written as JSON read as before. Each is
parsed once where it enters: the scenario loader and `make_algorithm` for the algorithm (whose
home is the foundation's `gcs_planner.choices`, since a scenario names one), the optimiser's own
``__post_init__`` for its parameters.
"""

from __future__ import annotations

from enum import StrEnum

from ..choices import Algorithm  # the scenario names one too: its home is the foundation

__all__ = ["Algorithm", "Init", "Inertia"]


class Init(StrEnum):
    """The kind of first population an algorithm asks its `Seeding` for."""

    UNIFORM = "uniform"
    RRT = "rrt"


class Inertia(StrEnum):
    """R*WOA's inertia weight (eq. 30): as written, mirrored, or none (w = 1)."""

    RISING = "rising"
    FALLING = "falling"
    NONE = "none"
