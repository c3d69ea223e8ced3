"""Checks and conversions of plain numbers shared by every layer that reads or writes them.

One definition each, so a scenario field, a path file and a report agree on what a usable
number is: TOML and JSON both allow booleans where numbers go, and JSON has no infinity.
"""

from __future__ import annotations

import math
from typing import Any

from .errors import InputError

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


HOME_ALT_RANGE_M = (-12_000.0, 12_000.0)  # a vehicle's home is on the ground: the DEM's height range


def wgs84_position(text: str, field: str) -> tuple[float, float, float]:
    """"LAT,LON,ALT" (degrees, degrees, metres AMSL) as three checked numbers.

    Each must be finite and in range: latitude [-90, 90], longitude [-180, 180], altitude
    within HOME_ALT_RANGE_M. `mock-vehicle --sim --home nan,nan,nan` used to print a traceback
    (and exit 0), `--home 91,200,0` to be accepted.
    """
    parts = text.split(",")
    try:
        lat, lon, alt = (float(p) for p in parts)
    except ValueError:
        raise InputError(None, field, f"expected LAT,LON,ALT (three numbers), got {text!r}") from None
    low, high = HOME_ALT_RANGE_M
    for name, value, lo, hi in (("latitude", lat, -90.0, 90.0), ("longitude", lon, -180.0, 180.0),
                                ("altitude", alt, low, high)):
        if not (math.isfinite(value) and lo <= value <= hi):
            raise InputError(None, field, f"{name} must be a finite number in [{lo:g}, {hi:g}], got {value!r} in {text!r}")
    return lat, lon, alt
