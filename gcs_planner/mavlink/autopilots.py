"""What each autopilot does with the mission items we send: the ground side's knowledge.

The HEARTBEAT's `autopilot` field names the firmware. It decides two things:

- whether seq 0 is home: ArduPilot keeps home at seq 0 (and overwrites it with its real
  home); PX4 flies seq 0 as the first item, so it gets no home item (QGC does the same);
- what a readback can return. Neither autopilot stores a MISSION_ITEM_INT verbatim:
  ArduPilot keeps per command only what `AP_Mission::mavlink_int_to_mission_cmd` packs into
  its 15-byte command and `mission_cmd_to_mavlink_int` unpacks (a copter's NAV_WAYPOINT keeps
  only param1 as a whole-second delay; NAV_LAND param4 comes back as +-1, a loiter
  direction; altitudes in whole centimetres); PX4 keeps what `MavlinkMissionManager::
  parse_mavlink_mission_item` copies into `mission_item_s` (yaw as radians wrapped to
  [0, 2 pi), float32 altitude, param3 of a waypoint dropped).

`expected_readback(item, autopilot)` is the item as that autopilot will return it, and
`compare_items` (in `link`) compares a readback with it, so `--verify` fails only on a real
difference. The mocked vehicle emulates the same firmwares independently (`mock_firmware`),
field by field from the C++ structures, so a mistake in this table shows up in the tests.
"""

from __future__ import annotations

import math
from dataclasses import replace
from enum import StrEnum

import numpy as np

from ..mission.items import (CMD_DO_CHANGE_SPEED, CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_CIRCLE_INCLUSION,
                             CMD_NAV_LAND, CMD_NAV_RALLY_POINT, CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_TAKEOFF,
                             CMD_NAV_WAYPOINT, FENCE_POLYGONS, FRAME_GLOBAL, GLOBAL_FRAMES, MISSION_TYPE_MISSION, MissionItem)
from .wire import mavlink

class Autopilot(StrEnum):
    """The firmware a HEARTBEAT names; str-valued, so "ardupilot" and Autopilot.ARDUPILOT are equal."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"
    GENERIC = "generic"  # any other autopilot: assumed to store items as sent


ARDUPILOT, PX4, GENERIC = Autopilot.ARDUPILOT, Autopilot.PX4, Autopilot.GENERIC
AUTOPILOTS = tuple(Autopilot)


def autopilot_of(heartbeat_autopilot: int) -> Autopilot:
    """ARDUPILOT, PX4 or GENERIC for a HEARTBEAT's MAV_AUTOPILOT value."""
    return {mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA: ARDUPILOT, mavlink.MAV_AUTOPILOT_PX4: PX4}.get(
        heartbeat_autopilot, GENERIC)


def wants_home_item(autopilot: str) -> bool:
    """Whether seq 0 of an upload is home: only for ArduPilot, as QGroundControl decides."""
    return autopilot != PX4


def _f32(v: float) -> float:
    return float(np.float32(v))


def _whole(v: float, top: int) -> float:
    """A float param stored in an unsigned integer field (C++ truncation, clamped)."""
    return float(min(max(math.trunc(v), 0), top)) if math.isfinite(v) else 0.0


def _ardupilot_params(it: MissionItem) -> tuple[float, float, float, float] | None:
    """ArduPilot (Copter) params after storage, for the commands we emit; None: stored as sent."""
    c, p = it.command, it.params
    if c in (CMD_NAV_WAYPOINT, CMD_NAV_TAKEOFF):  # p1 (uint16): delay / minimum pitch
        return (_whole(p[0], 0xFFFF), 0.0, 0.0, 0.0)
    if c == CMD_NAV_LAND:  # p1 abort altitude; param4's sign is a loiter direction
        return (_whole(p[0], 0xFFFF), 0.0, 0.0, -1.0 if p[3] < 0 else 1.0)
    if c == CMD_NAV_RETURN_TO_LAUNCH:
        return (0.0, 0.0, 0.0, 0.0)
    if c == CMD_DO_CHANGE_SPEED:  # speed_type uint8, target_ms and throttle_pct float
        return (_whole(p[0], 0xFF), _f32(p[1]), _f32(p[2]), 0.0)
    if c in (CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_CIRCLE_INCLUSION) or c in FENCE_POLYGONS:
        return (_f32(p[0]), 0.0, 0.0, 0.0)  # radius / vertex count
    if c == CMD_NAV_RALLY_POINT:
        return (0.0, 0.0, 0.0, 0.0)
    return None


def _px4_yaw(deg: float) -> float:
    """PX4 stores yaw as radians wrapped to [0, 2 pi) and returns degrees; NaN stays NaN."""
    return deg if math.isnan(deg) else _f32(math.degrees(math.radians(deg) % (2 * math.pi)))


def _px4_params(it: MissionItem) -> tuple[float, float, float, float] | None:
    c, p = it.command, it.params
    if c == CMD_NAV_WAYPOINT:  # time_inside, acceptance_radius, yaw
        return (_f32(p[0]), _f32(p[1]), 0.0, _px4_yaw(p[3]))
    if c == CMD_NAV_TAKEOFF:
        return (0.0, 0.0, 0.0, _px4_yaw(p[3]))
    if c == CMD_NAV_LAND:  # land_precision, yaw
        return (0.0, _f32(p[1]), 0.0, _px4_yaw(p[3]))
    if c in (CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_CIRCLE_INCLUSION):
        return (_f32(p[0]), 0.0, 0.0, 0.0)
    if c in FENCE_POLYGONS:
        return (float(int(p[0] + 0.5)), 0.0, 0.0, 0.0)
    if c == CMD_NAV_RALLY_POINT:
        return (0.0, 0.0, 0.0, 0.0)
    return None  # position-free commands (RTL, DO_CHANGE_SPEED): params kept as sent


def expected_readback(it: MissionItem, autopilot: str) -> MissionItem:
    """`it` as `autopilot` returns it after storing it (frames compared modulo INT spelling)."""
    if autopilot == ARDUPILOT:
        params = _ardupilot_params(it)
        positioned = it.frame in GLOBAL_FRAMES and it.command not in (CMD_NAV_RETURN_TO_LAUNCH, CMD_DO_CHANGE_SPEED)
        if not positioned:  # no location stored: zeros, and the zeroed packet's frame 0
            out = replace(it, frame=FRAME_GLOBAL, x=0, y=0, z=0.0)
        elif it.command == CMD_NAV_RALLY_POINT:  # AP_Rally keeps whole metres (int16)
            out = replace(it, z=float(math.trunc(it.z)))
        else:  # int32 centimetres, C++ truncation toward zero of the float32 product
            out = replace(it, z=math.trunc(_f32(_f32(it.z) * 100.0)) / 100.0)
        if it.mission_type != MISSION_TYPE_MISSION:
            # AC_PolyFence_loader and AP_Rally keep no autocontinue: MissionItemProtocol's get_item
            # fills a zeroed packet, so fence and rally items read back with autocontinue 0
            out = replace(out, autocontinue=0)
    elif autopilot == PX4:
        params = _px4_params(it)
        out = replace(it, z=_f32(it.z))
    else:
        return it
    return out if params is None else replace(out, param1=params[0], param2=params[1], param3=params[2],
                                              param4=params[3])
