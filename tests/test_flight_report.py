"""The flight report and the live alerts on synthetic records whose answers are known by construction."""

from __future__ import annotations

import numpy as np
from pyproj import Geod
import pytest

from gcs_planner import mission as m
from gcs_planner.data import scenario_path
from gcs_planner.mavlink.flight import FlightRecord, LinkGap, Reached, Sample, next_target
from gcs_planner.outputs.flight_alerts import FlightAlerts
from gcs_planner.outputs.flight_report import flight_frame, flight_report, planned_points
from gcs_planner.world.loader import load_scenario

GEOD = Geod(ellps="WGS84")
LAT0, LON0, HOME = 47.0, 8.0, 500.0


def to_latlon(east: float, north: float) -> tuple[float, float]:
    """`north` metres up the meridian from home along the WGS84 ellipsoid, then `east` metres due east
    (pyproj's geodesic: the local frame about home keeps both distances to well under a millimetre)."""
    lon, lat, _ = GEOD.fwd(LON0, LAT0, 0.0, north)
    lon, lat, _ = GEOD.fwd(lon, lat, 90.0, east)
    return lat, lon


def straight_flight(offset_east_m: float) -> FlightRecord:
    """Takeoff to 50 m, one 1000 m leg north, land; flown `offset_east_m` east of the leg."""
    end = to_latlon(0.0, 1000.0)
    items = (m.home_item(LAT0, LON0, HOME), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, LAT0, LON0, 50.0),
             m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, *end, 50.0), m.MissionItem.at(3, m.CMD_NAV_LAND, *end, 0.0))
    rec = FlightRecord(items, home=(LAT0, LON0, HOME), outcome="landed")
    t = 0.0
    for north in np.linspace(0.0, 1000.0, 101):  # 10 m/s along the leg, 1 s apart
        rec.samples.append(Sample(t, *to_latlon(offset_east_m, float(north)), HOME + 50.0, 50.0, 10.0, 0.0, 0.0, 2, "AUTO", True))
        t += 1.0
    rec.reached = {1: Reached(1, 0.0), 2: Reached(2, 100.0), 3: Reached(3, 100.0)}
    return rec


def test_cross_track_time_and_distance_of_a_known_flight():
    r = flight_report(straight_flight(3.0))
    leg = next(g for g in r["legs"] if g["to_seq"] == 2)
    # takeoff was at the home point: the leg's planned start is where the takeoff ended (home, 50 m up)
    assert abs(leg["cross_track_max_m"] - 3.0) < 0.01 and abs(leg["cross_track_rms_m"] - 3.0) < 0.01
    assert r["distance"]["flown_m"] == 1000.0 and r["time"]["flown_s"] == 100.0
    # planned: 50 m up at 2.5 m/s (20 s), 1000 m at 10 m/s (100 s), 50 m down: 40 m at 1.5 m/s and
    # the last 10 m at LAND_SPEED 0.5 m/s (26.7 + 20 s)
    assert r["distance"]["planned_m"] == 1100.0 and r["time"]["planned_s"] == 166.7
    assert r["waypoints_reached"] == "3/3" and r["all_reached_in_order"]
    assert next(w for w in r["waypoints"] if w["seq"] == 2)["miss_m"] == 3.0


def test_planned_is_the_route_as_flown_rtl_home_and_here():
    """The vehicle's home (HOME_POSITION) 500 m east of item 0, at 520 m AMSL; takeoff to 50 m
    relative, 1000 m north of home, a waypoint at lat/lon 0/0 (here) 30 m higher, then RTL
    (RTL_ALT 15 m < 80 m: no climb). By hand, in the local frame about that home: the takeoff
    at home 570 m, the waypoints at (0, 1000), RTL on the ground at home; planned 50 m up (20 s),
    1000 m (100 s), 30 m up (12 s), 1000 m back (100 s) and 80 m down (70 m at 1.5 m/s, the last
    10 m at 0.5 m/s: 66.7 s)."""
    home = to_latlon(500.0, 0.0)

    def north_of_home(d: float) -> tuple[float, float]:  # due north along the ellipsoid: (0, d) about home
        lon, lat, _ = GEOD.fwd(home[1], home[0], 0.0, d)
        return lat, lon

    north = north_of_home(1000.0)
    items = (m.home_item(LAT0, LON0, HOME), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, *home, 50.0),
             m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, *north, 50.0),
             m.MissionItem(seq=3, frame=m.FRAME_GLOBAL_RELATIVE_ALT, command=m.CMD_NAV_WAYPOINT, z=80.0),
             m.MissionItem(seq=4, frame=m.FRAME_MISSION, command=m.CMD_NAV_RETURN_TO_LAUNCH))
    rec = FlightRecord(items, home=(*home, 520.0))
    planned = planned_points(rec, flight_frame(rec, None))
    assert list(planned) == [1, 2, 3, 4]
    for seq, xyz in {1: (0.0, 0.0, 570.0), 2: (0.0, 1000.0, 570.0), 3: (0.0, 1000.0, 600.0), 4: (0.0, 0.0, 520.0)}.items():
        assert planned[seq] == pytest.approx(xyz, abs=0.01), seq
    r = flight_report(rec)
    assert r["distance"]["planned_m"] == 2160.0 and r["time"]["planned_s"] == 298.7
    # fly's progress: the distance to item 3 (lat/lon 0/0) is the distance to where item 2 left the vehicle
    rec.samples.append(Sample(0.0, *north_of_home(400.0), 580.0, 60.0, 0.0, 0.0, 0.0, 3, "AUTO", True))
    rec.seq = 3
    assert next_target(rec) == (3, pytest.approx(600.0, abs=1.0))  # protocol.distance_ne: a sphere, 0.13 % here


def test_a_link_gap_is_reported_and_its_segment_not_used():
    rec = straight_flight(0.0)
    del rec.samples[30:70]  # silence from t = 29 s to t = 70 s
    rec.gaps.append(LinkGap(lost_wall=0.0, last_t_s=29.0, restored_wall=4.0, first_t_s=70.0))
    r = flight_report(rec)
    assert r["link_gaps"] == [{"seconds": 4.0, "vehicle_t_s": [29.0, 70.0]}]
    assert next(g for g in r["legs"] if g["to_seq"] == 2)["link_gap"] is True


def test_alerts_say_once_when_a_keep_out_is_entered_and_when_it_is_clear(tmp_path):
    scenario = load_scenario(scenario_path("default"))
    items = (m.home_item(36.5, -84.2, 400.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, 36.5, -84.2, 100.0))
    alerts = FlightAlerts(scenario, FlightRecord(items))
    (cx, cy), keep_out = scenario.threats.centers[0], scenario.threats.radii[0] + scenario.limits.drone_size_m

    def at(x: float, y: float, t: float) -> Sample:
        lat, lon = scenario.georef.to_wgs84(np.array([x]), np.array([y]))
        return Sample(t, float(lat[0]), float(lon[0]), 2000.0, 1600.0, 0, 0, 0, 1, "AUTO", True)

    inside = alerts.check(at(cx + keep_out - 10.0, cy, 1.0))
    assert len(inside) == 1 and inside[0].startswith("ALERT t=1.0 s: inside threat 0's keep-out")
    assert alerts.check(at(cx + keep_out - 5.0, cy, 2.0)) == []  # still inside: not repeated
    assert alerts.check(at(cx + keep_out + 5.0, cy, 3.0)) == ["clear t=3.0 s: threat 0 no longer broken"]


def test_a_track_through_a_no_fly_polygon_is_a_violation_and_an_alert():
    """ridge_nofly's polygon: a straight flight through a point inside it (shapely's
    representative point, inside by construction) must be reported at distance 0 and alerted."""
    from shapely.geometry import Polygon

    scenario = load_scenario(scenario_path("ridge_nofly"))
    ring = scenario.keep_outs[0]
    inside = Polygon(ring).representative_point()
    xs = np.linspace(inside.x - 3000.0, inside.x + 3000.0, 601)  # 10 m apart, 1 s apart at 10 m/s
    lat, lon = scenario.georef.to_wgs84(xs, np.full_like(xs, inside.y))
    ground = scenario.terrain.height(xs, np.full_like(xs, inside.y), scenario.cost.terrain_sampling)
    items = (m.home_item(float(lat[0]), float(lon[0]), float(ground[0])),
             m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, float(lat[0]), float(lon[0]), 500.0),
             m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, float(lat[0]), float(lon[0]), 500.0),
             m.MissionItem.at(3, m.CMD_NAV_WAYPOINT, float(lat[-1]), float(lon[-1]), 500.0),
             m.MissionItem.at(4, m.CMD_NAV_LAND, float(lat[-1]), float(lon[-1]), 0.0))
    rec = FlightRecord(items, home=(float(lat[0]), float(lon[0]), float(ground[0])))
    alerts = FlightAlerts(scenario, rec)
    said = []
    for k in range(len(xs)):
        s = Sample(float(k), float(lat[k]), float(lon[k]), float(ground[0]) + 500.0, 500.0, 0, 10.0, 0, 3, "AUTO", True)
        rec.samples.append(s)
        said += alerts.check(s)
    rec.reached = {1: Reached(1, 0.0), 2: Reached(2, 0.0), 3: Reached(3, float(len(xs) - 1))}
    r = flight_report(rec, scenario)
    assert r["clearance"]["no_fly"]["distance_m"] == 0.0 and r["clearance"]["no_fly"]["zone"] == 0
    assert any(v.startswith("entered no-fly polygon 0") for v in r["violations"])
    leg = next(g for g in r["legs"] if g["to_seq"] == 3)
    assert leg["no_fly_min_m"][0] == 0.0 and leg["planned_no_fly_min_m"][0] == 0.0
    assert sum("inside no-fly polygon 0" in line for line in said) == 1  # said once, on entering
