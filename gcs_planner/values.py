"""Checks and conversions of plain numbers shared by every layer that reads or writes them.

One definition each, so a scenario field, a path file and a report agree on what a usable
number is: TOML and JSON both allow booleans where numbers go, and JSON has no infinity.
"""

from __future__ import annotations

import math
from typing import Any

MAX_COORDINATE_M = 1e7  # |x|, |y|, |h| of any planning-frame point (10,000 km): 1e308 would overflow the cost model


def is_finite_number(value: Any) -> bool:
    """An int or float (not a bool, which Python counts as an int) that is neither inf nor NaN.

    TOML and JSON integers have no size limit: one too large for a float (10**400) is not a
    usable number either (math.isfinite would raise OverflowError on it).
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def finite_or_none(value: float) -> float | None:
    """JSON has no infinity: an infinite cost (infeasible path) is written as null."""
    return float(value) if math.isfinite(value) else None
