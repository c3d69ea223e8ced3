"""The link verbs as a user runs them: `python -m gcs_planner ...` in a subprocess, against a
mocked vehicle; exit codes 0/2/3 and one-line errors without a traceback."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from gcs_planner import mission as m
from gcs_planner.mavlink.link import compare_items
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig

from .helpers import fence_circles, plan_mission

pytestmark = pytest.mark.timeout(90)
FAST = ["--item-timeout", "0.05", "--retries", "10"]
ROOT = Path(__file__).resolve().parents[1]


def run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def assert_one_line_error(proc: subprocess.CompletedProcess, code: int, text: str) -> None:
    assert proc.returncode == code, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gcs-planner: error: ") and text in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.fixture
def plan_folder(tmp_path):
    folder = tmp_path / "plan-out"
    m.write_plan(folder / "mission.plan", m.Mission(plan_mission(6), fence_circles()))
    return folder


def test_upload_verify_download_clear(plan_folder, tmp_path):
    with MockVehicle() as vehicle:
        proc = run("upload", str(plan_folder), "--connect", vehicle.url, "--verify", "--json", *FAST)
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout) == {"uploaded": {"mission": 9, "fence": 2}, "target_system": 1,
                                           "target_component": 1, "verified": True, "home_sent": True}
        assert vehicle.mission() == plan_mission(6)
        assert vehicle.mission(m.MISSION_TYPE_FENCE) == fence_circles()

        out = tmp_path / "back.plan"
        proc = run("download", "--connect", vehicle.url, "--out", str(out), *FAST)
        assert proc.returncode == 0, proc.stderr
        assert m.read_mission(out) == m.read_mission(plan_folder)

        proc = run("clear", "--connect", vehicle.url, "--type", "all", *FAST)
        assert (proc.returncode, proc.stdout.strip()) == (0, "cleared all")
        assert vehicle.mission() == () and vehicle.mission(m.MISSION_TYPE_FENCE) == ()


def test_waypoints_upload_over_tcp(tmp_path):
    path = tmp_path / "m.waypoints"
    m.write_waypoints(path, m.Mission(plan_mission(4)))
    with MockVehicle("tcpin:127.0.0.1:0") as vehicle:
        proc = run("upload", str(path), "--connect", vehicle.url, *FAST)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip() == "uploaded 7 mission items to system 1 component 1"
        assert vehicle.mission() == plan_mission(4)


def test_bad_mission_file_exits_2(tmp_path):
    bad = tmp_path / "bad.waypoints"
    bad.write_text("QGC WPL 110\n0\t1\t0\n")
    proc = run("upload", str(bad), "--connect", "udpout:127.0.0.1:9")
    assert_one_line_error(proc, 2, f"{bad}: line 2: expected 12 tab-separated fields, got 3")


def test_bad_signing_key_exits_2(plan_folder, tmp_path):
    key = tmp_path / "key"
    key.write_text("not a key")
    proc = run("upload", str(plan_folder), "--connect", "udpout:127.0.0.1:9", "--signing-key", str(key))
    assert_one_line_error(proc, 2, "signing key must be 32 raw bytes or 64 hex characters")


def test_no_vehicle_exits_3(plan_folder):
    with MockVehicle() as vehicle:
        url = vehicle.url  # a port nobody listens on once the vehicle has stopped
    proc = run("upload", str(plan_folder), "--connect", url, "--timeout", "0.5")
    assert_one_line_error(proc, 3, f"no HEARTBEAT from a vehicle on {url} within 0.5 s")


def test_bad_connection_string_names_the_flag(plan_folder):
    """Core says `connection`; the user typed --connect, and the message says so."""
    proc = run("upload", str(plan_folder), "--connect", "bluetooth:x")
    assert_one_line_error(proc, 2, "--connect: unsupported connection string 'bluetooth:x'")


def test_vehicle_refusal_exits_3(plan_folder):
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(capacity=3, uptime_at_start_s=600)) as vehicle:
        proc = run("upload", str(plan_folder), "--connect", vehicle.url, *FAST)
    assert_one_line_error(proc, 3, "vehicle refused the mission upload: MAV_MISSION_NO_SPACE")


def test_signed_upload_through_cli(plan_folder, tmp_path):
    key = tmp_path / "key"
    key.write_text(bytes(range(32)).hex())
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(signing_key=bytes(range(32)))) as vehicle:
        ok = run("upload", str(plan_folder), "--connect", vehicle.url, "--signing-key", str(key), "--verify", *FAST)
        assert ok.returncode == 0, ok.stderr
        refused = run("upload", str(plan_folder), "--connect", vehicle.url, "--item-timeout", "0.05", "--retries", "2")
    assert_one_line_error(refused, 3, "give its signing key")


def test_mock_vehicle_verb_serves_an_upload(plan_folder):
    """The vehicle runs in another process here, which a loaded machine deschedules for whole
    seconds: the link gets room for that (1 s per retransmission, not loopback's 0.05 s), and
    --duration is only a backstop far beyond the test (it used to be 30 s, which a slow start
    of both processes could use up, leaving no vehicle to stop with Ctrl-C)."""
    proc = subprocess.Popen([sys.executable, "-m", "gcs_planner", "mock-vehicle", "--listen", "udpin:127.0.0.1:0",
                             "--duration", "600", "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT)
    try:
        url = json.loads(proc.stdout.readline())["url"]
        up = run("upload", str(plan_folder), "--connect", url, "--verify", "--item-timeout", "1", "--retries", "10",
                 "--timeout", "60", timeout=240)
        assert up.returncode == 0, up.stderr
        proc.send_signal(signal.SIGINT)  # Ctrl-C: a clean stop, no traceback
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130 and "Traceback" not in err, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def test_bench_link_small_run():
    proc = run("bench", "link", "--runs", "2", "--items", "10", "--loss", "0", "0.1", "--json")
    assert proc.returncode == 0, proc.stderr
    results = json.loads(proc.stdout)["results"]
    assert [r["loss"] for r in results] == [0.0, 0.1]
    assert all(r["mismatches"] == 0 for r in results) and results[0]["ok"] == 2


def test_skip_home_for_px4(plan_folder):
    with MockVehicle() as vehicle:
        proc = run("upload", str(plan_folder / "mission.plan"), "--connect", vehicle.url, "--skip-home", "--verify", *FAST)
        assert proc.returncode == 0, proc.stderr
        assert vehicle.mission() == m.renumber(plan_mission(6)[1:], m.MISSION_TYPE_MISSION)


def test_fence_from_scenario(tmp_path):
    """--fence: the scenario's threat cylinders go up as the fence list, beside the mission."""
    from gcs_planner.mission.build import fence_items_from_scenario
    from gcs_planner.world.loader import load_scenario

    scenario = ROOT / "gcs_planner" / "data" / "scenarios" / "default.toml"
    path = tmp_path / "m.waypoints"
    m.write_waypoints(path, m.Mission(plan_mission(3)))
    with MockVehicle() as vehicle:
        # a Zurich mission beside Tennessee threats breaks the scenario's area: --force sends it anyway
        proc = run("upload", str(path), "--connect", vehicle.url, "--fence", str(scenario), "--verify", "--force", *FAST)
        assert "warning: uploading a mission that breaks" in proc.stderr
        assert proc.returncode == 0, proc.stderr
        expected = tuple(fence_items_from_scenario(load_scenario(scenario)))
        assert len(expected) > 0
        assert compare_items(expected, vehicle.mission(m.MISSION_TYPE_FENCE)) == []
        missing = run("upload", str(path), "--connect", vehicle.url, "--fence", str(tmp_path / "none.toml"), *FAST)
    assert missing.returncode == 2 and "Traceback" not in missing.stderr, missing.stderr
