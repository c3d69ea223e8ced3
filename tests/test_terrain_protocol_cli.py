"""The terrain server where it runs: `serve-terrain`, `upload` with terrain-frame items, `fly`,
`monitor --serve-terrain`, against the mocked vehicle asking as ArduPilot's AP_Terrain does.

The ramp scenario, its hand-worked heights and the mission come from test_terrain_protocol.py.
"""

from __future__ import annotations

import json
import time

import pytest

from gcs_planner import mission as m
from gcs_planner.cli import main
from gcs_planner.errors import VehicleRejected
from gcs_planner.mavlink.flight import FlightLink
from gcs_planner.sim.flight_sim import FlightModel
from gcs_planner.sim.terrain_client import TerrainConfig
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig
from gcs_planner.mission.route import ground_amsl

from test_terrain_protocol import (DEADLINE_S, SPACING, fast_terrain, home_of, ramp_at, ramp_dem, terrain_mission)
from test_terrain_protocol import scenario as scenario  # noqa: F401  (the fixture)


@pytest.fixture
def scenario_file(make_scenario):
    from test_terrain_protocol import CELL, ORIGIN

    def edit(d):
        d["geo"] = {"origin_lat": ORIGIN[0], "origin_lon": ORIGIN[1]}
        d["terrain"]["cell_size_m"] = CELL
        d["route"] = {"start": [3000.0, 3000.0, 100.0], "goal": [4000.0, 3500.0, 100.0], "interior_waypoints": 1}
        d["threats"] = [{"center": [500.0, 6500.0, 0.0], "radius_m": 10.0}]

    return make_scenario(terrain=ramp_dem(), edit=edit, name="ramp.toml")


def test_serve_terrain_until_loaded(scenario, scenario_file, capsys):
    home = home_of(scenario)
    with MockVehicle(config=VehicleConfig(autopilot="ardupilot", home=home, terrain=fast_terrain())) as mock:
        code = main(["--quiet", "serve-terrain", "--connect", mock.url, "--scenario", str(scenario_file), "--until-loaded",
                     "--timeout", str(DEADLINE_S), "--rate", "1000", "--json"])
        received = mock.received["TERRAIN_DATA"]
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["loaded"] and out["report"]["pending"] == 0 and out["report"]["loaded"] > 0
    assert out["pieces_sent"] == received > 0 and out["unserved"] == []
    r = out["report"]  # the vehicle's own report, at home
    assert (round(r["lat"] * 1e7), round(r["lon"] * 1e7)) == (round(home[0] * 1e7), round(home[1] * 1e7))
    assert r["terrain_height_m"] == pytest.approx(float(ramp_at(home[0], home[1])), abs=0.5 + 1e-3)


def test_serve_terrain_outside_the_dem_names_the_area_and_gives_up(scenario_file, capsys):
    home = (36.2, -84.6, 300.0)  # 35 km south-west of the DEM
    with MockVehicle(config=VehicleConfig(autopilot="ardupilot", home=home, terrain=fast_terrain())) as mock:
        code = main(["--quiet", "serve-terrain", "--connect", mock.url, "--scenario", str(scenario_file), "--until-loaded",
                     "--timeout", "2"])
        received = mock.received["TERRAIN_DATA"]
    err = capsys.readouterr().err
    assert code == 3 and received == 0
    assert "outside the DEM: not sent" in err and ("lat 36.1" in err or "lat 36.2" in err)
    assert "error: the vehicle does not hold its terrain after 2 s" in err and "reach outside the DEM (not sent)" in err


def flying(scenario) -> MockVehicle:
    sim = FlightModel(speedup=20.0, home=home_of(scenario), ground=ground_amsl(scenario))
    return MockVehicle(config=VehicleConfig(terrain=TerrainConfig(spacing_m=SPACING, request_gap_s=0.5)), sim=sim)


def test_upload_of_a_terrain_mission_serves_until_the_vehicle_can_arm(scenario, scenario_file, tmp_path, capsys):
    path = tmp_path / "terrain.waypoints"
    m.write_mission(path, m.Mission(terrain_mission(home_of(scenario)), (), ()))
    with flying(scenario) as mock:
        code = main(["--quiet", "upload", str(path), "--connect", mock.url, "--scenario", str(scenario_file), "--force",
                     "--terrain-timeout", str(DEADLINE_S)])
        err = capsys.readouterr().err
        assert code == 0, err
        assert mock.received["TERRAIN_DATA"] > 0 and "the mission flies above terrain" in err and "loaded:" in err
        with FlightLink(mock.url, item_timeout=0.2) as link:  # no server now: what upload left on the vehicle
            link.set_mode("GUIDED")
            deadline = time.monotonic() + DEADLINE_S
            while True:  # the mock's 1 Hz mission check may still be finishing its last point
                try:
                    link.arm()
                    break
                except VehicleRejected:
                    assert time.monotonic() < deadline
                    time.sleep(0.2)
        assert mock.sim.armed


def test_upload_without_a_scenario_warns_and_serves_nothing(scenario, tmp_path, capsys):
    path = tmp_path / "terrain.waypoints"
    m.write_mission(path, m.Mission(terrain_mission(home_of(scenario)), (), ()))
    with flying(scenario) as mock:
        code = main(["--quiet", "upload", str(path), "--connect", mock.url, "--force"])
        received = mock.received["TERRAIN_DATA"]
    assert code == 0 and received == 0
    assert "no scenario names the DEM: no terrain served" in capsys.readouterr().err


def test_monitor_serves_terrain_only_when_asked(scenario, scenario_file, tmp_path, capsys):
    home = home_of(scenario)
    config = VehicleConfig(autopilot="ardupilot", home=home, terrain=fast_terrain())
    with MockVehicle(config=config) as mock:
        code = main(["--quiet", "monitor", "--connect", mock.url, "--scenario", str(scenario_file), "--timeout", "2",
                     "--out", str(tmp_path / "plain")])
        assert code == 0 and mock.received["TERRAIN_DATA"] == 0  # read-only
        code = main(["--quiet", "monitor", "--connect", mock.url, "--scenario", str(scenario_file), "--timeout", "3",
                     "--serve-terrain", "--out", str(tmp_path / "served")])
        assert code == 0 and mock.received["TERRAIN_DATA"] > 0
    capsys.readouterr()
    with MockVehicle(config=config) as mock:
        code = main(["--quiet", "monitor", "--connect", mock.url, "--timeout", "2", "--serve-terrain",
                     "--out", str(tmp_path / "none")])
    assert code == 2 and "--serve-terrain: needs a scenario" in capsys.readouterr().err


def test_fly_serves_terrain_before_arming_and_throughout(scenario, scenario_file, tmp_path, capsys):
    """`fly --arm` of a terrain mission: it would be refused without terrain; fly serves the DEM,
    waits for the mission's area, arms and flies it to the landing."""
    path = tmp_path / "terrain.waypoints"
    m.write_mission(path, m.Mission(terrain_mission(home_of(scenario)), (), ()))
    with flying(scenario) as mock:
        code = main(["--quiet", "fly", str(path), "--connect", mock.url, "--scenario", str(scenario_file), "--arm",
                     "--force", "--timeout", str(DEADLINE_S), "--out", str(tmp_path / "flight")])
        received = mock.received["TERRAIN_DATA"]
    err = capsys.readouterr().err
    assert (tmp_path / "flight" / "flight.json").is_file(), (code, err)
    report = json.loads((tmp_path / "flight" / "flight.json").read_text())
    assert "the mission flies above terrain" in err and "loaded:" in err and "waiting for terrain data" not in err
    assert received > 0 and report["outcome"] == "landed" and report["waypoints_reached"] == "3/3", (code, err)


def test_mock_vehicle_terrain_and_serve_terrain_from_the_command_line(tmp_path):
    """The two verbs as a user runs them: `mock-vehicle --terrain --sim --home` at the default
    scenario's start, `serve-terrain --scenario default --until-loaded`."""
    import subprocess
    import sys

    from gcs_planner.data import scenario_path
    from gcs_planner.mission.route import RouteFrame
    from gcs_planner.world.loader import load_scenario

    ground = RouteFrame.for_scenario(load_scenario(scenario_path("default"))).ground_at(36.518342, -84.190257)
    mock = subprocess.Popen([sys.executable, "-m", "gcs_planner", "mock-vehicle", "--listen", "udpin:127.0.0.1:0", "--json",
                             "--terrain", "--sim", "--speedup", "10", "--home", f"36.518342,-84.190257,{ground:.2f}",
                             "--duration", "120"], stdout=subprocess.PIPE, text=True)
    try:
        url = json.loads(mock.stdout.readline())["url"]
        served = subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "serve-terrain", "--connect", url,
                                 "--scenario", "default", "--until-loaded", "--rate", "1000", "--json",
                                 "--timeout", str(DEADLINE_S)], capture_output=True, text=True, timeout=DEADLINE_S + 30)
    finally:
        mock.terminate()
        mock.wait(timeout=10)
    assert served.returncode == 0, served.stderr
    out = json.loads(served.stdout)
    assert out["loaded"] and out["report"]["pending"] == 0 and out["report"]["loaded"] % 56 == 0 and out["report"]["loaded"]
    assert out["report"]["spacing_m"] == 100 and abs(out["report"]["terrain_height_m"] - ground) < 3.0


def test_plan_alt_frame_terrain_then_fly_arm_on_the_mock(scenario, scenario_file, tmp_path, capsys):
    """Issue 23's rehearsal on the mocked vehicle: `plan --alt-frame terrain`, then `fly --arm`: the
    terrain is served, the mission accepted and flown to the end, and on every cruise leg the least
    height above our DEM flown is the planned one within 3 m (on a ramp a straight leg between two
    points h above it stays h above it; the mock flies h above what it was served, whole metres,
    and reaches a point within its 2 m WPNAV_RADIUS)."""
    plan = tmp_path / "plan"
    assert main(["--quiet", "plan", str(scenario_file), "--alt-frame", "terrain", "--pop", "30", "--iters", "10",
                 "--out", str(plan)]) == 0
    items = m.read_mission(plan).items
    assert {it.frame for it in items[1:] if it.command != m.CMD_NAV_RETURN_TO_LAUNCH} == {10}
    sim = FlightModel(speedup=40.0, ground=ground_amsl(scenario))  # stands at the mission's home once uploaded
    with MockVehicle(config=VehicleConfig(terrain=TerrainConfig(spacing_m=SPACING, request_gap_s=0.5)), sim=sim) as mock:
        code = main(["--quiet", "fly", str(plan), "--connect", mock.url, "--arm", "--timeout", str(3 * DEADLINE_S)])
        received = mock.received["TERRAIN_DATA"]
    err = capsys.readouterr().err
    report = json.loads((plan / "flight" / "flight.json").read_text())
    assert code in (0, 1), err  # 1: the flight report saw a limit broken (a plan on the band's edge, flown 2 m low)
    assert received > 0 and "loaded:" in err and "waiting for terrain data" not in err
    assert report["outcome"] == "landed"
    reached, total = map(int, report["waypoints_reached"].split("/"))
    assert reached == total == len(record_nav(items))
    cruise = [leg for leg in report["legs"] if leg["command"] == "waypoint" and leg["samples"] > 1]
    assert cruise and all(abs(leg["terrain_min_m"] - leg["planned_terrain_min_m"]) <= 3.0 for leg in cruise), cruise


def record_nav(items):
    from gcs_planner.mavlink.flight import FlightRecord

    return FlightRecord(items).nav_seqs
