"""The ground side of MAVLink's terrain protocol: the vehicle's terrain database filled from our DEM.

ArduPilot (`AP_Terrain`, TERRAIN_ENABLE 1) flies terrain-frame altitudes above its own terrain
database, which it fills by asking the ground station: a TERRAIN_REQUEST names a block (its
south-west corner, its grid spacing) and a 56-bit mask of the 4 x 4 pieces it lacks; each piece
comes back as one TERRAIN_DATA (the block's lat/lon and spacing echoed, `gridbit`, 16 heights in
whole metres AMSL); the vehicle re-asks every 2 s for what is still missing and streams
TERRAIN_REPORTs saying how many pieces are `pending` and `loaded`, and answers a TERRAIN_CHECK
with a TERRAIN_REPORT for that point. Mission Planner and MAVProxy's terrain module answer from
SRTM; `TerrainServer` answers from the DEM the route was planned and checked on.

- The heights are the checks' own: the scenario's planning frame and `scenario.terrain.height`
  with its sampling (`RouteFrame.ground`), at the points the vehicle's grid indices stand for
  (`terrain_grid.piece_points`, ArduPilot's offset maths), rounded to whole metres.
- Nothing is sent outside the DEM: a piece with any of its 16 points outside the DEM's extent
  (or on nodata) is not sent, and the operator is told once which area the vehicle asked for
  (`Unserved`); the vehicle then keeps it pending, and refuses to arm a terrain mission.
- The server is a tap on a `MissionLink` (every message any exchange receives passes through
  it), so it answers during an upload, a flight being followed or a wait of its own, and paces
  its TERRAIN_DATA (`rate_hz`) for slow radios.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from ..mission.items import FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT, MissionItem
from ..mission.route import FLOWN_COMMANDS, RouteFrame
from ..world.scenario import Scenario
from . import terrain_grid as grid
from .protocol import distance_ne
from .wire import mavlink

HeightsAt = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (lat, lon) degrees -> metres AMSL, NaN where unknown
TERRAIN_FRAMES = (FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT)
DEFAULT_RATE_HZ = 50.0  # TERRAIN_DATA per second: a 9-block neighbourhood (504 pieces) in ~10 s
CHECK_EVERY_S = 1.0  # a point's TERRAIN_CHECK is repeated this often until the vehicle has data there
CHECKS_AT_ONCE = 4  # TERRAIN_CHECKs in flight at once (each may make the vehicle load a block)
WAITING_FOR_TERRAIN = "waiting for terrain data"  # ArduPilot's pre-arm refusal (AP_Terrain::pre_arm_checks)


def dem_heights(scenario: Scenario) -> HeightsAt:
    """(lat, lon) -> the scenario's DEM height AMSL exactly as the checks sample it (its planning
    frame, `terrain.height` with the scenario's sampling); NaN outside the DEM's extent, where the
    checks clamp to the edge and nothing is known."""
    frame = RouteFrame.for_scenario(scenario)
    x_min, x_max, y_min, y_max = scenario.terrain.extent()

    def at(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
        x, y = frame.xy(lat, lon)
        h = np.asarray(frame.ground(x, y), dtype=float)
        inside = (x >= x_min) & (x <= x_max) & (y >= y_min) & (y <= y_max)
        return np.where(inside, h, np.nan)

    return at


def has_terrain_frame(items: Sequence[MissionItem]) -> bool:
    """Whether a mission flies any altitude above terrain (ArduPilot then needs its terrain
    database before arming: `AP_Arming::terrain_database_required`)."""
    return any(it.frame in TERRAIN_FRAMES for it in items)


def mission_area(items: Sequence[MissionItem], step_m: float = 1000.0) -> list[tuple[float, float]]:
    """The points whose terrain a mission needs on the vehicle: every positioned flown item (home
    included) and points every `step_m` along the straight lines between them, so that every block
    under the route is loaded before take-off (a vehicle flying with no ground station in reach
    still has them), not only the ones under the waypoints ArduPilot's own pre-arm check loads."""
    stops = [(it.lat, it.lon) for it in items if it.command in FLOWN_COMMANDS and (it.x, it.y) != (0, 0)]
    points: list[tuple[float, float]] = []
    for (lat0, lon0), (lat1, lon1) in zip(stops, stops[1:]):
        n = max(1, int(np.ceil(np.hypot(*distance_ne(lat0, lon0, lat1, lon1)) / step_m)))
        points += [(lat0 + (lat1 - lat0) * k / n, lon0 + (lon1 - lon0) * k / n) for k in range(n)]
    return points + stops[-1:]


@dataclass(frozen=True)
class TerrainReport:
    """One TERRAIN_REPORT: the vehicle's terrain height at a point (`spacing_m` 0: it has none
    there), its height above that terrain, and its database's progress."""

    lat: float
    lon: float
    spacing_m: int
    terrain_height_m: float
    current_height_m: float
    pending: int  # 4x4 pieces the vehicle still waits for (in its memory cache)
    loaded: int

    @property
    def has_data(self) -> bool:
        return self.spacing_m != 0

    @classmethod
    def of(cls, msg: Any) -> TerrainReport:
        return cls(msg.lat / 1e7, msg.lon / 1e7, msg.spacing, msg.terrain_height, msg.current_height,
                   msg.pending, msg.loaded)

    def text(self) -> str:
        return f"vehicle terrain: {self.pending} pieces pending, {self.loaded} loaded"


@dataclass(frozen=True)
class Unserved:
    """A block the vehicle asked for that the DEM does not (fully) cover: the pieces not sent and
    the area their points span."""

    block_lat: float  # the block's south-west corner, as the request named it
    block_lon: float
    spacing_m: int
    pieces: int  # of the pieces asked for
    asked: int
    south: float
    west: float
    north: float
    east: float

    def text(self) -> str:
        return (f"the vehicle asked for terrain at lat {self.south:.5f}..{self.north:.5f}, lon {self.west:.5f}.."
                f"{self.east:.5f} ({self.pieces} of {self.asked} pieces of the {self.spacing_m} m block at "
                f"{self.block_lat:.7f}, {self.block_lon:.7f}), outside the DEM: not sent")


@dataclass(frozen=True)
class TerrainStatus:
    """What serving has done so far, and what the vehicle last said."""

    requests: int  # TERRAIN_REQUESTs heard
    pieces_sent: int  # TERRAIN_DATA sent
    unserved: tuple[Unserved, ...]  # blocks asked for outside the DEM, once each
    report: TerrainReport | None  # the vehicle's last TERRAIN_REPORT (its position's, or a checked point's)
    points_missing: int = 0  # checked points (`TerrainServer.check`) the vehicle has no terrain at yet

    @property
    def loaded(self) -> bool:
        """The vehicle has terrain loaded, none pending, and every checked point covered."""
        r = self.report
        return r is not None and r.pending == 0 and r.loaded > 0 and self.points_missing == 0

    def text(self) -> str:
        said = self.report.text() if self.report is not None else "no TERRAIN_REPORT from the vehicle yet"
        missing = f"; {self.points_missing} mission points still without terrain" if self.points_missing else ""
        outside = (f"; {len(self.unserved)} blocks asked for reach outside the DEM (not sent)" if self.unserved else "")
        return f"{said}{missing}{outside} ({self.requests} requests heard, {self.pieces_sent} pieces sent)"


@dataclass
class _Check:
    lat_e7: int
    lon_e7: int
    sent_at: float = -np.inf
    report: TerrainReport | None = None


@dataclass
class TerrainServer:
    """Answers a vehicle's TERRAIN_REQUESTs from `heights` (`dem_heights(scenario)`).

    `attach(link)` (a context manager) taps the link; `on_unserved` hears each `Unserved` block
    once, `on_report` every TERRAIN_REPORT."""

    heights: HeightsAt
    rate_hz: float = DEFAULT_RATE_HZ
    on_unserved: Callable[[Unserved], None] | None = None
    on_report: Callable[[TerrainReport], None] | None = None
    requests: int = field(default=0, init=False)  # TERRAIN_REQUESTs heard
    pieces_sent: int = field(default=0, init=False)
    report: TerrainReport | None = field(default=None, init=False)  # the last TERRAIN_REPORT
    unserved: dict[tuple[int, int, int], Unserved] = field(default_factory=dict, init=False)
    _queue: dict[tuple[int, int, int], list[int]] = field(default_factory=dict, init=False)  # block -> bits to send
    _pieces: dict[tuple[int, int, int, int], tuple[int, ...] | None] = field(default_factory=dict, init=False)  # None: outside
    _checks: dict[tuple[int, int], _Check] = field(default_factory=dict, init=False)
    _tokens: float = field(default=0.0, init=False)
    _last_pump: float | None = field(default=None, init=False)
    _mav: Any = field(default=None, init=False)
    _target_system: int | None = field(default=None, init=False)

    # ------------------------------------------------------------------ wiring

    @contextmanager
    def attach(self, link: Any) -> Iterator[TerrainServer]:
        """Serve the vehicle on `link` (a `MissionLink`) for the block's duration. Asks for the
        EXTRA3 stream (TERRAIN_REQUEST and TERRAIN_REPORT ride on it; ArduPilot streams nothing on
        a port until asked): telemetry configuration, as MAVProxy asks, not a command."""
        self._mav = lambda: link.mav
        self._target_system = link.target_system
        self.report = None  # what the vehicle said while nobody listened is unknown: wait for its next report
        link.mav.request_data_stream_send(link.target_system, link.target_component,
                                          mavlink.MAV_DATA_STREAM_EXTRA3, 2, 1)
        link.taps.append(self.on_message)
        try:
            yield self
        finally:
            link.taps.remove(self.on_message)

    def on_message(self, msg: Any) -> None:
        """Every message the link receives: requests and reports from our vehicle are taken in,
        then whatever is due is sent."""
        if self._target_system is not None and msg.get_srcSystem() != self._target_system:
            return
        kind = msg.get_type()
        if kind == "TERRAIN_REQUEST":
            self._on_request(msg)
        elif kind == "TERRAIN_REPORT":
            self._on_report(TerrainReport.of(msg))
        self.pump()

    # ------------------------------------------------------------------ requests -> data

    def _on_request(self, msg: Any) -> None:
        self.requests += 1
        key = (msg.lat, msg.lon, msg.grid_spacing)
        asked = [bit for bit in range(grid.BITS) if msg.mask >> bit & 1]
        self._compute(key, asked)
        self._queue[key] = [bit for bit in asked if self._pieces[key + (bit,)] is not None]
        outside = [bit for bit in asked if self._pieces[key + (bit,)] is None]
        if outside and key not in self.unserved:
            self._tell_unserved(key, outside, len(asked))
        if not self._queue[key]:
            del self._queue[key]

    def _compute(self, key: tuple[int, int, int], bits: list[int]) -> None:
        """The 16 heights of each piece not computed yet, sampled in one call; None for a piece
        with a point outside the DEM."""
        todo = [bit for bit in bits if key + (bit,) not in self._pieces]
        if not todo:
            return
        lat, lon = (np.concatenate(a) for a in zip(*(grid.piece_points(*key, bit) for bit in todo)))
        heights = np.asarray(self.heights(lat, lon), dtype=float).reshape(len(todo), grid.PIECE * grid.PIECE)
        for bit, h in zip(todo, heights):
            self._pieces[key + (bit,)] = tuple(int(v) for v in np.rint(h)) if np.isfinite(h).all() else None

    def _tell_unserved(self, key: tuple[int, int, int], bits: list[int], asked: int) -> None:
        lat, lon = (np.concatenate(a) for a in zip(*(grid.piece_points(*key, bit) for bit in bits)))
        block = Unserved(key[0] / 1e7, key[1] / 1e7, key[2], len(bits), asked,
                         float(lat.min()), float(lon.min()), float(lat.max()), float(lon.max()))
        self.unserved[key] = block
        if self.on_unserved is not None:
            self.on_unserved(block)

    def pump(self, now: float | None = None) -> None:
        """Send what the pace allows: queued TERRAIN_DATA first, then due TERRAIN_CHECKs."""
        if self._mav is None:
            return
        now = time.monotonic() if now is None else now
        if self._last_pump is not None:
            self._tokens = min(self.rate_hz, self._tokens + max(0.0, now - self._last_pump) * self.rate_hz)
        else:
            self._tokens = max(self._tokens, 1.0)
        self._last_pump = now
        mav = self._mav()
        while self._tokens >= 1.0 and self._queue:
            key = next(iter(self._queue))
            bits = self._queue[key]
            bit = bits.pop(0)
            if not bits:
                del self._queue[key]
            mav.terrain_data_send(key[0], key[1], key[2], bit, list(self._pieces[key + (bit,)]))
            self.pieces_sent += 1
            self._tokens -= 1.0
        waiting = [c for c in self._checks.values() if c.report is None or not c.report.has_data]
        for check in [c for c in waiting if now - c.sent_at >= CHECK_EVERY_S][:CHECKS_AT_ONCE]:
            if self._tokens < 1.0:
                break
            mav.terrain_check_send(check.lat_e7, check.lon_e7)
            check.sent_at = now
            self._tokens -= 1.0

    # ------------------------------------------------------------------ reports, checks

    def _on_report(self, report: TerrainReport) -> None:
        """Any TERRAIN_REPORT carries the vehicle's progress (pending and loaded count its whole
        cache); one about a checked point also says whether the vehicle has terrain there."""
        check = self._checks.get((round(report.lat * 1e7), round(report.lon * 1e7)))
        if check is not None:
            check.report = report
        self.report = report
        if self.on_report is not None:
            self.on_report(report)

    def check(self, points: Sequence[tuple[float, float]]) -> None:
        """Also make sure the vehicle holds terrain at these (lat, lon) points: TERRAIN_CHECK each
        (which makes ArduPilot load the block) until its TERRAIN_REPORT there has data. Points
        outside the DEM are left out (they can never load; the vehicle's requests for them are
        `unserved`)."""
        if not points:
            return
        lat, lon = np.array(points, dtype=float).T
        inside = np.isfinite(np.asarray(self.heights(lat, lon), dtype=float))
        for a, o in zip(lat[inside], lon[inside]):
            key = (round(a * 1e7), round(o * 1e7))
            self._checks.setdefault(key, _Check(*key))

    def status(self) -> TerrainStatus:
        missing = sum(1 for c in self._checks.values() if c.report is None or not c.report.has_data)
        return TerrainStatus(self.requests, self.pieces_sent, tuple(self.unserved.values()), self.report, missing)


def serve_until(link: Any, server: TerrainServer, *, deadline: float, done: Callable[[], bool] | None = None,
                stop: Callable[[], bool] | None = None, beat_s: float = 1.0) -> TerrainStatus:
    """Receive (and so serve) until `done()` (by default: the vehicle has the terrain `server` was
    asked to see loaded, `TerrainStatus.loaded`), `deadline` (monotonic; inf: never) passes or
    `stop()` says so; sends GCS HEARTBEATs meanwhile (which command nothing). The status at the end."""
    done = done or (lambda: server.status().loaded)
    next_beat = 0.0
    while not done():
        now = time.monotonic()
        if now >= deadline or (stop is not None and stop()):
            break
        if now >= next_beat:
            link.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            next_beat = now + beat_s
        link._recv(min(deadline, now + 0.1))  # every message goes through the server's tap
        server.pump()
    return server.status()
