"""The energy model against a whole flight on ArduCopter SITL (issue 24; docs/energy.md, "Measured on ArduPilot SITL").

The shipped default scenario's plan is flown on SITL with SIM_WIND_SPD / SIM_WIND_DIR set to the
scenario's wind (4 m/s from 270 deg), home at the mission's item 0 (the DEM's ground at the
start), and the time and energy the mission gate predicts for it (`check_mission(...).flight`,
the airframe `data/sitl_copter.toml`: SITL's own powers, measured from one other flight) are held
to what it flew, within 15 %.

SITL's world is flat at home's altitude, and the goal's ground is 367 m above home on the DEM.
ArduCopter descends at WPNAV_SPEED_DN until LAND_ALT_LOW above what it takes as the ground (the
NAV_LAND's altitude, the DEM's ground) and then at LAND_SPEED, as it would over real ground; in
SITL it then goes on at 0.5 m/s through the 367 m of ground that is not there. The flight is
therefore taken from arming to the moment it reaches the planned ground under the goal, which is
the touchdown on real ground; what SITL adds below is reported beside it, never compared.

Expected values are the model's prediction from the mission (the thing under test is that
prediction); nothing is taken from the flight report. Skipped, saying so, where ../shared/sitl/ is absent.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.api.scenarios import load_scenario
from gcs_planner.checks.mission import check_mission
from gcs_planner.mavlink.flight import FlightLink, FlightRecord
from gcs_planner.outputs.flight_report import flight_report, write_flight_files
from gcs_planner.world.scenario import Weather

pytestmark = [pytest.mark.sitl_flight, pytest.mark.timeout(1800)]
ROOT = Path(__file__).resolve().parents[1]
AIRFRAME = Path(__file__).resolve().parent / "data" / "sitl_copter.toml"
WIND = Weather(4.0, 270.0)  # SIM_WIND_DIR is where the wind comes from, as [weather] wind_from_deg
WITHIN = 0.15


def test_the_default_missions_time_and_energy_within_15_percent_of_a_sitl_flight_in_wind(ardupilot, tmp_path):
    folder = tmp_path / "plan"
    proc = subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "plan", "--out", str(folder)],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    mission = m.read_mission(folder)
    items = mission.items
    scenario = load_scenario(None, vehicle=AIRFRAME, wind=WIND)
    predicted = check_mission(mission, scenario=scenario).flight
    assert predicted is not None and not predicted.unflyable
    home, land = items[0], items[-1]
    assert land.command == m.CMD_NAV_LAND and land.z > 300.0  # the goal's ground, above home (relative frame)

    sitl = ardupilot("copter", (home.lat, home.lon, home.z, 0.0),
                     params={"SIM_WIND_SPD": WIND.wind_m_s, "SIM_WIND_DIR": WIND.wind_from_deg})
    sitl.wait_ready(armable=True)
    record = FlightRecord(items)
    with FlightLink(sitl.url, connect_timeout=30, tlog=tmp_path / "flight.tlog") as link:
        link.upload(items)  # after wait_ready(armable=True) its mission storage is up
        assert link.verify(items) == []
        link.start_mission()
        for _ in link.follow(record, deadline=time.monotonic() + 1500):
            pass
    assert record.outcome == "landed", (record.outcome, record.texts[-10:])

    t = np.array([s.t_s for s in record.samples])
    rel = np.array([s.rel_alt_m for s in record.samples])
    armed = np.array([s.armed for s in record.samples])
    landing = np.array([s.seq == land.seq for s in record.samples]) & armed
    t_armed, t_disarmed = t[armed][0], t[armed][-1]
    t_land = t[landing][0]
    t_ground = t[landing & (rel <= land.z)][0]  # where it would touch down on the DEM's ground
    flown_s = t_ground - t_armed
    flown_wh = _energy_wh(record, t_armed, t_ground)
    summary = {"predicted_s": round(predicted.time_s, 1), "flown_to_planned_ground_s": round(flown_s, 1),
               "time_error_pct": round(100 * (predicted.time_s / flown_s - 1), 1),
               "predicted_wh": round(predicted.energy_wh, 2), "flown_to_planned_ground_wh": round(flown_wh, 2),
               "energy_error_pct": round(100 * (predicted.energy_wh / flown_wh - 1), 1),
               "landing_predicted_s": round(predicted.legs[-1].time_s, 1),
               "landing_flown_to_planned_ground_s": round(t_ground - t_land, 1),
               "sitl_below_the_planned_ground_s": round(t_disarmed - t_ground, 1),
               "sitl_whole_flight_s": round(t_disarmed - t_armed, 1)}
    print("\nArduCopter SITL, default mission, 4 m/s from 270 deg:", json.dumps(summary))
    (tmp_path / "energy_sitl.json").write_text(json.dumps(summary, indent=1))
    # the flight report's predicted-against-flown table (its landing runs on to SITL's touchdown)
    write_flight_files(tmp_path / "flight", record, scenario, flight_report(record, scenario))
    assert abs(predicted.time_s / flown_s - 1) <= WITHIN, summary
    assert abs(predicted.energy_wh / flown_wh - 1) <= WITHIN, summary
    # the landing as ArduCopter flies it over ground: the descent rate, then LAND_SPEED for the last
    # LAND_ALT_LOW above what it takes as the ground (the NAV_LAND's altitude)
    assert abs(predicted.legs[-1].time_s / (t_ground - t_land) - 1) <= WITHIN, summary
    below = (t > t_ground) & armed & (rel > 10.0)  # SITL's phantom descent: LAND_SPEED all the way
    assert np.median(np.diff(rel[below]) / np.diff(t[below])) == pytest.approx(-0.5, abs=0.05)


def _energy_wh(record: FlightRecord, t0: float, t1: float) -> float:
    """Volts x amps (SYS_STATUS) integrated from t0 to t1 (vehicle seconds)."""
    p = [(s.t_s, s.voltage_v * s.current_a) for s in record.power
         if s.voltage_v is not None and s.current_a is not None and t0 <= s.t_s <= t1]
    ts, watts = np.array(p).T
    return float(np.sum(np.diff(ts) * (watts[1:] + watts[:-1]) / 2.0) / 3600.0)
