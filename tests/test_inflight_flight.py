"""`fly --watch` on the mocked vehicle: a zone written on the remaining route in flight is avoided
without leaving AUTO; one off the route changes nothing; one round the goal holds the vehicle.

The default plan (pinned in tests/data) is flown by the mock's flight model (an ArduCopter, as
`mock-vehicle --sim`). The zone file is written when the record's position (a SAMPLE event) is a third
of the way along the route (an event, never a sleep); every deadline is generous, for a
loaded machine. The expected values come from the zone the test writes (its centre and radius, D
from the scenario) and from the .tlog read back with pymavlink, never from the report under test.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from inflight_case import (FLOWN_FRACTION, SPEEDUP, ZONE_FRACTION, ZONE_RADIUS_M, along, count_in_tlog, flown_fraction,  # noqa: F401
                           plan, said, tlog_track, write_zone)

import gcs_planner as gp
from gcs_planner.api.inflight import InflightFlight, InflightKind, ReplanOptions
from gcs_planner.api.vehicle import flight_record, gate_upload
from gcs_planner.mavlink.flight import EventKind, FailSafe, Outcome
from gcs_planner.outputs.flight_report import ground_amsl
from gcs_planner.sim.flight_sim import FlightModel
from gcs_planner.sim.vehicle import MockVehicle

pytestmark = pytest.mark.timeout(600)


def fly_with_zone(plan, tmp_path, zone_xy: np.ndarray | None, *, on_no_route: FailSafe = FailSafe.HOLD,
                  malformed_first: bool = False, deadline_s: float = 400.0):
    """Fly the default plan through the API with one watched file, written when the record's position
    is a third of the way along the route; the flight, its events and the .tlog."""
    scenario, mission, _, route = plan
    zone_file = tmp_path / "zones.geojson"
    if malformed_first:
        zone_file.write_text('{"type": "FeatureCollection", "features": [{"type": "Feature"')
    tlog = tmp_path / "flight.tlog"
    sim = FlightModel(speedup=SPEEDUP, ground=ground_amsl(scenario))
    events, written_at = [], None
    with MockVehicle(sim=sim) as mock, gp.connect(mock.url, tlog=tlog, item_timeout_s=0.2, retries=10) as vehicle:
        record = flight_record(vehicle.upload(gate_upload(mission, scenario=scenario), verify=True))
        flight = InflightFlight(vehicle, record, scenario, watch=[zone_file],
                                options=ReplanOptions(speedup=SPEEDUP, on_no_route=on_no_route))
        vehicle.start_mission()
        for event in flight.follow(deadline=time.monotonic() + deadline_s):
            events.append(event)
            if (event.kind == EventKind.SAMPLE and written_at is None
                    and flown_fraction(route, scenario, event.sample.lat, event.sample.lon) >= FLOWN_FRACTION):
                written_at = record.t_s
                if zone_xy is not None:
                    write_zone(zone_file, scenario, zone_xy)
            if event.kind == InflightKind.FAIL_SAFE:
                held = len(record.samples)
            if record.fail_safes and len(record.samples) > held + 400:  # 100 s of vehicle time held
                break
        flown_by = sim
    return flight, record, events, tlog, written_at, flown_by


def test_a_zone_on_the_remaining_route_is_avoided_in_auto_and_the_flight_lands_at_the_goal(plan, tmp_path):
    scenario, mission, _, route = plan
    centre, _ = along(route, ZONE_FRACTION)  # on the remaining route, ~2.3 km past the vehicle when it appears
    flight, record, events, tlog, written_at, sim = fly_with_zone(plan, tmp_path, centre)
    kinds = [e.kind for e in events]
    assert InflightKind.ZONES in kinds and InflightKind.SWITCHED in kinds, (written_at, said(events))
    assert flight.failure is None and record.outcome == Outcome.LANDED
    assert len(record.versions) == 2 and record.versions[1].t_s > written_at
    xy, beats = tlog_track(tlog, scenario)
    keep_out = ZONE_RADIUS_M + scenario.limits.drone_size_m
    assert np.hypot(*(xy - centre).T).min() > keep_out  # never within R + D of the new zone
    armed_modes = [mode for armed, mode in beats if armed]
    assert armed_modes and set(armed_modes[armed_modes.index("AUTO"):]) == {"AUTO"}  # AUTO from the start to landing
    goal = mission.items[-1]
    lat, lon = sim.lat, sim.lon
    assert not sim.armed and sim.landed
    assert abs(lat - goal.lat) * 111_320 < 5.0 and abs(lon - goal.lon) * 111_320 * np.cos(np.radians(lat)) < 5.0
    assert count_in_tlog(tlog, "MISSION_COUNT") == 2  # the vehicle's answers to the two read-backs: two uploads


def test_a_zone_off_the_route_uploads_nothing(plan, tmp_path):
    scenario, mission, _, route = plan
    centre, _ = along(route, ZONE_FRACTION)
    a, b = np.array([[p.x, p.y] for p in route.cruise])[[0, -1]]
    normal = np.array([-(b - a)[1], (b - a)[0]]) / np.hypot(*(b - a))
    far = centre + 4000.0 * normal  # 4 km beside the route (the default route bends far less than that)
    far = np.clip(far, [scenario.area[0] + 500, scenario.area[2] + 500], [scenario.area[1] - 500, scenario.area[3] - 500])
    P = np.array([[p.x, p.y] for p in route.cruise])
    assert min(np.hypot(*(P - far).T)) > 2 * ZONE_RADIUS_M  # by hand: off the route
    flight, record, events, tlog, _, _ = fly_with_zone(plan, tmp_path, far)
    kinds = [e.kind for e in events]
    assert InflightKind.UNCHANGED in kinds and InflightKind.SWITCHED not in kinds
    assert flight.failure is None and record.outcome == Outcome.LANDED and len(record.versions) == 1
    assert count_in_tlog(tlog, "MISSION_COUNT") == 1  # the take-off upload's read-back only


def test_a_zone_round_the_goal_holds_the_vehicle_outside_it(plan, tmp_path):
    scenario, mission, _, route = plan
    goal = np.array([route.cruise[-1].x, route.cruise[-1].y])
    flight, record, events, tlog, _, sim = fly_with_zone(plan, tmp_path, goal)
    assert record.fail_safes and record.fail_safes[0].mode == "BRAKE"
    assert "goal inside" in flight.failure
    xy, beats = tlog_track(tlog, scenario)
    assert np.hypot(*(xy - goal).T).min() > ZONE_RADIUS_M + scenario.limits.drone_size_m
    assert beats[-1] == (True, "BRAKE") and sim.armed and not sim.landed  # holding in the air, not flying on
    assert count_in_tlog(tlog, "MISSION_COUNT") == 1  # nothing was uploaded


def test_a_malformed_watched_file_is_reported_and_ignored(plan, tmp_path):
    scenario, mission, _, route = plan
    flight, record, events, tlog, _, _ = fly_with_zone(plan, tmp_path, None, malformed_first=True)
    malformed = [e for e in events if getattr(e, "kind", None) == InflightKind.MALFORMED]
    assert len(malformed) == 1 and "zones.geojson" in malformed[0].text and "not valid JSON" in malformed[0].text
    assert flight.failure is None and record.outcome == Outcome.LANDED and len(record.versions) == 1
