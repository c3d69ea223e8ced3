"""Progress bars for long loops: shown on a terminal, silent when piped or when the caller says quiet."""

from __future__ import annotations

import sys
from typing import Iterable, TypeVar

from tqdm import tqdm

T = TypeVar("T")


def progress(iterable: Iterable[T] | None = None, *, total: int | None = None, desc: str = "",
             quiet: bool = False) -> tqdm:
    """A tqdm bar on stderr that disables itself when `quiet` or when stderr is not a terminal."""
    return tqdm(
        iterable,
        total=total,
        desc=desc,
        file=sys.stderr,
        disable=quiet or not sys.stderr.isatty(),
        leave=False,
        dynamic_ncols=True,
    )
