"""Our upload against the mocked vehicle in ArduPilot and in PX4 mode, each item compared field
by field with values worked out by hand from AP_Mission / PX4's mission storage; the HEARTBEAT
deciding home; downloads from each keeping every item; and the CLI conventions of MAVProxy and
QGC users (source ids, other tools' URLs, JSON errors). The CLI runs in-process (`main`)."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import geojson
import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.cli import main
from gcs_planner.errors import VehicleRejected
from gcs_planner.mavlink.link import ListLeftUnknown, MissionLink, compare_items
from gcs_planner.sim.mock_firmware import CMAC_HOME
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig
from gcs_planner.mavlink.wire import mavlink
from gcs_planner.mission.build import path_to_mission
from gcs_planner.world.loader import load_scenario

from .helpers import FAST, fence_circles

pytestmark = pytest.mark.timeout(60)
CLI_FAST = ["--item-timeout", "0.05", "--retries", "10"]
NAN = math.nan
LAT, LON = -35.3632621, 149.1652374
PX4_HOME = (47.3977419, 8.5455938, 488.123)


def default_mission() -> m.Mission:
    """The default scenario's mission along a 14-point straight path (what `plan` uploads)."""
    from pathlib import Path

    s = load_scenario(Path(__file__).resolve().parents[1] / "gcs_planner" / "data" / "scenarios" / "default.toml")
    W = np.linspace(s.start, s.goal, 14)
    return path_to_mission(s, W)


def hand_mission() -> tuple[m.MissionItem, ...]:
    """Home, takeoff (min pitch 15), two waypoints (hold 2.7 s, radius 3, pass-by 4, yaw NaN and
    -90), land (yaw NaN), DO_CHANGE_SPEED, RTL; awkward altitudes to see the centimetre rounding."""
    at = m.MissionItem.at
    return (m.home_item(LAT, LON, 500.0),
            at(1, 22, LAT, LON, 30.257, params=(15.0, 0, 0, NAN)),
            at(2, 16, LAT + 1e-4, LON, 35.256, params=(2.7, 3.0, 4.0, NAN)),
            at(3, 16, LAT + 2e-4, LON, -1.999, params=(0.0, 0.0, 0.0, -90.0)),
            at(4, 21, LAT + 3e-4, LON, 0.0, params=(0.0, 0.0, 0.0, NAN)),
            m.MissionItem(5, m.FRAME_MISSION, 178, param1=1.0, param2=8.0, param3=-1.0),
            m.MissionItem(6, m.FRAME_MISSION, 20))


def fields(it: m.MissionItem) -> tuple:
    """Every field, NaN as the string 'nan' so that tuples compare."""
    return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in
                 (it.seq, it.frame, it.command, it.current, it.autocontinue, *it.params, it.x, it.y, it.z))


def test_ardupilot_mode_stores_what_ap_mission_keeps():
    items = hand_mission()
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="ardupilot")) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        assert (link.autopilot, link.wants_home_item) == ("ardupilot", True)
        link.upload(items)
        got = link.download()
        assert link.verify(items) == []
    x, y = round(LAT * 1e7), round(LON * 1e7)
    f32 = lambda v: float(np.float32(v))  # noqa: E731
    assert [fields(it) for it in got] == [
        (0, 0, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, round(CMAC_HOME[0] * 1e7), round(CMAC_HOME[1] * 1e7), f32(584.09)),
        (1, 3, 22, 0, 1, 15.0, 0.0, 0.0, 0.0, x, y, f32(30.25)),  # min pitch kept; NaN yaw -> 0; cm truncated
        (2, 3, 16, 0, 1, 2.0, 0.0, 0.0, 0.0, x + 1000, y, f32(35.25)),  # copter: whole-second delay only
        (3, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, x + 2000, y, f32(-1.99)),  # truncation toward zero
        (4, 3, 21, 0, 1, 0.0, 0.0, 0.0, 1.0, x + 3000, y, 0.0),  # param4: a loiter direction, +1
        (5, 0, 178, 0, 1, 1.0, 8.0, -1.0, 0.0, 0, 0, 0.0),
        (6, 0, 20, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0)]


def test_verify_of_the_default_mission_on_ardupilot_compares_what_it_keeps():
    """The false failure of a real Copter 4.7 ('item 16: param4 1, sent 0'), now on the mock."""
    items = default_mission().items
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="ardupilot")) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        link.upload(items)
        assert link.verify(items) == []
        raw = compare_items(items, link.download())  # as if every field were kept
    assert f"item {len(items) - 1}: param4 1, sent nan" in raw


def test_ardupilot_mode_refuses_nan_outside_param4():
    bad = (m.home_item(LAT, LON, 500.0), m.MissionItem.at(1, 16, LAT, LON, 30.0, params=(NAN,)))
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="ardupilot")) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        with pytest.raises(ListLeftUnknown) as err:  # refused at item 1, after home was taken
            link.upload(bad)
    assert isinstance(err.value.cause, VehicleRejected) and err.value.cause.result == mavlink.MAV_MISSION_INVALID_PARAM1


def test_px4_mode_stores_what_mission_item_s_keeps():
    items = m.renumber(hand_mission()[1:], m.MISSION_TYPE_MISSION)  # PX4 gets no home item
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="px4", home=PX4_HOME)) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        assert (link.autopilot, link.wants_home_item) == ("px4", False)
        link.upload(items)
        got = link.download()
        assert link.verify(items, skip_home=False) == []
        home = link.home_position()
    x, y = round(LAT * 1e7), round(LON * 1e7)
    f32 = lambda v: float(np.float32(v))  # noqa: E731
    assert [fields(it) for it in got] == [
        (0, 6, 22, 0, 1, 0.0, 0.0, 0.0, "nan", x, y, f32(30.257)),  # min pitch dropped, NaN yaw kept
        (1, 6, 16, 0, 1, f32(2.7), 3.0, 0.0, "nan", x + 1000, y, f32(35.256)),  # pass-by radius dropped
        (2, 6, 16, 0, 1, 0.0, 0.0, 0.0, 270.0, x + 2000, y, f32(-1.999)),  # yaw wrapped to [0, 360)
        (3, 6, 21, 0, 1, 0.0, 0.0, 0.0, "nan", x + 3000, y, 0.0),
        (4, 2, 178, 0, 1, 1.0, 8.0, -1.0, 0.0, 0, 0, 0.0),
        (5, 2, 20, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0)]
    assert fields(home) == (0, 0, 16, 1, 1, 0.0, 0.0, 0.0, 0.0, 473977419, 85455938, 488.123)


@pytest.mark.parametrize("item, result", [
    (m.MissionItem.at(0, 16, LAT, LON, 30.0, frame=m.FRAME_GLOBAL_TERRAIN_ALT), "MAV_MISSION_UNSUPPORTED_FRAME"),
    (m.MissionItem(0, m.FRAME_GLOBAL_RELATIVE_ALT, 20), "MAV_MISSION_UNSUPPORTED")])
def test_px4_mode_refuses_what_px4_refuses(item, result):
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="px4")) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        with pytest.raises(VehicleRejected) as err:
            link.upload((item,))
    assert err.value.result == getattr(mavlink, result)


def test_the_link_ignores_answers_addressed_to_another_ground_station():
    """A refusal addressed to another system, or to another component of ours, is not ours."""

    class Crowded(MockVehicle):
        def _on_mission_count(self, msg, peer):
            for other in ((200, 190), (peer[0], 42)):
                self.mav.mission_ack_send(*other, mavlink.MAV_MISSION_DENIED, msg.mission_type)
                self.mav.mission_request_int_send(*other, 3, msg.mission_type)
            super()._on_mission_count(msg, peer)

    items = hand_mission()
    with Crowded() as vehicle, MissionLink(vehicle.url, **FAST) as link:
        link.upload(items)
        assert compare_items(items, vehicle.mission(), skip_home=False) == []


def test_source_ids_are_ours_on_the_wire():
    seen = []

    class Recording(MockVehicle):
        def _on_mission_count(self, msg, peer):
            seen.append(peer)
            super()._on_mission_count(msg, peer)

    with Recording() as vehicle, MissionLink(vehicle.url, source_system=42, source_component=77, **FAST) as link:
        link.upload(hand_mission())
    assert seen == [(42, 77)]


# ------------------------------------------------------------------ the CLI, in-process


def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_upload_to_px4_leaves_home_out_by_itself(capsys, tmp_path):
    path = tmp_path / "m.plan"
    m.write_plan(path, default_mission())
    n = len(default_mission().items)
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="px4")) as vehicle:
        code, out, err = cli(capsys, "upload", str(path), "--connect", vehicle.url, "--verify", "--json", *CLI_FAST)
        assert code == 0, err
        assert json.loads(out)["home_sent"] is False and json.loads(out)["uploaded"]["mission"] == n - 1
        assert [it.command for it in vehicle.mission()[:2]] == [22, 16]
        code, out, err = cli(capsys, "upload", str(path), "--connect", vehicle.url, "--no-skip-home", "--json",
                             *CLI_FAST)
        assert code == 0 and len(vehicle.mission()) == n  # the override still sends it


def test_upload_verify_to_ardupilot_passes(capsys, tmp_path):
    path = tmp_path / "m.waypoints"
    m.write_waypoints(path, default_mission())
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="ardupilot")) as vehicle:
        code, out, err = cli(capsys, "upload", str(path), "--connect", vehicle.url, "--verify", *CLI_FAST)
    assert code == 0, err


@pytest.mark.parametrize("autopilot, home", [("px4", PX4_HOME), ("ardupilot", CMAC_HOME)])
def test_download_keeps_every_item_and_takes_home_from_the_vehicle(capsys, tmp_path, autopilot, home):
    """PX4: seq 0 is a 30 m takeoff, never home; home is its HOME_POSITION. ArduPilot: seq 0."""
    route = hand_mission()[1:5]
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot=autopilot, home=home)) as vehicle:
        with MissionLink(vehicle.url, **FAST) as link:
            link.upload(route if autopilot == "px4" else (m.home_item(0, 0, 0), *route))
        for suffix in ("plan", "waypoints", "geojson"):
            code, _, err = cli(capsys, "download", "--connect", vehicle.url, "--out", str(tmp_path / f"d.{suffix}"),
                               *CLI_FAST)
            assert code == 0, err
    plan = json.loads((tmp_path / "d.plan").read_text())["mission"]
    assert plan["plannedHomePosition"] == pytest.approx(list(home), abs=1e-3)
    assert [it["command"] for it in plan["items"]] == [22, 16, 16, 21]
    assert plan["items"][0]["params"][6] == pytest.approx(30.257 if autopilot == "px4" else 30.25, abs=1e-4)
    back = m.read_mission(tmp_path / "d.waypoints")
    assert [it.command for it in back.items] == [16, 22, 16, 16, 21]
    assert geojson.loads((tmp_path / "d.geojson").read_text()).is_valid


@pytest.mark.parametrize("count", [0, 1, 6])
def test_downloads_of_0_1_and_many_items_are_valid_geojson(capsys, tmp_path, count):
    with MockVehicle() as vehicle:
        vehicle.load(hand_mission()[:count])
        code, _, err = cli(capsys, "download", "--connect", vehicle.url, "--out", str(tmp_path / "d.geojson"), *CLI_FAST)
    assert code == 0, err
    doc = geojson.loads((tmp_path / "d.geojson").read_text())
    assert doc.is_valid, doc.errors()
    assert len([f for f in doc["features"] if f["properties"]["kind"] in ("home", "item")]) == min(count, 5)


@pytest.mark.parametrize("url, hint", [("udpin://0.0.0.0:14550", "'udpin:0.0.0.0:14550'"),
                                       ("udp://:14550", "'udpin:0.0.0.0:14550'"),
                                       ("tcp://127.0.0.1:5760", "'tcp:127.0.0.1:5760'"),
                                       ("serial:///dev/ttyUSB0:57600", "'/dev/ttyUSB0,57600'")])
def test_another_tools_url_is_refused_with_the_pymavlink_spelling(capsys, url, hint):
    code, out, err = cli(capsys, "clear", "--connect", url)
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [f"gcs-planner: error: --connect: {url!r} is another tool's URL form; "
                                        f"pymavlink spells it {hint}"]


@pytest.mark.parametrize("args, code, flag", [
    (["clear", "--connect", "udp://:14550", "--json"], 2, "--connect"),
    (["clear", "--connect", "udpout:127.0.0.1:9", "--source-system", "0", "--json"], 2, "--source-system"),
    (["clear", "--connect", "/dev/ttyUSB0,57600", "--baud", "115200", "--json"], 2, "--baud"),
    (["evaluate", "no-such.toml", "p.json", "--json"], 2, "no-such.toml"),
    (["clear", "--connect", "udpout:127.0.0.1:9", "--timeout", "0.3", "--json"], 3, "no HEARTBEAT")])
def test_json_errors_on_stdout_for_every_verb(capsys, args, code, flag):
    got, out, err = cli(capsys, *args)
    assert got == code
    body = json.loads(out)
    assert body["exit"] == code and flag in body["error"] and set(body) == {"error", "exit"}
    assert err.startswith("gcs-planner: error: ")


def test_ardupilot_mode_keeps_fence_and_rally_as_ardupilot_does():
    """Fence and rally items read back with autocontinue 0 (MissionItemProtocol's zeroed packet,
    measured on Copter 4.7 SITL), rally altitudes in whole metres; verify expects exactly that."""
    fence = tuple(m.MissionItem.at(i, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, LAT + 0.001 * i, LON, 0.0, frame=m.FRAME_GLOBAL,
                                   params=(50.5,), mission_type=m.MISSION_TYPE_FENCE) for i in range(2))
    rally = (m.MissionItem.at(0, m.CMD_NAV_RALLY_POINT, LAT, LON + 0.001, 60.75, mission_type=m.MISSION_TYPE_RALLY),)
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="ardupilot")) as vehicle, \
            MissionLink(vehicle.url, **FAST) as link:
        link.upload(fence, m.MISSION_TYPE_FENCE)
        link.upload(rally, m.MISSION_TYPE_RALLY)
        assert [it.autocontinue for it in link.download(m.MISSION_TYPE_FENCE)] == [0, 0]
        (point,) = link.download(m.MISSION_TYPE_RALLY)
        assert (point.autocontinue, point.z, point.frame) == (0, 60.0, m.FRAME_GLOBAL_RELATIVE_ALT)
        assert link.verify(fence, m.MISSION_TYPE_FENCE) == [] and link.verify(rally, m.MISSION_TYPE_RALLY) == []
    with MockVehicle() as vehicle, MissionLink(vehicle.url, **FAST) as link:  # a generic vehicle keeps it as sent
        link.upload(fence, m.MISSION_TYPE_FENCE)
        assert [it.autocontinue for it in link.download(m.MISSION_TYPE_FENCE)] == [1, 1]


def test_clear_all_on_ardupilot_clears_each_list():
    """ArduPilot answers MISSION_CLEAR_ALL for MAV_MISSION_TYPE_ALL with MAV_MISSION_UNSUPPORTED
    (measured on Copter 4.7 SITL): `clear` then clears mission, fence and rally one by one."""
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="ardupilot")) as vehicle, \
            MissionLink(vehicle.url, **FAST) as link:
        vehicle.load(hand_mission())
        vehicle.load(fence_circles(), m.MISSION_TYPE_FENCE)
        link.clear(m.MISSION_TYPE_ALL)
        assert vehicle.mission() == () and vehicle.mission(m.MISSION_TYPE_FENCE) == ()
        assert vehicle.received["MISSION_CLEAR_ALL"] == 4  # ALL (refused), then one per list
