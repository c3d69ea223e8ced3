"""Typed command-line values with their documented ranges, and argparse's errors as one line.

Every numeric option of every verb goes through one of these types, so `--timeout nan`,
`--loss 2` or `--items -5` is refused while parsing (exit 2, one line naming the flag), before
a socket is opened or a byte allocated. The ranges are documented in README.md and
docs/mavlink.md; the scenario's own ranges live in `world.loader`, and the ranges the Python API
checks too (the seed, the RTL altitude) live below it and are imported here.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, Callable, NoReturn

from ..world.loader import MAX_HEIGHT_M, MAX_WIND_M_S

if TYPE_CHECKING:
    from ..world.scenario import Weather

from ..mission.route import MAX_RTL_ALT_M
from ..world.loader import MAX_SEED

# Upper bounds: far beyond any real use, low enough that deadlines, counts and allocations
# derived from them stay finite and small.
MAX_TIMEOUT_S = 86_400.0  # a day: an operation deadline or the time to wait for a HEARTBEAT
MAX_ITEM_TIMEOUT_S = 60.0  # one retransmission interval
MAX_RETRIES = 100
MAX_DELAY_S = 60.0
MAX_DURATION_S = 1e7


class OneLineParser(argparse.ArgumentParser):
    """argparse with the project's error format: `gcs-planner: error: ...` on one line, exit 2.

    argparse prints a usage line and the error on two; scripts and tests expect every error of
    every verb to be one line (`--help` still shows the usage).
    """

    def error(self, message: str) -> NoReturn:
        print(f"gcs-planner: error: {message.splitlines()[0] if message else 'bad arguments'}", file=sys.stderr)
        sys.exit(2)


def _number(text: str, kind: type) -> float:
    try:
        value = kind(text)
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"expected {'an integer' if kind is int else 'a number'}, got {text!r}") from None
    return value


def bounded_float(low: float, high: float, *, low_open: bool = False) -> Callable[[str], float]:
    """A finite float in [low, high] (or (low, high] with `low_open`)."""
    shown = f"{'(' if low_open else '['}{low:g}, {high:g}]"

    def parse(text: str) -> float:
        value = _number(text, float)
        if not math.isfinite(value) or value > high or value < low or (low_open and value == low):
            raise argparse.ArgumentTypeError(f"must be a finite number in {shown}, got {text}")
        return value

    parse.__name__ = "number"  # argparse names the type in its messages
    return parse


def bounded_int(low: int, high: int) -> Callable[[str], int]:
    """An integer in [low, high]."""

    def parse(text: str) -> int:
        value = _number(text, int)
        if not low <= value <= high:
            shown = text if len(text) <= 20 else f"an integer of {len(text)} digits"
            raise argparse.ArgumentTypeError(f"must be an integer in [{low}, {high}], got {shown}")
        return value

    parse.__name__ = "integer"
    return parse


timeout_s = bounded_float(0.0, MAX_TIMEOUT_S, low_open=True)
item_timeout_s = bounded_float(0.0, MAX_ITEM_TIMEOUT_S, low_open=True)
retries = bounded_int(0, MAX_RETRIES)
rate = bounded_float(0.0, 1.0)  # a packet loss or duplication probability
delay_s = bounded_float(0.0, MAX_DELAY_S)
duration_s = bounded_float(0.0, MAX_DURATION_S, low_open=True)
seed = bounded_int(0, MAX_SEED)
rtl_alt_m = bounded_float(0.0, MAX_RTL_ALT_M)
wind_speed_m_s = bounded_float(0.0, MAX_WIND_M_S)
wind_from_deg = bounded_float(0.0, 360.0)
dem_accuracy_m = bounded_float(0.0, MAX_HEIGHT_M)  # --dem-accuracy, as [terrain] vertical_accuracy_m


def wind(text: str) -> "Weather":
    """--wind SPEED@FROM_DEG: m/s, and where the wind blows from, degrees clockwise from north."""
    from ..world.scenario import Weather

    speed, at, frm = text.partition("@")
    if not at:
        raise argparse.ArgumentTypeError(f"expected SPEED@FROM_DEG (m/s, and the direction it blows from), got {text!r}")
    return Weather(wind_speed_m_s(speed), wind_from_deg(frm))
