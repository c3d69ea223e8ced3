"""Oracle tests for the route as flown (`mission.route`): every leg worked out by hand on a ramp
DEM (ground = 0.5 x + 0.25 y + 400 m AMSL, 1 m cells, bilinear sampling of a plane exact), from
ArduCopter's reading of each command (ModeAuto: takeoff climbs where it stands, lat/lon 0/0 is
"here", altitude 0 keeps the current one, LOITER_TIME holds param1 s, LAND flies level then
descends, RTL climbs to max(current, home + RTL_ALT) and returns).

The same route is what the gate checks, what the flight report compares with and what the
simulator flies: the last tests fly it in the flight model and hold the vehicle to these legs.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.checks.mission import check_mission
from gcs_planner.mission.route import LegKind, RouteFrame, Stop, build_route
from gcs_planner.world.loader import load_scenario

A, B, C = 0.5, 0.25, 400.0
HOME = A * 10 + B * 10 + C  # 407.5: home on the ground at (10, 10)


def ramp() -> np.ndarray:
    r, c = np.mgrid[0:301, 0:301].astype(float)
    return A * (c + 0.5) + B * (300.5 - r) + C


@pytest.fixture
def ramp_scenario(make_scenario):
    def edit(d):
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}
        d["threats"] = [{"center": [290.0, 20.0, 0.0], "radius_m": 5.0}]
        d["limits"].update(h_min_m=10.0, h_max_m=300.0, terrain_clearance_m=5.0, turn_max_deg=90.0, climb_max_deg=90.0)

    return load_scenario(make_scenario(terrain=ramp(), edit=edit))


def _items(scenario, finish: str = "land") -> tuple[m.MissionItem, ...]:
    """The mission, placed at planning-frame points (x, y) through the scenario's georeference."""

    def at(seq, command, x, y, z, frame=m.FRAME_GLOBAL_RELATIVE_ALT, params=()):
        lat, lon = scenario.georef.to_wgs84(np.array([float(x)]), np.array([float(y)]))
        return m.MissionItem.at(seq, command, float(lat[0]), float(lon[0]), z, frame=frame, params=params)

    items = [at(0, m.CMD_NAV_WAYPOINT, 10, 10, HOME, frame=m.FRAME_GLOBAL),
             at(1, m.CMD_NAV_TAKEOFF, 50, 50, 30.0),  # Copter ignores the takeoff's lat/lon
             m.MissionItem(seq=2, frame=m.FRAME_MISSION, command=m.CMD_DO_CHANGE_SPEED, param1=1.0, param2=8.0),
             at(3, m.CMD_NAV_WAYPOINT, 10, 110, 40.0),  # relative: 407.5 + 40
             at(4, m.CMD_NAV_WAYPOINT, 110, 110, 50.0, frame=m.FRAME_GLOBAL_TERRAIN_ALT),  # 482.5 + 50
             at(5, m.CMD_NAV_WAYPOINT, 110, 210, 550.0, frame=m.FRAME_GLOBAL),
             m.MissionItem(seq=6, frame=m.FRAME_GLOBAL_RELATIVE_ALT, command=m.CMD_NAV_LOITER_TIME, param1=20.0,
                           z=250.0),  # lat/lon 0/0: here, at 407.5 + 250
             at(7, m.CMD_NAV_WAYPOINT, 210, 210, 0.0)]  # altitude 0: the current altitude, 657.5
    if finish == "land":
        items += [at(8, m.CMD_NAV_LAND, 210, 110, 0.0), at(9, m.CMD_NAV_WAYPOINT, 10, 10, 100.0)]
    else:
        items += [m.MissionItem(seq=8, frame=m.FRAME_MISSION, command=m.CMD_NAV_RETURN_TO_LAUNCH),
                  at(9, m.CMD_NAV_WAYPOINT, 10, 10, 100.0)]
    return tuple(items)


# kind, seq, where, horizontal, climb, end (x, y, AMSL) -- by hand from the ramp
LAND_LEGS = [
    (LegKind.TAKEOFF, 1, "item 1", 0.0, 30.0, (10, 10, 437.5)),
    (LegKind.CRUISE, 3, "item 1 (takeoff) -> item 3", 100.0, 10.0, (10, 110, 447.5)),
    (LegKind.CRUISE, 4, "item 3 -> item 4", 100.0, 85.0, (110, 110, 532.5)),
    (LegKind.CRUISE, 5, "item 4 -> item 5", 100.0, 17.5, (110, 210, 550.0)),
    (LegKind.CRUISE, 6, "item 5 -> item 6", 0.0, 107.5, (110, 210, 657.5)),
    (LegKind.CRUISE, 7, "item 6 -> item 7", 100.0, 0.0, (210, 210, 657.5)),
    (LegKind.CRUISE, 8, "item 7 -> item 8 (land approach)", 100.0, 0.0, (210, 110, 657.5)),
    (LegKind.LANDING, 8, "item 8", 0.0, -125.0, (210, 110, 532.5)),  # ground 105 + 27.5 + 400
]


def _legs(route):
    return [(leg.kind, leg.seq, leg.where, leg.horizontal_m, leg.climb_m, (leg.end.x, leg.end.y, leg.end.z))
            for leg in route.legs]


def _approx(legs):
    """The hand values to the int32 lat/lon of the items (1e-7 degrees, about a centimetre)."""
    return [(k, s, w, pytest.approx(h, abs=0.02), pytest.approx(c, abs=0.02), pytest.approx(e, abs=0.02))
            for k, s, w, h, c, e in legs]


def test_every_leg_of_a_mission_in_every_frame_by_hand(ramp_scenario):
    route = build_route(_items(ramp_scenario), RouteFrame.for_scenario(ramp_scenario))
    assert _legs(route) == _approx(LAND_LEGS)
    assert route.flown_seqs == (1, 3, 4, 5, 6, 7, 8)  # item 9, after the landing, is never flown
    assert [p.hold_s for p in route.cruise] == [0.0, 0.0, 0.0, 0.0, 20.0, 0.0, 0.0]
    assert [p.stop for p in route.cruise] == [Stop.TAKEOFF, *[Stop.ITEM] * 5, Stop.LAND_APPROACH]
    assert route.target(8).z == pytest.approx(532.5) and route.target(9) is None
    touchdown = route.target(8)
    assert (touchdown.stop, touchdown.seq, touchdown.hold_s, touchdown.label) == (Stop.GROUND, 8, 0.0, "item 8")
    # the angle of a cruise leg, nothing for the vertical ones
    assert route.legs[2].angle_deg == pytest.approx(math.degrees(math.atan2(85.0, 100.0)), abs=0.01)
    assert route.legs[0].angle_deg is None and route.legs[-1].angle_deg is None


@pytest.mark.parametrize("rtl_alt, z", [(15.0, 657.5), (300.0, 707.5)])  # max(657.5, 407.5 + RTL_ALT)
def test_rtl_returns_at_the_higher_of_here_and_rtl_alt(ramp_scenario, rtl_alt, z):
    route = build_route(_items(ramp_scenario, "rtl"), RouteFrame.for_scenario(ramp_scenario), rtl_alt_m=rtl_alt)
    home_distance = math.hypot(200.0, 200.0)
    assert _legs(route)[6:] == _approx([
        (LegKind.RTL, 8, "item 7 -> home (item 8)", home_distance, z - 657.5, (10, 10, z)),
        (LegKind.LANDING, 8, "home (item 8)", 0.0, HOME - z, (10, 10, HOME)),
    ])
    start, home = route.rtl_return
    assert (start.x, start.y, start.z) == pytest.approx((210, 210, z), abs=0.02) and home.z == z
    assert (start.seq, home.seq, start.hold_s) == (8, 8, 0.0)
    assert [(leg.end.seq, leg.end.hold_s, leg.end.label) for leg in route.legs_of(8)] == [(8, 0.0, "home"), (8, 0.0, "home")]
    assert start.label == "RTL (item 8) from item 7" and (start.stop, home.stop) == (Stop.RTL, Stop.RTL)
    assert (route.legs[-1].end.stop, route.legs[-1].end.seq, route.target(8)) == (Stop.GROUND, 8, route.legs[-1].end)


def test_without_a_scenario_terrain_altitudes_are_above_home_in_the_local_frame(ramp_scenario):
    """No DEM: the local frame about home (the same one the gate, the report and the simulator
    use); distances as on the planning frame to a centimetre, terrain-frame item 4 at home + 50."""
    items = _items(ramp_scenario)
    route = build_route(items, RouteFrame.local(items[0].lat, items[0].lon))
    got = _legs(route)
    assert [g[:3] for g in got] == [leg[:3] for leg in LAND_LEGS]
    assert [g[3] for g in got] == pytest.approx([leg[3] for leg in LAND_LEGS], abs=0.02)
    climbs = [g[4] for g in got]
    # item 4 at 407.5 + 50 (not 532.5): +10 from item 3; item 5 climbs 92.5 to 550; landing to home's 407.5
    assert climbs == pytest.approx([30.0, 10.0, 10.0, 92.5, 107.5, 0.0, 0.0, 407.5 - 657.5], abs=0.02)


def test_the_gate_checks_this_route(ramp_scenario):
    """check_mission reports the route's legs as they are, and, against a turn limit set below
    90 degrees, the right-angle turns at items 3 (north, then east), 4 (east, north), 7 (east,
    south) and at both ends of the climb in place from item 5 to 6 (north, then east)."""
    mission = m.Mission(_items(ramp_scenario))
    check = check_mission(mission, scenario=ramp_scenario)
    assert [(str(leg.kind), leg.where) for leg in check.legs] == [(str(k), w) for k, _, w, *_ in LAND_LEGS]
    # every limit holds; but the mission does not run the scenario's start (10, 10) -> goal (210, 10): the
    # first place it flies to is item 3 (10, 110) (the takeoff climbs at home whatever its lat/lon), the
    # last item 8's land approach (210, 110), each 100 m off
    ends = [(str(v.kind), v.where, str(v.end), v.at.seq) for v in check.violations]
    assert ends == [("endpoint", "item 3", "start", 3), ("endpoint", "item 8 (land approach)", "goal", 8)]
    assert [v.value for v in check.violations] == pytest.approx([100.0, 100.0], abs=0.02)
    strict = replace(ramp_scenario, limits=replace(ramp_scenario.limits, turn_max_deg=80.0))
    tight = check_mission(mission, scenario=strict)
    turns = [(v.where, round(v.value, 1), v.at.seq) for v in tight.violations if v.kind == "turn"]
    assert turns == [("item 3", 90.0, 3), ("item 4", 90.0, 4), ("item 5", 90.0, 5), ("item 6", 90.0, 6),
                     ("item 7", 90.0, 7)]


def _circle_mission(scenario) -> tuple[m.MissionItem, ...]:
    """Takeoff at (100, 100) to 100 m, LOITER_TURNS of 2 turns, radius 20 m, about (200, 100), land there."""
    def at(seq, command, x, y, z, params=()):
        lat, lon = scenario.georef.to_wgs84(np.array([float(x)]), np.array([float(y)]))
        return m.MissionItem.at(seq, command, float(lat[0]), float(lon[0]), z, params=params)

    items = (at(0, m.CMD_NAV_WAYPOINT, 100, 100, 0.0), at(1, m.CMD_NAV_TAKEOFF, 100, 100, 100.0),
             at(2, m.CMD_NAV_WAYPOINT, 100, 100, 100.0),
             at(3, m.CMD_NAV_LOITER_TURNS, 200, 100, 100.0, params=(2.0, 0.0, 20.0)),
             at(4, m.CMD_NAV_LAND, 200, 100, 0.0))
    return (m.home_item(items[0].lat, items[0].lon, A * 100 + B * 100 + C), *items[1:])


def test_a_circle_is_flown_from_its_nearest_edge_and_checked_all_round(ramp_scenario):
    """LOITER_TURNS of radius 20 m about (200, 100), 2 turns, entered from (100, 100): the edge is
    (180, 100); 2 x 2 pi x 20 m round. A threat at (200, 75) with keep-out 6 m (R 5 + D 1): 5 m from
    the ring's nearest point (200, 80), 25 m from the centre: only the circle breaks it."""
    items = _circle_mission(ramp_scenario)
    s = ramp_scenario
    route = build_route(items, RouteFrame.for_scenario(s))
    circle = route.circles[0]
    assert (circle.edge.x, circle.edge.y) == pytest.approx((180.0, 100.0), abs=0.02)
    assert (circle.radius_m, circle.turns, circle.clockwise) == (20.0, 2, True)
    assert route.legs_of(3)[1].horizontal_m == pytest.approx(2 * 2 * math.pi * 20.0)
    to_edge, round_it = route.legs_of(3)
    assert (to_edge.kind, to_edge.where, to_edge.horizontal_m) == (LegKind.CRUISE, "item 2 -> item 3 (circle edge)",
                                                                   pytest.approx(80.0, abs=0.02))
    assert (round_it.kind, round_it.where, round_it.start, round_it.end) == (LegKind.CIRCLE, "item 3", circle.edge, circle.edge)
    assert (circle.edge.stop, circle.edge.seq, circle.edge.hold_s, circle.edge.z) == (Stop.CIRCLE_EDGE, 3, 0.0, 475.0 + 100.0)
    ex, ey = s.georef.from_wgs84(np.array([circle.edge.lat]), np.array([circle.edge.lon]))  # its WGS84 is the same point
    assert (float(ex[0]), float(ey[0])) == pytest.approx((180.0, 100.0), abs=0.02)
    assert (circle.centre.x, circle.centre.y, circle.centre.stop) == (pytest.approx(200.0, abs=0.02), pytest.approx(100.0, abs=0.02), Stop.ITEM)
    # round the ring: 73 points from the edge back to it, clockwise (west, north, east, south), at the centre's altitude
    ring = circle.ring()
    assert ring.shape == (73, 3) and ring[0] == pytest.approx(ring[-1]) and np.all(ring[:, 2] == circle.centre.z)
    assert ring[[0, 18, 36, 54], :2] == pytest.approx(np.array([[180, 100], [200, 120], [220, 100], [200, 80]]), abs=0.03)
    ccw = replace(circle, clockwise=False).ring(vertices=4)
    assert ccw[:, :2] == pytest.approx(np.array([[180, 100], [200, 80], [220, 100], [200, 120], [180, 100]]), abs=0.03)
    threatened = replace(s, start=np.array([100.0, 100.0, 100.0]), goal=np.array([200.0, 100.0, 100.0]),  # the mission's ends
                         threats=replace(s.threats, centers=np.array([[200.0, 75.0]]), z=np.zeros(1), radii=np.array([5.0])))
    v = check_mission(m.Mission(items), scenario=threatened).violations
    assert [(x.kind, x.where, x.subject, x.at.seq) for x in v] == [("threat", "circle of item 3", 0, 3)]
    assert v[0].value == pytest.approx(5.0, abs=0.05)
    assert v[0].message == "circle of item 3 passes 5.0 m from threat 0's centre, within radius + drone size 6 m"


class _Telemetry:
    """The flight model's MAVLink encoder, keeping only when and where each item was reached."""

    def __init__(self) -> None:
        self.model = None
        self.reached: list[tuple[int, float, float, float, float]] = []  # seq, t, lat, lon, alt
        self.track: list[tuple[float, float, float]] = []  # every GLOBAL_POSITION_INT: t, lat, lon

    def global_position_int_send(self, t_ms, lat, lon, *rest) -> None:
        self.track.append((t_ms / 1000.0, lat / 1e7, lon / 1e7))

    def mission_item_reached_send(self, seq: int) -> None:
        f = self.model
        self.reached.append((seq, f.time_s, f.lat, f.lon, f.alt))

    def __getattr__(self, name):
        return lambda *args, **kwargs: None


def _fly(scenario, items) -> _Telemetry:
    """Fly `items` to the end in the simulator's flight model over the ramp (simulated time only)."""
    from gcs_planner.mission.route import ground_amsl
    from gcs_planner.sim.flight_sim import FlightModel

    model = FlightModel(speedup=100.0, home=(items[0].lat, items[0].lon, items[0].z), ground=ground_amsl(scenario))
    telemetry = _Telemetry()
    telemetry.model = model
    model.attach(telemetry, lambda: None)
    model.mission_changed(items)
    assert model.set_mode("GUIDED") and model._arm(False) == 0 and model._mission_start(0, 0) == 0
    wall = 0.0
    while (model.armed or not telemetry.reached) and model.time_s < 1000.0:  # the flights here take 300-400 s
        wall += 0.25
        model.update(wall)
    assert not model.armed, "the flight did not end"
    return telemetry


def test_the_simulator_flies_the_same_route(ramp_scenario):
    """Every item is reached where the route puts it (within WPNAV_RADIUS 2 m and the velocity lag),
    item 6 (lat/lon 0/0) above item 5 and item 7 (altitude 0) at item 6's altitude; item 9, after
    the landing, never; the touchdown on the ramp's ground at (210, 110)."""
    items = _items(ramp_scenario)
    flown = _fly(ramp_scenario, items)
    assert [r[0] for r in flown.reached] == [1, 3, 4, 5, 6, 7, 8]
    route = build_route(items, RouteFrame.for_scenario(ramp_scenario))
    for seq, _, lat, lon, alt in flown.reached:
        x, y = ramp_scenario.georef.from_wgs84(np.array([lat]), np.array([lon]))
        target = route.target(seq)
        assert math.dist((float(x[0]), float(y[0]), alt), (target.x, target.y, target.z)) < 3.0, seq
    assert flown.reached[-1][4] == pytest.approx(532.5, abs=0.05)


def test_the_simulator_holds_loiter_time_for_its_param1(ramp_scenario):
    """The same mission with LOITER_TIME param1 = 0 reaches item 6 20 s sooner, everything else equal."""
    items = _items(ramp_scenario)
    no_hold = tuple(replace(it, param1=0.0) if it.command == m.CMD_NAV_LOITER_TIME else it for it in items)
    held, quick = (dict((r[0], r[1]) for r in _fly(ramp_scenario, i).reached) for i in (items, no_hold))
    assert held[5] == quick[5]
    assert held[6] - quick[6] == pytest.approx(20.0, abs=0.06)  # one 0.05 s integration step


def test_the_simulator_flies_loiter_turns_round_the_circle(ramp_scenario):
    """Reached at the edge (180, 100) after going round: the track passes the circle's far side
    (220, 100) and its north and south points, and two turns of 251 m take at least 25 s at 10 m/s."""
    flown = _fly(ramp_scenario, _circle_mission(ramp_scenario))
    reached = {r[0]: r for r in flown.reached}
    assert list(reached) == [1, 2, 3, 4]
    t0, t1 = reached[2][1], reached[3][1]
    lat, lon = np.array([p[1] for p in flown.track]), np.array([p[2] for p in flown.track])
    x, y = ramp_scenario.georef.from_wgs84(lat, lon)
    t = np.array([p[0] for p in flown.track])
    during = (t >= t0) & (t <= t1)
    for px, py in ((220.0, 100.0), (200.0, 120.0), (200.0, 80.0)):
        assert np.hypot(x[during] - px, y[during] - py).min() < 3.0, (px, py)
    on = np.flatnonzero(during & (np.hypot(x - 180.0, y - 100.0) < 2.5))[0]  # at the edge: on the ring from here
    off_ring = np.abs(np.hypot(x[on:][during[on:]] - 200.0, y[on:][during[on:]] - 100.0) - 20.0)
    assert off_ring.max() < 5.0  # the velocity lag cuts the right-angle turn onto the ring by about 4 m
    assert np.median(off_ring) < 0.5
    ex, ey = ramp_scenario.georef.from_wgs84(np.array([reached[3][2]]), np.array([reached[3][3]]))
    assert math.hypot(ex[0] - 180.0, ey[0] - 100.0) < 3.0
    assert t1 - t0 >= 2 * 2 * math.pi * 20.0 / 10.0


@pytest.mark.parametrize("param1, param3, expected", [
    (2.0, 20.0, (20.0, 2, True)),  # clockwise for a positive radius
    (2.7, -25.6, (25.0, 2, False)),  # whole turns and whole metres, as AP_Mission stores them; ccw
    (1.0, 0.0, (10.0, 1, True)),  # no radius: Copter's CIRCLE_RADIUS
    (300.0, 1234.0, (1230.0, 255, True)),  # over 255 m in tens of metres; turns a byte
    (1.0, 255.0, (255.0, 1, True)),  # 255 m is still whole metres
    (0.0, 256.0, (250.0, 0, True)),  # 256 m is tens; no turns: none flown
    (1.0, 1.0, (1.0, 1, True)),  # 1 m is a radius, not "none"
])
def test_a_loiter_turns_radius_and_turns_as_ardupilot_stores_them(param1, param3, expected):
    from gcs_planner.mission.route import Circle

    item = m.MissionItem.at(3, m.CMD_NAV_LOITER_TURNS, 47.0, 8.0, 50.0, params=(param1, 0.0, param3))
    assert Circle.of_item(item) == expected


def test_loiter_unlim_ends_the_route_and_the_simulator_holds_there(ramp_scenario):
    """Items after a LOITER_UNLIM are never flown: the route ends at it, and the simulated vehicle
    reaches nothing after item 6 (it loiters, armed, at item 6's point)."""
    items = tuple(replace(it, command=m.CMD_NAV_LOITER_UNLIM, param1=5.0) if it.seq == 6 else it
                  for it in _items(ramp_scenario))
    route = build_route(items, RouteFrame.for_scenario(ramp_scenario))
    assert route.flown_seqs == (1, 3, 4, 5, 6) and route.target(6).hold_s == 0.0  # param1 is no hold time here
    assert (route.target(6).x, route.target(6).y, route.target(6).z) == pytest.approx((110, 210, 657.5), abs=0.02)
    from gcs_planner.mission.route import ground_amsl
    from gcs_planner.sim.flight_sim import FlightModel

    model = FlightModel(speedup=100.0, home=(items[0].lat, items[0].lon, items[0].z), ground=ground_amsl(ramp_scenario))
    telemetry = _Telemetry()
    telemetry.model = model
    model.attach(telemetry, lambda: None)
    model.mission_changed(items)
    assert model.set_mode("GUIDED") and model._arm(False) == 0 and model._mission_start(0, 0) == 0
    for k in range(1, 200):  # 50 s of wall time at 100 x: far longer than the flight to item 6
        model.update(0.25 * k)
    assert [r[0] for r in telemetry.reached] == [1, 3, 4, 5] and model.seq == 6 and model.armed
    x, y = ramp_scenario.georef.from_wgs84(np.array([model.lat]), np.array([model.lon]))
    assert math.dist((float(x[0]), float(y[0]), model.alt), (110, 210, 657.5)) < 1.0


def test_a_takeoff_below_the_vehicle_leaves_it_where_it_is(ramp_scenario):
    """A second NAV_TAKEOFF to 20 m relative (427.5 AMSL) after item 6 at 657.5: no descent, a climb
    of 0, and no hold (item 6's 20 s are not the takeoff's)."""
    items = _items(ramp_scenario)[:7] + (m.MissionItem.at(7, m.CMD_NAV_TAKEOFF, 0.0, 0.0, 20.0),)
    route = build_route(items, RouteFrame.for_scenario(ramp_scenario))
    assert route.legs[-1].kind is LegKind.TAKEOFF and route.legs[-1].climb_m == 0.0
    top = route.cruise[-1]
    assert (top.z, top.seq, top.hold_s, top.stop, top.label) == (pytest.approx(657.5), 7, 0.0, Stop.TAKEOFF, "item 7 (takeoff)")


def test_a_terrain_frame_takeoff_climbs_above_the_ground_where_the_vehicle_stands(ramp_scenario):
    """Taking off at (110, 110) (ground 482.5) to 200 m above terrain: 682.5, whatever the item's lat/lon."""
    items = _items(ramp_scenario)[:5] + (m.MissionItem.at(5, m.CMD_NAV_TAKEOFF, 47.5, 8.5, 200.0,
                                                          frame=m.FRAME_GLOBAL_TERRAIN_ALT),)
    route = build_route(items, RouteFrame.for_scenario(ramp_scenario))
    assert route.cruise[-1].z == pytest.approx(682.5, abs=0.01)


def test_home_given_apart_from_item_0_and_a_start_elsewhere(ramp_scenario):
    """The vehicle's home (HOME_POSITION) at (110, 10), 460 m AMSL, not item 0; the vehicle starts at
    (10, 110) 500 m AMSL. Relative altitudes are above that home, RTL returns there, the first leg starts there."""
    items = _items(ramp_scenario, "rtl")
    (hlat, slat), (hlon, slon) = ramp_scenario.georef.to_wgs84(np.array([110.0, 10.0]), np.array([10.0, 110.0]))
    route = build_route(items, RouteFrame.for_scenario(ramp_scenario), home=(float(hlat), float(hlon), 460.0),
                        start=(float(slat), float(slon), 500.0))
    first = route.legs[0]
    assert (first.start.x, first.start.y, first.start.z, first.start.label) == (
        pytest.approx(10.0, abs=0.02), pytest.approx(110.0, abs=0.02), 500.0, "start")
    assert (first.start.lat, first.start.lon, first.start.stop) == (float(slat), float(slon), Stop.POSITION)
    assert first.end.z == pytest.approx(500.0)  # the takeoff to 460 + 30 is below the start: no climb
    assert route.target(3).z == pytest.approx(500.0)  # item 3, 40 m relative: 460 + 40
    home = route.target(8)
    assert (home.x, home.y, home.z, home.lat, home.lon) == (pytest.approx(110.0, abs=0.02), pytest.approx(10.0, abs=0.02),
                                                             460.0, float(hlat), float(hlon))


def test_a_home_item_not_in_amsl_is_the_ground_there(ramp_scenario):
    """Item 0 in the relative frame says nothing of its own altitude: home is the DEM's 407.5 at (10, 10),
    0 without a DEM."""
    items = _items(ramp_scenario)
    relative_home = (replace(items[0], frame=m.FRAME_GLOBAL_RELATIVE_ALT, z=0.0), *items[1:])
    assert build_route(relative_home, RouteFrame.for_scenario(ramp_scenario)).home.z == pytest.approx(HOME, abs=0.01)
    assert build_route(relative_home, RouteFrame.local(items[0].lat, items[0].lon)).home.z == 0.0


def test_latitude_or_longitude_zero_alone_is_a_place():
    """Only 0/0 together means "here": a waypoint on the prime meridian (Greenwich) is flown to."""
    items = (m.home_item(51.4778, -0.0015, 50.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, 51.4778, -0.0015, 30.0),
             m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, 51.4778, 0.0, 30.0))
    route = build_route(items, RouteFrame.local(51.4778, -0.0015))
    # 0.0015 deg of longitude at 51.4778 N on WGS84: N cos(lat) dlon = 6391271 m x 0.62284 x 2.618e-5 rad
    assert route.legs[-1].horizontal_m == pytest.approx(104.21, abs=0.01)


@pytest.mark.parametrize("came_from, edge", [
    ((230.0, 140.0), (212.0, 116.0)),  # 50 m away along (0.6, 0.8): the edge 20 m from the centre that way
    ((200.0, 100.0), (220.0, 100.0)),  # at the centre: east, Copter's choice of no direction
    ((200.0, 100.5), (200.0, 120.0)),  # half a metre north of it: north
])
def test_a_circle_is_entered_at_the_edge_nearest_the_vehicle(ramp_scenario, came_from, edge):
    items = list(_circle_mission(ramp_scenario))
    lat, lon = ramp_scenario.georef.to_wgs84(np.array([came_from[0]]), np.array([came_from[1]]))
    items[2] = m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, float(lat[0]), float(lon[0]), 100.0)
    circle = build_route(items, RouteFrame.for_scenario(ramp_scenario)).circles[0]
    assert (circle.edge.x, circle.edge.y) == pytest.approx(edge, abs=0.03)


def test_a_frame_without_a_dem_knows_no_ground():
    frame = RouteFrame.local(47.0, 8.0)
    assert frame.ground_at(47.001, 8.001) is None and frame.ground(0.0, 0.0) is None
    flat = RouteFrame.local(47.0, 8.0, ground_at=lambda lat, lon: 321.0)
    assert flat.ground_at(47.001, 8.001) == 321.0 and list(flat.ground([0.0, 10.0], [0.0, 10.0])) == [321.0, 321.0]


def test_a_land_approach_keeps_the_altitude_and_a_landing_under_the_vehicle_has_none(ramp_scenario):
    """NAV_LAND flies level whatever its altitude field says (here 10 m, not 0), east 20 m from the
    circle's edge to (200, 100); landing where the vehicle is (0/0, or within 0.5 m) adds no approach."""
    items = _circle_mission(ramp_scenario)
    items = (*items[:4], replace(items[4], z=10.0))
    route = build_route(items, RouteFrame.for_scenario(ramp_scenario))
    approach, down = route.legs_of(4)
    assert (approach.kind, approach.horizontal_m, approach.climb_m) == (LegKind.CRUISE, pytest.approx(20.0, abs=0.02), 0.0)
    assert (approach.end.stop, down.kind, down.end.stop, down.end.z) == (Stop.LAND_APPROACH, LegKind.LANDING, Stop.GROUND,
                                                                         pytest.approx(A * 200 + B * 100 + C, abs=0.01))
    here = (*items[:3], m.MissionItem(seq=3, frame=m.FRAME_GLOBAL_RELATIVE_ALT, command=m.CMD_NAV_LAND, z=10.0))
    assert [leg.kind for leg in build_route(here, RouteFrame.for_scenario(ramp_scenario)).legs_of(3)] == [LegKind.LANDING]
    # in place after LOITER_TIME's 20 s hold: the touchdown is the landing item's, and holds nothing
    after_hold = (*_items(ramp_scenario)[:7], m.MissionItem(seq=7, frame=m.FRAME_GLOBAL_RELATIVE_ALT, command=m.CMD_NAV_LAND))
    touchdown = build_route(after_hold, RouteFrame.for_scenario(ramp_scenario)).target(7)
    assert (touchdown.seq, touchdown.hold_s, touchdown.z) == (7, 0.0, pytest.approx(A * 110 + B * 210 + C, abs=0.01))
    rtl_after_hold = (*_items(ramp_scenario)[:7], m.MissionItem(seq=7, frame=m.FRAME_MISSION, command=m.CMD_NAV_RETURN_TO_LAUNCH))
    top, _ = build_route(rtl_after_hold, RouteFrame.for_scenario(ramp_scenario)).rtl_return
    assert (top.seq, top.hold_s, top.stop) == (7, 0.0, Stop.RTL)


def test_without_a_takeoff_home_is_no_cruise_point_unless_it_makes_the_only_leg(ramp_scenario):
    """The gate holds the path limits on the cruise: from the first item when there are two or more
    (home, on the ground, would make a climb of its own), from home when there is only one."""
    items = _circle_mission(ramp_scenario)
    two = build_route((items[0], replace(items[2], seq=1), replace(items[2], seq=2)), RouteFrame.for_scenario(ramp_scenario))
    assert [p.label for p in two.checked_points()] == ["item 1", "item 2"]
    one = build_route((items[0], replace(items[2], seq=1)), RouteFrame.for_scenario(ramp_scenario))
    assert [p.label for p in one.checked_points()] == ["home", "item 1"]
    with_takeoff = build_route(items, RouteFrame.for_scenario(ramp_scenario))
    assert with_takeoff.checked_points() == with_takeoff.cruise and with_takeoff.cruise[0].stop is Stop.TAKEOFF


def test_a_negative_radius_circles_counter_clockwise(ramp_scenario):
    items = list(_circle_mission(ramp_scenario))
    items[3] = replace(items[3], param3=-20.0)
    assert build_route(items, RouteFrame.for_scenario(ramp_scenario)).circles[0].clockwise is False
