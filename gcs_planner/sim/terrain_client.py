"""The mocked vehicle's terrain database: ArduPilot's `AP_Terrain`, asking the ground station for terrain.

What it does, and where it came from (libraries/AP_Terrain: AP_Terrain.cpp, TerrainGCS.cpp,
TerrainMission.cpp, TerrainUtil.cpp; AP_Arming.cpp `terrain_checks`):

- blocks of 28 x 32 heights on ArduPilot's grid (`mavlink.terrain_grid`), `spacing_m` apart
  (TERRAIN_SPACING), held in an LRU cache of 12 (TERRAIN_GRID_BLOCK_CACHE_SIZE); a block pushed out
  is kept on the "SD card" (a dict, read back at once: the mock has no slow disk, so no block is
  ever waiting for a disk read or write);
- once a second (`AP_Terrain::update`): the heights at home and at the vehicle, the nine blocks
  around it (±0.7 of a block north and east), and the mission's NAV_WAYPOINTs one at a time, each
  at its point and at four points 10 grid spacings away (45°, 135°, 225°, 315°), moving to the next
  only when nothing is pending (`update_mission_data`); a height it lacks puts its block in the
  cache, where it counts as pending;
- at its stream rate (`send_request`): a TERRAIN_REPORT about the vehicle's position, and at most
  one TERRAIN_REQUEST every 2 s (`request_gap_s`), for the first block lacking pieces: the
  vehicle's own, the nine around it, the other cached ones, in that order, with the mask of the
  pieces it lacks;
- TERRAIN_DATA fills a piece of a cached block whose corner and spacing match exactly; TERRAIN_CHECK
  is answered with a TERRAIN_REPORT about that point (spacing 0 when it has no terrain there);
- heights are interpolated bilinearly between the four grid points around a point (`height_amsl`);
- arming a mission with terrain-frame items is refused with "PreArm: waiting for terrain data"
  while anything is pending, home's or the vehicle's terrain is unknown, or the mission's
  waypoints have not all been checked (`AP_Terrain::pre_arm_checks`);
- the flight model holds terrain-frame altitudes above these heights (what it was served), not
  above the ground it flies over; where it has none it uses the last height it had under the
  vehicle, as ArduPilot extrapolates.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ..mavlink import terrain_grid as grid
from ..mavlink.terrain import WAITING_FOR_TERRAIN, has_terrain_frame
from ..mavlink.wire import mavlink
from ..mission.items import CMD_NAV_WAYPOINT
from .flight_sim import FORCE_MAGIC

if TYPE_CHECKING:
    from .vehicle import MockVehicle

CMD_NAV_SPLINE_WAYPOINT = 82
WAITING = f"PreArm: {WAITING_FOR_TERRAIN}"
_SURROUNDING = [(x, y) for x in (-1, 0, 1) for y in (-1, 0, 1)]


@dataclass(frozen=True)
class TerrainConfig:
    """The mock's AP_Terrain settings (TERRAIN_ENABLE 1 when given to `VehicleConfig.terrain`).
    Times are the vehicle's (simulated with a flight model, else wall seconds)."""

    spacing_m: int = grid.DEFAULT_SPACING_M  # TERRAIN_SPACING
    cache_blocks: int = 12  # TERRAIN_GRID_BLOCK_CACHE_SIZE
    request_gap_s: float = 2.0  # send_request: no second TERRAIN_REQUEST within 2000 ms
    report_every_s: float = 0.5  # MSG_TERRAIN on the EXTRA3 stream at 2 Hz
    update_every_s: float = 1.0  # AP_Terrain::update runs at 1 Hz


@dataclass
class _Block:
    lat: int
    lon: int
    heights: np.ndarray = field(default_factory=lambda: np.zeros((grid.BLOCK_NORTH, grid.BLOCK_EAST), dtype=np.int16))
    bitmap: int = 0

    @property
    def missing(self) -> int:
        return grid.FULL_MASK & ~self.bitmap


class TerrainClient:
    """AP_Terrain inside a `MockVehicle` (which builds it from `VehicleConfig.terrain`)."""

    def __init__(self, vehicle: MockVehicle, config: TerrainConfig) -> None:
        self.vehicle = vehicle
        self.config = config
        self.cache: OrderedDict[tuple[int, int], _Block] = OrderedDict()  # least recently used first
        self.disk: dict[tuple[int, int], _Block] = {}
        self.have_home_height = False
        self.current_height: float | None = None  # last terrain height under the vehicle (extrapolation)
        self.requests_sent = 0
        self._mission: tuple[Any, ...] | None = None
        self._next_mission_index = 0  # 0: every waypoint checked
        self._next_mission_pos = 0
        self._last_request = -math.inf
        self._next_report = self._next_update = 0.0
        if vehicle.sim is not None:
            vehicle.sim.terrain_fn = self.navigation_height

    # ------------------------------------------------------------------ wiring

    def handlers(self, command_long: Callable[[Any, tuple[int, int]], None]) -> dict[str, Callable]:
        """The vehicle's handler-table entries: terrain messages, and COMMAND_LONG guarded by the
        pre-arm terrain check."""
        def guarded(msg: Any, peer: tuple[int, int]) -> None:
            sim = self.vehicle.sim
            arming = (msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and msg.param1 == 1
                      and msg.param2 not in FORCE_MAGIC and sim is not None and not sim.armed)
            failure = self.prearm_failure() if arming else None
            if failure is None:
                return command_long(msg, peer)
            sim.text(mavlink.MAV_SEVERITY_CRITICAL, failure)
            self.vehicle.mav.command_ack_send(msg.command, mavlink.MAV_RESULT_FAILED, 0, 0, *peer)

        return {"TERRAIN_DATA": self.on_terrain_data, "TERRAIN_CHECK": self.on_terrain_check, "COMMAND_LONG": guarded}

    def _now(self) -> float:
        sim = self.vehicle.sim
        return sim.time_s if sim is not None else self.vehicle.uptime_s()

    def _position(self) -> tuple[int, int] | None:
        sim = self.vehicle.sim
        if sim is not None:
            return (round(sim.lat * 1e7), round(sim.lon * 1e7)) if sim.positioned else None
        home = self.vehicle.home()
        return None if home is None else (round(home[0] * 1e7), round(home[1] * 1e7))

    def _home(self) -> tuple[int, int] | None:
        home = self.vehicle.home()
        return None if home is None else (round(home[0] * 1e7), round(home[1] * 1e7))

    def tick(self) -> None:
        """Called from the vehicle's loop: the 1 Hz update and the stream's reports and requests."""
        now = self._now()
        if now >= self._next_update:
            self._next_update = now + self.config.update_every_s
            self.update()
        if now >= self._next_report:
            self._next_report = now + self.config.report_every_s
            self.send_request(now)

    # ------------------------------------------------------------------ the cache

    def _find(self, info: grid.GridInfo) -> _Block:
        """`find_grid_cache`: the block, from the cache, else read back from the SD card, else new
        and empty (pending); the least recently used one goes to the SD card to make room."""
        key = (info.block_lat, info.block_lon)
        block = self.cache.pop(key, None) or self.disk.pop(key, None) or _Block(*key)
        self.cache[key] = block  # most recently used last
        while len(self.cache) > self.config.cache_blocks:
            old_key, old = self.cache.popitem(last=False)
            if old.bitmap:
                self.disk[old_key] = old
        return block

    def statistics(self) -> tuple[int, int]:
        """(pending, loaded) pieces over the cache (`get_statistics`)."""
        loaded = sum(b.bitmap.bit_count() for b in self.cache.values())
        return grid.BITS * len(self.cache) - loaded, loaded

    def height_amsl(self, lat: int, lon: int) -> float | None:
        """`AP_Terrain::height_amsl`: bilinear between the four grid points around (lat, lon), or
        None while any of them is missing."""
        info = grid.grid_info(lat, lon, self.config.spacing_m)
        block = self._find(info)
        r, c = info.row, info.col
        if any(not block.bitmap >> grid.piece_bit(rr, cc) & 1 for rr in (r, r + 1) for cc in (c, c + 1)):
            return None
        h = block.heights.astype(float)
        fn, fe = info.frac_north, info.frac_east
        south = (1.0 - fn) * h[r, c] + fn * h[r + 1, c]
        north = (1.0 - fn) * h[r, c + 1] + fn * h[r + 1, c + 1]
        height = (1.0 - fe) * south + fe * north
        if (lat, lon) == self._home():
            self.have_home_height = True
        return height

    def height_at(self, lat_deg: float, lon_deg: float) -> float | None:
        return self.height_amsl(round(lat_deg * 1e7), round(lon_deg * 1e7))

    def navigation_height(self, lat_deg: float, lon_deg: float) -> float:
        """The terrain the flight model holds terrain-frame altitudes above: served heights, else
        the last one under the vehicle (ArduPilot's extrapolation), else home's altitude."""
        height = self.height_at(lat_deg, lon_deg)
        if height is not None:
            return height
        if self.current_height is not None:
            return self.current_height
        home = self.vehicle.home()
        return home[2] if home is not None else 0.0

    # ------------------------------------------------------------------ the 1 Hz update

    def update(self) -> None:
        home, here = self._home(), self._position()
        if home is not None:
            self.height_amsl(*home)
        if here is not None:
            height = self.height_amsl(*here)
            if height is not None:
                self.current_height = height
        self._update_mission()
        if here is not None:
            for lat, lon in self._surrounding(here):
                self.height_amsl(lat, lon)

    def _surrounding(self, here: tuple[int, int]) -> list[tuple[int, int]]:
        s = self.config.spacing_m
        return [grid.offset(*here, x * grid.BLOCK_NORTH * 0.7 * s, y * grid.BLOCK_EAST * 0.7 * s) for x, y in _SURROUNDING]

    def _track_mission(self) -> tuple[Any, ...]:
        """The stored mission; a changed one is checked again from its first waypoint."""
        items = self.vehicle.mission()
        if items != self._mission:
            self._mission = items
            self._next_mission_index, self._next_mission_pos = 1, 0
        return items

    def _update_mission(self) -> None:
        """`update_mission_data`: the mission's waypoints' terrain, one point at a time."""
        items = self._track_mission()
        if self._next_mission_index == 0 or self.statistics()[0]:
            return  # all checked, or the current set of blocks is not filled yet
        for _ in range(20):  # at most 20 points a call, as ArduPilot
            index = self._next_mission_index
            while index < len(items) and (items[index].command not in (CMD_NAV_WAYPOINT, CMD_NAV_SPLINE_WAYPOINT)
                                          or (items[index].x, items[index].y) == (0, 0)):
                index += 1
            if index >= len(items):
                self._next_mission_index = self._next_mission_pos = 0
                return
            self._next_mission_index = index
            lat, lon = items[index].x, items[index].y
            if self._next_mission_pos != 4:
                bearing = math.radians(45 + 90 * self._next_mission_pos)
                distance = 10.0 * self.config.spacing_m
                lat, lon = grid.offset(lat, lon, math.cos(bearing) * distance, math.sin(bearing) * distance)
            if self.height_amsl(lat, lon) is None:
                return  # asked for; checked again next time
            self._next_mission_pos += 1
            if self._next_mission_pos == 5:
                self._next_mission_index += 1
                self._next_mission_pos = 0

    # ------------------------------------------------------------------ the protocol

    def send_request(self, now: float) -> None:
        """`send_request`: a TERRAIN_REPORT always, a TERRAIN_REQUEST at most every `request_gap_s`."""
        here = self._position()
        if here is None:
            return
        self.send_report(here, extrapolate=True)
        if now - self._last_request < self.config.request_gap_s:
            return
        s = self.config.spacing_m
        own = grid.grid_info(*here, s)
        candidates = [own] + [grid.grid_info(lat, lon, s) for lat, lon in self._surrounding(here)]
        for info in candidates:
            if self._request_missing(self._find(info), now):
                return
        for block in list(self.cache.values()):
            if self._request_missing(block, now):
                return
        self._request_missing(self._find(own), now)

    def _request_missing(self, block: _Block, now: float) -> bool:
        if not block.missing:
            return False
        self.vehicle.mav.terrain_request_send(block.lat, block.lon, self.config.spacing_m, block.missing)
        self.requests_sent += 1
        self._last_request = now
        return True

    def send_report(self, point: tuple[int, int], *, extrapolate: bool) -> None:
        """`send_terrain_report` about `point`: spacing 0 when there is no terrain there."""
        home, here = self._home(), self._position()
        terrain = home_terrain = 0.0
        spacing = 0
        home_h = self.height_amsl(*home) if home is not None and here is not None else None
        point_h = self.height_amsl(*point) if home_h is not None else None
        if point_h is not None:
            terrain, home_terrain, spacing = point_h, home_h, self.config.spacing_m
        elif extrapolate and self.current_height is not None:
            terrain = self.current_height
        pending, loaded = self.statistics()
        current = 0.0
        if spacing or (extrapolate and self.current_height is not None):
            sim, home_alt = self.vehicle.sim, self.vehicle.home()
            current = (sim.alt if sim is not None else home_alt[2]) - home_alt[2]
        current += home_terrain - terrain
        self.vehicle.mav.terrain_report_send(point[0], point[1], spacing, terrain, current, pending, loaded)

    def on_terrain_data(self, msg: Any, peer: tuple[int, int]) -> None:
        """`handle_terrain_data`: a piece for a cached block with this exact corner and spacing."""
        block = self.cache.get((msg.lat, msg.lon))
        if block is None or msg.grid_spacing != self.config.spacing_m or msg.gridbit >= grid.BITS:
            return  # a block we do not have: ignored
        r0, c0 = (msg.gridbit // grid.PIECES_EAST) * grid.PIECE, (msg.gridbit % grid.PIECES_EAST) * grid.PIECE
        block.heights[r0:r0 + grid.PIECE, c0:c0 + grid.PIECE] = np.array(msg.data, dtype=np.int16).reshape(grid.PIECE, grid.PIECE)
        block.bitmap |= 1 << msg.gridbit

    def on_terrain_check(self, msg: Any, peer: tuple[int, int]) -> None:
        self.send_report((msg.lat, msg.lon), extrapolate=False)

    def prearm_failure(self) -> str | None:
        """`AP_Arming::terrain_checks`: why a terrain-frame mission may not arm yet, or None."""
        items = self._track_mission()
        if not has_terrain_frame(items):
            return None
        if (self.statistics()[0] or self.current_height is None or not self.have_home_height
                or self._next_mission_index != 0):
            return WAITING
        return None
