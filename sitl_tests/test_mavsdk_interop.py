"""MAVSDK (the native mavsdk 4.x binding) as the independent peer, both ways, over real UDP.

MAVSDK's MissionRaw client uploads to and downloads from our mocked vehicle; our uploader
uploads to MAVSDK's MissionRawServer vehicle; MAVSDK's importers read our plan files.
"""

from __future__ import annotations

import math
import socket
import threading
from dataclasses import replace

import pytest

from gcs_planner import mission as m
from gcs_planner.mavlink.link import MissionLink, compare_items
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig

from .helpers import FAST, fence_circles, plan_mission

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.mission_raw.mission_raw import MissionItem as RawItem  # noqa: E402
from mavsdk.plugins.mission_raw.mission_raw import MissionRaw  # noqa: E402
from mavsdk.plugins.mission_raw_server.mission_raw_server import (  # noqa: E402
    MissionRawServer, MissionRawServerResult)

pytestmark = pytest.mark.timeout(60)
_FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3",
           "param4", "x", "y", "z", "mission_type")


def to_raw(it: m.MissionItem) -> RawItem:
    return RawItem(*(getattr(it, f) for f in _FIELDS))


def from_raw(raw: object) -> m.MissionItem:
    return m.MissionItem(*(getattr(raw, f) for f in _FIELDS))


@pytest.fixture
def sdk_factory():
    """Mavsdk instances with console logging silenced, destroyed (threads joined) afterwards."""
    made = []
    mavsdk.log_subscribe(lambda *args: True)

    def make(component_type):
        sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(component_type))
        made.append(sdk)
        return sdk

    yield make
    for sdk in made:
        sdk.destroy()


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def mavsdk_ground(sdk_factory, vehicle: MockVehicle) -> MissionRaw:
    sdk = sdk_factory(mavsdk.ComponentType.GROUND_STATION)
    assert sdk.add_any_connection(f"udpout://127.0.0.1:{vehicle.port}") == mavsdk.ConnectionResult.SUCCESS
    system = sdk.first_autopilot(5.0)
    assert system is not None, "MAVSDK saw no HEARTBEAT from the mocked vehicle"
    return MissionRaw(system)


def test_mavsdk_uploads_to_our_vehicle(sdk_factory):
    items, fence = plan_mission(10), fence_circles()
    with MockVehicle() as vehicle:
        raw = mavsdk_ground(sdk_factory, vehicle)
        raw.upload_mission([to_raw(it) for it in items])
        raw.upload_geofence([to_raw(it) for it in fence])
        assert compare_items(items, vehicle.mission(), skip_home=False) == []
        assert vehicle.mission(m.MISSION_TYPE_FENCE) == fence


def test_mavsdk_downloads_what_we_uploaded(sdk_factory):
    items = plan_mission(10)
    with MockVehicle() as vehicle:
        with MissionLink(vehicle.url, **FAST) as link:
            link.upload(items)
        raw = mavsdk_ground(sdk_factory, vehicle)
        assert [from_raw(r) for r in raw.download_mission()] == list(items)


def test_our_uploader_to_mavsdk_vehicle(sdk_factory):
    items = plan_mission(10)
    port = free_udp_port()
    vehicle = sdk_factory(mavsdk.ComponentType.AUTOPILOT)
    assert vehicle.add_any_connection(f"udpout://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
    server = MissionRawServer(vehicle.server_component())
    received, done = [], threading.Event()

    def incoming(result, plan, _user_data):  # runs on MAVSDK's thread, also for failed transfers
        received.append((result, [from_raw(r) for r in plan.mission_items]))
        done.set()

    server.subscribe_incoming_mission(incoming)
    with MissionLink(f"udpin:127.0.0.1:{port}", item_timeout=0.5, retries=5, connect_timeout=5) as link:
        link.upload(items)
        assert done.wait(5), "MissionRawServer reported no incoming mission"
        result, got = received[-1]
        assert result == MissionRawServerResult.SUCCESS
        assert compare_items(items, got, skip_home=False) == []
        assert link.verify(items) == []  # and MAVSDK serves it back to our download


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_mavsdk_importers_read_our_files(sdk_factory, tmp_path, autopilot):
    """MAVSDK's QGC-plan and Mission-Planner importers agree with our writers to the integer,
    field by field (NaN yaw read from `null`); home at seq 0 for ArduPilot only, as we upload."""
    items = tuple(replace(it, param4=m.YAW_UNCHANGED) if it.seq else it for it in plan_mission(4))
    m.write_plan(tmp_path / "a.plan", m.Mission(items, fence_circles()))
    m.write_waypoints(tmp_path / "a.waypoints", m.Mission(items))
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot=autopilot)) as vehicle:
        raw = mavsdk_ground(sdk_factory, vehicle)
        plan = raw.import_qgroundcontrol_mission(str(tmp_path / "a.plan"))
        imported = [from_raw(r) for r in plan.mission_items]
        expected = items if autopilot == "ardupilot" else items[1:]  # plannedHomePosition only for ArduPilot
        assert compare_items(expected, imported, skip_home=False) == []
        assert [math.isnan(it.param4) for it in imported] == [math.isnan(it.param4) for it in expected]
        assert [(g.command, g.x, g.y, g.param1) for g in plan.geofence_items] == [
            (f.command, f.x, f.y, f.param1) for f in fence_circles()]
        wpl = raw.import_mission_planner_mission(str(tmp_path / "a.waypoints"))
        # for ArduPilot MAVSDK inserts its own home and keeps line 0 (our home) as an item
        got = [from_raw(r) for r in wpl.mission_items][1 if autopilot == "ardupilot" else 0:]
        assert [(g.command, g.x, g.y, g.z) for g in got] == [(it.command, it.x, it.y, it.z) for it in items]
