"""The energy model against a whole flight on ArduCopter SITL (issue 24; docs/energy.md, "Measured on ArduPilot SITL").

The shipped default scenario's plan is flown on SITL with SIM_WIND_SPD / SIM_WIND_DIR set to the
scenario's wind (4 m/s from 270 deg), home at the mission's item 0 (the DEM's ground at the
start), and the time and energy the mission gate predicts for it (`check_mission(...).flight`,
the airframe `data/sitl_copter.toml`: SITL's own powers and largest airspeed, measured from two
other flights) are held to the whole flight, arming to disarming, within 15 %.

SITL's own world is flat at home's altitude, and the goal's ground is 367 m above home on the
DEM: a landing there would go on through 367 m of ground that is not there. So the terrain
server (`mavlink.terrain`, as `fly` with a scenario runs it) serves the scenario's DEM during the
flight: SITL's `SIM_TERRAIN` makes its simulated ground follow what its terrain database holds
(`Aircraft::ground_height_difference`), and the copter lands on the goal's ground, as on real ground.

Expected values are the model's prediction from the mission (the thing under test is that
prediction); nothing is taken from the flight report. The airframe file's numbers are SITL's own:
`test_the_airframe_file_is_what_sitl_flies` measures them again from the calibration flights
(still air and 4 m/s from 270 deg). Skipped, saying so, where ../shared/sitl/ is absent.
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
from gcs_planner.mavlink.terrain import TerrainServer, dem_heights
from gcs_planner.outputs.flight_report import flight_report, write_flight_files
from gcs_planner.world.loader import load_vehicle_file
from gcs_planner.world.scenario import Weather

pytestmark = [pytest.mark.sitl_flight, pytest.mark.timeout(1800)]
ROOT = Path(__file__).resolve().parents[1]
AIRFRAME = Path(__file__).resolve().parent / "data" / "sitl_copter.toml"
WIND = Weather(4.0, 270.0)  # SIM_WIND_DIR is where the wind comes from, as [weather] wind_from_deg
WITHIN = 0.15


def test_the_default_missions_time_and_energy_within_15_percent_of_a_whole_sitl_flight_in_wind(ardupilot, tmp_path):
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
    server = TerrainServer(dem_heights(scenario))
    with FlightLink(sitl.url, connect_timeout=30, tlog=tmp_path / "flight.tlog") as link, server.attach(link):
        link.upload(items)  # after wait_ready(armable=True) its mission storage is up
        assert link.verify(items) == []
        link.start_mission()
        for _ in link.follow(record, deadline=time.monotonic() + 1500):
            pass
    assert record.outcome == "landed", (record.outcome, record.texts[-10:])
    assert server.pieces_sent > 0 and not server.unserved  # the route lies inside the DEM

    t = np.array([s.t_s for s in record.samples])
    rel = np.array([s.rel_alt_m for s in record.samples])
    armed = np.array([s.armed for s in record.samples])
    landing = np.array([s.seq == land.seq for s in record.samples]) & armed
    t_armed, t_disarmed = t[armed][0], t[armed][-1]
    t_land = t[landing][0]
    flown_s = t_disarmed - t_armed
    flown_wh = _energy_wh(record, t_armed, t_disarmed)
    summary = {"predicted_s": round(predicted.time_s, 1), "flown_s": round(flown_s, 1),
               "time_error_pct": round(100 * (predicted.time_s / flown_s - 1), 1),
               "predicted_wh": round(predicted.energy_wh, 2), "flown_wh": round(flown_wh, 2),
               "energy_error_pct": round(100 * (predicted.energy_wh / flown_wh - 1), 1),
               "landing_predicted_s": round(predicted.legs[-1].time_s, 1), "landing_flown_s": round(t_disarmed - t_land, 1),
               "touchdown_above_home_m": round(float(rel[armed][-1]), 1), "goal_ground_above_home_m": round(land.z, 1),
               "terrain_pieces_sent": server.pieces_sent}
    print("\nArduCopter SITL over the DEM, default mission, 4 m/s from 270 deg:", json.dumps(summary))
    (tmp_path / "energy_sitl.json").write_text(json.dumps(summary, indent=1))
    write_flight_files(tmp_path / "flight", record, scenario, flight_report(record, scenario))  # the report's table
    # SITL's ground followed the DEM: it touched down on the goal's ground (SITL interpolates a 100 m grid of it)
    assert rel[armed][-1] == pytest.approx(land.z, abs=5.0), summary
    assert abs(predicted.time_s / flown_s - 1) <= WITHIN, summary
    assert abs(predicted.energy_wh / flown_wh - 1) <= WITHIN, summary
    # the landing as ArduCopter flies it over ground: the descent rate, then LAND_SPEED for the last
    # LAND_ALT_LOW above the ground
    assert abs(predicted.legs[-1].time_s / (t_disarmed - t_land) - 1) <= WITHIN, summary


def _energy_wh(record: FlightRecord, t0: float, t1: float) -> float:
    """Volts x amps (SYS_STATUS) integrated from t0 to t1 (vehicle seconds)."""
    p = [(s.t_s, s.voltage_v * s.current_a) for s in record.power
         if s.voltage_v is not None and s.current_a is not None and t0 <= s.t_s <= t1]
    ts, watts = np.array(p).T
    return float(np.sum(np.diff(ts) * (watts[1:] + watts[:-1]) / 2.0) / 3600.0)


CALIBRATION_HOME = (36.518342, -84.190257, 388.52)  # the default mission's home
CALIBRATION_LEG_M = 1500.0


def calibration_mission() -> tuple[m.MissionItem, ...]:
    """Take-off to 50 m, a 30 s hold there, 1.5 km east and back at 50 m, land: a hover, a climb and
    level cruise both ways, the log an airframe's numbers are read from (docs/energy.md)."""
    lat, lon, alt = CALIBRATION_HOME
    east = lon + CALIBRATION_LEG_M / (111_320.0 * np.cos(np.radians(lat)))
    return (m.home_item(lat, lon, alt), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, lat, lon, 50.0),
            m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, lat, lon, 50.0, params=(30.0,)),
            m.MissionItem.at(3, m.CMD_NAV_WAYPOINT, lat, east, 50.0), m.MissionItem.at(4, m.CMD_NAV_WAYPOINT, lat, lon, 50.0),
            m.MissionItem.at(5, m.CMD_NAV_LAND, lat, lon, 0.0))


def fly_calibration(ardupilot, tmp_path: Path, wind: Weather) -> FlightRecord:
    items = calibration_mission()
    sitl = ardupilot("copter", (*CALIBRATION_HOME, 0.0), params={"SIM_WIND_SPD": wind.wind_m_s,
                                                                 "SIM_WIND_DIR": wind.wind_from_deg})
    sitl.wait_ready(armable=True)
    record = FlightRecord(items)
    with FlightLink(sitl.url, connect_timeout=30, tlog=tmp_path / f"calibration-{wind.wind_m_s:g}.tlog") as link:
        link.upload(items)
        assert link.verify(items) == []
        link.start_mission()
        for _ in link.follow(record, deadline=time.monotonic() + 900):
            pass
    assert record.outcome == "landed", (record.outcome, record.texts[-10:])
    return record


def phases(record: FlightRecord) -> dict[str, np.ndarray]:
    """Each power sample (W) beside the vehicle's state nearest before it: hovering at 50 m,
    climbing at WPNAV_SPEED_UP, level flight over 9 m/s on the outbound (east) and return legs."""
    t = np.array([s.t_s for s in record.samples])
    watts = [(p.t_s, p.voltage_v * p.current_a) for p in record.power if p.voltage_v is not None and p.current_a is not None]
    out: dict[str, list[float]] = {"hover": [], "climb": [], "east": [], "west": []}
    speeds: dict[str, list[float]] = {"east": [], "west": [], "climb": []}
    for t_s, w in watts:
        k = np.searchsorted(t, t_s) - 1
        if k < 0:
            continue
        s = record.samples[k]
        ground = float(np.hypot(s.vn, s.ve))
        if s.armed and s.rel_alt_m > 45.0 and ground < 0.3 and abs(s.vd) < 0.2:
            out["hover"].append(w)
        elif s.armed and s.vd < -2.0:
            out["climb"].append(w)
            speeds["climb"].append(-s.vd)
        elif ground > 5.0 and abs(s.vd) < 0.2 and s.seq in (3, 4):
            leg = "east" if s.seq == 3 else "west"
            out[leg].append(w)
            speeds[leg].append(ground)
    result = {k: np.array(v) for k, v in out.items()}
    result.update({f"{k}_speed": np.array(v) for k, v in speeds.items() if k != "climb"})
    result["climb_rate"] = np.array(speeds["climb"])
    return result


def test_the_airframe_file_is_what_sitl_flies(ardupilot, tmp_path):
    """data/sitl_copter.toml, measured again: in still air the hover, level-cruise and climb
    powers (SYS_STATUS volts x amps, median over each phase); in 4 m/s from 270 deg the ground speed
    held downwind (WPNAV_SPEED, 10 m/s) and made upwind, whose sum with the wind is the copter's
    largest airspeed. Each within 3 % of the file."""
    airframe = load_vehicle_file(AIRFRAME)
    still = phases(fly_calibration(ardupilot, tmp_path, Weather(0.0, 0.0)))
    windy = phases(fly_calibration(ardupilot, tmp_path, WIND))
    hover, climb = float(np.median(still["hover"])), float(np.median(still["climb"]))
    cruise = float(np.median(np.concatenate([still["east"], still["west"]])))
    climb_w_per_m_s = (climb - hover) / float(np.median(still["climb_rate"]))
    downwind, upwind = float(np.median(windy["east_speed"])), float(np.median(windy["west_speed"]))
    measured = {"hover_w": round(hover, 1), "cruise_w": round(cruise, 1), "climb_w_per_m_s": round(climb_w_per_m_s, 1),
                "downwind_m_s": round(downwind, 2), "max_airspeed_m_s": round(upwind + WIND.wind_m_s, 2)}
    print("\nSITL's airframe, measured:", json.dumps(measured))
    assert hover == pytest.approx(airframe.hover_w, rel=0.03) and cruise == pytest.approx(airframe.cruise_w, rel=0.03)
    assert climb_w_per_m_s == pytest.approx(airframe.climb_w_per_m_s, rel=0.25)  # a small difference of two powers
    assert downwind == pytest.approx(10.0, abs=0.1)  # WPNAV_SPEED held over the ground, whatever the tailwind
    assert upwind + WIND.wind_m_s == pytest.approx(airframe.max_airspeed_m_s, rel=0.03)
