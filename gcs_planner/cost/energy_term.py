"""The energy objective: F1 as the energy a path's legs take in the wind ([cost] objective = "energy").

With the paper's objective F1 is the path's 3-D length. With this one every leg is flown by the
physics of `world.performance`, the home it shares with the mission's energy estimate
(`mission.energy`): the ground speed from the wind triangle, the longer of the horizontal and
vertical times, cruise power while moving over the ground, hover power for the rest, and the
climb's joules per metre. So an upwind leg costs more than the same leg downwind, a steep climb
costs more than its length, and the optimiser prefers a longer detour where it takes less
energy (docs/energy.md, "Planning for it").

The energy is written in metres of level still-air cruise, E · V / P_cruise: in still air a
level path costs its length, so b1 keeps its scale and meaning beside F2..F4. The take-off and
the landing are left out: they are the same for every path between the same start and goal.

A leg the wind forbids (the crosswind at least the airspeed, or no headway) has no energy; it is
priced as if flown at UNFLYABLE_SPEED_SHARE of the airspeed, a finite continuation, and counts
in `limit_excess` (one per such leg plus the m/s of airspeed it lacks), so that with
`limits_in_objective` the search treats it as over a limit and is led back to flyable legs, and
the gate (`checks.mission`, kind `wind`) would refuse it anyway.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..world.choices import Objective
from ..world.performance import Performance, cruise_leg, ground_speed_on_track, track_wind, wind_vector
from ..world.scenario import Scenario

__all__ = ["UNFLYABLE_SPEED_SHARE", "EnergyTerm", "LENGTH_OBJECTIVE"]

UNFLYABLE_SPEED_SHARE = 0.01  # an unflyable leg is priced as if flown at 1 % of the airspeed
LENGTH_OBJECTIVE = np.zeros(0)  # the compiled kernel's argument for the paper's F1 (`EnergyTerm.kernel_args`)


@dataclass(frozen=True)
class EnergyTerm:
    """The energy objective's F1 for one airframe in one wind (east, north components, m/s)."""

    performance: Performance
    wind_east_m_s: float = 0.0
    wind_north_m_s: float = 0.0

    @classmethod
    def of(cls, scenario: Scenario) -> EnergyTerm | None:
        """The scenario's term when its objective is the energy; None for the paper's length."""
        if scenario.cost.objective is not Objective.ENERGY:
            return None
        return cls(Performance.of(scenario.vehicle), *wind_vector(scenario.weather))

    @property
    def metres_per_joule(self) -> float:
        """Level still-air cruise covers V metres for P_cruise joules."""
        return self.performance.airspeed_m_s / self.performance.cruise_w

    def path_terms(self, leg_xy: np.ndarray, leg_dz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F1, wind excess) of every path, from its legs' horizontal vectors (..., L, 2) and
        altitude changes (..., L): the energy in metres of level still-air cruise, and one per
        leg the wind forbids plus the m/s of airspeed that leg lacks."""
        p = self.performance
        dx, dy = leg_xy[..., 0], leg_xy[..., 1]
        horizontal = np.hypot(dx, dy)
        moving = horizontal > 0
        along, across = track_wind(dx, dy, np.where(moving, horizontal, 1.0), self.wind_east_m_s, self.wind_north_m_s)
        g, flyable = ground_speed_on_track(along, across, p)
        flyable = flyable | ~moving  # a vertical leg has no track to hold
        speed = np.where(flyable, g, UNFLYABLE_SPEED_SHARE * p.airspeed_m_s)
        t_horizontal = np.where(moving, horizontal / speed, 0.0)
        _, joules = cruise_leg(t_horizontal, leg_dz, p)
        # the airspeed that would fly the track: the crosswind downwind, the whole wind upwind
        needed = np.where(along >= 0, np.abs(across), np.hypot(along, across))
        excess = np.where(flyable, 0.0, 1.0 + np.maximum(needed - p.wind_airspeed_m_s, 0.0))
        return (joules * self.metres_per_joule).sum(axis=-1), excess.sum(axis=-1)

    def kernel_args(self) -> np.ndarray:
        """The compiled kernel's copy of this term (`kernel_numba._leg_energy`) reads these, in order."""
        p = self.performance
        return np.array([p.climb_m_s, p.descent_m_s, p.cruise_w, p.hover_w, p.climb_w_per_m_s,
                         self.wind_east_m_s, self.wind_north_m_s, self.metres_per_joule,
                         UNFLYABLE_SPEED_SHARE * p.airspeed_m_s, p.wind_airspeed_m_s,
                         np.inf if p.max_airspeed_m_s is None else p.airspeed_m_s], dtype=float)
