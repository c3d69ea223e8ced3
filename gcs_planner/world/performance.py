"""The vehicle's performance and the physics of one leg: the wind triangle, the time and the energy.

One home for the flight physics, read by two layers that may not read each other: the energy
model (`mission.energy`) flies a mission's legs through it one at a time, and the energy
objective (`cost.energy_term`) prices every leg of a whole population of paths through it at
once. So every function here takes floats or numpy arrays alike (numpy's ufuncs do both; a
caller with floats converts the result with float()); the compiled cost kernel's copy of
`cruise_leg` (`cost.kernel_numba._leg_energy`) is held to it by tests/test_kernels.py.

- **horizontal flight** draws the cruise power. With the wind's components `along` the track and
  `across` it, an aircraft flying at airspeed V crabs into the crosswind and makes
  `g = along + sqrt(V² - across²)` over the ground; a track where `|across| >= V` or `g <= 0`
  cannot be flown. A plane holds its cruise airspeed (V = cruise). A multicopter in AUTO aims at
  its cruise speed *over the ground* (ArduCopter's WPNAV_SPEED) and leans into the wind as far as
  its angle limit lets it, up to the airspeed `max_airspeed_m_s`: then V = that airspeed and g is
  at most the cruise speed (`Performance.max_airspeed_m_s` set);
- **climbing** costs `climb_w_per_m_s` watts per m/s of climb on top of whatever else is drawn:
  per metre climbed that many joules (m g / efficiency), whatever the rate. A descent gets
  nothing back;
- a leg that climbs or descends takes the longer of its horizontal and vertical times (the
  autopilot limits both speeds at once), hovering for the part beyond the horizontal time, and
  a hold (a waypoint's param1) hovers.

Tracks are in the planning frame, x east and y north; the wind is meteorological:
`wind_from_deg` is where it blows from, clockwise from north.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scenario import VehicleSettings, Weather

__all__ = ["DEFAULT_CRUISE_M_S", "DEFAULT_CLIMB_M_S", "Performance", "wind_vector", "track_wind", "ground_speed_on_track",
           "cruise_leg", "landing_s"]

# The speeds an ArduPilot Copter flies when the mission does not set them (cm/s parameters):
DEFAULT_CRUISE_M_S = 10.0  # WPNAV_SPEED 1000
DEFAULT_CLIMB_M_S = 2.5  # WPNAV_SPEED_UP 250


@dataclass(frozen=True)
class Performance:
    """The vehicle's speeds and powers, and its battery (None: no battery declared)."""

    airspeed_m_s: float = DEFAULT_CRUISE_M_S
    climb_m_s: float = DEFAULT_CLIMB_M_S
    descent_m_s: float = VehicleSettings.descent_m_s
    land_speed_m_s: float = VehicleSettings.land_speed_m_s
    land_alt_low_m: float = VehicleSettings.land_alt_low_m
    max_airspeed_m_s: float | None = None  # None: holds airspeed_m_s; set: holds airspeed_m_s over the ground, leaning up to this
    cruise_w: float = VehicleSettings.cruise_w
    hover_w: float = VehicleSettings.hover_w
    climb_w_per_m_s: float = VehicleSettings.climb_w_per_m_s
    battery_wh: float | None = None
    reserve_pct: float = VehicleSettings.reserve_pct

    @classmethod
    def of(cls, vehicle: VehicleSettings) -> Performance:
        """The scenario's [vehicle]; unset speeds are the autopilot's own (ArduPilot's defaults)."""
        return cls(airspeed_m_s=vehicle.cruise_m_s or DEFAULT_CRUISE_M_S, climb_m_s=vehicle.climb_m_s or DEFAULT_CLIMB_M_S,
                   descent_m_s=vehicle.descent_m_s, land_speed_m_s=vehicle.land_speed_m_s,
                   land_alt_low_m=vehicle.land_alt_low_m, max_airspeed_m_s=vehicle.max_airspeed_m_s,
                   cruise_w=vehicle.cruise_w, hover_w=vehicle.hover_w,
                   climb_w_per_m_s=vehicle.climb_w_per_m_s, battery_wh=vehicle.battery_wh,
                   reserve_pct=vehicle.reserve_pct)

    @property
    def wind_airspeed_m_s(self) -> float:
        """The airspeed the wind triangle is solved at: the most the aircraft can make good
        against the wind (its cruise airspeed, or a copter's lean-limited one)."""
        return self.airspeed_m_s if self.max_airspeed_m_s is None else self.max_airspeed_m_s

    @property
    def speed_phrase(self) -> str:
        """How the estimate flies horizontally, for the notes `check` and the reports print."""
        if self.max_airspeed_m_s is None:
            return f"{self.airspeed_m_s:g} m/s airspeed"
        return f"{self.airspeed_m_s:g} m/s over the ground (at most {self.max_airspeed_m_s:g} m/s airspeed)"

    @property
    def reserve_wh(self) -> float | None:
        return None if self.battery_wh is None else self.battery_wh * self.reserve_pct / 100.0


def wind_vector(weather: Weather) -> tuple[float, float]:
    """Where the air moves (east, north), m/s: towards `wind_from_deg` + 180."""
    frm = math.radians(weather.wind_from_deg)
    return -weather.wind_m_s * math.sin(frm), -weather.wind_m_s * math.cos(frm)


def track_wind(dx, dy, horizontal, wind_east: float, wind_north: float):
    """The wind's components (along, across) a track (dx east, dy north) of length `horizontal`
    (> 0; the caller's hypot, so that every caller's arithmetic is the same)."""
    tx, ty = dx / horizontal, dy / horizontal
    return wind_east * tx + wind_north * ty, wind_east * ty - wind_north * tx


def ground_speed_on_track(along, across, p: Performance):
    """(ground speed, flyable): g = along + sqrt(V² - across²) at V = `p.wind_airspeed_m_s`, at
    most the cruise speed when the aircraft holds that over the ground; not flyable where the
    crosswind is at least V or g <= 0 (g is then only a finite continuation)."""
    airspeed_m_s = p.wind_airspeed_m_s
    g = along + np.sqrt(np.maximum(airspeed_m_s ** 2 - across ** 2, 0.0))
    flyable = (np.abs(across) < airspeed_m_s) & (g > 0)
    if p.max_airspeed_m_s is not None:  # a copter: the autopilot's target over the ground caps it
        g = np.minimum(g, p.airspeed_m_s)
    return g, flyable


def cruise_leg(t_horizontal, climb_m, p: Performance, hold_s=0.0):
    """(seconds, joules) of a cruise leg whose horizontal part takes `t_horizontal` seconds and
    which climbs `climb_m` (negative: descends), holding `hold_s` seconds at its end."""
    t_vertical = np.where(climb_m >= 0, np.maximum(climb_m, 0.0) / p.climb_m_s, -climb_m / p.descent_m_s)
    t = np.maximum(t_horizontal, t_vertical)
    joules = p.cruise_w * t_horizontal + p.hover_w * (t - t_horizontal + hold_s) + p.climb_w_per_m_s * np.maximum(climb_m, 0.0)
    return t + hold_s, joules


def landing_s(height_m: float, p: Performance) -> float:
    """Seconds to land from `height_m` above the ground: at the descent rate down to
    `land_alt_low_m`, then at `land_speed_m_s` (ArduCopter's LAND: WPNAV_SPEED_DN or
    LAND_SPEED_HIGH above LAND_ALT_LOW, LAND_SPEED below it, Copter/mode.cpp
    `land_run_vertical_control`). Measured on SITL (docs/energy.md): it slows 10 m above what
    it takes as the ground, the NAV_LAND item's altitude when it has no rangefinder or terrain
    data; a plan's NAV_LAND is the DEM's ground under the goal."""
    slow = min(max(height_m, 0.0), p.land_alt_low_m)
    return (max(height_m, 0.0) - slow) / p.descent_m_s + slow / p.land_speed_m_s
