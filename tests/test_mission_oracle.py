"""Oracle tests for the mission that reaches the vehicle: every expected value is worked out
by hand from a ramp DEM (height = a*x + b*y + c), not by calling the code under test.

They pin the chain "what the vehicle flies is what was checked": altitudes and frames per
`alt_frame`, the landing altitude, the fence radius R + D (metres and pixel frame), the speed
items, the hard-limit checks the gate relies on, and the report's waypoint table.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from pyproj import Geod

from gcs_planner import mission as m
from gcs_planner.checks.path import check_path
from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.mission.build import fence_items_from_scenario, path_to_mission
from gcs_planner.outputs.report import plan_report_markdown
from gcs_planner.world.loader import load_scenario

A, B, C = 0.5, 0.25, 400.0  # ground = A x + B y + C, metres AMSL
W = np.array([[10.0, 10.0, 150.0], [110.0, 30.0, 150.0], [210.0, 10.0, 150.0]])
GROUND = [A * 10 + B * 10 + C, A * 110 + B * 30 + C, A * 210 + B * 10 + C]  # 407.5, 462.5, 507.5
HOME = 407.5


def ramp() -> np.ndarray:
    """301 x 301 cells of 1 m; cell (r, c) is centred at x = c + 0.5, y = 300.5 - r (metric frame),
    and bilinear sampling of a plane is exact."""
    r, c = np.mgrid[0:301, 0:301].astype(float)
    return A * (c + 0.5) + B * (300.5 - r) + C


@pytest.fixture
def ramp_scenario(make_scenario):
    def make(**vehicle):
        def edit(d):
            d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}
            d["threats"] = [{"center": [150.0, 250.0, 0.0], "radius_m": 12.0}]
            d["limits"]["drone_size_m"] = 2.5
            if vehicle:
                d["vehicle"] = vehicle

        return load_scenario(make_scenario(terrain=ramp(), edit=edit))

    return make


EXPECTED = {  # alt_frame: (MAV_FRAME, takeoff, waypoints, land)
    "relative": (3, 150.0, [150.0, 205.0, 250.0], 100.0),
    "amsl": (0, 557.5, [557.5, 612.5, 657.5], 507.5),
    "terrain": (10, 150.0, [150.0, 150.0, 150.0], 0.0),
}


@pytest.mark.parametrize("alt_frame", EXPECTED)
def test_every_item_altitude_and_frame_by_hand(ramp_scenario, alt_frame):
    frame, takeoff, waypoints, land = EXPECTED[alt_frame]
    items = path_to_mission(ramp_scenario(), W, alt_frame=alt_frame).items
    assert [it.command for it in items] == [16, 22, 16, 16, 16, 21]
    home = items[0]
    assert (home.frame, home.current, home.z) == (0, 1, HOME)  # home: AMSL ground under the start
    assert [it.frame for it in items[1:]] == [frame] * 5
    assert items[1].z == pytest.approx(takeoff)
    assert [it.z for it in items[2:5]] == pytest.approx(waypoints)
    assert items[5].z == pytest.approx(land)
    for it in items[1:]:  # NaN yaw: keep the vehicle's yaw mode; no hold, default radius
        assert it.params[:3] == (0.0, 0.0, 0.0) and math.isnan(it.param4)
    # positions: the takeoff and first waypoint are the start, land is the goal
    assert (items[1].x, items[1].y) == (items[2].x, items[2].y) == (home.x, home.y)
    assert (items[5].x, items[5].y) == (items[4].x, items[4].y)


def test_positions_are_the_path_on_the_ellipsoid(ramp_scenario):
    items = path_to_mission(ramp_scenario(), W).items[2:5]
    geod = Geod(ellps="WGS84")
    for (a, b), (pa, pb) in zip(zip(items, items[1:]), zip(W, W[1:])):
        _, _, dist = geod.inv(a.y / 1e7, a.x / 1e7, b.y / 1e7, b.x / 1e7)
        assert dist == pytest.approx(math.hypot(*(pb[:2] - pa[:2])), abs=0.2)
    assert items[0].x == pytest.approx(47.0 * 1e7 + 10 / 111_200 * 1e7, abs=30)  # 10 m north of 47 N


def test_rtl_has_no_position_and_the_mission_frame(ramp_scenario):
    rtl = path_to_mission(ramp_scenario(), W, finish="rtl").items[-1]
    assert (rtl.command, rtl.frame, rtl.x, rtl.y, rtl.z) == (20, 2, 0, 0, 0.0)


def test_speeds_from_the_scenario_become_do_change_speed(ramp_scenario, tmp_path):
    items = path_to_mission(ramp_scenario(cruise_m_s=8.0, climb_m_s=2.0), W).items
    assert [it.command for it in items] == [16, 22, 178, 178, 16, 16, 16, 21]
    assert [(it.frame, it.param1, it.param2, it.param3) for it in items[2:4]] == [(2, 1.0, 8.0, -1.0), (2, 2.0, 2.0, -1.0)]
    m.write_plan(tmp_path / "p.plan", m.Mission(items))
    doc = json.loads((tmp_path / "p.plan").read_text())["mission"]
    assert (doc["cruiseSpeed"], doc["hoverSpeed"]) == (8.0, 8.0)
    plain = path_to_mission(ramp_scenario(), W).items
    assert 178 not in [it.command for it in plain]
    m.write_plan(tmp_path / "q.plan", m.Mission(plain))
    doc = json.loads((tmp_path / "q.plan").read_text())["mission"]
    assert (doc["cruiseSpeed"], doc["hoverSpeed"]) == (15.0, 5.0)  # QGC's defaults


@pytest.mark.parametrize("vehicle, field", [({"cruise_m_s": -1.0}, "vehicle.cruise_m_s"),
                                            ({"speed": 3.0}, "vehicle.speed")])
def test_vehicle_table_is_validated(make_scenario, vehicle, field):
    with pytest.raises(InputError, match=field.replace(".", r"\.")):
        load_scenario(make_scenario(edit=lambda d: d.update(vehicle=vehicle)))


def test_fence_radius_is_r_plus_d_in_metres(ramp_scenario):
    (fence,) = fence_items_from_scenario(ramp_scenario())
    assert (fence.command, fence.frame, fence.mission_type, fence.param1) == (5004, 0, 1, 14.5)  # 12 + 2.5


def test_fence_radius_in_the_pixel_frame_is_scaled_by_the_cell_size(ramp_scenario):
    s = ramp_scenario()
    pixel = replace(s, terrain=replace(s.terrain, frame="pixel", cell_size_m=(30.0, 30.0)))
    (fence,) = fence_items_from_scenario(pixel)
    assert fence.param1 == pytest.approx(14.5 * 30.0)


def test_sixty_degree_descent_breaks_the_climb_limit(ramp_scenario):
    s = ramp_scenario()
    # leg 1 runs 20 m east and loses tan(60 deg) * 20 = 34.64 m of absolute altitude; the other
    # legs are level in absolute terms except the last, which keeps the height above the ramp
    run = 20.0
    ground_0, ground_1 = A * 100 + B * 50 + C, A * (100 + run) + B * 50 + C
    drop = math.tan(math.radians(60.0)) * run  # 34.64 m down
    h1 = ground_0 + 190.0 - drop - ground_1  # height above terrain at the end of the descending leg
    path = np.array([[10.0, 50.0, 190.0], [100.0, 50.0, 190.0], [100.0 + run, 50.0, h1], [210.0, 50.0, h1]])
    climbs = [v for v in check_path(s, path) if v.kind == "climb"]
    assert [v.where for v in climbs] == ["leg 1 (waypoints 1-2)"]
    assert climbs[0].value == pytest.approx(-60.0, abs=1e-6) and "descent" in climbs[0].message


def test_a_waypoint_outside_the_area_is_refused(ramp_scenario):
    path = np.array([[10.0, 10.0, 150.0], [110.0, -5.0, 150.0], [210.0, 10.0, 150.0]])
    area = [(v.where, v.value) for v in check_path(ramp_scenario(), path) if v.kind == "area"]
    assert area == [("waypoint 1", -5.0)]


def test_terrain_clipped_between_two_clear_waypoints(make_scenario):
    terrain = ramp()
    terrain[:, 100:103] += 200.0  # a ridge 3 cells wide at x = 100.5..102.5, under no waypoint

    def edit(d):
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}
        d["limits"]["terrain_clearance_m"] = 20.0

    s = load_scenario(make_scenario(terrain=terrain, edit=edit))
    v = check_path(s, W)
    assert [(x.kind, x.where) for x in v] == [("terrain", "leg 0 (waypoints 0-1)")]


def test_evaluate_of_a_path_off_the_dem_is_not_feasible(ramp_scenario, make_scenario, tmp_path, capsys):
    scenario = make_scenario(terrain=ramp(), edit=lambda d: d.update(geo={"origin_lat": 47.0, "origin_lon": 8.0}))
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"waypoints": [[10, 10, 150], [110, 400, 150], [210, 10, 150]]}))
    assert main(["evaluate", str(scenario), str(path), "--json"]) == 0
    body = json.loads(capsys.readouterr().out)
    assert body["feasible"] is False and "area" in [v["kind"] for v in body["violations"]]


def test_report_waypoint_table_is_x_y_h():
    r = {"scenario": {"name": "n", "file": "f", "terrain": "t", "frame": "metric", "sampling": "bilinear",
                      "smoothness": "spso", "georeference": None},
         "algorithm": "rwoa", "seed": 1, "settings": {}, "evaluations": 1,
         "timings_s": {"total": 0.0, "rrt_init": 0.0, "optimise": 0.0, "check": 0.0},
         "mission": {"alt_frame": "relative", "finish": "land"},
         "cost": {"F1": 1.0, "F2": 0.0, "F3": 0.0, "F4": 0.0, "total": 1.0, "feasible": True, "weights": [1, 1, 1, 1]},
         "checks": {"passed": True, "violations": []}, "waypoints": [[1.0, 2.0, 3.0], [40.5, 60.25, 150.0]]}
    lines = plan_report_markdown(r).splitlines()
    header = lines.index("| # | x | y | h |")
    assert lines[header + 2:header + 4] == ["| 0 | 1.00 | 2.00 | 3.00 |", "| 1 | 40.50 | 60.25 | 150.00 |"]


def test_sequence_numbers_fence_and_speed_items(ramp_scenario):
    s = ramp_scenario(cruise_m_s=8.0, climb_m_s=2.0)
    mission = path_to_mission(s, W, finish="rtl")
    assert [it.seq for it in mission.items] == list(range(8)) and mission.items[-1].command == 20
    assert [(f.seq, f.z, f.x != 0) for f in mission.fence] == [(0, 0.0, True)]
    assert path_to_mission(s, W, with_fence=False).fence == ()
    assert path_to_mission(s, W.astype(int)).items == path_to_mission(s, W).items  # integer paths too


def test_the_scenarios_sampling_decides_the_ground(make_scenario):
    """Nearest sampling (SPSO's) at x = 10.9: the cell centred at 10.5, ground 405.25 + ...;
    bilinear would give the plane's own value at 10.9. The mission uses the scenario's choice."""
    def edit(d):
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}
        d["terrain"]["sampling"] = "nearest"

    s = load_scenario(make_scenario(terrain=ramp(), edit=edit))
    path = np.array([[10.9, 10.9, 150.0], [110.9, 30.9, 150.0], [210.9, 10.9, 150.0]])
    home = path_to_mission(s, path, alt_frame="amsl").items[0]
    assert home.z == pytest.approx(A * 10.5 + B * 10.5 + C)  # the nearest cell centre, not A*10.9 + B*10.9 + C
    from gcs_planner.mission.build import ground_amsl

    lat, lon = s.georef.to_wgs84(np.array([110.9]), np.array([30.9]))
    assert ground_amsl(s)(float(lat[0]), float(lon[0])) == pytest.approx(A * 110.5 + B * 30.5 + C)


def test_threat_radius_scaling_is_for_the_pixel_frame_only(make_scenario, ramp_scenario):
    from gcs_planner.mission.build import threat_circles

    def edit(d):
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}
        d["terrain"]["cell_size_m"] = 2.0  # metric: radii are metres already, whatever the cell

    metric = load_scenario(make_scenario(edit=edit))
    assert [(c.radius_m, c.keep_out_m) for c in threat_circles(metric)] == [(10.0, 11.0)]
    s = ramp_scenario()
    pixel = replace(s, terrain=replace(s.terrain, frame="pixel", cell_size_m=(30.0, 30.0)))
    assert [(c.radius_m, c.keep_out_m) for c in threat_circles(pixel)] == [(360.0, 435.0)]


@pytest.mark.parametrize("kwargs, field, reason", [
    ({"alt_frame": "agl"}, "alt_frame", "unknown value 'agl'; expected one of amsl, relative, terrain"),
    ({"finish": "loiter"}, "finish", "unknown value 'loiter'; expected one of land, rtl")])
def test_bad_arguments_name_the_parameter(ramp_scenario, kwargs, field, reason):
    with pytest.raises(InputError) as err:
        path_to_mission(ramp_scenario(), W, **kwargs)
    assert (err.value.file, err.value.field, err.value.reason) == (None, field, reason)


def test_no_georeference_is_named(ramp_scenario):
    s = replace(ramp_scenario(), georef=None)
    with pytest.raises(InputError) as err:
        path_to_mission(s, W)
    assert (err.value.file, err.value.field, err.value.reason) == (
        str(s.source), "geo", "the scenario has no georeference: add [geo] origin_lat/origin_lon or use a DEM with a CRS")
