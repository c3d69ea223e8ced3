"""What the ground side and the mocked vehicle share about the mission protocol's messages.

One conversion each way between `MissionItem` and the wire, so a float `MISSION_ITEM` from a
legacy peer and a `MISSION_ITEM_INT` decode to the same item, and one naming of results, so a
vehicle's refusal reads as `MAV_MISSION_NO_SPACE (...)` rather than a bare number.
"""

from __future__ import annotations

import math
from typing import Any

from ..mission.items import MissionItem, coordinate_scale, plain_frame
from .wire import mavlink, mavutil

REQUEST_TYPES = ("MISSION_REQUEST_INT", "MISSION_REQUEST")
EARTH_RADIUS_M = 6378137.0  # ArduPilot's RADIUS_OF_EARTH (the WGS84 semi-major axis)
COPTER_MODES = {name: number for number, name in mavutil.mode_mapping_acm.items()}  # ArduCopter custom modes
ITEM_TYPES = ("MISSION_ITEM_INT", "MISSION_ITEM")


def send_item(mav: Any, target: tuple[int, int], item: MissionItem) -> None:
    """Send one item as MISSION_ITEM_INT: the answer to both REQUEST_INT and legacy REQUEST."""
    mav.mission_item_int_send(*target, item.seq, item.frame, item.command, item.current,
                              item.autocontinue, item.param1, item.param2, item.param3,
                              item.param4, item.x, item.y, item.z, item.mission_type)


def send_float_item(mav: Any, target: tuple[int, int], item: MissionItem) -> None:
    """Send one item as legacy float MISSION_ITEM (for peers that ask with MISSION_REQUEST)."""
    scale = coordinate_scale(item.frame)
    mav.mission_item_send(*target, item.seq, plain_frame(item.frame), item.command, item.current,
                          item.autocontinue, item.param1, item.param2, item.param3,
                          item.param4, item.x / scale, item.y / scale, item.z, item.mission_type)


def item_from_message(msg: Any) -> MissionItem:
    """MISSION_ITEM_INT as is; float MISSION_ITEM with x/y scaled back to integers."""
    scale = 1.0 if msg.get_type() == "MISSION_ITEM_INT" else coordinate_scale(msg.frame)
    return MissionItem(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue,
                       msg.param1, msg.param2, msg.param3, msg.param4,
                       round(msg.x * scale), round(msg.y * scale), msg.z, msg.mission_type)


def distance_ne(lat0: float, lon0: float, lat1: float, lon1: float) -> tuple[float, float]:
    """North and east metres from point 0 to point 1, scaled at their mean latitude (ArduPilot's
    `Location::get_distance_NE`): how the flight model steers and the ground side shows progress."""
    north = math.radians(lat1 - lat0) * EARTH_RADIUS_M
    east = math.radians(lon1 - lon0) * EARTH_RADIUS_M * math.cos(math.radians(0.5 * (lat0 + lat1)))
    return north, east


def result_name(code: int) -> str:
    """`MAV_MISSION_NO_SPACE (Not enough space left...)` for a MAV_MISSION_RESULT code."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(code)
    if entry is None:
        return f"unknown mission result {code}"
    return f"{entry.name} ({entry.description.rstrip('.')})" if entry.description else entry.name
