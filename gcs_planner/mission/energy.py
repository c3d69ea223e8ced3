"""Will it fit one battery? Time, energy and battery left on every leg of the route as flown.

The model is deliberately small and physical (docs/energy.md says what each term means, its
default and how to read it from a flight log). It reads the legs of `mission.route` (take-off,
cruise, circles, landing and the RTL return, all in metres AMSL) and a `Performance`:

- **cruise legs** by the physics of one leg in `world.performance` (the wind triangle, climbing
  and descending, holds), the one home it shares with the energy objective of the cost model;
  a track the aircraft cannot hold in the wind cannot be flown (`LegFlight.flyable`);
- **vertical flight** (take-off, landing) draws the hover power; a landing descends at the
  descent rate down to `land_alt_low_m` above the ground, then at `land_speed_m_s`
  (ArduCopter's LAND_ALT_LOW and LAND_SPEED);
- the RTL return climbs first, then flies home (ArduCopter's RTL);
- a LOITER_TURNS circle sees the wind from every direction in turn: its time is the circle's
  length averaged over ground speeds at evenly spaced tracks.

Tracks are in the planning frame, x east and y north (grid north; in a UTM frame within a
degree or two of true north). The wind is the meteorological one: `wind_from_deg` is where it
blows from, clockwise from north.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from ..values import finite_or_none
from ..world.performance import (DEFAULT_CLIMB_M_S, DEFAULT_CRUISE_M_S, Performance, cruise_leg, ground_speed_on_track,
                                 landing_s, track_wind, wind_vector)
from ..world.scenario import Scenario, Weather
from .route import Leg, LegKind

__all__ = ["DEFAULT_CRUISE_M_S", "DEFAULT_CLIMB_M_S", "Performance", "LegFlight", "FlightEstimate", "BatteryProfile",
           "ground_speed", "estimate_flight", "estimate_of", "battery_profile", "energy_rows", "energy_sentence"]

CIRCLE_TRACKS = 360  # tracks a circle's time is averaged over (1 degree apart)


def ground_speed(dx: float, dy: float, p: Performance, weather: Weather) -> float | None:
    """Ground speed along the track (dx east, dy north) in this wind (`world.performance`); None
    when the aircraft cannot hold the track (crosswind at least the airspeed) or makes no headway."""
    along, across = track_wind(dx, dy, math.hypot(dx, dy), *wind_vector(weather))
    g, flyable = ground_speed_on_track(along, across, p)
    return float(g) if flyable else None


@dataclass(frozen=True)
class LegFlight:
    """One leg as the model flies it: how long, how much energy, the battery left at its end."""

    leg: Leg
    time_s: float  # inf when the leg cannot be flown in this wind
    energy_wh: float
    battery_left_wh: float | None  # None without a battery
    ground_speed_m_s: float | None = None  # along the track; None for vertical legs, circles and unflyable legs

    @property
    def flyable(self) -> bool:
        return math.isfinite(self.time_s)

    def to_dict(self) -> dict:
        return {"kind": str(self.leg.kind), "where": self.leg.where, "time_s": finite_or_none(self.time_s),
                "energy_wh": finite_or_none(self.energy_wh), "ground_speed_m_s": self.ground_speed_m_s,
                "battery_left_wh": None if self.battery_left_wh is None else finite_or_none(self.battery_left_wh),
                "flyable": self.flyable}


@dataclass(frozen=True)
class FlightEstimate:
    """Every leg's time, energy and battery left, the totals, and where the reserve is crossed."""

    legs: tuple[LegFlight, ...]
    performance: Performance
    weather: Weather

    @property
    def time_s(self) -> float:
        return sum(f.time_s for f in self.legs)

    @property
    def energy_wh(self) -> float:
        return sum(f.energy_wh for f in self.legs)

    @property
    def battery_left_wh(self) -> float | None:
        return self.legs[-1].battery_left_wh if self.legs else self.performance.battery_wh

    @property
    def unflyable(self) -> tuple[LegFlight, ...]:
        return tuple(f for f in self.legs if not f.flyable)

    @property
    def reserve_crossed(self) -> LegFlight | None:
        """The first leg at whose end less than the reserve is left (None: lands with it, or no battery)."""
        reserve = self.performance.reserve_wh
        if reserve is None:
            return None
        return next((f for f in self.legs if f.battery_left_wh < reserve), None)

    @property
    def summary(self) -> str:
        """One line for `check`: the whole mission's time and energy, and what is left on landing."""
        if self.unflyable:
            return f"not flyable in this wind ({len(self.unflyable)} leg(s))"
        text = f"{self.time_s:.1f} s, {self.energy_wh:.2f} Wh"
        if self.battery_left_wh is not None:
            text += (f"; lands with {self.battery_left_wh:.2f} of {self.performance.battery_wh:g} Wh "
                     f"(reserve {self.performance.reserve_wh:.2f} Wh)")
        return text

    def to_dict(self) -> dict:
        p, w = self.performance, self.weather
        return {"legs": [f.to_dict() for f in self.legs], "time_s": finite_or_none(self.time_s),
                "energy_wh": finite_or_none(self.energy_wh),
                "battery_wh": p.battery_wh, "reserve_wh": p.reserve_wh,
                "battery_left_wh": None if self.battery_left_wh is None else finite_or_none(self.battery_left_wh),
                "wind": {"speed_m_s": w.wind_m_s, "from_deg": w.wind_from_deg},
                "vehicle": {"airspeed_m_s": p.airspeed_m_s, "climb_m_s": p.climb_m_s, "descent_m_s": p.descent_m_s,
                            "land_speed_m_s": p.land_speed_m_s, "land_alt_low_m": p.land_alt_low_m,
                            "max_airspeed_m_s": p.max_airspeed_m_s, "cruise_w": p.cruise_w, "hover_w": p.hover_w, "climb_w_per_m_s": p.climb_w_per_m_s,
                            "reserve_pct": p.reserve_pct}}


def estimate_flight(legs: Sequence[Leg], performance: Performance, weather: Weather = Weather()) -> FlightEstimate:
    """Time, energy and battery left on each of `legs` (a `Route`'s, in order)."""
    out, left = [], performance.battery_wh
    for leg in legs:
        time_s, energy_j, g = _fly(leg, performance, weather)
        energy_wh = energy_j / 3600.0
        if left is not None:
            left -= energy_wh
        out.append(LegFlight(leg, time_s, energy_wh, left, g))
    return FlightEstimate(tuple(out), performance, weather)


def estimate_of(legs: Sequence[Leg], scenario: Scenario | None) -> FlightEstimate | None:
    """The scenario's estimate of these legs when it declares a battery or a wind; None otherwise
    (no energy model: the gate and the report stay as they were)."""
    if scenario is None or (scenario.vehicle.battery_wh is None and scenario.weather.wind_m_s == 0):
        return None
    return estimate_flight(legs, Performance.of(scenario.vehicle), scenario.weather)


def _fly(leg: Leg, p: Performance, weather: Weather) -> tuple[float, float, float | None]:
    """(seconds, joules, ground speed) of one leg; seconds inf when it cannot be flown."""
    climb = max(leg.climb_m, 0.0)
    climb_j = p.climb_w_per_m_s * climb
    hold_s = leg.end.hold_s
    if leg.kind is LegKind.TAKEOFF:
        t = climb / p.climb_m_s
        return t + hold_s, p.hover_w * (t + hold_s) + climb_j, None
    if leg.kind is LegKind.LANDING:
        t = landing_s(-leg.climb_m, p)
        return t, p.hover_w * t, None
    if leg.kind is LegKind.CIRCLE:
        return _circle(leg, p, weather)
    dx, dy = leg.end.x - leg.start.x, leg.end.y - leg.start.y
    g = ground_speed(dx, dy, p, weather) if leg.horizontal_m > 0 else None
    if leg.horizontal_m > 0 and g is None:
        return math.inf, math.inf, None
    t_h = leg.horizontal_m / g if g else 0.0
    t_v = climb / p.climb_m_s if leg.climb_m >= 0 else -leg.climb_m / p.descent_m_s
    if leg.kind is LegKind.RTL:  # climbs vertically to the RTL altitude, then flies home
        return t_v + t_h, p.hover_w * t_v + p.cruise_w * t_h + climb_j, g
    t, joules = cruise_leg(t_h, leg.climb_m, p, hold_s)
    return float(t), float(joules), g


def _circle(leg: Leg, p: Performance, weather: Weather) -> tuple[float, float, None]:
    seconds_per_m = 0.0
    for k in range(CIRCLE_TRACKS):
        a = 2.0 * math.pi * k / CIRCLE_TRACKS
        g = ground_speed(math.sin(a), math.cos(a), p, weather)
        if g is None:
            return math.inf, math.inf, None
        seconds_per_m += 1.0 / g / CIRCLE_TRACKS
    t = leg.horizontal_m * seconds_per_m
    return t, p.cruise_w * t, None


@dataclass(frozen=True)
class BatteryProfile:
    """The battery along a planned path, for the altitude profile's battery line: full at the
    start, after the take-off, at each of the path's waypoints, and on landing (after an RTL)."""

    full_wh: float
    after_takeoff_wh: float
    at_waypoints_wh: tuple[float, ...]
    landed_wh: float
    reserve_wh: float


def battery_profile(energy: dict | None, n_waypoints: int) -> BatteryProfile | None:
    """The battery line of a plan's mission from its estimate as report.json keeps it
    (`FlightEstimate.to_dict`): a plan's mission flies one cruise leg into each path waypoint
    (`mission.build`). None without a battery, with a leg the wind forbids, or when the legs are
    not one a waypoint (a mission edited by hand)."""
    if energy is None or energy["battery_wh"] is None:
        return None
    legs = energy["legs"]
    cruise = [leg for leg in legs if leg["kind"] == str(LegKind.CRUISE)]
    if len(cruise) != n_waypoints or legs[0]["kind"] != str(LegKind.TAKEOFF) \
            or any(leg["battery_left_wh"] is None for leg in legs):
        return None
    return BatteryProfile(energy["battery_wh"], legs[0]["battery_left_wh"],
                          tuple(leg["battery_left_wh"] for leg in cruise), legs[-1]["battery_left_wh"], energy["reserve_wh"])


def _cell(value: float | None, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)  # None: unflyable, or no battery


def energy_sentence(e: dict) -> str:
    """What an estimate (`FlightEstimate.to_dict`) assumed, in one sentence for report.md and view.html."""
    w = e["wind"]
    v = e["vehicle"]
    speed = (f"Airspeed {v['airspeed_m_s']:g} m/s" if v.get("max_airspeed_m_s") is None else
             f"Cruise {v['airspeed_m_s']:g} m/s over the ground, airspeed at most {v['max_airspeed_m_s']:g} m/s")
    return (f"{speed}, wind {w['speed_m_s']:g} m/s from {w['from_deg']:g} deg; "
            f"battery {_cell(e['battery_wh'], '.1f')} Wh, reserve {_cell(e['reserve_wh'], '.1f')} Wh (docs/energy.md).")


def energy_rows(e: dict) -> list[list[str]]:
    """An estimate as table cells, one table for report.md and view.html: a header, a row a leg, the total."""
    rows = [["leg", "where", "ground speed m/s", "time s", "energy Wh", "battery left Wh"]]
    rows += [[g["kind"], g["where"], _cell(g["ground_speed_m_s"], ".1f"), _cell(g["time_s"], ".1f"),
              _cell(g["energy_wh"], ".2f"), _cell(g["battery_left_wh"], ".2f")] for g in e["legs"]]
    rows.append(["**total**", "", "", _cell(e["time_s"], ".1f"), _cell(e["energy_wh"], ".2f"),
                 _cell(e["battery_left_wh"], ".2f")])
    return rows
