"""The pieces of the in-flight switch on their own: the zone watch, the splice, the upload's
`set_current`, the fail-safe modes. Expected values by hand (the items, the files written) and from
what the mocked vehicle holds afterwards."""

from __future__ import annotations

import json
import os

import pytest

import gcs_planner as gp
from gcs_planner import mission as m
from gcs_planner.api.zone_watch import ZoneWatch
from gcs_planner.errors import InputError
from gcs_planner.mavlink.flight import FailSafe, FlightLink
from gcs_planner.mavlink.upload import UploadOptions, upload_lists
from gcs_planner.mission.splice import splice_mission
from gcs_planner.sim.flight_sim import FlightModel
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig

LAT0, LON0 = 47.3977419, 8.5455938


def circle(lat: float, radius_m: float) -> str:
    return json.dumps({"type": "Feature", "properties": {"radius_m": radius_m},
                       "geometry": {"type": "Point", "coordinates": [LON0, lat]}})


def line(n: int) -> tuple[m.MissionItem, ...]:
    """Home, takeoff, n waypoints 100 m apart due north, land at the last."""
    items = [m.home_item(LAT0, LON0, 488.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, LAT0, LON0, 30.0)]
    items += [m.MissionItem.at(2 + k, m.CMD_NAV_WAYPOINT, LAT0 + (k + 1) * 0.0009, LON0, 30.0) for k in range(n)]
    items.append(m.MissionItem.at(len(items), m.CMD_NAV_LAND, items[-1].lat, LON0, 0.0))
    return tuple(items)


def test_the_watch_sees_creation_rewrite_atomic_replacement_and_reports_a_malformed_file(tmp_path):
    path = tmp_path / "z.geojson"
    watch = ZoneWatch([path])
    assert watch.poll() == []  # not there yet: nothing
    path.write_text(circle(47.40, 100.0))
    (first,) = watch.poll()
    assert first.error is None and [z.radius_m for z in first.zones] == [100.0]
    assert watch.poll() == []  # unchanged: nothing
    path.write_text(circle(47.40, 250.0))  # rewritten in place: another size
    assert [z.radius_m for z in watch.poll()[0].zones] == [250.0]
    aside = tmp_path / "z.tmp"
    aside.write_text(circle(47.41, 250.0))  # the same size, renamed over the watched name
    stat = path.stat()
    os.utime(aside, ns=(stat.st_atime_ns, stat.st_mtime_ns))  # even with the same timestamp: a new inode
    os.replace(aside, path)
    assert [float(z.lat[0]) for z in watch.poll()[0].zones] == [47.41]
    path.write_text('{"type": "Feature", "properties": {}')  # cut short
    (bad,) = watch.poll()
    assert bad.zones == () and str(path) in bad.error and "not valid JSON" in bad.error
    path.unlink()
    assert watch.poll() == []  # gone: not a change (its zones stay announced)


def test_the_splice_keeps_every_item_before_the_junction_and_the_finish():
    old = line(5)  # 0 home, 1 takeoff, 2-6 waypoints, 7 land
    route = [m.MissionItem.at(0, m.CMD_NAV_WAYPOINT, LAT0 + 0.0025, LON0 + 0.001, 40.0),
             m.MissionItem.at(0, m.CMD_NAV_WAYPOINT, LAT0 + 0.0045, LON0, 40.0)]
    new = splice_mission(old, 4, route)
    assert [it.seq for it in new] == list(range(7))
    assert new[:4] == old[:4]  # home, takeoff, waypoints 1 and 2: unchanged, item for item
    assert [(it.x, it.y) for it in new[4:6]] == [(route[0].x, route[0].y), (route[1].x, route[1].y)]
    assert new[6].command == m.CMD_NAV_LAND and (new[6].x, new[6].y) == (old[7].x, old[7].y)
    with pytest.raises(InputError, match="junction"):
        splice_mission(old, 0, route)
    with pytest.raises(InputError, match="route"):
        splice_mission(old, 4, [old[-1]])


def test_set_current_needs_verify_and_numbers_the_item_as_the_vehicle_does(tmp_path):
    with pytest.raises(InputError, match="set_current"):
        UploadOptions(set_current=3)
    items = line(3)
    for autopilot, expected in (("ardupilot", 3), ("px4", 2)):  # PX4 was sent no home: our item 3 is its 2
        with MockVehicle(config=VehicleConfig(autopilot=autopilot)) as mock, \
                FlightLink(mock.url, item_timeout=0.2, retries=10) as link:
            sent = upload_lists(link, {m.MISSION_TYPE_MISSION: items}, UploadOptions(verify=True, set_current=lambda: 3))
            assert sent.current == expected and mock.current_seq == expected
            assert set(sent.phases_s) == {"upload", "verify", "set current"}


@pytest.mark.parametrize("action, mode", [(FailSafe.HOLD, "BRAKE"), (FailSafe.RTL, "RTL"), (FailSafe.LAND, "LAND")])
def test_the_fail_safe_is_the_copters_mode(action, mode):
    sim = FlightModel(speedup=10.0)
    with MockVehicle(sim=sim) as mock, gp.connect(mock.url, item_timeout_s=0.2, retries=10) as vehicle:
        vehicle.upload(m.Mission(line(2)), verify=True)
        assert vehicle.fail_safe(action) == mode
        assert sim.mode == mode  # the vehicle flies it (its ACK confirmed the change)


def test_zones_are_announced_once_each_and_a_rewritten_file_adds_only_its_new_ones(tmp_path):
    """What a watched file announces, file by file: its zones the first time, only the zones it did
    not hold before when it is rewritten with more, nothing when rewritten the same."""
    from gcs_planner.api.inflight import InflightFlight, InflightKind
    from gcs_planner.api.zone_watch import ZoneUpdate, signature_of
    from gcs_planner.world.loader import load_scenario
    from gcs_planner.world.nofly import read_zones

    scenario = load_scenario(gp.__file__.replace("__init__.py", "data/scenarios/default.toml"))
    flight = InflightFlight(None, gp.FlightRecord(line(2)), scenario)  # no vehicle: nothing is followed here
    path = tmp_path / "z.geojson"

    def announce(*lats: float) -> list:
        path.write_text(json.dumps({"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {"radius_m": 200.0}, "geometry": {"type": "Point", "coordinates": [-84.25, a]}}
            for a in lats]}))
        return list(flight._announce(ZoneUpdate(path, tuple(read_zones(path)), signature=signature_of(path))))

    (first,) = announce(36.55)
    assert first.kind == InflightKind.ZONES and "1 new cylinder(s)" in first.text
    (more,) = announce(36.55, 36.56)
    assert "1 new cylinder(s)" in more.text
    assert announce(36.55, 36.56) == []  # the same zones again: nothing new
    assert [z.lat for z in flight.record.zones] == [(36.55,), (36.56,)] and len(flight.zoned_scenario().threats) >= 2
