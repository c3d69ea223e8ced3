"""The mission data model: MAVLink mission items, frames, commands and mission types.

A `MissionItem` mirrors MAVLink's `MISSION_ITEM_INT` field for field, so the link can put it on
the wire unchanged and tests can compare what the vehicle returns with what was sent. A
`Mission` holds the three lists a vehicle keeps apart (mission, fence, rally), because the
MAVLink mission protocol transfers each with its own `mission_type`.

The file formats that carry these items are in `mission.files`.

This module imports no pymavlink: the MAVLink 2 switch must happen before pymavlink's first
import (see `gcs_planner.mavlink.wire`), and file handling has no business deciding that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Iterable, Sequence

from ..errors import InputError


__all__ = [
    "FRAME_GLOBAL",
    "FRAME_MISSION",
    "FRAME_GLOBAL_RELATIVE_ALT",
    "FRAME_GLOBAL_INT",
    "FRAME_GLOBAL_RELATIVE_ALT_INT",
    "FRAME_GLOBAL_TERRAIN_ALT",
    "FRAME_GLOBAL_TERRAIN_ALT_INT",
    "GLOBAL_FRAMES",
    "AltFrame",
    "POSITION_FREE_COMMANDS",
    "YAW_UNCHANGED",
    "MISSION_TYPE_MISSION",
    "MISSION_TYPE_FENCE",
    "MISSION_TYPE_RALLY",
    "MISSION_TYPE_ALL",
    "MISSION_TYPE_NAMES",
    "CMD_NAV_WAYPOINT",
    "CMD_NAV_LOITER_UNLIM",
    "CMD_NAV_LOITER_TURNS",
    "CMD_NAV_LOITER_TIME",
    "CMD_NAV_RETURN_TO_LAUNCH",
    "CMD_NAV_LAND",
    "CMD_NAV_TAKEOFF",
    "CMD_DO_CHANGE_SPEED",
    "SPEED_TYPE_GROUND",
    "SPEED_TYPE_CLIMB",
    "CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION",
    "CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION",
    "CMD_NAV_FENCE_CIRCLE_INCLUSION",
    "CMD_NAV_FENCE_CIRCLE_EXCLUSION",
    "CMD_NAV_RALLY_POINT",
    "FENCE_CIRCLES",
    "FENCE_POLYGONS",
    "parse_choice",
    "plain_frame",
    "coordinate_scale",
    "MissionItem",
    "home_item",
    "Mission",
    "renumber",
]

# MAV_FRAME values (common.xml). The *_INT frames (5, 6, 11) are deprecated spellings of 0, 3, 10:
# MISSION_ITEM_INT already says the coordinates are integers. We write 0/3/10 everywhere (wire
# and files, as QGC and MAVProxy do) and accept 5/6/11 when reading (PX4 answers with them).
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11
_PLAIN_OF_FRAME = {FRAME_GLOBAL_INT: FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT_INT: FRAME_GLOBAL_RELATIVE_ALT,
                   FRAME_GLOBAL_TERRAIN_ALT_INT: FRAME_GLOBAL_TERRAIN_ALT}
GLOBAL_FRAMES = frozenset(_PLAIN_OF_FRAME) | frozenset(_PLAIN_OF_FRAME.values())
_MAV_FRAME_OF = {"amsl": FRAME_GLOBAL, "relative": FRAME_GLOBAL_RELATIVE_ALT, "terrain": FRAME_GLOBAL_TERRAIN_ALT}
_ALT_FRAME_OF = {frame: name for name, frame in _MAV_FRAME_OF.items()}

# MAV_MISSION_TYPE values.
MISSION_TYPE_MISSION = 0
MISSION_TYPE_FENCE = 1
MISSION_TYPE_RALLY = 2
MISSION_TYPE_ALL = 255
MISSION_TYPE_NAMES = {MISSION_TYPE_MISSION: "mission", MISSION_TYPE_FENCE: "fence",
                      MISSION_TYPE_RALLY: "rally", MISSION_TYPE_ALL: "all"}

# MAV_CMD values used by the planner and the fence.
CMD_NAV_WAYPOINT = 16
CMD_NAV_LOITER_UNLIM = 17
CMD_NAV_LOITER_TURNS = 18
CMD_NAV_LOITER_TIME = 19
CMD_NAV_RETURN_TO_LAUNCH = 20
CMD_NAV_LAND = 21
CMD_NAV_TAKEOFF = 22
CMD_DO_CHANGE_SPEED = 178
CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
CMD_NAV_FENCE_CIRCLE_INCLUSION = 5003
CMD_NAV_FENCE_CIRCLE_EXCLUSION = 5004
CMD_NAV_RALLY_POINT = 5100
FENCE_CIRCLES = (CMD_NAV_FENCE_CIRCLE_INCLUSION, CMD_NAV_FENCE_CIRCLE_EXCLUSION)
FENCE_POLYGONS = (CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
# Commands without a position: sent in MAV_FRAME_MISSION, as QGC does (PX4 refuses them in a
# global frame with MAV_MISSION_UNSUPPORTED).
POSITION_FREE_COMMANDS = frozenset({CMD_NAV_RETURN_TO_LAUNCH, CMD_DO_CHANGE_SPEED})
# DO_CHANGE_SPEED param1 (SPEED_TYPE): ArduPilot Copter and PX4 take 0/1 as horizontal speed.
SPEED_TYPE_GROUND = 1
SPEED_TYPE_CLIMB = 2
# param4 of NAV_WAYPOINT / TAKEOFF / LAND: NaN keeps the vehicle's yaw mode (a 0 would point
# a PX4 multicopter north at every waypoint); QGC writes it as null in `.plan`.
YAW_UNCHANGED = math.nan


class AltFrame(StrEnum):
    """What a global item's altitude is measured from; the value is the name the CLI and files use."""

    AMSL = "amsl"
    RELATIVE = "relative"  # above home
    TERRAIN = "terrain"  # above the ground under the item

    @property
    def mav_frame(self) -> int:
        """The MAV_FRAME we write for it (the plain spelling, not the deprecated *_INT one)."""
        return _MAV_FRAME_OF[self]

    @classmethod
    def of_mav(cls, frame: int) -> AltFrame | None:
        """The altitude frame of a MAV_FRAME in either spelling; None for a frame without one."""
        name = _ALT_FRAME_OF.get(plain_frame(frame))
        return None if name is None else cls(name)

    @classmethod
    def parse(cls, value: str | AltFrame, field: str = "alt_frame") -> AltFrame:
        """The member named `value`; InputError naming `field` and the choices otherwise."""
        return parse_choice(cls, value, field)

    def to_amsl(self, z: float, *, home_amsl: float, ground_amsl: float) -> float:
        """Metres AMSL of an altitude `z` in this frame, home and the ground under the item being known."""
        if self is AltFrame.AMSL:
            return z
        return z + (home_amsl if self is AltFrame.RELATIVE else ground_amsl)


def parse_choice(enum: type, value: object, field: str):
    """`enum(value)`, or InputError naming `field`, the value and the choices, in declaration order."""
    try:
        return enum(value)
    except ValueError:
        raise InputError(None, field, f"unknown value {value!r}; expected one of {', '.join(enum)}") from None


def plain_frame(frame: int) -> int:
    """0/3/10 for a global frame in either spelling (others unchanged): the form we store,
    write and compare."""
    return _PLAIN_OF_FRAME.get(frame, frame)


def coordinate_scale(frame: int) -> float:
    """Factor between MISSION_ITEM_INT's integer x/y and the float in MISSION_ITEM/files.

    Global frames carry degrees x 1e7; local frames metres x 1e4; the MISSION frame carries
    param5/6 as plain integers.
    """
    if frame in GLOBAL_FRAMES:
        return 1e7
    return 1.0 if frame == FRAME_MISSION else 1e4


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item, the fields of `MISSION_ITEM_INT` in their wire order.

    `x`/`y` are integers: for global frames latitude/longitude in degrees x 1e7 (use
    `MissionItem.at` to build from degrees). `z` is the altitude in metres in the frame's
    reference (AMSL, relative to home, or above terrain). Only `seq`, `frame` and `command`
    are required; a fence circle is e.g.
    `MissionItem.at(i, CMD_NAV_FENCE_CIRCLE_EXCLUSION, lat, lon, 0.0, frame=FRAME_GLOBAL_INT,
    params=(radius_m,), mission_type=MISSION_TYPE_FENCE)`.
    """

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = MISSION_TYPE_MISSION

    @classmethod
    def at(cls, seq: int, command: int, lat_deg: float, lon_deg: float, alt_m: float, *,
           frame: int = FRAME_GLOBAL_RELATIVE_ALT, params: Sequence[float] = (),
           mission_type: int = MISSION_TYPE_MISSION, current: int = 0) -> MissionItem:
        """An item at a position in degrees; `params` fills param1..param4 from the left."""
        p = [float(v) for v in params] + [0.0] * (4 - len(params))
        return cls(seq=seq, frame=frame, command=command, current=current, param1=p[0],
                   param2=p[1], param3=p[2], param4=p[3], x=round(lat_deg * 1e7),
                   y=round(lon_deg * 1e7), z=float(alt_m), mission_type=mission_type)

    @property
    def params(self) -> tuple[float, float, float, float]:
        return (self.param1, self.param2, self.param3, self.param4)

    @property
    def lat(self) -> float:
        """x as a float in the frame's units (degrees for global frames)."""
        return self.x / coordinate_scale(self.frame)

    @property
    def lon(self) -> float:
        return self.y / coordinate_scale(self.frame)


def home_item(lat_deg: float, lon_deg: float, alt_amsl_m: float) -> MissionItem:
    """Item 0 as ArduPilot, Mission Planner and QGC's plannedHomePosition expect it."""
    return MissionItem.at(0, CMD_NAV_WAYPOINT, lat_deg, lon_deg, alt_amsl_m, frame=FRAME_GLOBAL, current=1)


@dataclass(frozen=True)
class Mission:
    """What goes to a vehicle: the mission (item 0 is home, as ArduPilot and QGC WPL expect; the
    link leaves it out for PX4, and a download from PX4 puts the vehicle's HOME_POSITION there),
    and optionally the geofence and rally points, each numbered from seq 0 in its own list."""

    items: tuple[MissionItem, ...]
    fence: tuple[MissionItem, ...] = field(default=())
    rally: tuple[MissionItem, ...] = field(default=())

    def of_type(self, mission_type: int) -> tuple[MissionItem, ...]:
        """The list transferred with this MAV_MISSION_TYPE."""
        return {MISSION_TYPE_MISSION: self.items, MISSION_TYPE_FENCE: self.fence,
                MISSION_TYPE_RALLY: self.rally}[mission_type]


def renumber(items: Iterable[MissionItem], mission_type: int) -> tuple[MissionItem, ...]:
    """Items with seq 0..n-1 and the given mission type: how a list must be before upload."""
    return tuple(replace(it, seq=i, mission_type=mission_type) for i, it in enumerate(items))
