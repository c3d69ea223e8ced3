"""Progress bars for long loops: shown on a terminal, silent when piped or with --quiet."""

from __future__ import annotations

import sys
from typing import Iterable, TypeVar

from tqdm import tqdm

T = TypeVar("T")

QUIET = False  # set by the CLI's --quiet


def progress(iterable: Iterable[T] | None = None, *, total: int | None = None, desc: str = "") -> tqdm:
    """A tqdm bar on stderr that disables itself unless stderr is a terminal."""
    return tqdm(
        iterable,
        total=total,
        desc=desc,
        file=sys.stderr,
        disable=QUIET or not sys.stderr.isatty(),
        leave=False,
        dynamic_ncols=True,
    )
