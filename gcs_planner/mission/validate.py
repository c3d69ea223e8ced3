"""Mission-file fields checked against the MAVLink types that will carry them.

`MISSION_ITEM_INT` carries seq and command as uint16, frame, current and autocontinue as
uint8, lat/lon as int32 (degrees x 1e7), param1-4 and the altitude as float32. A value the
wire cannot hold would otherwise surface as a `struct.error` or `OverflowError` traceback when
the item is built or sent; here it is one line naming the file, the line or item and the field.
Global-frame latitudes and longitudes must also be places on Earth ([-90, 90], [-180, 180]).

This is the *type* check every reader runs on every item. Whether a well-typed mission is
safe to fly (finite params, climb and turn angles, clearance) is the mission gate's job
(`checks.mission`).
"""

from __future__ import annotations

import math
import os
from typing import Sequence

from ..errors import InputError
from .items import GLOBAL_FRAMES, coordinate_scale

FLOAT32_MAX = 3.4028234663852886e38
INT32 = (-(2**31), 2**31 - 1)
_UINT = {8: 2**8 - 1, 16: 2**16 - 1}


def check_item_fields(source: str | os.PathLike, where: str, *, frame: float, command: float,
                      params: Sequence[float], x: float, y: float, z: float, seq: float = 0,
                      current: float = 0, autocontinue: float = 1) -> None:
    """InputError naming `source`, `where` (`line 4`, `mission.items[2]`) and the field, unless
    every value fits its MAVLink type. `x`/`y` are the file's floats (degrees in global frames)."""

    def bad(field: str, reason: str) -> InputError:
        return InputError(source, f"{where}: {field}", reason)

    for field, value, bits in (("seq", seq, 16), ("command", command, 16), ("frame", frame, 8),
                               ("current", current, 8), ("autocontinue", autocontinue, 8)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value == int(value)
                and 0 <= value <= _UINT[bits]):
            raise bad(field, f"{_shown(value)} is not a uint{bits} (0-{_UINT[bits]})")
    for k, value in enumerate(params, start=1):
        if not math.isnan(value) and not abs(value) <= FLOAT32_MAX:
            raise bad(f"param{k}", f"{_shown(value)} is outside float32 range (|v| <= {FLOAT32_MAX:.4g})")
    if not math.isnan(z) and not abs(z) <= FLOAT32_MAX:
        raise bad("altitude", f"{_shown(z)} is outside float32 range")
    scale = coordinate_scale(int(frame))
    for field, value, limit in (("latitude", x, 90.0), ("longitude", y, 180.0)):
        if not math.isfinite(value):
            raise bad(field, f"{value} is not a finite number")
        if int(frame) in GLOBAL_FRAMES and abs(value) > limit:
            raise bad(field, f"{_shown(value)} is outside [-{limit:g}, {limit:g}] degrees")
        if not INT32[0] <= round(value * scale) <= INT32[1]:
            raise bad(field, f"{_shown(value)} x {scale:g} does not fit MAVLink's int32")


def _shown(value: float) -> str:
    """A value as the user wrote it, or its size if it is an absurdly long integer."""
    text = repr(value)
    return text if len(text) <= 24 else f"a number of {len(text)} digits"
