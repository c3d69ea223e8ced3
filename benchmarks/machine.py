"""What a benchmark figure was measured on, and the one timing rule every benchmark here uses."""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from typing import Callable

import numpy as np

from gcs_planner.cost import kernels

from .bench_optimizers import cpu_name


def describe() -> str:
    """numpy, CPU, cores, cost kernel and load: a figure means little without them (the machine
    is shared, so the 1-minute load average says whether other work competed for the cores)."""
    numba = "absent"
    if kernels.numba_available():
        import numba as nb

        numba = f"{nb.__version__}, {nb.get_num_threads()} threads"
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    return (f"numpy {np.__version__}, numba {numba}, cost kernel {kernels.resolve('auto')} for 'auto'; {cpu_name()}, "
            f"{os.cpu_count()} CPUs; Python {platform.python_version()}; load average {load}")


def median_seconds(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time of `repeats` calls after one untimed warm-up call (JIT, caches)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def repeats_and_seed_main(doc: str, report: Callable[[int, int], None], repeats: int, argv: list[str] | None) -> None:
    """Command line of a benchmark whose only knobs are the repetitions and the seed."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=repeats, help="repetitions behind each median")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    report(args.repeats, args.seed)
