"""Checks and conversions of plain numbers shared by every layer that reads or writes them.

One definition each, so a scenario field, a path file and a report agree on what a usable
number is: TOML and JSON both allow booleans where numbers go, and JSON has no infinity.
"""

from __future__ import annotations

import math
import numbers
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


def checked_number(value: Any, field: str, low: float, high: float, *, integer: bool = False,
                   low_open: bool = False) -> Any:
    """`value` when it is a finite number (an int when `integer`) in [low, high] (or (low, high]
    with `low_open`); otherwise InputError naming `field`, in the words the CLI's typed options
    use for the same range (`cli.options`). A bool is not a number here, as in the files.
    """
    if integer:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not low <= value <= high:
            raise InputError(None, field, f"must be an integer in [{low}, {high}], got {value!r}")
        return int(value)
    if not is_finite_number(value) or value > high or value < low or (low_open and value == low):
        shown = f"{'(' if low_open else '['}{low:g}, {high:g}]"
        raise InputError(None, field, f"must be a finite number in {shown}, got {value!r}")
    return value


def waypoint_rows(points: Any, file: object, field: str) -> list:
    """`points` when it is a list (or tuple) of at least 2 [x, y, h] rows of finite numbers within
    ±MAX_COORDINATE_M; otherwise InputError naming `file` and `field` (`field[i]` for a bad row).

    The path file's rows (JSON lists) and a caller's array (`ndarray.tolist()`) are checked by
    the same rule: a bool, a string, a NaN, a row of two or a single waypoint is refused.
    """
    if not isinstance(points, (list, tuple)) or len(points) < 2:
        raise InputError(file, field, "must be a list of at least 2 [x, y, h] points (start and goal)")
    for i, p in enumerate(points):
        if (
            not isinstance(p, (list, tuple))
            or len(p) != 3
            or not all(is_finite_number(v) and abs(v) <= MAX_COORDINATE_M for v in p)
        ):
            raise InputError(file, f"{field}[{i}]",
                             f"must be [x, y, h] with three finite numbers within ±{MAX_COORDINATE_M:g}, got {p!r}")
    return list(points)
