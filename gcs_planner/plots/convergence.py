"""Convergence curves (paper Fig. 9 and Fig. 12): best cost against iteration, one line per algorithm."""

from __future__ import annotations

import io
import os
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from ..fsutil import atomic_write_bytes  # noqa: E402


def wants_log_scale(curves: Mapping[str, np.ndarray]) -> bool:
    """Log-y when every plotted value is positive and they span more than two decades."""
    values = np.concatenate([np.asarray(c, dtype=float).ravel() for c in curves.values()])
    values = values[np.isfinite(values)]
    positive = values[values > 0]
    return positive.size > 0 and np.log10(positive.max()) - np.log10(positive.min()) > 2.0


def plot_convergence(
    curves: Mapping[str, np.ndarray],
    path: str | os.PathLike,
    title: str = "",
    log_y: bool | None = None,
    xlabel: str = "iteration",
    ylabel: str = "best cost",
) -> None:
    """Write a PNG of `curves` (label -> values per iteration, index 0 = initial population).

    ``log_y=None`` decides by `wants_log_scale`. On a log axis, values ≤ 0 (an exact optimum
    of 0) cannot be drawn: the curve ends where it reaches 0.
    """
    log = wants_log_scale(curves) if log_y is None else log_y
    fig, ax = plt.subplots(figsize=(6.0, 4.0), dpi=120)
    try:
        for label, values in curves.items():
            y = np.asarray(values, dtype=float)
            if log:
                y = np.where(y > 0, y, np.nan)
            ax.plot(np.arange(y.size), y, label=label, linewidth=1.4)
        if log:
            ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
    finally:
        plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
