"""The upload door (issue 15): the gate refuses before anything is sent, one uploader at a time
(20 overlapping uploads from two processes: 0 spliced missions, 0 false successes), a refused
second station told so clearly, and an interrupted mission+fence pair put back."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs_planner import mission as m
from gcs_planner.cli import main
from gcs_planner.errors import VehicleRejected
from gcs_planner.mavlink.link import GCS_COMPONENT_ID, MissionLink, compare_items
from gcs_planner.sim.vehicle import Faults, MockVehicle, VehicleConfig

from .helpers import FAST, fence_circles, plan_mission
from .uploader import station_mission

pytestmark = pytest.mark.timeout(120)
ROOT = Path(__file__).resolve().parents[1]
CLI_FAST = ["--item-timeout", "0.05", "--retries", "10"]
PREVIOUS = plan_mission(3)


def run(capsys, *argv: str) -> tuple[int, list[str]]:
    capsys.readouterr()
    code = main(["--quiet", *argv])
    return code, capsys.readouterr().err.strip().splitlines()


def test_upload_refuses_what_the_gate_refuses(tmp_path, capsys):
    """The 60-degree climb (exit 1, --force overrides), lat 95 and the header-only file (exit 2,
    never overridden): the vehicle keeps its previous mission."""
    items = list(plan_mission(6))
    a, b = items[4], items[5]  # raise item 5 so that the leg 4 -> 5 climbs 60 degrees
    north = (b.lat - a.lat) * math.pi / 180 * 6_371_000
    east = (b.lon - a.lon) * math.pi / 180 * 6_371_000 * math.cos(math.radians(a.lat))
    items[5] = m.MissionItem.at(5, m.CMD_NAV_WAYPOINT, b.lat, b.lon, a.z + math.hypot(north, east) * math.tan(math.radians(60)))
    steep = tmp_path / "steep.waypoints"
    m.write_waypoints(steep, m.Mission(tuple(items)))
    lat95 = tmp_path / "lat95.waypoints"
    lat95.write_text(steep.read_text().replace(f"{b.lat:.7f}", "95.0000000", 1))
    empty = tmp_path / "empty.waypoints"
    empty.write_text("QGC WPL 110\n")
    with MockVehicle() as vehicle:
        vehicle.load(PREVIOUS)
        for path, code, text in ((steep, 1, "climb of 60.0 deg on leg item 4 -> item 5 exceeds 45 deg"),
                                 (lat95, 2, "latitude: 95.0 is outside [-90, 90] degrees"),
                                 (empty, 2, "no item to fly after home")):
            got, err = run(capsys, "upload", str(path), "--connect", vehicle.url, *CLI_FAST)
            assert got == code and len(err) == 1 and text in err[0], (path, err)
        assert vehicle.commits == [] and vehicle.mission() == PREVIOUS
        got, err = run(capsys, "upload", str(steep), "--connect", vehicle.url, "--force", *CLI_FAST)
        assert got == 0 and "warning: uploading a mission that breaks 2 hard limit(s) (--force)" in err[0]
        assert compare_items(m.read_mission(steep).items, vehicle.mission(), skip_home=False) == []


def test_second_station_is_refused_and_told(tmp_path, capsys):
    """While station 254 is uploading, station 255 is refused (MAV_MISSION_DENIED, as ArduPilot):
    exit 3 saying another ground station is uploading; reads are refused too; nothing changes."""
    path = tmp_path / "m.waypoints"
    m.write_waypoints(path, m.Mission(plan_mission(4)))
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(item_timeout=10.0)) as vehicle:
        vehicle.load(PREVIOUS)
        with MissionLink(vehicle.url, source_system=254, **FAST) as other:
            other._conn.mav.mission_count_send(other.target_system, other.target_component, 5, m.MISSION_TYPE_MISSION)
            deadline = time.monotonic() + 5
            while vehicle._upload is None and time.monotonic() < deadline:  # it has started, and stalls
                time.sleep(0.01)
            got, err = run(capsys, "upload", str(path), "--connect", vehicle.url, *CLI_FAST)
            assert got == 3 and len(err) == 1, err
            assert "refused the mission upload: MAV_MISSION_DENIED" in err[0] and "another ground station is uploading" in err[0]
            got, err = run(capsys, "download", "--connect", vehicle.url, "--out", str(tmp_path / "d.waypoints"), *CLI_FAST)
            assert got == 3 and "refused to send its mission list" in err[0], err
            with MissionLink(vehicle.url, **FAST) as link, pytest.raises(VehicleRejected, match="another ground station"):
                link.upload(plan_mission(2))
        assert vehicle.mission() == PREVIOUS and vehicle.commits == []


def test_twenty_overlapping_uploads_from_two_processes():
    """Two ground stations (systems 254 and 255) upload 10 times each, at the same moment, to one
    vehicle: every stored mission is exactly one station's, and every success reported is one
    the vehicle stored from that station (0 spliced, 0 false successes)."""
    stations = (254, 255)
    with MockVehicle(faults=Faults(delay_s=0.003)) as vehicle:  # a few ms per packet: uploads overlap
        start_at = time.time() + 4.0  # both connected by then, even on a loaded machine
        procs = [subprocess.Popen([sys.executable, "-m", "sitl_tests.uploader", vehicle.url, str(s), repr(start_at), "10"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT) for s in stations]
        results = {}
        for s, proc in zip(stations, procs):
            out, err = proc.communicate(timeout=100)
            assert proc.returncode == 0, err
            results[s] = json.loads(out)
        commits = list(vehicle.commits)
    for peer, mission_type, items in commits:
        assert mission_type == m.MISSION_TYPE_MISSION and peer[1] == GCS_COMPONENT_ID
        assert compare_items(station_mission(peer[0]), items, skip_home=False) == [], f"spliced: {peer}"
    for s in stations:
        stored = sum(1 for peer, _, _ in commits if peer[0] == s)
        acked = sum(1 for r in results[s] if r in ("verified", "differs", "verify refused") or r.startswith("verify failed"))
        assert acked == stored, (s, results[s])  # every ACK the station took for success, the vehicle stored
        assert len(results[s]) == 10
    outcomes = [r for rs in results.values() for r in rs]
    assert outcomes.count("denied") >= 1, outcomes  # the uploads did overlap
    assert not [r for r in outcomes if r.startswith("failed")], outcomes


def test_ctrl_c_between_mission_and_fence_restores_the_pair(tmp_path, capsys, monkeypatch):
    """Ctrl-C after the mission went up, before the fence: said on stderr, the old mission put back."""
    path = tmp_path / "pair.plan"
    m.write_plan(path, m.Mission(plan_mission(6), fence_circles()))
    real_upload = MissionLink.upload

    def interrupted(self, items, mission_type=m.MISSION_TYPE_MISSION, **kw):
        if mission_type == m.MISSION_TYPE_FENCE:
            raise KeyboardInterrupt
        return real_upload(self, items, mission_type, **kw)

    monkeypatch.setattr(MissionLink, "upload", interrupted)
    with MockVehicle() as vehicle:
        vehicle.load(PREVIOUS)
        got, err = run(capsys, "upload", str(path), "--connect", vehicle.url, *CLI_FAST)
        assert got == 130 and "restored the vehicle's previous mission" in err[0] and err[1] == "gcs-planner: interrupted", err
        assert compare_items(PREVIOUS, vehicle.mission(), skip_home=False) == []


def test_interrupted_pair_is_restored(tmp_path, capsys):
    """The mission goes up, the fence is refused: upload says so and puts the previous mission
    back, so the vehicle holds its previous mission and fence as a pair."""
    fence = tuple(m.MissionItem.at(i, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, 47.4 + 0.001 * i, 8.56, 0.0, frame=m.FRAME_GLOBAL_INT,
                                   params=(20.0,), mission_type=m.MISSION_TYPE_FENCE) for i in range(12))
    path = tmp_path / "pair.plan"
    m.write_plan(path, m.Mission(plan_mission(6), fence))  # 9 mission items, 12 fence items
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(capacity=10, uptime_at_start_s=600)) as vehicle:  # room for the mission, not the fence
        vehicle.load(PREVIOUS)
        vehicle.load(fence_circles(), m.MISSION_TYPE_FENCE)
        got, err = run(capsys, "upload", str(path), "--connect", vehicle.url, *CLI_FAST)
        assert got == 3 and len(err) == 2, err
        assert "warning: the fence upload failed after the mission; restored the vehicle's previous mission" in err[0]
        assert "refused the fence upload: MAV_MISSION_NO_SPACE" in err[1]
        assert compare_items(PREVIOUS, vehicle.mission(), skip_home=False) == []
        assert vehicle.mission(m.MISSION_TYPE_FENCE) == fence_circles()
        assert [len(items) for _, _, items in vehicle.commits] == [9, len(PREVIOUS)]  # new mission, then the old one back


def test_a_list_left_mixed_is_put_back_too(tmp_path, capsys):
    """The mission upload is refused part-way (item 7 of 9, after the vehicle took items 0-6:
    ArduPilot has written those over its old ones). The previous mission was read before the pair
    went up, so it is sent back whole: the vehicle gets one more complete upload, the old mission,
    and stderr says so before the error that the failed upload left the list unknown."""
    path = tmp_path / "pair.plan"
    m.write_plan(path, m.Mission(plan_mission(6), fence_circles()))  # 9 mission items
    assert len(PREVIOUS) < 7  # the restore itself never reaches the refused seq
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(uptime_at_start_s=600), faults=Faults(nack_seq=7)) as vehicle:
        vehicle.load(PREVIOUS)
        got, err = run(capsys, "upload", str(path), "--connect", vehicle.url, *CLI_FAST)
        assert got == 3 and len(err) == 2, err
        assert ("warning: the mission upload failed and may have left the vehicle's mission mixed; restored the "
                "vehicle's previous mission, so it holds its previous lists as before") in err[0], err
        assert "the vehicle's mission is now unknown: it had taken 7 of the 9 new items" in err[1], err
        assert [len(items) for _, _, items in vehicle.commits] == [len(PREVIOUS)]  # the old mission, sent back whole
        assert compare_items(PREVIOUS, vehicle.mission(), skip_home=False) == []
