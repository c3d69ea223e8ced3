"""Flights on ArduPilot SITL from ../shared/sitl/ (marker `sitl_flight`: `pytest -m sitl_flight`).

1. ArduCopter: `gcs-planner fly PLAN --arm` of a short plan, take-off to landing, with the
   flight report; `gcs-planner monitor` on SITL's second port (SERIAL1) follows that flight to
   the same landing, commanding nothing.
2. ArduPlane: a shipped scenario's plan flown by the fixed-wing from take-off to landing, and the
   planner's 45 deg climb and turn limits set against what the plane flew (docs/flight.md).

Expected values come from the mission itself (its waypoints, its legs' geometry), never from the
report under test. Skipped, saying so, where ../shared/sitl/ is absent.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.errors import VehicleRejected
from gcs_planner.mavlink.wire import mavlink

from .helpers import Lines
from .test_flight import line_mission

pytestmark = [pytest.mark.sitl_flight, pytest.mark.timeout(600)]
ROOT = Path(__file__).resolve().parents[1]


def gcs(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "gcs_planner", "--quiet", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)


def test_fly_arm_a_short_plan_to_landing_while_monitor_joins(ardupilot, tmp_path):
    items = line_mission(3, spacing_m=200.0, lat0=-35.3632621, lon0=149.1652374)  # SITL's CMAC home
    items = (m.home_item(-35.3632621, 149.1652374, 584.09), *items[1:])
    folder = tmp_path / "short"
    m.write_plan(folder / "mission.plan", m.Mission(items))
    sitl = ardupilot("copter", (-35.3632621, 149.1652374, 584.09, 0))
    sitl.wait_ready(armable=True)
    # monitor on SERIAL1 first, watching before anything is armed: at speedup 30 the whole flight is
    # a few wall seconds, less than a loaded machine takes to start a Python process
    monitor = gcs("monitor", "--connect", sitl.second_url, "--plan", str(folder), "--out", str(tmp_path / "monitor"),
                  "--json", "--timeout", "420")
    mon_err = Lines(monitor)
    fly = None
    try:
        mon_err.wait_for("watching system 1", timeout=120)
        fly = gcs("fly", str(folder), "--connect", sitl.url, "--arm", "--json", "--timeout", "420")
        fly_err = Lines(fly)
        fly_out, _ = fly_err.finish(timeout=480)
        mon_out, _ = mon_err.finish(timeout=120)
    finally:
        for proc in (fly, monitor):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait()
    assert fly.returncode == 0, fly_err.text()
    report = json.loads(fly_out)
    nav = len(items) - 1  # takeoff, three waypoints, land
    assert report["outcome"] == "landed"
    # ArduCopter reports MISSION_ITEM_REACHED for the takeoff and every waypoint, in order, but not
    # for NAV_LAND (it ends the mission by disarming on touchdown; the mock reports it): the landing
    # is where the last position was, within a few metres of the land item
    reached = {w["seq"]: w for w in report["waypoints"] if w["reached"]}
    assert sorted(reached) in ([1, 2, 3, 4], [1, 2, 3, 4, 5]), report["waypoints"]
    assert [reached[s]["t_s"] for s in (1, 2, 3, 4)] == sorted(reached[s]["t_s"] for s in (1, 2, 3, 4))
    assert all(reached[s]["miss_m"] <= 3.0 for s in (2, 3, 4))  # WPNAV_RADIUS 2 m, and the track between samples
    with open(folder / "flight" / "track.csv") as f:
        last = list(csv.DictReader(f))[-1]
    land = items[-1]
    north = (float(last["lat"]) - land.x * 1e-7) * 111_320.0
    east = (float(last["lon"]) - land.y * 1e-7) * 111_320.0 * math.cos(math.radians(land.x * 1e-7))
    assert math.hypot(north, east) < 5.0 and float(last["alt_rel_m"]) < 1.0  # on the ground at the land item
    legs = [g for g in report["legs"] if g.get("cross_track_max_m") is not None]
    assert legs and all(g["cross_track_max_m"] <= 10.0 for g in legs), legs  # straight 200 m legs
    assert report["distance"]["flown_m"] == pytest.approx(report["distance"]["planned_m"], rel=0.15)
    for name in ("flight.json", "flight.md", "track.csv", "flight.tlog"):
        assert (folder / "flight" / name).stat().st_size > 0
    # monitor, a second ground station on SERIAL1, commanded nothing and followed the flight to the
    # same landing, every waypoint in order
    assert monitor.returncode == 0, mon_err.text()
    watched = json.loads(mon_out)
    assert watched["outcome"] == "landed", watched
    assert [w["seq"] for w in watched["waypoints"] if w["reached"]][:4] == [1, 2, 3, 4]


# ---------------------------------------------------------------------------- ArduPlane


PLANE_AUTO = 10  # ArduPlane's custom mode numbers (Plane/mode.h): AUTO 10
PLANE_TAKEOFF_PITCH_DEG = 15.0  # NAV_TAKEOFF param1: the minimum pitch of the climb-out
PLANE_APPROACH_M = 60.0  # LOITER_TO_ALT down to this above home, then a glide to the land point
PLANE_GLIDE_M = 1200.0  # 60 m over 1.2 km: a 2.9 deg glide slope, LAND_PITCH_DEG 1 and a 3 s flare


def plane_mission(planned: tuple[m.MissionItem, ...]) -> tuple[m.MissionItem, ...]:
    """The plan's mission as a fixed-wing flies it (what ArduPlane needs, Plane/commands_logic.cpp):
    NAV_TAKEOFF with a climb-out pitch (param1; the copter plan leaves it 0), the plan's waypoints
    as planned, then instead of a copter's vertical descent at the goal a landing approach: a
    NAV_LOITER_TO_ALT over the goal down to 60 m, and a NAV_LAND 1.2 km further on the final leg's
    heading, on SITL's flat ground at home (0 m above home)."""
    home, takeoff, *route, land = planned
    takeoff = replace(takeoff, param1=PLANE_TAKEOFF_PITCH_DEG)
    goal, before = route[-1], route[-2]
    heading = math.atan2((goal.y - before.y) * math.cos(math.radians(goal.x * 1e-7)), goal.x - before.x)
    lat, lon = goal.x * 1e-7, goal.y * 1e-7
    loiter = m.MissionItem.at(0, 31, lat, lon, PLANE_APPROACH_M, params=(0.0, 0.0, 0.0, 0.0))  # NAV_LOITER_TO_ALT
    land_lat = lat + PLANE_GLIDE_M * math.cos(heading) / 111_320.0
    land_lon = lon + PLANE_GLIDE_M * math.sin(heading) / (111_320.0 * math.cos(math.radians(lat)))
    touchdown = m.MissionItem.at(0, m.CMD_NAV_LAND, land_lat, land_lon, 0.0)
    return m.renumber((home, takeoff, *route, loiter, touchdown), m.MISSION_TYPE_MISSION)


def leg_angles(items: tuple[m.MissionItem, ...]) -> tuple[list[float], list[float]]:
    """Planned climb angle of every leg between waypoints and the turn at every inner waypoint (deg),
    in a local flat frame at the first item: the quantities the planner's 45 deg limits bound."""
    lat0 = items[0].x * 1e-7
    pts = np.array([[it.x * 1e-7 * 111_320.0, it.y * 1e-7 * 111_320.0 * math.cos(math.radians(lat0)), it.z]
                    for it in items])
    d = np.diff(pts, axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    climbs = np.degrees(np.arctan2(d[:, 2], horiz))
    heading = np.arctan2(d[:, 1], d[:, 0])
    turns = np.degrees(np.abs((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi))
    return climbs.tolist(), turns.tolist()


def test_arduplane_flies_a_shipped_plan_from_takeoff_to_landing(ardupilot, tmp_path):
    """The shipped default scenario's plan, flown by ArduPlane SITL (plane.parm: AIRSPEED_CRUISE
    22 m/s, PTCH_LIM_MAX_DEG 25, ROLL_LIMIT_DEG 65, WP_RADIUS 50 m, TECS at its defaults:
    TECS_CLMB_MAX 5 m/s, TECS_SINK_MAX 5 m/s). What the planner's 45 deg limits allow is set
    against what the plane flew: the climb angle of its track and its heading change at each
    waypoint (docs/flight.md, "ArduPlane")."""
    from gcs_planner.mavlink.flight import FlightLink, FlightRecord
    from gcs_planner.outputs.flight_report import flight_report, write_flight_files

    folder = tmp_path / "plan"
    proc = subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "plan", "--out", str(folder)],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    planned = m.read_mission(folder).items
    items = plane_mission(planned)
    home = planned[0]
    sitl = ardupilot("plane", (home.x * 1e-7, home.y * 1e-7, home.z, 0.0))
    sitl.wait_ready(armable=True)
    record = FlightRecord(items)
    with FlightLink(sitl.url, connect_timeout=30, tlog=tmp_path / "flight.tlog") as link:
        link.upload(items)
        assert link.verify(items) == []
        # Copter's ground start (GUIDED 4, AUTO 3) would be AUTOTUNE and TRAINING here: refused
        # before anything is sent, the plane still disarmed
        assert link.modes()["AUTO"] == PLANE_AUTO
        with pytest.raises(VehicleRejected, match="implemented for ArduCopter's ground start"):
            link.start_mission()
        assert not link.heartbeat().base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        link.set_mode("AUTO")  # by the plane's own number
        link.arm()  # armed in AUTO, ArduPlane starts the mission: the take-off
        for _ in link.follow(record, deadline=time.monotonic() + 480):
            pass
    report = flight_report(record)
    write_flight_files(tmp_path / "flight", record, None, report)
    assert report["outcome"] == "landed", (report["outcome"], record.texts[-10:])
    waypoints = [w for w in report["waypoints"] if w["command"] == "waypoint"]
    assert waypoints and all(w["reached"] for w in waypoints), report["waypoints"]
    seqs = [w["seq"] for w in waypoints]
    assert [w["t_s"] for w in waypoints] == sorted(w["t_s"] for w in waypoints) and seqs == sorted(seqs)

    # what the plan asked of the plane, and what it flew (track samples, 4 Hz of vehicle time)
    S = record.samples
    t = np.array([s.t_s for s in S])
    speed = np.hypot([s.vn for s in S], [s.ve for s in S])
    climb_rate = -np.array([s.vd for s in S])
    cruising = (speed > 15.0) & (t > reached_at(report, seqs[0]))  # after the take-off, before the approach
    cruising &= t < reached_at(report, seqs[-1])
    flown_climb = np.degrees(np.arctan2(climb_rate[cruising], speed[cruising]))
    plan_climbs, plan_turns = leg_angles(tuple(it for it in items[1:] if it.command == m.CMD_NAV_WAYPOINT))
    heading = np.degrees(np.arctan2([s.ve for s in S], [s.vn for s in S]))
    flown_turns = []
    for w in waypoints[1:-1]:  # heading 20 s before and after each inner waypoint
        at = reached_at(report, w["seq"])
        before = heading[np.argmin(np.abs(t - (at - 20.0)))]
        after = heading[np.argmin(np.abs(t - (at + 20.0)))]
        flown_turns.append(abs((after - before + 180.0) % 360.0 - 180.0))
    summary = {"planned_climb_max_deg": round(max(np.abs(plan_climbs)), 1),
               "flown_climb_max_deg": round(float(flown_climb.max()), 1),
               "flown_descent_max_deg": round(float(-flown_climb.min()), 1),
               "planned_turn_max_deg": round(max(plan_turns), 1),
               "flown_turn_max_deg": round(max(flown_turns), 1),
               "cross_track_max_m": max(g["cross_track_max_m"] for g in report["legs"] if g.get("cross_track_max_m")),
               "flight_time_s": report["time"]["flown_s"], "waypoints": report["waypoints_reached"],
               "cross_track_by_leg_m": {f"{g['from_seq']}-{g['to_seq']}": g.get("cross_track_max_m")
                                        for g in report["legs"]},
               "miss_by_waypoint_m": {w["seq"]: w["miss_m"] for w in report["waypoints"]},
               "flown_turns_deg": [round(v, 1) for v in flown_turns],
               "planned_turns_deg": [round(v, 1) for v in plan_turns]}
    print("\nArduPlane on the default plan:", json.dumps(summary))
    (tmp_path / "flight" / "plane_limits.json").write_text(json.dumps(summary, indent=1))
    # the plan's own legs are within 45 deg; the plane's climbs are bounded by TECS_CLMB_MAX / cruise
    # speed and PTCH_LIM_MAX_DEG, far inside 45 deg, and it turned through each planned turn
    assert summary["planned_climb_max_deg"] <= 45.0 and summary["planned_turn_max_deg"] <= 45.0
    assert summary["flown_climb_max_deg"] < 30.0
    assert all(abs(f - p) <= 20.0 for f, p in zip(flown_turns, plan_turns)), (flown_turns, plan_turns)


def reached_at(report: dict, seq: int) -> float:
    return next(w["t_s"] for w in report["waypoints"] if w["seq"] == seq)
