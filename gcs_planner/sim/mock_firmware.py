"""How the mocked vehicle stores mission items: verbatim, like ArduPilot, or like PX4.

Each firmware turns an incoming item into what that autopilot keeps (or a MAV_MISSION_RESULT
refusal) and turns the kept form back into the item a download returns. The ArduPilot and PX4
models follow the C++ they imitate, structure by structure (`AP_Mission::Mission_Command` via
`mavlink_int_to_mission_cmd` / `mission_cmd_to_mavlink_int`; PX4's `mission_item_s` via
`MavlinkMissionManager::parse_mavlink_mission_item` / `format_mavlink_mission_item`), and are
written apart from the ground side's table (`autopilots`), so the tests compare two readings
of the same sources rather than one function with itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..mission.items import (CMD_DO_CHANGE_SPEED, CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_CIRCLE_INCLUSION,
                             CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                             CMD_NAV_LAND, CMD_NAV_RALLY_POINT, CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_TAKEOFF,
                             CMD_NAV_WAYPOINT, FRAME_GLOBAL, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT,
                             FRAME_GLOBAL_RELATIVE_ALT_INT, FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT,
                             FRAME_MISSION, GLOBAL_FRAMES, MISSION_TYPE_FENCE, MISSION_TYPE_MISSION,
                             MISSION_TYPE_RALLY, MissionItem)
from ..mavlink.wire import mavlink

CMAC_HOME = (-35.3632621, 149.1652374, 584.09)  # ArduPilot SITL's default home, AMSL
_FENCE = (CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_CIRCLE_INCLUSION,
          CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION)
ACCEPTED = mavlink.MAV_MISSION_ACCEPTED


def f32(v: float) -> float:
    return float(np.float32(v))


def _uint(v: float, bits: int) -> int:
    """C++ float -> unsigned integer field: truncation, wrapped to the field's width."""
    return int(math.trunc(v)) % (1 << bits) if math.isfinite(v) else 0


class Verbatim:
    """A vehicle that keeps every field as sent (the protocol reference the link tests use); its
    HEARTBEAT says MAV_AUTOPILOT_GENERIC, so the ground side sends it home and expects it all back."""

    heartbeat_autopilot = mavlink.MAV_AUTOPILOT_GENERIC
    gives_home_position = False
    clears_all_types = True  # MISSION_CLEAR_ALL with MAV_MISSION_TYPE_ALL

    def __init__(self, home: Callable[[], tuple[float, float, float] | None]) -> None:
        # where the vehicle stands, asked each time (a flying mock's home moves: it is the flight
        # model's); None while it has none yet, when ArduPilot's seq 0 reads back as uploaded
        self.home = home

    def store(self, item: MissionItem) -> tuple[int, Any]:
        if item.frame not in GLOBAL_FRAMES | {FRAME_MISSION}:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME, None
        return ACCEPTED, item

    def readback(self, stored: Any, seq: int) -> MissionItem:
        return stored


@dataclass
class _APCommand:
    """AP_Mission::Mission_Command, reduced to the fields of the commands we model."""

    mission_type: int
    id: int
    p1: int = 0
    lat: int = 0
    lng: int = 0
    alt_cm: int = 0
    relative_alt: bool = False
    terrain_alt: bool = False
    loiter_ccw: bool = False
    speed: tuple[int, float, float] = (0, 0.0, 0.0)  # speed_type (uint8), target_ms, throttle_pct
    fence_value: float = 0.0  # AC_PolyFence_loader: a circle's radius or a polygon's vertex count
    rally_alt_m: int = 0  # AP_Rally: int16 metres


_AP_LOCATION = (CMD_NAV_WAYPOINT, CMD_NAV_LAND, CMD_NAV_TAKEOFF)  # of ours, stored_in_location()
_AP_NAN_PARAM4 = (CMD_NAV_WAYPOINT, 17, CMD_NAV_LAND, CMD_NAV_TAKEOFF)  # sanity_check_params


class ArduPilot(Verbatim):
    """ArduPilot Copter 4.x: AP_Mission for the mission, AC_PolyFence_loader, AP_Rally."""

    heartbeat_autopilot = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    gives_home_position = True
    clears_all_types = False  # GCS_MAVLINK::handle_mission_clear_all: no protocol for TYPE_ALL, UNSUPPORTED

    def store(self, item: MissionItem) -> tuple[int, Any]:
        params = item.params
        for k, p in enumerate(params, start=1):  # AP_Mission::sanity_check_params
            if math.isinf(p) or (math.isnan(p) and not (k == 4 and item.command in _AP_NAN_PARAM4)):
                return getattr(mavlink, f"MAV_MISSION_INVALID_PARAM{k}"), None
        cmd = _APCommand(item.mission_type, item.command)
        if item.mission_type == MISSION_TYPE_FENCE:
            if item.command not in _FENCE:
                return mavlink.MAV_MISSION_UNSUPPORTED, None
            cmd.lat, cmd.lng, cmd.fence_value = item.x, item.y, f32(params[0])
            return ACCEPTED, cmd
        if item.mission_type == MISSION_TYPE_RALLY:  # MissionItemProtocol_Rally: relative altitude only
            if item.command != CMD_NAV_RALLY_POINT:
                return mavlink.MAV_MISSION_UNSUPPORTED, None
            if item.frame not in (FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT):
                return mavlink.MAV_MISSION_UNSUPPORTED_FRAME, None
            cmd.lat, cmd.lng, cmd.rally_alt_m = item.x, item.y, int(math.trunc(item.z))
            return ACCEPTED, cmd
        if item.command in (CMD_NAV_WAYPOINT, CMD_NAV_TAKEOFF):
            cmd.p1 = _uint(params[0], 16)
        elif item.command == CMD_NAV_LAND:
            cmd.p1 = _uint(params[0], 16)
            cmd.loiter_ccw = params[3] < 0  # is_negative(NaN) is false
        elif item.command == CMD_DO_CHANGE_SPEED:
            cmd.speed = (_uint(params[0], 8), f32(params[1]), f32(params[2]))
        elif item.command != CMD_NAV_RETURN_TO_LAUNCH:
            return mavlink.MAV_MISSION_UNSUPPORTED, None
        if item.command in _AP_LOCATION:
            if math.isnan(item.z):
                return mavlink.MAV_MISSION_INVALID_PARAM7, None
            cmd.lat, cmd.lng, cmd.alt_cm = item.x, item.y, int(math.trunc(f32(f32(item.z) * 100.0)))
            if item.frame in (FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT):
                cmd.relative_alt = True
            elif item.frame in (FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT):
                cmd.relative_alt = cmd.terrain_alt = True
            elif item.frame not in (FRAME_GLOBAL, FRAME_GLOBAL_INT, FRAME_MISSION):
                return mavlink.MAV_MISSION_UNSUPPORTED_FRAME, None
        return ACCEPTED, cmd

    def readback(self, cmd: _APCommand, seq: int) -> MissionItem:
        # MissionItemProtocol's get_item for fence and rally fills a zeroed packet: autocontinue 0
        if cmd.mission_type == MISSION_TYPE_FENCE:
            return MissionItem(seq, FRAME_GLOBAL, cmd.id, autocontinue=0, param1=cmd.fence_value, x=cmd.lat,
                               y=cmd.lng, mission_type=MISSION_TYPE_FENCE)
        if cmd.mission_type == MISSION_TYPE_RALLY:
            return MissionItem(seq, FRAME_GLOBAL_RELATIVE_ALT, CMD_NAV_RALLY_POINT, autocontinue=0, x=cmd.lat,
                               y=cmd.lng, z=float(cmd.rally_alt_m), mission_type=MISSION_TYPE_RALLY)
        home = self.home()
        if seq == 0 and home is not None:  # read_cmd_from_storage(0) is the AHRS home
            lat, lon, alt = home
            return MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT, x=round(lat * 1e7), y=round(lon * 1e7),
                               z=f32(round(alt * 100) / 100.0))
        p = [0.0, 0.0, 0.0, 0.0]
        if cmd.id in (CMD_NAV_WAYPOINT, CMD_NAV_TAKEOFF):
            p[0] = float(cmd.p1)
        elif cmd.id == CMD_NAV_LAND:
            p[0], p[3] = float(cmd.p1), -1.0 if cmd.loiter_ccw else 1.0
        elif cmd.id == CMD_DO_CHANGE_SPEED:
            p[0], p[1], p[2] = float(cmd.speed[0]), cmd.speed[1], cmd.speed[2]
        frame, x, y, z = FRAME_GLOBAL, 0, 0, 0.0  # the zeroed packet for commands without a location
        if cmd.id in _AP_LOCATION:
            frame = FRAME_GLOBAL_TERRAIN_ALT if cmd.terrain_alt else (
                FRAME_GLOBAL_RELATIVE_ALT if cmd.relative_alt else FRAME_GLOBAL)
            x, y, z = cmd.lat, cmd.lng, f32(cmd.alt_cm / 100.0)
        return MissionItem(seq, frame, cmd.id, 0, 1, *p, x, y, z, MISSION_TYPE_MISSION)


@dataclass
class _PX4Item:
    """PX4's mission_item_s, reduced to the fields of the commands we model."""

    mission_type: int
    nav_cmd: int
    autocontinue: int
    lat: float = 0.0
    lon: float = 0.0
    altitude: float = 0.0
    altitude_is_relative: bool = False
    time_inside: float = 0.0
    acceptance_radius: float = 0.0
    yaw: float = 0.0  # radians, wrapped to [0, 2 pi)
    land_precision: float = 0.0
    circle_radius: float = 0.0
    vertex_count: int = 0
    params: list[float] = field(default_factory=lambda: [0.0] * 7)  # MAV_FRAME_MISSION items
    positioned: bool = True


_PX4_POSITIONED = (CMD_NAV_WAYPOINT, CMD_NAV_LAND, CMD_NAV_TAKEOFF, CMD_NAV_RALLY_POINT, *_FENCE)
_PX4_POSITION_FREE = (CMD_NAV_RETURN_TO_LAUNCH, CMD_DO_CHANGE_SPEED)


def _wrap_2pi(rad: float) -> float:
    return rad if math.isnan(rad) else f32(rad % (2 * math.pi))


class PX4(Verbatim):
    """PX4 (MavlinkMissionManager in int mode): no home item, no terrain frame."""

    heartbeat_autopilot = mavlink.MAV_AUTOPILOT_PX4
    gives_home_position = True

    def store(self, item: MissionItem) -> tuple[int, Any]:
        p = item.params
        if item.frame in (FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT):
            if item.command not in _PX4_POSITIONED:
                return mavlink.MAV_MISSION_UNSUPPORTED, None
            it = _PX4Item(item.mission_type, item.command, item.autocontinue, item.x * 1e-7, item.y * 1e-7,
                          f32(item.z), item.frame in (FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT))
            if item.command == CMD_NAV_WAYPOINT:
                it.time_inside, it.acceptance_radius = f32(p[0]), f32(p[1])
            if item.command == CMD_NAV_LAND:
                it.land_precision = f32(p[1])
            if item.command in (CMD_NAV_WAYPOINT, CMD_NAV_LAND, CMD_NAV_TAKEOFF):
                it.yaw = _wrap_2pi(f32(math.radians(p[3])))
            if item.command in (CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_CIRCLE_INCLUSION):
                it.circle_radius = f32(p[0])
            if item.command in (CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION):
                it.vertex_count = int(p[0] + 0.5)
            return ACCEPTED, it
        if item.frame == FRAME_MISSION:
            if item.command not in _PX4_POSITION_FREE:
                return mavlink.MAV_MISSION_UNSUPPORTED, None
            return ACCEPTED, _PX4Item(item.mission_type, item.command, item.autocontinue, positioned=False,
                                      params=[f32(v) for v in p] + [float(item.x), float(item.y), f32(item.z)])
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME, None

    def readback(self, it: _PX4Item, seq: int) -> MissionItem:
        if not it.positioned:
            q = it.params
            return MissionItem(seq, FRAME_MISSION, it.nav_cmd, 0, it.autocontinue, *q[:4], round(q[4]), round(q[5]),
                               q[6], it.mission_type)
        p = [0.0, 0.0, 0.0, 0.0]
        yaw_deg = it.yaw if math.isnan(it.yaw) else f32(math.degrees(it.yaw))
        if it.nav_cmd == CMD_NAV_WAYPOINT:
            p = [it.time_inside, it.acceptance_radius, 0.0, yaw_deg]
        elif it.nav_cmd == CMD_NAV_LAND:
            p = [0.0, it.land_precision, 0.0, yaw_deg]
        elif it.nav_cmd == CMD_NAV_TAKEOFF:
            p[3] = yaw_deg
        elif it.nav_cmd in (CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_CIRCLE_INCLUSION):
            p[0] = it.circle_radius
        elif it.nav_cmd in (CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION):
            p[0] = float(it.vertex_count)
        frame = FRAME_GLOBAL_RELATIVE_ALT_INT if it.altitude_is_relative else FRAME_GLOBAL_INT
        return MissionItem(seq, frame, it.nav_cmd, 0, it.autocontinue, *p, round(it.lat * 1e7), round(it.lon * 1e7),
                           it.altitude, it.mission_type)


FIRMWARES = {None: Verbatim, "ardupilot": ArduPilot, "px4": PX4}
