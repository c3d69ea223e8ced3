"""`fly` and `monitor` over loopback against the mocked vehicle's flight model (MockVehicle(sim=...)).

The default plan (pinned in tests/data, so the planner's evolution does not move these numbers)
is flown to the end at 200x; shorter flights check refusals, link loss, Ctrl-C and that nothing
arms a vehicle without --arm. Expected values come from the plan itself (the pinned path and
cost.geometry on it), never from the report under test.
"""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.cost.geometry import leg_terrain_margin, path_geometry, segment_distances
from gcs_planner.errors import VehicleRejected
from gcs_planner.mavlink.flight import FlightLink
from gcs_planner.sim.flight_sim import FlightModel
from gcs_planner.sim.mock_firmware import CMAC_HOME
from gcs_planner.mavlink.link import compare_items
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig
from gcs_planner.mavlink.wire import mavlink, mavutil
from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.pathfile import load_path, save_path
from gcs_planner.outputs.flight_report import ground_amsl
from gcs_planner.world.loader import load_scenario

from .helpers import Lines

pytestmark = pytest.mark.timeout(120)
ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "gcs_planner" / "data" / "scenarios" / "default.toml"
PINNED = ROOT / "tests" / "data" / "default_plan_path.json"
FAST = ["--item-timeout", "0.1", "--retries", "10"]
TOLERANCE_M = 5.0  # the model cuts corners by ~3 m (lag) and accepts a waypoint within 2 m


def fly(*args: str, timeout: float = 90) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def start_fly(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "gcs_planner", "--quiet", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)


def wait_for(condition, timeout: float = 30.0) -> None:
    end = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < end, "condition not met in time"
        time.sleep(0.02)


def line_mission(legs: int = 5, spacing_m: float = 300.0, lat0: float = 47.3977419, lon0: float = 8.5455938):
    """Home, takeoff to 30 m, `legs` waypoints `spacing_m` apart heading north-east, land."""
    dlat, dlon = spacing_m / 111_320.0 * 0.8, spacing_m / (111_320.0 * np.cos(np.radians(lat0))) * 0.6
    items = [m.home_item(lat0, lon0, 488.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, lat0, lon0, 30.0)]
    for k in range(1, legs + 1):
        items.append(m.MissionItem.at(len(items), m.CMD_NAV_WAYPOINT, lat0 + k * dlat, lon0 + k * dlon, 30.0))
    items.append(m.MissionItem.at(len(items), m.CMD_NAV_LAND, lat0 + legs * dlat, lon0 + legs * dlon, 0.0))
    return tuple(items)


@pytest.fixture(scope="module")
def default_plan(tmp_path_factory):
    """A plan folder as `plan` writes it (mission.plan + path.json), from the pinned default path."""
    scenario = load_scenario(SCENARIO)
    W = load_path(PINNED)
    folder = tmp_path_factory.mktemp("default-plan")
    m.write_plan(folder / "mission.plan", path_to_mission(scenario, W, with_fence=False))
    save_path(folder / "path.json", W, scenario=str(SCENARIO))
    return scenario, W, folder


def short_plan(tmp_path: Path, legs: int = 5) -> Path:
    folder = tmp_path / "short"
    m.write_plan(folder / "mission.plan", m.Mission(line_mission(legs)))
    return folder


def test_default_plan_flown_to_the_end(default_plan, tmp_path):
    scenario, W, folder = default_plan
    out = tmp_path / "flight"
    sim = FlightModel(speedup=200, ground=ground_amsl(scenario))
    with MockVehicle(sim=sim) as vehicle:
        proc = fly("fly", str(folder), "--connect", vehicle.url, "--arm", "--out", str(out), "--json", *FAST)
        assert proc.returncode in (0, 1), proc.stderr
        assert not sim.armed and sim.landed
        arms = [c for c, p in sim.commands if c == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and p[0] == 1]
        assert len(arms) == 1
    report = json.loads(proc.stdout)
    n_nav = len(W) + 2  # takeoff, every path point, land
    assert report["outcome"] == "landed"
    assert report["waypoints_reached"] == f"{n_nav}/{n_nav}" and report["all_reached_in_order"]
    # a MISSION_ITEM_REACHED lost from a full UDP buffer on a loaded machine is inferred, never missing
    assert sum(w["inferred"] for w in report["waypoints"]) <= 2
    # exit 1 exactly when a limit was broken in flight; the only one the model can break is the
    # terrain clearance, and only on a leg the plan put within the model's tolerance of it
    assert proc.returncode == (1 if report["violations"] else 0)
    z_abs = path_geometry(W, scenario.terrain, scenario.cost.terrain_sampling).z_abs
    planned_terrain = leg_terrain_margin(W, z_abs, scenario.terrain, scenario.cost.terrain_sampling)
    clearance = scenario.limits.terrain_clearance_m
    assert all(v.startswith("came within") for v in report["violations"])
    if report["violations"]:
        assert planned_terrain.min() < clearance + TOLERANCE_M
    # mission leg seq i+2 -> i+3 flies path leg i: its least distance to each threat is the plan's
    planned = segment_distances(W, scenario.threats.centers)  # (legs, threats), independent of the report
    legs = {(g["from_seq"], g["to_seq"]): g for g in report["legs"]}
    whole = 0  # legs whose track lost no more than 3 samples in a row (loopback UDP drops under load)
    for i in range(len(W) - 1):
        leg = legs[(i + 2, i + 3)]
        assert leg["cross_track_max_m"] <= TOLERANCE_M
        assert abs(leg["terrain_min_m"] - planned_terrain[i]) <= TOLERANCE_M, (i, leg, planned_terrain[i])
        if leg["max_sample_interval_s"] <= 1.0:
            whole += 1
            flown = np.array(leg["threat_min_m"])
            assert np.all(np.abs(flown - planned[i]) <= TOLERANCE_M), (i, flown, planned[i])
    assert whole >= len(W) - 4
    assert all(w["miss_m"] <= 2.5 for w in report["waypoints"] if w["command"] == "waypoint")
    # the track and the .tlog hold the same flight (pymavlink reads the log back)
    rows = list(csv.DictReader(open(out / "track.csv")))
    assert len(rows) == report["samples"] > 1000
    log = mavutil.mavlink_connection(str(out / "flight.tlog"))
    positions = 0
    while log.recv_match(type="GLOBAL_POSITION_INT") is not None:
        positions += 1
    assert positions >= len(rows)
    geo = json.loads((out / "track.geojson").read_text())
    assert len(geo["features"][0]["geometry"]["coordinates"]) == len(rows)
    assert (out / "flight.png").stat().st_size > 10_000 and "# Flight report" in (out / "flight.md").read_text()
    # the plan folder's view.html (rebuilt from path.json) now carries the flown track, every sample a vertex
    assert (folder / "view.html").is_file(), proc.stderr
    page = (folder / "view.html").read_text()
    start = page.index("var figures = ") + len("var figures = ")
    figures = {f["div"]: f for f in json.loads(page[start:page.index(";\n  window.gcsView", start)])}
    (flown,) = [t for t in figures["scene3d"]["data"] if (t.get("meta") or {}).get("role") == "flown"]
    assert sum(x is not None for x in flown["x"]) == len(rows)
    np.testing.assert_allclose([z for z in flown["z"] if z is not None], [float(r["alt_amsl_m"]) for r in rows], atol=1e-3)
    assert [t["meta"]["role"] for t in figures["profile"]["data"]][-2:] == ["profile-flown", "clearance-flown"]


def test_ardupilot_mock_with_a_sim_takes_the_uploaded_home_and_flies_there(tmp_path):
    """`mock-vehicle --sim --autopilot ardupilot` without --home: its one home is the first
    uploaded mission's (as SITL started there), not SITL's CMAC: a download returns it as seq 0
    and `fly --arm` flies the mission from there to its landing."""
    folder = short_plan(tmp_path, legs=2)
    home = line_mission(2)[0]  # Zurich, 488 m AMSL; CMAC is 16,000 km away
    sim = FlightModel(speedup=200)
    with MockVehicle(config=VehicleConfig(autopilot="ardupilot"), sim=sim) as vehicle:
        proc = fly("upload", str(folder), "--connect", vehicle.url, "--verify", *FAST)
        assert proc.returncode == 0, proc.stderr
        back = tmp_path / "back.plan"
        proc = fly("download", "--connect", vehicle.url, "--out", str(back), *FAST)
        assert proc.returncode == 0, proc.stderr
        seq0 = m.read_mission(back).items[0]
        assert (seq0.x, seq0.y) == (home.x, home.y) != (round(CMAC_HOME[0] * 1e7), round(CMAC_HOME[1] * 1e7))
        assert seq0.z == pytest.approx(488.0, abs=0.01)
        proc = fly("fly", str(folder), "--connect", vehicle.url, "--arm", "--json", "--out", str(tmp_path / "f"), *FAST)
        assert proc.returncode in (0, 1), proc.stderr
        assert not sim.armed and sim.landed
    report = json.loads(proc.stdout)
    assert report["outcome"] == "landed"
    assert report["waypoints_reached"] == "4/4" and report["all_reached_in_order"]  # takeoff, 2 waypoints, land


@pytest.mark.parametrize("autopilot", [None, "ardupilot"])  # a flying mock is an ArduPilot either way
def test_a_flying_mocks_given_home_is_its_seq_0_whatever_is_uploaded(autopilot):
    """With a home given (`mock-vehicle --sim --home`), ArduPilot's seq 0 reads back as where the
    vehicle stands, overwriting the uploaded home, as a real ArduPilot keeps its own."""
    stands = (47.40, 8.55, 500.0)
    sim = FlightModel(speedup=10, home=stands)
    with MockVehicle(config=VehicleConfig(autopilot=autopilot), sim=sim) as vehicle, \
            FlightLink(vehicle.url, item_timeout=0.1, retries=10) as link:
        link.upload(line_mission(1))  # its home is 47.3977419, 8.5455938, 488 m
        stored = vehicle.mission()
        told = link.home_position()
    assert (stored[0].x, stored[0].y, stored[0].z) == (474000000, 85500000, 500.0)
    assert (told.x, told.y, told.z) == (474000000, 85500000, 500.0)  # HOME_POSITION says the same
    assert compare_items(line_mission(1), stored, autopilot="ardupilot", skip_home=True) == []  # the rest as sent


def test_a_flying_mock_without_a_home_sends_none_until_the_first_upload_gives_it_one():
    """ArduPilot sends no HOME_POSITION before its home is set; the mock then goes on serving."""
    sim = FlightModel(speedup=10)
    with MockVehicle(sim=sim) as vehicle, FlightLink(vehicle.url, item_timeout=0.1, retries=10) as link:
        assert link.home_position(timeout=0.5) is None
        link.upload(line_mission(1))
        told, seq0 = link.home_position(), vehicle.mission()[0]
    assert (told.x, told.y, told.z) == (seq0.x, seq0.y, seq0.z) == (473977419, 85455938, 488.0)  # the uploaded home


def test_arming_refused_without_a_mission():
    sim = FlightModel(speedup=50, home=(47.3977419, 8.5455938, 488.0))
    with MockVehicle(sim=sim) as vehicle, FlightLink(vehicle.url, item_timeout=0.1, retries=10) as link:
        link.set_mode("GUIDED")
        with pytest.raises(VehicleRejected) as refused:
            link.arm()
        assert refused.value.result == mavlink.MAV_RESULT_FAILED
        assert "PreArm: Missing mission item: takeoff" in str(refused.value)
        with pytest.raises(VehicleRejected, match="MAV_RESULT_FAILED.*Mode change to AUTO failed"):
            link.set_mode("AUTO")
        assert not sim.armed and sim.mode == "GUIDED"
        # with a mission: arming in AUTO is refused as ArduPilot does; the ground sequence flies
        items = line_mission(1)
        link.upload(items)
        link.set_mode("AUTO")
        with pytest.raises(VehicleRejected, match="Arm: Mode not armable"):
            link.arm()
        link.start_mission()
        wait_for(lambda: sim.alt > 488.0 + 5)
        with pytest.raises(VehicleRejected, match="MAV_RESULT_FAILED"):  # no disarm in the air
            link.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, what="disarming")
        assert sim.armed and sim.mode == "AUTO"


def test_link_loss_mid_flight_is_reported_and_the_record_stays_whole(tmp_path):
    """The mock goes silent for 2 s of wall time (50 s of its flight at 25x) halfway through.
    It starts in real time: fly's --sim-speedup sets its SIM_SPEEDUP, as it would SITL's."""
    folder, out = short_plan(tmp_path, legs=5), tmp_path / "flight"
    sim = FlightModel(speedup=1)
    with MockVehicle(sim=sim) as vehicle:
        proc = start_fly("fly", str(folder), "--connect", vehicle.url, "--arm", "--out", str(out), "--json",
                         "--link-timeout", "0.5", "--sim-speedup", "25", *FAST)
        wait_for(lambda: sim.mission_running and sim.seq >= 3)
        vehicle.silent = True
        time.sleep(2.0)
        vehicle.silent = False
        stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert sim.speedup == 25 and "SIM_SPEEDUP set to 25" in stderr
    assert "link lost" in stderr and "link restored" in stderr
    report = json.loads(stdout)
    assert report["outcome"] == "landed" and report["all_reached_in_order"]
    assert report["waypoints_reached"] == "7/7"
    assert len(report["link_gaps"]) == 1 and report["link_gaps"][0]["seconds"] >= 1.0
    t_lost, t_back = report["link_gaps"][0]["vehicle_t_s"]
    assert t_back - t_lost >= 30  # 2 s x 25, less the link timeout's detection delay
    rows = list(csv.DictReader(open(out / "track.csv")))
    t = [float(r["t_s"]) for r in rows]
    assert t == sorted(t) and min(t) < t_lost and max(t) > t_back  # before and after the gap, in one record
    assert any(g.get("link_gap") for g in report["legs"])


def test_ctrl_c_leaves_the_mock_flying(tmp_path):
    """Ctrl-C while fly follows the flight. It waits for fly's own word that it is following
    ("at start: ..." comes from inside the follow loop) and for the vehicle past its take-off:
    a Ctrl-C timed by the vehicle alone could land, on a loaded machine, while fly was still
    starting the mission."""
    folder, out = short_plan(tmp_path, legs=5), tmp_path / "flight"
    sim = FlightModel(speedup=10)
    with MockVehicle(sim=sim) as vehicle:
        proc = start_fly("fly", str(folder), "--connect", vehicle.url, "--arm", "--out", str(out), *FAST)
        err = Lines(proc)
        err.wait_for("at start: ", timeout=120)
        wait_for(lambda: sim.mission_running and sim.seq >= 2, timeout=120)
        seen = len(sim.commands)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = err.finish(timeout=60)
        assert proc.returncode == 130, stderr
        assert "left as it is (armed, mode AUTO" in stderr and "no command was sent" in stderr
        time.sleep(0.3)
        assert sim.armed and sim.mode == "AUTO" and not sim.landed and sim.mission_running
        assert len(sim.commands) == seen  # nothing sent on the way out
    assert (out / "flight.md").is_file() and (out / "flight.tlog").stat().st_size > 0


def test_nothing_arms_a_vehicle_without_arm(tmp_path):
    folder = short_plan(tmp_path, legs=2)
    sim = FlightModel(speedup=50)
    with MockVehicle(sim=sim) as vehicle:
        proc = fly("fly", str(folder), "--connect", vehicle.url, "--timeout", "1.5", "--out", str(tmp_path / "f"), *FAST)
        assert proc.returncode == 3, proc.stderr
        assert "waiting for the operator" in proc.stderr and "left as it is (disarmed" in proc.stderr
        # it did upload and verify (the flying mock stores as ArduPilot does)
        assert compare_items(line_mission(2), vehicle.mission(), autopilot="ardupilot", skip_home=False) == []
        proc = fly("monitor", "--connect", vehicle.url, "--timeout", "1.0", "--out", str(tmp_path / "m"), *FAST)
        assert proc.returncode == 0, proc.stderr
        assert "read-only" in proc.stderr
        assert sim.commands == [] and not sim.armed and sim.mode == "STABILIZE"
        commanding = {"COMMAND_LONG", "COMMAND_INT", "SET_MODE", "PARAM_SET", "SET_POSITION_TARGET_GLOBAL_INT"}
        assert not commanding & set(vehicle.received), vehicle.received


def test_monitor_follows_a_flight_started_elsewhere_and_alerts(tmp_path):
    """monitor joins an armed vehicle (armed here by another FlightLink, as an operator's GCS
    would) and follows it flying through threat 0 of the default scenario: it alerts, and commands
    nothing. The operator starts the mission only once monitor says it is watching: started
    before, a loaded machine could end the 25x flight before monitor's process was up."""
    scenario = load_scenario(SCENARIO)
    lat, lon = scenario.georef.to_wgs84(scenario.threats.centers[:1, 0], scenario.threats.centers[:1, 1])
    items = line_mission(3, lat0=float(lat[0]), lon0=float(lon[0]))
    sim = FlightModel(speedup=25)
    plan = tmp_path / "p"
    m.write_plan(plan / "mission.plan", m.Mission(items))
    with MockVehicle(sim=sim) as vehicle:  # UDP: the vehicle answers both ground stations
        with FlightLink(vehicle.url, item_timeout=0.1, retries=10) as operator:
            operator.upload(items)
            operator.set_mode("GUIDED")
            operator.arm()
            operator.set_mode("AUTO")  # armed in AUTO on the ground: waiting for MISSION_START
            proc = start_fly("monitor", "--connect", vehicle.url, "--plan", str(plan), "--scenario", str(SCENARIO),
                             "--out", str(tmp_path / "m"), "--json", *FAST)
            watch = Lines(proc)
            watch.wait_for("watching system 1 (armed", timeout=120)
            operator.command(mavlink.MAV_CMD_MISSION_START, 0, 0, what="mission start")
        stdout, stderr = watch.finish(timeout=300)
        assert proc.returncode == 0, stderr
        report = json.loads(stdout)
        assert report["outcome"] == "landed" and not sim.armed
        assert stderr.count("ALERT") >= 1 and "inside threat 0's keep-out" in stderr
        assert any("threat 0's keep-out" in v for v in report["violations"])
        assert [c for c, _ in sim.commands].count(mavlink.MAV_CMD_COMPONENT_ARM_DISARM) == 1  # the operator's only


def test_fly_refuses_an_armed_vehicle_and_leaves_its_mission(tmp_path):
    items = line_mission(3)
    sim = FlightModel(speedup=10)
    with MockVehicle(sim=sim) as vehicle:
        with FlightLink(vehicle.url, item_timeout=0.1, retries=10) as operator:
            operator.upload(items)
            operator.start_mission()
        proc = fly("fly", str(short_plan(tmp_path, legs=5)), "--connect", vehicle.url, "--arm", *FAST)
        assert proc.returncode == 3 and "the vehicle is armed (AUTO)" in proc.stderr, proc.stderr
        assert compare_items(items, vehicle.mission(), autopilot="ardupilot", skip_home=False) == []
        assert sim.armed and sim.mode == "AUTO"
        assert [c for c, _ in sim.commands].count(mavlink.MAV_CMD_COMPONENT_ARM_DISARM) == 1  # the operator's


def test_fly_goes_through_uploads_mission_gate(tmp_path):
    """A mission across a threat of its scenario is refused before a byte is sent (exit 1)."""
    scenario = load_scenario(SCENARIO)
    lat, lon = scenario.georef.to_wgs84(scenario.threats.centers[:1, 0], scenario.threats.centers[:1, 1])
    plan = tmp_path / "p"
    m.write_plan(plan / "mission.plan", m.Mission(line_mission(3, lat0=float(lat[0]), lon0=float(lon[0]))))
    sim = FlightModel(speedup=10)
    with MockVehicle(sim=sim) as vehicle:
        proc = fly("fly", str(plan), "--connect", vehicle.url, "--arm", "--scenario", "default", *FAST)
        assert proc.returncode == 1, proc.stderr
        assert "nothing sent" in proc.stderr and "Traceback" not in proc.stderr
        assert vehicle.mission() == () and sim.commands == [] and not vehicle.received


def test_fly_never_arms_after_a_failed_upload(tmp_path):
    """An upload refused at item 3 (after the vehicle took items 0-2): the vehicle's mission is
    unknown, `fly` says so with what to do, and sends no arming, mode or start command."""
    from gcs_planner.sim.vehicle import Faults

    folder = short_plan(tmp_path, legs=4)
    sim = FlightModel(speedup=10)
    with MockVehicle(sim=sim, faults=Faults(nack_seq=3, nack_result=mavlink.MAV_MISSION_ERROR)) as vehicle:
        proc = fly("fly", str(folder), "--connect", vehicle.url, "--arm", "--out", str(tmp_path / "f"), *FAST)
        assert proc.returncode == 3, proc.stderr
        assert "vehicle refused the mission upload: MAV_MISSION_ERROR" in proc.stderr
        assert "the vehicle's mission is now unknown: it had taken 3 of the 7 new items" in proc.stderr
        assert "`gcs-planner download`" in proc.stderr and "upload again before flying" in proc.stderr
        assert sim.commands == [] and not sim.armed and sim.mode == "STABILIZE"
