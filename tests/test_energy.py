"""The energy model against hand-derived values (mission.energy; docs/energy.md).

The route is a 1 km square flown at 50 m above home (north, east, south, west), after a 50 m
take-off and before a 50 m landing, with round performance numbers: airspeed 10 m/s, climb
2.5 m/s, descent 1.5 m/s, cruise 180 W, hover 200 W, 30 W per m/s of climb. Every expected
time and energy below is worked out by hand in the comments, never by the model.
"""

from __future__ import annotations

import math

import pytest

from gcs_planner.mission.energy import Performance, estimate_flight, ground_speed
from gcs_planner.mission.route import Circle, Leg, LegKind, RoutePoint, Stop
from gcs_planner.world.scenario import Weather

PERF = Performance(airspeed_m_s=10.0, climb_m_s=2.5, descent_m_s=1.5, cruise_w=180.0, hover_w=200.0,
                   climb_w_per_m_s=30.0)
Z0, Z1 = 100.0, 150.0  # home AMSL, cruise AMSL


def point(x, y, z, label, hold_s=0.0):
    return RoutePoint(x, y, z, 0.0, 0.0, Stop.ITEM, None, hold_s, label)


def square_legs():
    home, top = point(0, 0, Z0, "home"), point(0, 0, Z1, "item 1 (takeoff)")
    corners = [top, point(0, 1000, Z1, "item 2"), point(1000, 1000, Z1, "item 3"), point(1000, 0, Z1, "item 4"),
               point(0, 0, Z1, "item 5")]
    legs = [Leg(LegKind.TAKEOFF, 1, home, top, "item 1")]
    legs += [Leg(LegKind.CRUISE, i + 2, a, b, f"{a.label} -> {b.label}") for i, (a, b) in enumerate(zip(corners, corners[1:]))]
    legs.append(Leg(LegKind.LANDING, 6, corners[-1], point(0, 0, Z0, "item 6"), "item 6"))
    return legs


# take-off: 50 m / 2.5 m/s = 20 s; 200 W x 20 s + 30 J/m x 50 m = 5500 J
# landing: 40 m at 1.5 m/s, the last 10 m (LAND_ALT_LOW) at 0.5 m/s (LAND_SPEED): 26.67 + 20 =
# 46.67 s; 200 W x 46.67 s = 9333.3 J
TAKEOFF_S, TAKEOFF_J = 20.0, 5500.0
LANDING_S = 40.0 / 1.5 + 10.0 / 0.5
LANDING_J = 200.0 * LANDING_S


def test_square_in_still_air():
    est = estimate_flight(square_legs(), PERF)
    times = [f.time_s for f in est.legs]
    energies_j = [f.energy_wh * 3600 for f in est.legs]
    # each 1 km side at 10 m/s: 100 s, 180 W x 100 s = 18000 J
    assert times == pytest.approx([TAKEOFF_S, 100, 100, 100, 100, LANDING_S])
    assert energies_j == pytest.approx([TAKEOFF_J, 18000, 18000, 18000, 18000, LANDING_J])
    assert est.time_s == pytest.approx(20 + 400 + 46.6667, rel=1e-5)
    assert est.energy_wh == pytest.approx((5500 + 72000 + 9333.333) / 3600, rel=1e-6)
    assert [f.ground_speed_m_s for f in est.legs] == [None, 10, 10, 10, 10, None]
    assert est.battery_left_wh is None and est.reserve_crossed is None and not est.unflyable


# Wind 6 m/s on a 10 m/s airspeed: a headwind leaves 4 m/s (250 s per km), a tailwind makes 16
# (62.5 s), a crosswind sqrt(10² - 6²) = 8 (125 s): the 3-4-5 triangle.
@pytest.mark.parametrize("wind_from, side_s", [
    (0.0, [250, 125, 62.5, 125]),  # from the north: the north side is upwind
    (90.0, [125, 250, 125, 62.5]),  # from the east
    (180.0, [62.5, 125, 250, 125]),
    (270.0, [125, 62.5, 125, 250]),
])
def test_square_in_wind_from_each_side(wind_from, side_s):
    est = estimate_flight(square_legs(), PERF, Weather(6.0, wind_from))
    assert [f.time_s for f in est.legs[1:5]] == pytest.approx(side_s)
    assert [f.energy_wh * 3600 for f in est.legs[1:5]] == pytest.approx([180.0 * t for t in side_s])
    assert [f.time_s for f in (est.legs[0], est.legs[5])] == pytest.approx([TAKEOFF_S, LANDING_S])  # vertical: no wind
    assert est.time_s == pytest.approx(TAKEOFF_S + 562.5 + LANDING_S)  # a round trip in wind takes longer


# Wind 6 m/s from a quadrant's middle: 6/sqrt(2) = 3*sqrt(2) along and across every side; the
# crab leaves sqrt(100 - 18) = sqrt(82) through the air along the track, so the ground speed is
# sqrt(82) - 3*sqrt(2) (4.81 m/s) into the wind and sqrt(82) + 3*sqrt(2) (13.30 m/s) with it.
SLOW, FAST = math.sqrt(82) - 3 * math.sqrt(2), math.sqrt(82) + 3 * math.sqrt(2)


@pytest.mark.parametrize("wind_from, speeds", [
    (45.0, [SLOW, SLOW, FAST, FAST]),  # from the north-east: north and east sides upwind
    (135.0, [FAST, SLOW, SLOW, FAST]),  # from the south-east
    (225.0, [FAST, FAST, SLOW, SLOW]),
    (315.0, [SLOW, FAST, FAST, SLOW]),
])
def test_square_in_wind_from_each_quadrant(wind_from, speeds):
    est = estimate_flight(square_legs(), PERF, Weather(6.0, wind_from))
    assert [f.ground_speed_m_s for f in est.legs[1:5]] == pytest.approx(speeds)
    assert [f.time_s for f in est.legs[1:5]] == pytest.approx([1000 / g for g in speeds])
    assert est.energy_wh * 3600 == pytest.approx(TAKEOFF_J + LANDING_J + 180 * 2000 * (1 / SLOW + 1 / FAST))


def test_a_wind_stronger_than_the_airspeed_makes_legs_unflyable():
    # 12 m/s from the north: the north side has 10 - 12 < 0 m/s of headway, the east and west
    # sides a 12 m/s crosswind the 10 m/s airspeed cannot crab against; the south side runs at 22.
    est = estimate_flight(square_legs(), PERF, Weather(12.0, 0.0))
    assert [f.leg.where for f in est.unflyable] == ["item 1 (takeoff) -> item 2", "item 2 -> item 3",
                                                  "item 4 -> item 5"]
    assert est.legs[3].ground_speed_m_s == pytest.approx(22.0) and est.legs[3].time_s == pytest.approx(1000 / 22)
    assert math.isinf(est.time_s)
    assert est.legs[1].to_dict()["time_s"] is None and est.legs[1].to_dict()["flyable"] is False


def test_ground_speed_at_exactly_the_airspeed_crosswind_is_unflyable():
    assert ground_speed(1.0, 0.0, PERF, Weather(10.0, 0.0)) is None  # all crab, no headway
    assert ground_speed(0.0, -1.0, PERF, Weather(10.0, 0.0)) == pytest.approx(20.0)
    assert ground_speed(0.0, 1.0, PERF, Weather(0.0, 0.0)) == pytest.approx(10.0)


# A copter (max_airspeed_m_s set): it aims at 10 m/s over the ground and leans into the wind up to
# 13 m/s of airspeed. Into a 4 m/s headwind -4 + 13 = 9 m/s; with it 4 + 13 = 17, held to 10; 5 m/s
# across, sqrt(13² - 5²) = 12, held to 10; a 13 m/s headwind leaves nothing, a 13 m/s crosswind too.
COPTER = Performance(**{**PERF.__dict__, "max_airspeed_m_s": 13.0})


def test_a_copter_holds_its_cruise_over_the_ground_while_its_lean_allows():
    assert ground_speed(0.0, 1.0, COPTER, Weather(4.0, 0.0)) == pytest.approx(9.0)  # north, wind from the north
    assert ground_speed(0.0, -1.0, COPTER, Weather(4.0, 0.0)) == pytest.approx(10.0)
    assert ground_speed(1.0, 0.0, COPTER, Weather(5.0, 0.0)) == pytest.approx(10.0)
    assert ground_speed(0.0, 1.0, COPTER, Weather(13.0, 0.0)) is None
    assert ground_speed(1.0, 0.0, COPTER, Weather(13.0, 0.0)) is None
    # the square in 6 m/s from the north: 1000 / (13 - 6) s north, 100 s on the other three sides
    # (sqrt(13² - 6²) = 11.5 across and 19 with it, both held to 10); cruise power all the way
    est = estimate_flight(square_legs(), COPTER, Weather(6.0, 0.0))
    assert [f.time_s for f in est.legs[1:5]] == pytest.approx([1000 / 7, 100, 100, 100])
    assert [f.energy_wh * 3600 for f in est.legs[1:5]] == pytest.approx([180 * 1000 / 7, 18000, 18000, 18000])
    assert [f.ground_speed_m_s for f in est.legs[1:5]] == pytest.approx([7, 10, 10, 10])
    assert COPTER.speed_phrase == "10 m/s over the ground (at most 13 m/s airspeed)"
    assert PERF.speed_phrase == "10 m/s airspeed"


def test_the_reserve_is_crossed_on_the_fourth_side():
    # 25 Wh battery, 20 % reserve = 5 Wh. Used: take-off 5500 J = 1.528 Wh, each side 18000 J = 5 Wh,
    # landing 2.593 Wh. Left at each leg's end: 23.47, 18.47, 13.47, 8.47, 3.47 (below 5), 0.88.
    est = estimate_flight(square_legs(), Performance(**{**PERF.__dict__, "battery_wh": 25.0, "reserve_pct": 20.0}))
    left = [25 - 5500 / 3600, 25 - 5500 / 3600 - 5, 25 - 5500 / 3600 - 10, 25 - 5500 / 3600 - 15,
            25 - 5500 / 3600 - 20, 25 - 5500 / 3600 - 20 - LANDING_J / 3600]
    assert [f.battery_left_wh for f in est.legs] == pytest.approx(left)
    assert est.performance.reserve_wh == pytest.approx(5.0)
    assert est.reserve_crossed is est.legs[4] and est.reserve_crossed.leg.where == "item 4 -> item 5"
    roomy = estimate_flight(square_legs(), Performance(**{**PERF.__dict__, "battery_wh": 31.0}))
    assert roomy.reserve_crossed is None  # 31 - 24.12 = 6.88 Wh left, above the 6.2 Wh reserve


def test_a_climbing_leg_takes_the_longer_of_its_horizontal_and_vertical_times_and_holds_hover():
    # 100 m east while climbing 50 m: 10 s horizontally, 50 / 2.5 = 20 s vertically: 20 s, of which
    # 10 s at cruise power and 10 s at hover power, plus 30 J/m x 50 m; then a 30 s hold at 200 W.
    a, b = point(0, 0, 100, "item 2"), point(100, 0, 150, "item 3", hold_s=30.0)
    f = estimate_flight([Leg(LegKind.CRUISE, 3, a, b, "item 2 -> item 3")], PERF).legs[0]
    assert f.time_s == pytest.approx(20 + 30)
    assert f.energy_wh * 3600 == pytest.approx(180 * 10 + 200 * 10 + 30 * 50 + 200 * 30)
    # descending 30 m over 1 km: 100 s horizontally (30 / 1.5 = 20 s vertically), no energy back
    c = point(1000, 0, 120, "item 4")
    f = estimate_flight([Leg(LegKind.CRUISE, 4, point(0, 0, 150, "item 3"), c, "item 3 -> item 4")], PERF).legs[0]
    assert (f.time_s, f.energy_wh * 3600) == pytest.approx((100, 18000))


def test_a_landing_descends_at_the_descent_rate_then_slows_for_the_last_ten_metres():
    """ArduCopter's LAND: WPNAV_SPEED_DN down to LAND_ALT_LOW (10 m), LAND_SPEED (0.5 m/s) below:
    measured on SITL, 60 m took 58.0 s (docs/energy.md), the model's 50 / 1.5 + 10 / 0.5 = 53.3 s."""
    def landing(height, perf=PERF):
        top, ground = point(0, 0, 100 + height, "item 5"), point(0, 0, 100, "item 6")
        return estimate_flight([Leg(LegKind.LANDING, 6, top, ground, "item 6")], perf).legs[0]

    assert landing(60).time_s == pytest.approx(50 / 1.5 + 10 / 0.5)
    assert landing(60).energy_wh * 3600 == pytest.approx(200 * (50 / 1.5 + 20))
    assert landing(6).time_s == pytest.approx(6 / 0.5)  # below LAND_ALT_LOW all the way
    assert landing(0).time_s == 0
    quick = Performance(**{**PERF.__dict__, "land_speed_m_s": 1.0, "land_alt_low_m": 5.0})
    assert landing(60, quick).time_s == pytest.approx(55 / 1.5 + 5 / 1.0)


def test_the_rtl_leg_climbs_first_then_flies_home():
    # from (1000, 0) at 150 m up to 160 m (10 / 2.5 = 4 s at hover power + 30 x 10 J), then 1 km home
    start, home = point(1000, 0, 150, "item 4"), point(0, 0, 160, "home")
    f = estimate_flight([Leg(LegKind.RTL, 5, start, home, "item 4 -> home (item 5)")], PERF).legs[0]
    assert f.time_s == pytest.approx(4 + 100)
    assert f.energy_wh * 3600 == pytest.approx(200 * 4 + 30 * 10 + 180 * 100)


def test_a_circle_averages_the_ground_speed_over_every_track():
    from scipy.integrate import quad

    centre = point(0, 0, 150, "item 3")
    edge = point(50, 0, 150, "item 3 (circle edge)")
    leg = Leg(LegKind.CIRCLE, 3, edge, edge, "item 3", Circle(centre, edge, 50.0, 2))
    length = 2 * math.pi * 50 * 2
    assert estimate_flight([leg], PERF).legs[0].time_s == pytest.approx(length / 10)  # still air: length / V
    # in a 6 m/s wind the track's angle t to the wind gives 6 cos t along it and 6 sin t across it
    mean_s_per_m = quad(lambda t: 1 / (6 * math.cos(t) + math.sqrt(100 - 36 * math.sin(t) ** 2)), 0, 2 * math.pi)[0] / (2 * math.pi)
    f = estimate_flight([leg], PERF, Weather(6.0, 200.0)).legs[0]
    assert f.time_s == pytest.approx(length * mean_s_per_m, rel=1e-4)
    assert f.energy_wh * 3600 == pytest.approx(180 * length * mean_s_per_m, rel=1e-4)
    assert not estimate_flight([leg], PERF, Weather(10.0, 0.0)).legs[0].flyable  # some track faces it head on


# ----------------------------------------------------------------------------- the scenario's tables


def test_the_scenario_declares_the_airframe_and_the_wind(make_scenario):
    from gcs_planner.world.loader import load_scenario
    from gcs_planner.world.scenario import VehicleSettings

    plain = load_scenario(make_scenario())
    assert plain.vehicle == VehicleSettings() and plain.weather == Weather()  # nothing declared: no battery, still air
    assert plain.vehicle.battery_wh is None
    s = load_scenario(make_scenario(edit=lambda d: d.update(
        vehicle={"cruise_m_s": 12.0, "descent_m_s": 2.0, "cruise_w": 300.0, "hover_w": 350.0, "climb_w_per_m_s": 50.0,
                 "battery_wh": 222.0, "reserve_pct": 25.0, "land_speed_m_s": 0.7, "land_alt_low_m": 5.0,
                 "max_airspeed_m_s": 15.0},
        weather={"wind_m_s": 7.5, "wind_from_deg": 250.0})))
    assert s.vehicle == VehicleSettings(cruise_m_s=12.0, climb_m_s=None, descent_m_s=2.0, cruise_w=300.0, hover_w=350.0,
                                        climb_w_per_m_s=50.0, battery_wh=222.0, reserve_pct=25.0, land_speed_m_s=0.7,
                                        land_alt_low_m=5.0, max_airspeed_m_s=15.0)
    assert s.weather == Weather(7.5, 250.0)
    p = Performance.of(s.vehicle)
    assert (p.airspeed_m_s, p.climb_m_s, p.reserve_wh) == (12.0, 2.5, 55.5)  # unset climb: WPNAV_SPEED_UP 2.5 m/s


@pytest.mark.parametrize("table, key, value, reason", [
    ("vehicle", "battery_wh", 0.0, "must be positive"),
    ("vehicle", "battery_wh", 2e6, "must be at most 1e+06"),
    ("vehicle", "reserve_pct", 100.0, "must be at most 99"),
    ("vehicle", "reserve_pct", -1.0, "must not be negative"),
    ("vehicle", "hover_w", "lots", "must be a finite number"),
    ("vehicle", "descent_m_s", 0.0, "must be positive"),
    ("vehicle", "land_speed_m_s", 0.0, "must be positive"),
    ("vehicle", "land_alt_low_m", 150.0, "must be at most 100"),
    ("vehicle", "land_alt_low_m", -1.0, "must not be negative"),
    ("vehicle", "max_airspeed_m_s", 0.0, "must be positive"),
    ("vehicle", "climb_w_per_m_s", -3.0, "must not be negative"),
    ("vehicle", "battery_mah", 5000, "unknown key"),
    ("weather", "wind_m_s", 101.0, "must be at most 100"),
    ("weather", "wind_m_s", -2.0, "must not be negative"),
    ("weather", "wind_from_deg", 361.0, "must be at most 360"),
    ("weather", "gusts_m_s", 3.0, "unknown key"),
])
def test_bad_airframe_or_wind_names_the_field(make_scenario, table, key, value, reason):
    from gcs_planner.errors import InputError
    from gcs_planner.world.loader import load_scenario

    path = make_scenario(edit=lambda d: d.update({table: {key: value}}))
    with pytest.raises(InputError) as exc:
        load_scenario(path)
    assert f"{table}.{key}" in str(exc.value) and reason in str(exc.value) and str(path) in str(exc.value)


# ----------------------------------------------------------------------------- the mission gate

LAT0, LON0 = 47.0, 8.0
W_EAST = [[100.0, 1000.0, 150.0], [1100.0, 1000.0, 150.0], [2100.0, 1000.0, 150.0]]  # 2 km due east, 150 m up


def gate_scenario(make_scenario, vehicle=None, weather=None):
    """Flat ground at 0 m, 3 km square, georeferenced; the threat far off the route."""
    from gcs_planner.world.loader import load_scenario

    def edit(d):
        d["terrain"]["cell_size_m"] = 10.0
        d["geo"] = {"origin_lat": LAT0, "origin_lon": LON0}
        d["route"] = {"start": W_EAST[0], "goal": W_EAST[-1], "interior_waypoints": 1}
        d["threats"] = [{"center": [100.0, 2900.0, 0.0], "radius_m": 10.0}]
        if vehicle is not None:
            d["vehicle"] = vehicle
        if weather is not None:
            d["weather"] = weather
    return make_scenario(edit=edit)


def gate(path):
    import numpy as np

    from gcs_planner.checks.mission import check_mission
    from gcs_planner.mission.build import path_to_mission
    from gcs_planner.world.loader import load_scenario

    s = load_scenario(path)
    return check_mission(path_to_mission(s, np.array(W_EAST)), scenario=s)


# The mission: take-off 150 m (60 s; 200 W x 60 s + 30 x 150 = 16500 J = 4.583 Wh), a 0 m leg
# to item 2 (the start), 1 km to item 3 and 1 km to item 4 (100 s and 18000 J = 5 Wh each in
# still air), the landing 150 m (140 m at 1.5 m/s and 10 m at 0.5 m/s: 93.33 + 20 = 113.33 s,
# 200 W x 113.33 s = 22666.7 J = 6.296 Wh): 373.33 s, 20.880 Wh in all (to the
# centimetre the items' 1e-7 degree positions keep: tolerances 0.01 s, 1e-4 Wh).


def test_the_gate_estimates_every_leg_when_a_battery_is_declared(make_scenario):
    check = gate(gate_scenario(make_scenario, vehicle={"battery_wh": 100.0}))
    assert check.passed
    f = check.flight
    assert [x.leg.where for x in f.legs] == ["item 1", "item 1 (takeoff) -> item 2", "item 2 -> item 3",
                                             "item 3 -> item 4", "item 5"]
    assert [x.time_s for x in f.legs] == pytest.approx([60, 0, 100, 100, 140 / 1.5 + 20], abs=0.01)
    assert f.time_s == pytest.approx(373.333, abs=0.01) and f.energy_wh == pytest.approx(75166.67 / 3600, abs=1e-4)
    assert f.battery_left_wh == pytest.approx(100 - 75166.67 / 3600, abs=1e-4)
    body = check.to_dict()["energy"]
    assert body["time_s"] == pytest.approx(373.333, abs=0.01) and body["reserve_wh"] == 20.0
    assert [leg["battery_left_wh"] for leg in body["legs"]] == pytest.approx(
        [100 - 16500 / 3600, 100 - 16500 / 3600, 95 - 16500 / 3600, 90 - 16500 / 3600, 100 - 75166.67 / 3600], abs=1e-4)


def test_no_battery_and_no_wind_no_energy_check(make_scenario):
    check = gate(gate_scenario(make_scenario))
    assert check.flight is None and "energy" not in check.to_dict()
    assert not any("energy" in a for a in check.assumptions)


def test_the_gate_refuses_landing_below_the_reserve_naming_the_leg(make_scenario):
    # 20 Wh, 50 % reserve = 10 Wh: left 15.42 after the take-off, 10.42 after item 3 (above 10),
    # 5.42 after item 4 (below): crossed on leg item 3 -> item 4; it lands with 20 - 20.880 Wh.
    check = gate(gate_scenario(make_scenario, vehicle={"battery_wh": 20.0, "reserve_pct": 50.0}))
    assert [v.kind for v in check.violations] == ["reserve"]
    v = check.violations[0]
    assert v.where == "leg item 3 -> item 4" and v.at.seq == 4
    assert v.limit == 10.0 and v.value == pytest.approx(20 - 75166.67 / 3600, abs=1e-4)
    assert v.message == ("the battery falls below the reserve of 10.0 Wh on leg item 3 -> item 4: "
                         "the mission would land with -0.9 Wh")
    # 25 % reserve = 5 Wh: 5.42 left after item 4 is above it, -0.88 after the landing is not
    low = gate(gate_scenario(make_scenario, vehicle={"battery_wh": 20.0, "reserve_pct": 25.0}))
    assert [v.where for v in low.violations] == ["the landing at item 5"]
    tight = gate(gate_scenario(make_scenario, vehicle={"battery_wh": 20.0, "reserve_pct": 0.0}))
    assert [v.where for v in tight.violations] == ["the landing at item 5"]  # runs out touching down


def test_the_gate_refuses_a_leg_against_a_wind_stronger_than_the_airspeed(make_scenario):
    # 12 m/s from the east on the default 10 m/s airspeed: both eastbound legs make no headway
    check = gate(gate_scenario(make_scenario, weather={"wind_m_s": 12.0, "wind_from_deg": 90.0}))
    assert [(v.kind, v.where) for v in check.violations] == [("wind", "leg item 2 -> item 3"),
                                                             ("wind", "leg item 3 -> item 4")]
    assert check.violations[0].message == ("leg item 2 -> item 3 cannot be flown against the wind: 12 m/s is more than "
                                           "the airspeed 10 m/s can hold on this track")
    # with a battery too, an unflyable leg is named once: as the wind's, not as the reserve's
    both = gate(gate_scenario(make_scenario, vehicle={"battery_wh": 100.0}, weather={"wind_m_s": 12.0, "wind_from_deg": 90.0}))
    assert [v.kind for v in both.violations] == ["wind", "wind"]
    # from the west it is a tailwind: 22 m/s over the ground, 1000 / 22 s a leg
    easy = gate(gate_scenario(make_scenario, weather={"wind_m_s": 12.0, "wind_from_deg": 270.0}))
    assert easy.passed and easy.flight.legs[2].time_s == pytest.approx(1000 / 22, abs=0.01)
    assert any("12 m/s wind from 270 deg" in a for a in easy.assumptions)


def test_check_upload_refuse_it_and_force_sends_it(make_scenario, tmp_path, capsys):
    import numpy as np

    from gcs_planner.api.gate import HardLimitsBroken
    from gcs_planner.api.vehicle import gate_upload
    from gcs_planner.cli import main
    from gcs_planner.mission.build import path_to_mission
    from gcs_planner.mission.files import write_waypoints
    from gcs_planner.world.loader import load_scenario

    path = gate_scenario(make_scenario, vehicle={"battery_wh": 20.0, "reserve_pct": 50.0})
    s = load_scenario(path)
    mission = tmp_path / "m.waypoints"
    write_waypoints(mission, path_to_mission(s, np.array(W_EAST)))
    assert main(["check", str(path), str(mission)]) == 1
    out = capsys.readouterr().out
    assert "reserve: the battery falls below the reserve of 10.0 Wh on leg item 3 -> item 4" in out
    with pytest.raises(HardLimitsBroken, match="reserve of 10.0 Wh on leg item 3 -> item 4"):
        gate_upload(mission, scenario=s)
    forced = gate_upload(mission, scenario=s, force=True)
    assert [v.kind for v in forced.check.violations] == ["reserve"]
    roomy = load_scenario(gate_scenario(make_scenario, vehicle={"battery_wh": 40.0}))
    assert gate_upload(mission, scenario=roomy).check.passed


# ----------------------------------------------------------------------------- the plan report


def test_report_md_has_every_leg_and_the_totals(make_scenario):
    from gcs_planner.outputs.report import energy_markdown

    check = gate(gate_scenario(make_scenario, vehicle={"battery_wh": 100.0}, weather={"wind_m_s": 6.0, "wind_from_deg": 0.0}))
    lines = energy_markdown(check.to_dict()["energy"])
    assert lines[2] == "Airspeed 10 m/s, wind 6 m/s from 0 deg; battery 100.0 Wh, reserve 20.0 Wh (docs/energy.md)."
    # eastbound in a 6 m/s north wind: 8 m/s over the ground, 125 s and 180 x 125 J = 6.25 Wh a leg
    assert lines[8] == "| cruise | item 2 -> item 3 | 8.0 | 125.0 | 6.25 | 89.17 |"  # 100 - 4.583 - 6.25
    assert lines[6] == "| takeoff | item 1 | n/a | 60.0 | 4.58 | 95.42 |"
    # 60 + 250 + 113.33 s; 16500 + 2 x 22500 + 22666.7 J = 84166.7 J = 23.38 Wh, 76.62 Wh left
    assert lines[-1] == "| **total** |  |  | 423.3 | 23.38 | 76.62 |"
    assert len(lines) == 6 + len(check.legs) + 1


def test_plan_writes_the_estimate_into_report_md_and_json(tmp_path):
    import dataclasses
    import json

    import gcs_planner as gp

    s = gp.load_scenario()
    s = dataclasses.replace(s, vehicle=dataclasses.replace(s.vehicle, battery_wh=500.0))
    result = gp.plan(s, gp.PlanOptions(algorithm="rwoa", population=10, iterations=2, seed=7, force=True))
    gp.write_plan(result, tmp_path / "p")
    report = json.loads((tmp_path / "p" / "report.json").read_text())
    energy = report["mission"]["gate"]["energy"]
    assert len(energy["legs"]) == len(result.mission_check.legs)
    assert energy["time_s"] == pytest.approx(sum(leg["time_s"] for leg in energy["legs"]))
    assert energy["battery_left_wh"] == pytest.approx(500.0 - energy["energy_wh"])
    md = (tmp_path / "p" / "report.md").read_text()
    assert "## Time and energy" in md and f"| {energy['time_s']:.1f} | {energy['energy_wh']:.2f} |" in md
    assert battery_coloured(tmp_path / "p" / "profile.png") > 1000  # the battery line
    page = (tmp_path / "p" / "view.html").read_text()
    assert '"role":"battery"' in page and '<h2>Time and energy</h2>' in page
    assert f"<td>total</td><td></td><td></td><td>{energy['time_s']:.1f}</td><td>{energy['energy_wh']:.2f}</td>" in page
    plain = gp.plan(gp.load_scenario(), gp.PlanOptions(algorithm="rwoa", population=10, iterations=2, seed=7, force=True))
    gp.write_plan(plain, tmp_path / "q")
    assert "Time and energy" not in (tmp_path / "q" / "report.md").read_text()  # no battery: as before
    assert "energy" not in json.loads((tmp_path / "q" / "report.json").read_text())["mission"]["gate"]
    assert "Time and energy" not in (tmp_path / "q" / "view.html").read_text()


# ----------------------------------------------------------------------------- --vehicle and --wind


def _mission_file(make_scenario, tmp_path):
    import numpy as np

    from gcs_planner.mission.build import path_to_mission
    from gcs_planner.mission.files import write_waypoints
    from gcs_planner.world.loader import load_scenario

    scenario = gate_scenario(make_scenario)  # no battery, still air
    mission = tmp_path / "m.waypoints"
    write_waypoints(mission, path_to_mission(load_scenario(scenario), np.array(W_EAST)))
    return scenario, mission


def test_check_with_vehicle_file_and_wind_flags(make_scenario, tmp_path, capsys):
    from gcs_planner.cli import main

    scenario, mission = _mission_file(make_scenario, tmp_path)
    assert main(["check", str(scenario), str(mission)]) == 0
    assert "energy" not in capsys.readouterr().out  # nothing declared: today's output
    airframe = tmp_path / "quad.toml"
    airframe.write_text('name = "test quad"\n[vehicle]\nbattery_wh = 20.0\nreserve_pct = 50.0\n')
    assert main(["check", str(scenario), str(mission), "--vehicle", str(airframe)]) == 1
    assert "reserve: the battery falls below the reserve of 10.0 Wh on leg item 3 -> item 4" in capsys.readouterr().out
    assert main(["check", str(scenario), str(mission), "--wind", "12@90"]) == 1
    out = capsys.readouterr().out
    assert "wind: leg item 2 -> item 3 cannot be flown against the wind: 12 m/s" in out
    assert "time and energy: not flyable in this wind (2 leg(s))" in out
    assert main(["check", str(scenario), str(mission), "--wind", "12@270"]) == 0  # a tailwind
    assert "time and energy: " in capsys.readouterr().out
    roomy = tmp_path / "roomy.toml"
    roomy.write_text("[vehicle]\nbattery_wh = 100.0\n")
    assert main(["check", str(scenario), str(mission), "--vehicle", str(roomy)]) == 0
    # 373.33 s, 75166.7 J = 20.88 Wh; 79.12 Wh left of 100 (reserve 20)
    assert "time and energy: 373.3 s, 20.88 Wh; lands with 79.12 of 100 Wh (reserve 20.00 Wh)" in capsys.readouterr().out


@pytest.mark.parametrize("args, reason", [
    (["--wind", "5"], "--wind: expected SPEED@FROM_DEG"),
    (["--wind", "200@0"], "--wind: must be a finite number in [0, 100], got 200"),
    (["--wind", "5@400"], "--wind: must be a finite number in [0, 360], got 400"),
    (["--vehicle", "nowhere.toml"], "nowhere.toml: no such vehicle file"),
    (["--vehicle", "{bad}"], "vehicle.battery_mah: unknown key"),
    (["--vehicle", "{empty}"], "vehicle: missing required table"),
])
def test_bad_vehicle_or_wind_flags_exit_2_one_line(make_scenario, tmp_path, args, reason):
    import subprocess
    import sys

    scenario, mission = _mission_file(make_scenario, tmp_path)
    (tmp_path / "bad.toml").write_text("[vehicle]\nbattery_mah = 5000\n")
    (tmp_path / "empty.toml").write_text('name = "nothing"\n')
    args = [a.format(bad=tmp_path / "bad.toml", empty=tmp_path / "empty.toml") for a in args]
    r = subprocess.run([sys.executable, "-m", "gcs_planner", "check", str(scenario), str(mission), *args],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and reason in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_upload_vehicle_without_a_scenario_is_refused_before_connecting(make_scenario, tmp_path, capsys):
    from gcs_planner.cli import main

    _, mission = _mission_file(make_scenario, tmp_path)
    assert main(["upload", str(mission), "--wind", "3@10", "--connect", "udpout:127.0.0.1:9"]) == 2
    assert "--wind: needs --scenario or --fence" in capsys.readouterr().err


def test_plan_with_a_vehicle_file(tmp_path):
    import json

    from gcs_planner.cli import main

    airframe = tmp_path / "quad.toml"
    airframe.write_text("[vehicle]\nbattery_wh = 400.0\n")
    out = tmp_path / "p"
    main(["--quiet", "plan", "--algo", "rwoa", "--pop", "10", "--iters", "2", "--seed", "7", "--force",
          "--vehicle", str(airframe), "--wind", "5@45", "--out", str(out)])
    energy = json.loads((out / "report.json").read_text())["mission"]["gate"]["energy"]
    assert energy["battery_wh"] == 400.0 and energy["wind"] == {"speed_m_s": 5.0, "from_deg": 45.0}


# ----------------------------------------------------------------------------- predicted against flown


def test_energy_used_prefers_the_batterys_count_else_integrates_volts_times_amps():
    from gcs_planner.mavlink.flight import FlightRecord, PowerSample

    rec = FlightRecord(())
    rec.power = [PowerSample(float(t), 20.0, 10.0 if t < 50 else 5.0) for t in range(0, 101, 10)]
    # 200 W for 0-40 s, the ramp 40-50 s (200 -> 100 W: 1500 J), 100 W for 50-100 s: 8000 + 1500 + 5000 J
    assert rec.energy_used_j(0.0, 100.0) == pytest.approx(8000 + 1500 + 5000)
    assert rec.energy_used_j(0.0, 5.0) is None  # one sample in the window: nothing to integrate
    rec.power += [PowerSample(30.0, 20.0, None, 1000.0), PowerSample(90.0, 20.0, None, 13000.0)]
    assert rec.energy_used_j(0.0, 100.0) == 12000.0  # the battery's own count wins


def test_follow_records_sys_status_and_battery_status():
    from gcs_planner.mavlink.flight import FlightLink, FlightRecord, Sample
    from gcs_planner.mavlink.wire import mavlink

    rec = FlightRecord(())
    sys_status = mavlink.MAVLink_sys_status_message(0, 0, 0, 200, 16_100, 1250, 80, 0, 0, 0, 0, 0, 0)
    list(FlightLink._absorb(None, rec, sys_status))  # no position yet: no time to put it at
    assert rec.power == [] and rec.battery_v == pytest.approx(16.1)
    rec.samples.append(Sample(12.5, 47.0, 8.0, 500.0, 100.0, 0, 0, 0, 1, "AUTO", True))
    list(FlightLink._absorb(None, rec, sys_status))
    battery = mavlink.MAVLink_battery_status_message(0, 0, 0, 2500, [16_050] + [65535] * 9, 1300, 1200, 432, 75)
    list(FlightLink._absorb(None, rec, battery))
    first, second = rec.power
    assert (first.t_s, first.voltage_v, first.current_a, first.consumed_j) == (12.5, pytest.approx(16.1), 12.5, None)
    assert (second.voltage_v, second.current_a, second.consumed_j) == (pytest.approx(16.05), 13.0, 43200.0)  # 432 hJ
    unmeasured = mavlink.MAVLink_sys_status_message(0, 0, 0, 200, 16_000, -1, 80, 0, 0, 0, 0, 0, 0)
    list(FlightLink._absorb(None, rec, unmeasured))
    assert rec.power[-1].current_a is None  # -1: the vehicle has no current sensor


def test_the_flight_report_puts_predicted_and_flown_side_by_side(make_scenario):
    import numpy as np

    from gcs_planner.mavlink.flight import FlightRecord, PowerSample, Reached, Sample
    from gcs_planner.mission.build import path_to_mission
    from gcs_planner.outputs.flight_report import flight_markdown, flight_report
    from gcs_planner.world.loader import load_scenario

    s = load_scenario(gate_scenario(make_scenario, vehicle={"battery_wh": 100.0}))
    mission = path_to_mission(s, np.array(W_EAST))
    lat0, lon0 = (float(v[0]) for v in s.georef.to_wgs84(np.array([100.0]), np.array([1000.0])))
    rec = FlightRecord(mission.items, home=(lat0, lon0, 0.0), outcome="landed")
    # flown: up in 60 s, 2 km east in 200 s, down in 100 s, at a steady 20 V x 10 A = 200 W
    for t in range(0, 361, 5):
        x = 100.0 + 10.0 * min(max(t - 60, 0), 200)
        z = min(t * 2.5, 150.0) if t <= 260 else 150.0 - 1.5 * (t - 260)
        lat, lon = s.georef.to_wgs84(np.array([x]), np.array([1000.0]))
        rec.samples.append(Sample(float(t), float(lat[0]), float(lon[0]), z, z, 0, 10.0, 0, 1, "AUTO", True))
        rec.power.append(PowerSample(float(t), 20.0, 10.0))
    rec.reached = {1: Reached(1, 60.0), 2: Reached(2, 60.0), 3: Reached(3, 160.0), 4: Reached(4, 260.0),
                   5: Reached(5, 360.0)}
    r = flight_report(rec, s)
    legs = {g["to_seq"]: g for g in r["legs"]}
    # predicted (the model, as in the gate test): take-off 60 s, 4.583 Wh; each km 100 s, 5 Wh; landing 113.33 s, 6.296 Wh
    assert [legs[k]["planned_time_s"] for k in (1, 2, 3, 4, 5)] == pytest.approx([60, 0, 100, 100, 113.33], abs=0.05)
    assert [legs[k]["planned_energy_wh"] for k in (1, 3, 5)] == pytest.approx([16500 / 3600, 5.0, 22666.67 / 3600], abs=1e-3)
    # flown: 200 W x 60 s = 3.333 Wh, 200 W x 100 s = 5.556 Wh
    assert [legs[k]["time_s"] for k in (1, 2, 3, 4, 5)] == pytest.approx([60, 0, 100, 100, 100])
    assert [legs[k]["energy_wh"] for k in (1, 3, 4, 5)] == pytest.approx([12000 / 3600, 20000 / 3600, 20000 / 3600,
                                                                         20000 / 3600], abs=1e-3)
    assert r["energy"]["flown_wh"] == pytest.approx(200 * 360 / 3600, abs=0.01)
    assert r["energy"]["planned_wh"] == pytest.approx(75166.67 / 3600, abs=0.01)
    assert r["time"]["planned_s"] == pytest.approx(373.33, abs=0.05) and r["time"]["flown_s"] == 360
    md = flight_markdown(r)
    assert "| 2→3 waypoint | 100 | 100 | 5 | 5.556 |" in md
    assert "| **total** | 373.3 | 360 | 20.88 | 20 |" in md
    # no battery or wind in the scenario: the report is as it was
    plain = flight_report(rec, load_scenario(gate_scenario(make_scenario)))
    assert "energy" not in plain and "planned_energy_wh" not in plain["legs"][0]
    assert "Time and energy" not in flight_markdown(plain)


def test_battery_profile_of_a_plans_mission(make_scenario):
    from gcs_planner.mission.energy import battery_profile

    energy = gate(gate_scenario(make_scenario, vehicle={"battery_wh": 100.0})).to_dict()["energy"]
    b = battery_profile(energy, 3)  # W_EAST's three waypoints
    after_takeoff = 100 - 16500 / 3600
    assert b.full_wh == 100.0 and b.after_takeoff_wh == pytest.approx(after_takeoff, abs=1e-4)
    assert b.at_waypoints_wh == pytest.approx([after_takeoff, after_takeoff - 5, after_takeoff - 10], abs=1e-4)
    assert b.landed_wh == pytest.approx(100 - 75166.67 / 3600, abs=1e-4) and b.reserve_wh == 20.0
    assert battery_profile(energy, 4) is None  # not one cruise leg a waypoint: no line
    assert battery_profile(None, 3) is None
    windy = gate(gate_scenario(make_scenario, weather={"wind_m_s": 3.0})).to_dict()["energy"]
    assert battery_profile(windy, 3) is None  # a wind but no battery


def test_view_profile_draws_the_battery_line(make_scenario):
    import numpy as np

    from gcs_planner.view.plan_page import view_of_path
    from gcs_planner.view.profile_panel import profile_figure
    from gcs_planner.world.loader import load_scenario

    path = gate_scenario(make_scenario, vehicle={"battery_wh": 100.0})
    report = {"mission": {"gate": gate(path).to_dict()}}
    fig = profile_figure(view_of_path(load_scenario(path), np.array(W_EAST), report))
    line = next(t for t in fig.data if t["meta"]["role"] == "battery")
    assert line["x"] == pytest.approx([0, 0, 0, 1, 2, 2], abs=1e-4)  # km along the path
    after_takeoff = 100 - 16500 / 3600
    assert line["y"] == pytest.approx([100, after_takeoff, after_takeoff, after_takeoff - 5, after_takeoff - 10,
                                       100 - 75166.67 / 3600], abs=0.01)
    reserve = next(t for t in fig.data if t["meta"]["role"] == "battery-reserve")
    assert reserve["y"] == [20.0, 20.0] and fig.layout["yaxis3"]["range"] == [0.0, 105.0]
    plain = profile_figure(view_of_path(load_scenario(path), np.array(W_EAST), {}))
    assert not [t for t in plain.data if t["meta"]["role"].startswith("battery")] and "yaxis3" not in plain.layout


def test_profile_png_draws_the_battery_line(make_scenario, tmp_path):
    import numpy as np

    from gcs_planner.mission.energy import battery_profile
    from gcs_planner.plots.profile import plot_profile
    from gcs_planner.world.loader import load_scenario

    path = gate_scenario(make_scenario, vehicle={"battery_wh": 100.0})
    s = load_scenario(path)
    battery = battery_profile(gate(path).to_dict()["energy"], 3)

    plot_profile(s, np.array(W_EAST), tmp_path / "with.png", battery=battery)
    plot_profile(s, np.array(W_EAST), tmp_path / "without.png")
    # (a few anti-aliased pixels of the terrain and markers come near that colour without the line)
    assert battery_coloured(tmp_path / "with.png") > 1000 and battery_coloured(tmp_path / "without.png") < 50


def battery_coloured(png):
    """How many pixels of a PNG are the battery line's colour (plots.profile.BATTERY_COLOR, #d08000)."""
    import numpy as np
    from PIL import Image

    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    return int((np.abs(rgb - [0xd0, 0x80, 0x00]).sum(axis=2) < 30).sum())
