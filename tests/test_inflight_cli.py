"""`gcs-planner fly --watch` end to end: the command line against `mock-vehicle --sim`'s flight model.

The zone file is written once the mocked vehicle (its position, read in this process) has flown a
third of the default plan's route; the expected values are the zone the
test writes and the .tlog read back with pymavlink (tests/test_inflight_flight.py's helpers).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest
from inflight_case import (FAST, FLOWN_FRACTION, ROOT, SPEEDUP, ZONE_FRACTION, ZONE_RADIUS_M, along,  # noqa: F401
                           assert_exit_matches_the_flight, count_in_tlog, flown_fraction, plan, tlog_track, write_zone)

from gcs_planner.outputs.flight_report import ground_amsl
from gcs_planner.sim.flight_sim import FlightModel
from gcs_planner.sim.vehicle import MockVehicle

pytestmark = pytest.mark.timeout(600)


def fly_and_write_zone(plan, tmp_path, zone_xy, *extra: str) -> tuple[subprocess.CompletedProcess, FlightModel]:
    """`fly --arm --watch` on the default plan; the zone written when the vehicle flies past a third."""
    scenario, mission, folder, route = plan
    zone_file, out = tmp_path / "zones.geojson", tmp_path / "flight"
    sim = FlightModel(speedup=SPEEDUP, ground=ground_amsl(scenario))
    with MockVehicle(sim=sim) as mock:
        proc = subprocess.Popen([sys.executable, "-m", "gcs_planner", "--quiet", "fly", str(folder), "--connect", mock.url,
                                 "--arm", "--watch", str(zone_file), "--sim-speedup", f"{SPEEDUP:g}", "--json",
                                 "--out", str(out), *FAST, *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, cwd=ROOT)
        try:
            end = time.monotonic() + 300
            while flown_fraction(route, scenario, sim.lat, sim.lon) < FLOWN_FRACTION:  # the vehicle's own state
                assert proc.poll() is None and time.monotonic() < end, "the flight did not get a third of the way"
                time.sleep(0.05)
            write_zone(zone_file, scenario, zone_xy)
            stdout, stderr = proc.communicate(timeout=400)
        finally:
            if proc.poll() is None:
                proc.kill()
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr), sim


def test_fly_watch_avoids_the_zone_exit_0_two_plan_versions_drawn(plan, tmp_path):
    scenario, mission, folder, route = plan
    centre, _ = along(route, ZONE_FRACTION)
    proc, sim = fly_and_write_zone(plan, tmp_path, centre)
    assert proc.stdout, proc.stderr
    report = json.loads(proc.stdout)
    assert_exit_matches_the_flight(proc.returncode, report, scenario)
    assert report["clearance"]["threat"]["least_margin_m"] > 0  # reported against the new zone too
    versions = report["replanning"]["plan_versions"]
    assert report["outcome"] == "landed" and [v["version"] for v in versions] == [1, 2]
    assert versions[1]["reason"].startswith("zones.geojson: remaining route") and versions[1]["legs_flown"] >= 2
    assert sum(v["legs_flown"] for v in versions) == len(report["waypoints"])  # every leg on one version
    xy, beats = tlog_track(tmp_path / "flight" / "flight.tlog", scenario)
    assert np.hypot(*(xy - centre).T).min() > ZONE_RADIUS_M + scenario.limits.drone_size_m
    assert "plan version 2 uploaded, verified and current" in proc.stderr
    assert not sim.armed and sim.landed
    page = (folder / "view.html").read_text()
    assert '"role":"plan-version"' in page and '"role":"zone-appeared"' in page  # the versions and the zone drawn
    assert "## Plan versions (replanned in flight)" in (tmp_path / "flight" / "flight.md").read_text()


def test_fly_watch_no_route_lands_outside_the_zone_and_exits_1_with_the_reason(plan, tmp_path):
    scenario, mission, folder, route = plan
    goal = np.array([route.cruise[-1].x, route.cruise[-1].y])
    proc, sim = fly_and_write_zone(plan, tmp_path, goal, "--on-no-route", "land")
    assert proc.returncode == 1 and proc.stdout, proc.stderr
    assert "FAIL-SAFE: zones.geojson: no route: goal inside" in proc.stderr
    report = json.loads(proc.stdout)
    assert report["replanning"]["fail_safes"][0]["mode"] == "LAND" and len(report["replanning"]["plan_versions"]) == 1
    xy, _ = tlog_track(tmp_path / "flight" / "flight.tlog", scenario)
    assert np.hypot(*(xy - goal).T).min() > ZONE_RADIUS_M + scenario.limits.drone_size_m
    assert not sim.armed and sim.landed  # landed where it was told, outside the keep-out
    assert count_in_tlog(tmp_path / "flight" / "flight.tlog", "MISSION_COUNT") == 1


def test_fly_watch_needs_a_scenario(plan, tmp_path):
    """A mission file alone (no plan folder, no --scenario): nothing to replan on, refused before any link."""
    mission_file = tmp_path / "m.plan"
    mission_file.write_text((plan[2] / "mission.plan").read_text())
    proc = subprocess.run([sys.executable, "-m", "gcs_planner", "fly", str(mission_file), "--connect",
                           "udpout:127.0.0.1:9", "--watch", "z.geojson"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and "--watch: needs a scenario" in proc.stderr and "Traceback" not in proc.stderr
