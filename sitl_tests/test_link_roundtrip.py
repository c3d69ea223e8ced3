"""Upload, download, clear and set-current against the mocked vehicle over real UDP and TCP."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from gcs_planner import mission as m
from gcs_planner.errors import BadConnectionString, InputError, LinkError
from gcs_planner.mavlink.link import MissionLink, compare_items, open_connection
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig

from .helpers import FAST, TRANSPORTS, fence_circles, plan_mission

pytestmark = pytest.mark.timeout(60)


@pytest.mark.parametrize("listen", TRANSPORTS)
def test_plan_upload_reads_back_equal(listen):
    items = plan_mission()
    with MockVehicle(listen) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        assert (link.target_system, link.target_component) == (1, 1)
        link.upload(items)
        assert link.download() == list(items)
        assert link.verify(items) == []
        assert vehicle.mission() == items


@pytest.mark.parametrize("listen", TRANSPORTS)
def test_fence_and_rally_are_separate_lists(listen):
    items, fence = plan_mission(3), fence_circles()
    rally = (m.MissionItem.at(0, m.CMD_NAV_RALLY_POINT, 47.397, 8.545, 25.0, mission_type=m.MISSION_TYPE_RALLY),)
    with MockVehicle(listen) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        link.upload(items)
        link.upload(fence, m.MISSION_TYPE_FENCE)
        link.upload(rally, m.MISSION_TYPE_RALLY)
        assert link.download(m.MISSION_TYPE_FENCE) == list(fence)
        assert link.download(m.MISSION_TYPE_RALLY) == list(rally)
        assert link.download() == list(items)
        link.clear(m.MISSION_TYPE_FENCE)
        assert link.download(m.MISSION_TYPE_FENCE) == []
        assert link.download() == list(items)
        link.clear(m.MISSION_TYPE_ALL)
        assert link.download() == [] and link.download(m.MISSION_TYPE_RALLY) == []


def test_legacy_mission_request_is_answered():
    """ArduPilot asks with MISSION_REQUEST during uploads; we answer with MISSION_ITEM_INT."""
    items = plan_mission(5)
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(request_int=False)) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        link.upload(items)
        assert vehicle.mission() == items


def test_non_int_frames_are_accepted_and_verify_ignores_the_spelling():
    """MAVProxy sends frame 3 inside MISSION_ITEM_INT; ArduPilot reads 6 back as 3."""
    items = plan_mission(3)
    plain = tuple(replace(it, frame=m.plain_frame(it.frame)) for it in items)
    with MockVehicle() as vehicle, MissionLink(vehicle.url, **FAST) as link:
        link.upload(plain)
        assert [it.frame for it in vehicle.mission()][:2] == [m.FRAME_GLOBAL, m.FRAME_GLOBAL_RELATIVE_ALT]
        assert link.verify(items) == []


def test_verify_reports_each_difference():
    items = plan_mission(3)
    changed = list(items)
    changed[2] = replace(items[2], x=items[2].x + 1, z=items[2].z + 0.5)
    with MockVehicle() as vehicle, MissionLink(vehicle.url, **FAST) as link:
        link.upload(changed)
        diffs = link.verify(items)
    assert diffs == [f"item 2: position {items[2].x + 1},{items[2].y}, sent {items[2].x},{items[2].y} (1e-7 deg)",
                     f"item 2: altitude {items[2].z + 0.5:.3f} m, sent {items[2].z:.3f} m"]
    assert compare_items(items, items[:-1]) == [f"vehicle holds {len(items) - 1} items, {len(items)} were sent"]


def test_verify_skips_home_the_vehicle_rewrote():
    items = plan_mission(2)
    with MockVehicle() as vehicle, MissionLink(vehicle.url, **FAST) as link:
        vehicle.load((replace(items[0], x=items[0].x + 500),) + items[1:])
        assert link.verify(items) == []


def test_set_current_and_out_of_range():
    items = plan_mission(4)
    with MockVehicle() as vehicle, MissionLink(vehicle.url, **FAST) as link:
        link.upload(items)
        link.set_current(3)
        assert vehicle.current_seq == 3
        with pytest.raises(LinkError, match="vehicle refused item 99 as current: MAV_RESULT_DENIED"):
            link.set_current(99, timeout=2)


def test_empty_upload_clears_the_list():
    with MockVehicle() as vehicle, MissionLink(vehicle.url, **FAST) as link:
        vehicle.load(plan_mission(2))
        link.upload([])
        assert vehicle.mission() == ()


def test_no_vehicle_is_a_clear_error():
    with MockVehicle() as vehicle:
        url = vehicle.url
    with pytest.raises(LinkError, match=r"no HEARTBEAT from a vehicle on udpout:127\.0\.0\.1:\d+ within 0.3 s"):
        MissionLink(url, connect_timeout=0.3)


def test_tcp_vehicle_gone_is_a_clear_error():
    with pytest.raises(LinkError, match="cannot open tcp:127.0.0.1:1"):
        MissionLink("tcp:127.0.0.1:1", connect_timeout=0.3)
    vehicle = MockVehicle("tcpin:127.0.0.1:0").start()
    with MissionLink(vehicle.url, **FAST) as link:
        vehicle.stop()
        with pytest.raises(LinkError, match="closed the connection|no MISSION_COUNT"):
            link.download(timeout=2)


def test_unsupported_connection_string():
    """Core names the parameter (`connection`); the CLI renames it to --connect (test_cli_link)."""
    with pytest.raises(BadConnectionString, match="^connection: unsupported connection string 'bluetooth:x'"):
        open_connection("bluetooth:x")
    with pytest.raises(BadConnectionString, match="^connection: udpin:127.0.0.1:99999"):
        open_connection("udpin:127.0.0.1:99999")


def test_missing_serial_device_is_a_link_error():
    with pytest.raises(LinkError, match="cannot open /dev/ttyNOPE,57600"):
        open_connection("/dev/ttyNOPE,57600")


def test_mavlink2_even_if_pymavlink_was_imported_first():
    """Another module importing pymavlink in v1 first must not turn our link into MAVLink 1."""
    code = ("from pymavlink import mavutil; assert mavutil.mavlink.WIRE_PROTOCOL_VERSION == '1.0'; "
            "from gcs_planner.mavlink.wire import mavlink; assert mavlink.WIRE_PROTOCOL_VERSION == '2.0'; "
            "from gcs_planner.mavlink.link import open_connection; "
            "c = open_connection('udpout:127.0.0.1:9'); assert c.WIRE_PROTOCOL_VERSION == '2.0' and '.v20.' in type(c.mav).__module__; c.close()")
    env = {k: v for k, v in os.environ.items() if k != "MAVLINK20"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60,
                          cwd=Path(__file__).resolve().parents[1])
    assert proc.returncode == 0, proc.stderr
