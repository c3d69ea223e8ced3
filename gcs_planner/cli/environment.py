"""What the CLI reads from the environment, once, at the edge: core code takes it as a parameter."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:
    from ..cost.choices import Kernel

KERNEL_ENV = "GCS_PLANNER_KERNEL"  # numpy | numba | auto: read once here and passed down as `kernel`


def kernel_from_environment() -> "Kernel":
    """The cost kernel GCS_PLANNER_KERNEL asks for (auto when unset); InputError names the variable."""
    from ..cost.choices import Kernel

    choice = os.environ.get(KERNEL_ENV, "").strip().lower() or Kernel.AUTO.value
    try:
        return Kernel(choice)
    except ValueError:
        raise InputError(None, KERNEL_ENV, f"unknown value {choice!r}; expected one of {', '.join(Kernel)}") from None
