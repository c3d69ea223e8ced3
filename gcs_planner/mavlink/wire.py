"""pymavlink in MAVLink 2, for every module of ours that touches the wire.

pymavlink picks MAVLink 1 or 2 from the `MAVLINK20` environment variable when `mavutil` is
first imported, and in v1 the `*_send` helpers lose `mission_type` (a 15th positional argument
silently becomes `force_mavlink1`). Importing `mavutil` and `mavlink` from here guarantees v2
even if something imported pymavlink earlier: the dialect is then reloaded in v2.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # noqa: E402

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":
    mavutil.set_dialect(mavutil.current_dialect)

mavlink = mavutil.mavlink

__all__ = ["mavutil", "mavlink"]
