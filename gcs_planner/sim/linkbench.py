"""Upload reliability under packet loss: the harness behind `gcs-planner bench link`.

Each run starts a fresh mocked vehicle on loopback with seeded loss and duplication, uploads a
synthetic mission, reads it back over the same lossy link, and also compares what the vehicle
really stores: a success that stored something else would be a protocol bug, not bad luck.
"""

from __future__ import annotations

import statistics
import time
from typing import Any, Callable, Iterable

from ..errors import LinkError
from ..mission.items import CMD_NAV_WAYPOINT, MissionItem, home_item
from ..mavlink.link import MissionLink, compare_items
from .vehicle import Faults, MockVehicle


def bench_mission(n: int) -> tuple[MissionItem, ...]:
    """A home item and n - 1 waypoints on a gentle line near Zurich, altitudes varying."""
    items = [home_item(47.3977419, 8.5455938, 488.0)]
    items += [MissionItem.at(i, CMD_NAV_WAYPOINT, 47.3977419 + 1.3e-5 * i, 8.5455938 + 7.1e-6 * i, 30.0 + i % 17)
              for i in range(1, n)]
    return tuple(items)


def bench_upload_reliability(loss: float, *, runs: int, items: int, dup: float, item_timeout: float, retries: int,
                             tcp: bool = False,
                             runs_iter: Callable[[range], Iterable[int]] = lambda r: r) -> dict[str, Any]:
    """One row of the table: `runs` uploads at this loss rate; timings, failures and mismatches."""
    mission = bench_mission(items)
    times, failures, mismatches = [], [], 0
    for run in runs_iter(range(runs)):
        faults = Faults.lossy(loss, dup, seed=run)
        with MockVehicle("tcpin:127.0.0.1:0" if tcp else "udpin:127.0.0.1:0", faults=faults) as vehicle:
            start = time.monotonic()
            try:
                with MissionLink(vehicle.url, item_timeout=item_timeout, retries=retries) as link:
                    link.upload(mission)
                    elapsed = time.monotonic() - start
                    diffs = link.verify(mission)
            except LinkError as exc:
                failures.append(str(exc))
                continue
            times.append(elapsed)
            # the read-back over the lossy link, and what the vehicle really stores, home included
            mismatches += bool(diffs or compare_items(mission, vehicle.mission(), skip_home=False))
    return {"loss": loss, "dup": dup, "runs": runs, "ok": len(times),
            "success_rate": len(times) / runs if runs else 0.0,
            "median_s": statistics.median(times) if times else None,
            "worst_s": max(times) if times else None, "mismatches": mismatches,
            "first_failure": failures[0] if failures else None}
