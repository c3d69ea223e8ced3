"""`fly --watch` on ArduCopter SITL (../shared/sitl/; marker `sitl_flight`): the default plan flown by
the real autopilot, a zone written on its remaining route a third of the way along, avoided in AUTO.

The same scenario as tests/test_inflight_flight.py's first test, on ArduPilot's own mission code
(the in-flight upload into AP_Mission's storage, MAV_CMD_DO_SET_MISSION_CURRENT): the vehicle never
comes within the zone's R + D (from the .tlog positions), stays in AUTO, lands at the goal; two
plan versions; exit 0, or 1 only for a terrain clearance the new route put within SITL's tracking
tolerance (measured: 29.8 m flown against 30 m, SITL flying without terrain data). When the vehicle has flown a third is read from SITL itself, on its second port
(SERIAL1), by a follow that commands nothing: an event, never a sleep. Skipped where SITL is absent.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import gcs_planner as gp
from gcs_planner.mavlink.flight import EventKind

from .helpers import Lines

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from inflight_case import (FLOWN_FRACTION, ROOT, ZONE_FRACTION, ZONE_RADIUS_M, along,  # noqa: E402,F401
                           assert_exit_matches_the_flight, flown_fraction, plan, tlog_track, write_zone)

pytestmark = [pytest.mark.sitl_flight, pytest.mark.timeout(900)]


def test_a_zone_on_the_remaining_route_is_avoided_on_arducopter(ardupilot, plan, tmp_path):
    scenario, mission, folder, route = plan
    home = mission.items[0]
    sitl = ardupilot("copter", (home.lat, home.lon, home.z, 0))
    sitl.wait_ready(armable=True)
    zone_file, out = tmp_path / "zones.geojson", tmp_path / "flight"
    centre, _ = along(route, ZONE_FRACTION)
    fly = subprocess.Popen([sys.executable, "-m", "gcs_planner", "--quiet", "fly", str(folder), "--connect", sitl.url,
                            "--arm", "--watch", str(zone_file), "--sim-speedup", f"{sitl.speedup:g}", "--json",
                            "--out", str(out), "--timeout", "600"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, cwd=ROOT)
    fly_err = Lines(fly)
    try:
        fly_err.wait_for("mission started", timeout=240)
        with gp.connect(sitl.second_url) as watcher:  # SERIAL1: a second ground station, commanding nothing
            record = gp.FlightRecord(mission.items)
            for event in watcher.follow(record, deadline=time.monotonic() + 400):
                if (event.kind == EventKind.SAMPLE and event.sample.armed
                        and flown_fraction(route, scenario, event.sample.lat, event.sample.lon) >= FLOWN_FRACTION):
                    write_zone(zone_file, scenario, centre)
                    break
            assert zone_file.is_file(), "the vehicle did not fly a third of the route"
        stdout, _ = fly_err.finish(timeout=600)
    finally:
        if fly.poll() is None:
            fly.kill()
            fly.wait()
    assert stdout, fly_err.text()
    report = json.loads(stdout)
    assert_exit_matches_the_flight(fly.returncode, report, scenario)
    assert report["outcome"] == "landed"
    assert [v["version"] for v in report["replanning"]["plan_versions"]] == [1, 2]
    xy, beats = tlog_track(out / "flight.tlog", scenario)
    assert np.hypot(*(xy - centre).T).min() > ZONE_RADIUS_M + scenario.limits.drone_size_m
    armed_modes = [mode for armed, mode in beats if armed]
    assert set(armed_modes[armed_modes.index("AUTO"):]) == {"AUTO"}
    goal = mission.items[-1]
    x, y = scenario.georef.from_wgs84(np.array([goal.lat]), np.array([goal.lon]))
    assert np.hypot(xy[-1, 0] - x[0], xy[-1, 1] - y[0]) < 5.0  # landed at the goal
