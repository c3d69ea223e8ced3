"""What the CLI reads from the environment, once, at the edge: core code takes it as a parameter."""

from __future__ import annotations

import os

from ..errors import InputError

KERNEL_ENV = "GCS_PLANNER_KERNEL"  # numpy | numba | auto: read once here and passed down as `kernel`


def kernel_from_environment() -> str:
    """The cost kernel GCS_PLANNER_KERNEL asks for ("auto" when unset); InputError names the variable."""
    from ..cost.kernels import CHOICES

    choice = os.environ.get(KERNEL_ENV, "").strip().lower() or "auto"
    if choice not in CHOICES:
        raise InputError(None, KERNEL_ENV, f"unknown value {choice!r}; expected one of {', '.join(CHOICES)}")
    return choice
