"""The mocked vehicle takes a mission upload in flight as ArduPilot does (`sim.inflight`).

The flight model is driven step by step here (no socket, no wall clock): its `update` is called
with a made-up monotonic time, so every assertion is about what happened in simulated time.
Expected behaviour is ArduPilot's, read from its source and measured on Copter SITL (truncate on
MISSION_COUNT; each item written restarts the waypoint being flown from storage, Copter's
ModeAuto; advance reads storage; the completed upload keeps the current item), not from the model
under test.
"""

from __future__ import annotations

import io

import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.mavlink.wire import mavlink
from gcs_planner.sim.flight_sim import FlightModel
from gcs_planner.sim.inflight import RESTART_FAILED_TEXT, RESTARTED_TEXT, UPLOAD_DONE_TEXT, truncated, written

LAT0, LON0 = 47.3977419, 8.5455938
GCS = (255, 190)


def line(legs: int, spacing_m: float = 300.0, east: float = 0.0) -> tuple[m.MissionItem, ...]:
    """Home, takeoff to 30 m, `legs` waypoints `spacing_m` apart due north (shifted `east` metres
    from the 3rd waypoint on), land at the last."""
    dlat, dlon = spacing_m / 111_320.0, east / (111_320.0 * np.cos(np.radians(LAT0)))
    items = [m.home_item(LAT0, LON0, 488.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, LAT0, LON0, 30.0)]
    for k in range(1, legs + 1):
        items.append(m.MissionItem.at(len(items), m.CMD_NAV_WAYPOINT, LAT0 + k * dlat, LON0 + (dlon if k >= 3 else 0.0), 30.0))
    last = items[-1]
    items.append(m.MissionItem.at(len(items), m.CMD_NAV_LAND, last.lat, last.lon, 0.0))
    return tuple(items)


class Clock:
    """The made-up monotonic time the model is advanced by: 0.25 s of wall time per step, the
    most it catches up at once (`SimParams.max_lag_s`)."""

    def __init__(self, sim: FlightModel) -> None:
        self.sim, self.now = sim, 0.0
        sim.update(self.now)

    def run_until(self, condition, limit_s: float = 3000.0) -> None:
        start = self.sim.time_s
        while not condition():
            assert self.sim.time_s - start < limit_s, "not reached in simulated time"
            self.now += 0.25
            self.sim.update(self.now)


def command(sim: FlightModel, cmd: int, *params: float) -> None:
    p = [float(v) for v in params] + [0.0] * (7 - len(params))
    sim.on_command_long(mavlink.MAVLink_command_long_message(1, 1, cmd, 0, *p), GCS)


@pytest.fixture
def flying():
    """A flight model in AUTO on `line(5)`, flying to item 4 (the 3rd waypoint), and what it said."""
    out = io.BytesIO()
    sim = FlightModel(speedup=20.0)
    sim.attach(mavlink.MAVLink(out, srcSystem=1, srcComponent=1), lambda: None)
    sim.mission_changed(line(5))
    command(sim, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)  # GUIDED
    command(sim, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    command(sim, mavlink.MAV_CMD_MISSION_START, 0, 0)
    clock = Clock(sim)
    clock.run_until(lambda: sim.seq == 4)
    assert sim.mode == "AUTO" and sim.flying
    return sim, clock, out


def target(sim: FlightModel) -> tuple[float, float]:
    return round(sim._target[0], 7), round(sim._target[1], 7)


def test_storage_truncates_on_count_and_writes_each_item_as_it_arrives():
    old = line(5)
    assert truncated(old, 4) == old[:4] and truncated(old, 20) == old
    new = line(5, east=200.0)
    mixed = written(written(old, new[0]), new[1])
    assert mixed[:2] == new[:2] and mixed[2:] == old[2:]  # old and new mixed, as ArduPilot leaves it part-way
    assert written(old[:3], new[3]) == (*old[:3], new[3])  # the next seq is appended


def test_each_item_written_restarts_the_command_being_flown_from_storage(flying):
    """Copter's ModeAuto restarts the waypoint it flies at every write (its change detector; measured
    on SITL: one "Auto mission changed, restarted command" per item): the old item until that
    item is rewritten, the new one after; the next item is read from storage as it is then; the
    completed upload keeps the current item."""
    sim, clock, out = flying
    old, new = line(5), line(5, east=200.0)  # items 4-6 (waypoints 3-5) and the landing move east
    assert target(sim) == (round(old[4].lat, 7), round(old[4].lon, 7))
    sim.mission_count(len(new))
    for item in new[:4]:  # items 0-3 written: the current item, 4, is still the old one
        sim.mission_item(item)
    assert target(sim) == (round(old[4].lat, 7), round(old[4].lon, 7)) and sim.seq == 4
    assert out.getvalue().count(RESTARTED_TEXT.encode()) == 4
    sim.mission_item(new[4])  # its own item rewritten: restarted onto the new one
    assert target(sim) == (round(new[4].lat, 7), round(new[4].lon, 7))
    clock.run_until(lambda: sim.seq == 5)  # item 4 completed: the next is read from storage as it is now
    assert target(sim) == (round(old[5].lat, 7), round(old[5].lon, 7))  # the old item 5: not yet overwritten
    for item in new[5:]:
        sim.mission_item(item)
    assert target(sim) == (round(new[5].lat, 7), round(new[5].lon, 7))
    said = len(out.getvalue())
    sim.mission_changed(new)  # the upload completes
    assert sim.seq == 5 and sim.mode == "AUTO" and sim.mission_running  # nothing that runs changed
    assert UPLOAD_DONE_TEXT.encode() in out.getvalue()[said:]
    sim.set_current(5)  # MISSION_SET_CURRENT: navigation restarts at item 5 (the new one), from here
    assert target(sim) == (round(new[5].lat, 7), round(new[5].lon, 7))
    clock.run_until(lambda: not sim.armed)
    assert sim.landed and (round(sim.lat, 5), round(sim.lon, 5)) == (round(new[-1].lat, 5), round(new[-1].lon, 5))


def test_a_shorter_mission_ends_the_flight_where_the_old_command_ends(flying):
    """MISSION_COUNT truncates at once; the item being flown cannot be restarted (it is past the new
    end) and completes from its RAM copy, then there is nothing after it: the mission completes and
    Copter holds there in AUTO."""
    sim, clock, out = flying
    old = line(5)
    sim.mission_count(4)  # home, takeoff, two waypoints: item 4 (being flown) is gone from storage
    for item in old[:4]:
        sim.mission_item(item)
    sim.mission_changed(old[:4])
    assert target(sim) == (round(old[4].lat, 7), round(old[4].lon, 7))  # not restartable: the RAM copy
    assert out.getvalue().count(RESTART_FAILED_TEXT.encode()) == 4
    clock.run_until(lambda: sim.mission_complete)
    assert sim.armed and not sim.landed and sim.mode == "AUTO"
    np.testing.assert_allclose((sim.lat, sim.lon), (old[4].lat, old[4].lon), atol=3.0 / 111_320.0)


def test_brake_stops_and_holds_where_it_was_told():
    """The hold fail-safe on Copter: BRAKE (mode 17) stops and holds, in the air, wherever AUTO had it."""
    out = io.BytesIO()
    sim = FlightModel(speedup=20.0)
    sim.attach(mavlink.MAVLink(out, srcSystem=1, srcComponent=1), lambda: None)
    sim.mission_changed(line(5))
    command(sim, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
    command(sim, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    command(sim, mavlink.MAV_CMD_MISSION_START, 0, 0)
    clock = Clock(sim)
    clock.run_until(lambda: sim.seq == 4 and np.hypot(*sim.vel[:2]) > 9.0)
    told = (sim.lat, sim.lon)
    command(sim, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 17)
    assert sim.mode == "BRAKE"
    start = sim.time_s
    clock.run_until(lambda: sim.time_s - start > 120.0)
    assert sim.armed and not sim.landed and sim.seq == 4
    north = (sim.lat - told[0]) * 111_320.0
    assert abs(north) < 3.0 and np.hypot(*sim.vel[:2]) < 0.5  # back over the point, stopped
