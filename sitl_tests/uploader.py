"""One of the ground stations of the concurrency test: `python -m sitl_tests.uploader URL SYSID START N`.

Uploads its own mission N times (each followed by a verify) from source system SYSID, starting
at wall-clock time START so that two processes overlap, and prints one JSON list of outcomes:
"verified", "differs" (read back something else), "denied" (the vehicle refused: another
station is uploading), "verify refused" (its read-back was refused), or "failed" (other errors).
"""

from __future__ import annotations

import json
import random
import sys
import time

from gcs_planner.errors import LinkError, VehicleRejected
from gcs_planner.mavlink.link import MissionLink
from gcs_planner.mavlink.wire import mavlink

from .helpers import plan_mission


def station_mission(source_system: int):
    """Each station's own mission, told apart by its position (and its length)."""
    return plan_mission(16 + source_system % 4, start=(47.39 + 0.001 * (source_system % 10), 8.54))


def main(url: str, source_system: int, start_at: float, uploads: int) -> list[str]:
    mission = station_mission(source_system)
    pause = random.Random(source_system)  # a station retries after a short, station-specific pause
    outcomes = []
    with MissionLink(url, item_timeout=0.2, retries=10, connect_timeout=15.0, source_system=source_system) as link:
        time.sleep(max(0.0, start_at - time.time()))
        for _ in range(uploads):
            time.sleep(pause.uniform(0.0, 0.15))
            try:
                link.upload(mission)
            except VehicleRejected as exc:
                outcomes.append("denied" if exc.result == mavlink.MAV_MISSION_DENIED else f"failed: {exc}")
                continue
            except LinkError as exc:
                outcomes.append(f"failed: {exc}")
                continue
            try:
                outcomes.append("differs" if link.verify(mission) else "verified")
            except VehicleRejected:
                outcomes.append("verify refused")
            except LinkError as exc:
                outcomes.append(f"verify failed: {exc}")
    return outcomes


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]))))
