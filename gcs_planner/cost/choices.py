"""The cost layer's choices as enums: which kernel evaluates, how terrain is sampled, which
smoothness term (issue 19 item 4).

They are `StrEnum`s, so every string the scenario files, the CLI and callers already pass still
works and compares equal (``Smoothness.SPSO == "spso"``), and JSON writes them as those strings;
each is parsed once where it enters the cost layer (`CostModel`, `kernels.resolve`), with the
values it accepts in the error. The scenario types (`world.scenario`) keep plain strings, since
the world layer sits below this one.
"""

from __future__ import annotations

from enum import StrEnum

from ..world.choices import Smoothness, TerrainSampling  # the scenario's own choices, one home

__all__ = ["Kernel", "TerrainSampling", "Smoothness", "parse"]


class Kernel(StrEnum):
    """Which implementation evaluates the cost model (`kernels`)."""

    AUTO = "auto"  # numba when importable, else numpy
    NUMPY = "numpy"  # the reference
    NUMBA = "numba"  # the compiled kernel


def parse(kind: type[StrEnum], value: object, what: str) -> StrEnum:
    """`kind(value)`, or ValueError naming `what`, the value and every accepted one."""
    try:
        return kind(value)
    except ValueError:
        raise ValueError(f"unknown {what} {value!r}; expected one of {', '.join(kind)}") from None
