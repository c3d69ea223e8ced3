"""What ArduPilot's mission storage does while a mission is uploaded to a vehicle flying it.

The mocked vehicle's download view stays atomic (`MockVehicle`: a list is replaced when its
upload completes, docs/mavlink.md); the flight model flies what ArduPilot's `AP_Mission`
storage holds, which an in-flight upload changes item by item. From ArduPilot's source
(libraries/GCS_MAVLink/MissionItemProtocol.cpp, MissionItemProtocol_Waypoints.cpp,
libraries/AP_Mission/AP_Mission.cpp, AP_Mission_ChangeDetector.cpp, ArduCopter/mode_auto.cpp):

- MISSION_COUNT truncates the stored mission to the new count at once
  (`MissionItemProtocol::handle_mission_count` -> `truncate` -> `AP_Mission::truncate`);
- each MISSION_ITEM_INT is written into storage as it arrives, replacing the item at its seq or
  appending it (`handle_mission_item` -> `replace_item` / `append_item` -> `replace_cmd` /
  `add_cmd`), so a transfer that fails part-way leaves old and new items mixed;
- the navigation command being flown is a copy in RAM: "replacing the current active command will
  have no effect until the command is restarted" (`AP_Mission::replace_cmd`); when it completes,
  `advance_current_nav_cmd` reads the next one from storage, as it is then (old, new or, past a
  truncation, none: the mission completes and Copter holds in AUTO);
- but Copter restarts it: `ModeAuto::run` asks `AP_Mission_ChangeDetector` every loop whether the
  next three navigation commands changed since the mission's last write and, flying a waypoint
  (SubMode::WP), calls `restart_current_nav_cmd` (`set_current_cmd` on the same index: re-read
  from storage, flown from where the vehicle is), saying "Auto mission changed, restarted
  command". Its commands are compared with `memcmp` over partly uninitialised structures, so in
  practice every item written restarts it: measured on Copter 4.7 SITL, one restart per item of a
  21-item in-flight upload, the identical ones included. So the vehicle re-reads its current item
  at each write: the old one until that item is rewritten, the new one after. An item past the
  truncated end cannot be restarted ("... but failed to restart command"): the RAM copy flies on;
- the completed upload changes nothing that runs (`MissionItemProtocol_Waypoints::complete` only
  says "Flight plan received" and logs the mission): the current item stays what it was until a
  MISSION_SET_CURRENT / MAV_CMD_DO_SET_MISSION_CURRENT restarts navigation at the given item
  (`AP_Mission::set_current_cmd` while running -> `advance_current_nav_cmd(index)`, from where the
  vehicle is).

`FlightModel` keeps its current target while `items` change (that is the RAM copy) and restarts
it on each write as Copter does; these functions say what the storage holds after each step.
"""

from __future__ import annotations

from ..mission.items import MissionItem

UPLOAD_DONE_TEXT = "Flight plan received"  # MissionItemProtocol_Waypoints::complete's STATUSTEXT
RESTARTED_TEXT = "Auto mission changed, restarted command"  # ArduCopter ModeAuto::run
RESTART_FAILED_TEXT = "Auto mission changed but failed to restart command"


def truncated(stored: tuple[MissionItem, ...], count: int) -> tuple[MissionItem, ...]:
    """The storage after MISSION_COUNT `count` (AP_Mission::truncate: only ever shorter)."""
    return stored[:count]


def written(stored: tuple[MissionItem, ...], item: MissionItem) -> tuple[MissionItem, ...]:
    """The storage after one uploaded item: replaced at its seq, or appended at the end (an item
    beyond the end is refused by the protocol before it gets here)."""
    seq = item.seq
    if seq < len(stored):
        return (*stored[:seq], item, *stored[seq + 1:])
    return (*stored, item)
