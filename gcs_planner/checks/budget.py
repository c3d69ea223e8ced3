"""Memory the planner would need, estimated before anything is allocated, and refused with the figure.

A population of 10**9 (or a scenario asking for it) used to die in numpy with a 22 GiB
`_ArrayMemoryError` traceback after the scenario had loaded. The optimisers evaluate the whole
population at once, so the peak is proportional to the population: per individual, a few
copies of its decision vector and decoded path, the threat distances of every leg, and the
terrain samples along its legs (half a cell apart; a path is taken as twice the straight
start-goal distance). The estimate is deliberately on the generous side; a plan is refused
only when it exceeds `USABLE_FRACTION` of the memory the system reports available.
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import InputError
from ..world.scenario import Scenario

USABLE_FRACTION = 0.8
_VECTOR_COPIES = 8  # population, trial positions, bounds clipping, best, fitness ...
_PATH_COPIES = 4
_SAMPLE_ARRAYS = 12  # x, y, z, t, leg index, heights and the interpolation's temporaries
_DISTANCE_ARRAYS = 6


def population_bytes(scenario: Scenario, population: int) -> int:
    """Estimated peak bytes of evaluating `population` paths of this scenario at once."""
    n_points = scenario.n_waypoints + 2
    dim = 3 * scenario.n_waypoints
    straight = float(np.hypot(*(scenario.goal[:2] - scenario.start[:2])))
    samples = 2.0 * straight / scenario.terrain.sample_step() + n_points
    per = 8 * (dim * _VECTOR_COPIES + n_points * 3 * _PATH_COPIES + samples * _SAMPLE_ARRAYS
               + (n_points - 1) * len(scenario.threats) * _DISTANCE_ARRAYS)
    return int(per * population)


def available_bytes() -> int:
    """MemAvailable from /proc/meminfo (Linux), else the physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def check_population_fits(scenario: Scenario, population: int, *, file: object = None,
                          field: str = "optimizer.population") -> None:
    """InputError naming `field` with the estimate and what is available, if it would not fit."""
    need, have = population_bytes(scenario, population), available_bytes()
    if need > USABLE_FRACTION * have:
        raise InputError(file, field, f"a population of {population} needs about {_gib(need)} to evaluate "
                         f"({scenario.n_waypoints} interior waypoints), more than {USABLE_FRACTION:.0%} of the "
                         f"{_gib(have)} available")


def _gib(n: float) -> str:
    return f"{n / 2**30:.1f} GiB"
