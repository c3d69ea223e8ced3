"""A real autopilot (ArduPilot or PX4 SITL, named by GCS_SITL_URL) takes and flies the default plan.

Skipped unless GCS_SITL_URL is set; docs/mavlink.md says how to start each SITL. Two steps:

1. upload the default plan (home item only for ArduPilot, decided from the HEARTBEAT), verify
   it against what the autopilot stores (`upload --verify` failed on Copter 4.7 before the
   per-autopilot comparison), upload and verify the threat fence, clear the fence;
2. only with GCS_SITL_ARM=1 (the operator's `--arm`; it arms the simulated vehicle): GUIDED or
   AUTO.MISSION, arm, MAV_CMD_MISSION_START, then every waypoint must be reported by
   MISSION_ITEM_REACHED within GCS_SITL_FLIGHT_S seconds (default 900; ArduPilot's default plan
   took ~4 min at --speedup 10 here).

The plan is GCS_SITL_PLAN (a `gcs-planner plan` output folder) or planned on the spot from
the default scenario (`gcs-planner plan`). SITL must start at the plan's home (`sim_vehicle.py -l LAT,LON,ALT,0`):
the test prints it and refuses to fly if the vehicle's home is more than 50 m away.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs_planner import mission as m
from gcs_planner.mavlink.link import MissionLink
from gcs_planner.mavlink.wire import mavlink

URL = os.environ.get("GCS_SITL_URL")
ROOT = Path(__file__).resolve().parents[1]
FLIGHT_S = float(os.environ.get("GCS_SITL_FLIGHT_S", "900"))
pytestmark = [pytest.mark.timeout(FLIGHT_S + 600),
              pytest.mark.skipif(not URL, reason="GCS_SITL_URL is not set (e.g. tcp:127.0.0.1:5760 for ArduPilot SITL)")]


@pytest.fixture(scope="module")
def default_plan(tmp_path_factory) -> m.Mission:
    folder = os.environ.get("GCS_SITL_PLAN")
    if folder is None:
        folder = tmp_path_factory.mktemp("plan") / "out"
        subprocess.run([sys.executable, "-m", "gcs_planner", "plan", "--out", str(folder), "--quiet"], cwd=ROOT,
                       check=True, timeout=600)
    mission = m.read_mission(folder)
    home = mission.items[0]
    print(f"\nplan home: sim_vehicle.py -v ArduCopter -l {home.lat:.7f},{home.lon:.7f},{home.z:.1f},0 --speedup 10")
    return mission


def _route(link: MissionLink, mission: m.Mission) -> tuple[m.MissionItem, ...]:
    return mission.items if link.wants_home_item else mission.items[1:]


def test_upload_and_verify_on_real_sitl(default_plan):
    with MissionLink(URL, connect_timeout=30) as link:
        route = _route(link, default_plan)
        link.upload(route)
        assert link.verify(route, skip_home=link.wants_home_item) == []
        if default_plan.fence:
            link.upload(default_plan.fence, m.MISSION_TYPE_FENCE)
            assert link.verify(default_plan.fence, m.MISSION_TYPE_FENCE) == []
            link.clear(m.MISSION_TYPE_FENCE)
            assert link.download(m.MISSION_TYPE_FENCE) == []


def _command(conn, target, command: int, *params: float, timeout: float = 5.0) -> int:
    """COMMAND_LONG, answered by its COMMAND_ACK result (MAV_RESULT_FAILED on silence)."""
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(*target, command, 0, *p)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if ack is not None and ack.command == command:
            return ack.result
    return mavlink.MAV_RESULT_FAILED


def _until_accepted(conn, target, what: str, command: int, *params: float, within_s: float = 120.0) -> None:
    """Retry a command until accepted: a fresh SITL refuses to arm until its EKF has converged."""
    deadline = time.monotonic() + within_s
    while (result := _command(conn, target, command, *params)) != mavlink.MAV_RESULT_ACCEPTED:
        assert time.monotonic() < deadline, f"{what} refused: MAV_RESULT {result}"
        time.sleep(2.0)


@pytest.mark.skipif(os.environ.get("GCS_SITL_ARM") != "1", reason="flying needs GCS_SITL_ARM=1 (it arms the SITL vehicle)")
def test_real_sitl_flies_every_waypoint(default_plan):
    with MissionLink(URL, connect_timeout=30) as link:
        route = _route(link, default_plan)
        link.upload(route)
        home = link.home_position(timeout=10)
        plan_home = default_plan.items[0]
        assert home is not None, "the vehicle reports no home (no GPS fix yet?)"
        offset = math.hypot((home.x - plan_home.x) * 1.11e-2, (home.y - plan_home.y) * 1.11e-2
                            * math.cos(math.radians(plan_home.lat)))
        assert offset < 50, f"SITL's home is {offset:.0f} m from the plan's: start it at the printed location"
        conn, target = link._conn, (link.target_system, link.target_component)
        flag = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if link.autopilot == "ardupilot":
            _until_accepted(conn, target, "GUIDED", mavlink.MAV_CMD_DO_SET_MODE, flag, 4)  # Copter GUIDED
            _until_accepted(conn, target, "arming", mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            _until_accepted(conn, target, "AUTO", mavlink.MAV_CMD_DO_SET_MODE, flag, 3)  # Copter AUTO
        else:
            _until_accepted(conn, target, "arming", mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            _until_accepted(conn, target, "AUTO.MISSION", mavlink.MAV_CMD_DO_SET_MODE, flag, 4, 4)  # PX4 AUTO, MISSION
        _until_accepted(conn, target, "MISSION_START", mavlink.MAV_CMD_MISSION_START, 0, 0)
        wanted = {it.seq for it in m.renumber(route, m.MISSION_TYPE_MISSION) if it.command == m.CMD_NAV_WAYPOINT}
        reached: set[int] = set()
        deadline = time.monotonic() + FLIGHT_S
        while not wanted <= reached and time.monotonic() < deadline:
            msg = conn.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=1.0)
            if msg is not None:
                reached.add(msg.seq)
        assert wanted <= reached, f"waypoints never reached within {FLIGHT_S:g} s: {sorted(wanted - reached)}"
