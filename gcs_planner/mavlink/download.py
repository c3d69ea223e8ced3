"""Download a vehicle's mission (and fence and rally points) as one `Mission`, home first.

What comes back differs by autopilot: ArduPilot returns its home as mission seq 0, PX4 only
the flown items (home is a separate HOME_POSITION). The downloaded mission always has home at
seq 0, as a QGC WPL file and the mission gate expect it; for PX4 it is asked for, and written
as 0, 0, 0 m when the vehicle has none (`Download.home_known` says so).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Sequence

from ..mission.items import (MISSION_TYPE_FENCE, MISSION_TYPE_MISSION, MISSION_TYPE_NAMES, MISSION_TYPE_RALLY,
                             Mission, home_item)
from ..progress import progress

ALL_LISTS = (MISSION_TYPE_MISSION, MISSION_TYPE_FENCE, MISSION_TYPE_RALLY)


@dataclass(frozen=True)
class Download:
    """The vehicle's lists as one mission; `counts`: items read per list by name (home inserted
    for PX4 not counted); `home_known`: False when a PX4 vehicle sent no HOME_POSITION."""

    mission: Mission
    counts: dict[str, int]
    home_known: bool = True


def download_mission(link: Any, lists: Sequence[int] = ALL_LISTS, *, timeout_s: float | None = None,
                     quiet: bool = True) -> Download:
    """Read each of `lists` (MAV_MISSION_TYPE values; the mission always) from an open `MissionLink`."""
    got = {}
    for mission_type in lists:
        with progress(desc=f"download {MISSION_TYPE_NAMES[mission_type]}", quiet=quiet) as bar:
            def step(seq: int, count: int, bar: Any = bar) -> None:
                bar.total = count
                bar.update(1)
            got[mission_type] = tuple(link.download(mission_type, timeout=timeout_s, on_item=step))
    route = got[MISSION_TYPE_MISSION]
    home_known = True
    if not link.wants_home_item:  # PX4: every item is flown; home comes from HOME_POSITION
        home = link.home_position(timeout=timeout_s)
        if home is None:
            home_known, home = False, home_item(0.0, 0.0, 0.0)
        route = (home, *(replace(it, seq=it.seq + 1) for it in route))
    mission = Mission(route, got.get(MISSION_TYPE_FENCE, ()), got.get(MISSION_TYPE_RALLY, ()))
    return Download(mission, {MISSION_TYPE_NAMES[t]: len(items) for t, items in got.items()}, home_known)
