"""Choices more than one layer names, as enums, in the foundation every layer may import.

`Algorithm` is the optimisers' registry key (`optim.ALGORITHMS`), but a scenario names one in
``[optimizer] algorithm``: the loader (`world`) must refuse ``algorithm = "nope"`` when the file
is read, not at plan time, and the optimisers may not import the world layer nor the world the
optimisers (import-linter, pyproject.toml). So the enum lives here; `optim.choices` re-exports it.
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
