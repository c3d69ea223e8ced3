"""Serve a vehicle terrain from the scenario's DEM (MAVLink's terrain protocol; `mavlink.terrain`).

    with gp.connect(url) as vehicle, serving_terrain(vehicle, scenario) as server:
        vehicle.upload(mission, scenario=scenario)
        status = wait_for_terrain(vehicle, server, items=mission.items, timeout_s=120)

While `serving_terrain` is open, every TERRAIN_REQUEST the vehicle sends is answered from the DEM
the route was planned and checked on, whatever the link is doing (an upload, a flight being
followed, a wait); `wait_for_terrain` receives until the vehicle reports nothing pending and holds
terrain at every point of the mission's area (`mavlink.terrain.mission_area`). ArduPilot refuses
to arm a mission with terrain-frame items until then ("PreArm: waiting for terrain data").
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from typing import Callable, Iterator, Sequence

from ..errors import VehicleRejected
from ..mavlink.terrain import (DEFAULT_RATE_HZ, TerrainReport, TerrainServer, TerrainStatus, Unserved, dem_heights,
                               has_terrain_frame, mission_area, serve_until)
from ..mavlink.terrain import WAITING_FOR_TERRAIN
from ..mission.items import MissionItem
from ..world.scenario import Scenario
from .vehicle import Vehicle

__all__ = ["serving_terrain", "wait_for_terrain", "start_when_terrain_ready", "has_terrain_frame", "TerrainServer", "TerrainStatus",
           "TerrainReport", "Unserved"]


@contextmanager
def serving_terrain(vehicle: Vehicle, scenario: Scenario, *, rate_hz: float = DEFAULT_RATE_HZ,
                    on_unserved: Callable[[Unserved], None] | None = None,
                    on_report: Callable[[TerrainReport], None] | None = None) -> Iterator[TerrainServer]:
    """Answer the vehicle's terrain requests from `scenario`'s DEM for the block's duration
    (`scenario` needs a georeference: InputError otherwise). `on_unserved` hears each block asked
    for outside the DEM (nothing of it is sent), `on_report` each TERRAIN_REPORT."""
    server = TerrainServer(dem_heights(scenario), rate_hz=rate_hz, on_unserved=on_unserved, on_report=on_report)
    with server.attach(vehicle.link):
        yield server


def wait_for_terrain(vehicle: Vehicle, server: TerrainServer, *, items: Sequence[MissionItem] = (),
                     timeout_s: float | None, until_loaded: bool = True,
                     stop: Callable[[], bool] | None = None) -> TerrainStatus:
    """Serve until the vehicle reports nothing pending with terrain loaded and (with `items`) holds
    terrain under every point of the mission's area, or, without `until_loaded`, for as long as it
    asks; in both cases at most `timeout_s` (None: no limit) and until `stop()` says so. The status
    at the end (`TerrainStatus.loaded` says whether it holds it all)."""
    server.check(mission_area(items))
    deadline = time.monotonic() + timeout_s if timeout_s is not None else float("inf")
    return serve_until(vehicle.link, server, deadline=deadline, stop=stop, done=None if until_loaded else (lambda: False))


def start_when_terrain_ready(vehicle: Vehicle, server: TerrainServer, *, timeout_s: float) -> None:
    """`vehicle.start_mission()`, tried again while the vehicle refuses it for want of terrain
    ("PreArm: waiting for terrain data"), serving meanwhile, for at most `timeout_s`. ArduPilot
    checks a new mission's waypoints against its terrain at 1 Hz, one point after another, so it
    may refuse for a few seconds more once every block is loaded; any other refusal is raised."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return vehicle.start_mission()
        except VehicleRejected as exc:
            if WAITING_FOR_TERRAIN not in str(exc).lower() or time.monotonic() >= deadline:
                raise
        serve_until(vehicle.link, server, deadline=min(deadline, time.monotonic() + 1.0), done=lambda: False)
