"""The altitude profile of one path: terrain, flight altitude, band and clearance along the route.

An operator reads a mission's vertical safety off a terrain profile (Mission Planner's and
QGroundControl's "terrain profile" views). This one is drawn from the very points at which the
checks test the terrain clearance (`cost.geometry.leg_samples`), so the tightest clearance it shows
is the one `checks` judged, not a re-sampled approximation. Both the HTML view and
`profile.png` draw it; it writes nothing itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cost.geometry import leg_samples, path_geometry
from ..world.scenario import Scenario


@dataclass(frozen=True)
class AltitudeProfile:
    distance_m: np.ndarray  # (S,) horizontal distance along the route from the start
    terrain_m: np.ndarray  # (S,) terrain AMSL under each sample
    altitude_m: np.ndarray  # (S,) flight altitude AMSL (linear between waypoints)
    leg: np.ndarray  # (S,) leg of each sample (leg i joins waypoints i and i + 1)
    waypoint_distance_m: np.ndarray  # (N,)
    waypoint_altitude_m: np.ndarray  # (N,) AMSL
    h_min_m: float  # the band, as height above terrain
    h_max_m: float
    clearance_limit_m: float  # the least height above the DEM, its vertical accuracy included
    dem_accuracy_m: float = 0.0  # how much of clearance_limit_m is the DEM's vertical accuracy

    @property
    def stated_limit_m(self) -> float:
        """The clearance asked for above the real ground, without the DEM's accuracy."""
        return self.clearance_limit_m - self.dem_accuracy_m

    @property
    def clearance_m(self) -> np.ndarray:
        return self.altitude_m - self.terrain_m

    @property
    def tightest(self) -> int:
        """Index of the sample with the least clearance (the first, on a tie)."""
        return int(np.argmin(self.clearance_m))


def altitude_profile(scenario: Scenario, W: np.ndarray, *, follows_terrain: bool = False) -> AltitudeProfile:
    """The profile of path W (N, 3) of (x, y, h above terrain), sampled as the checks sample it.

    Flown as an AMSL or relative mission: straight between the waypoints; `follows_terrain` (a
    terrain-frame mission, `--alt-frame terrain`): the terrain under each sample plus the height
    above it interpolated between the waypoints, as the vehicle flies it (`mission.route.LegProfile`).
    """
    W = np.asarray(W, dtype=float)
    sampling = scenario.cost.terrain_sampling
    geo = path_geometry(W, scenario.terrain, sampling)
    s = leg_samples(W, geo.z_abs, scenario.terrain, sampling)
    hor = np.hypot(geo.leg_xy[:, 0], geo.leg_xy[:, 1])
    at_wp = np.concatenate([[0.0], np.cumsum(hor)])
    lim = scenario.limits
    altitude = s.terrain + W[s.leg, 2] + s.t * (W[s.leg + 1, 2] - W[s.leg, 2]) if follows_terrain else s.z
    return AltitudeProfile(at_wp[s.leg] + s.t * hor[s.leg], s.terrain, altitude, s.leg, at_wp, geo.z_abs,
                           lim.h_min_m, lim.h_max_m, lim.terrain_clearance_m, lim.dem_accuracy_m)


def tightest_clearance(scenario: Scenario, W: np.ndarray, *, follows_terrain: bool = False) -> dict:
    """The least height above terrain along the whole route, where it is, and the limit (JSON-able);
    over a DEM with a vertical accuracy, also the limit without it and the least height above the
    real ground at worst (the DEM reading the accuracy too high)."""
    p = altitude_profile(scenario, W, follows_terrain=follows_terrain)
    i = p.tightest
    out = {"min_m": round(float(p.clearance_m[i]), 3), "leg": int(p.leg[i]),
           "distance_m": round(float(p.distance_m[i]), 1), "limit_m": p.clearance_limit_m}
    if p.dem_accuracy_m > 0:  # only then: report.json stays as it was without [terrain] vertical_accuracy_m
        out.update(dem_accuracy_m=p.dem_accuracy_m, limit_without_accuracy_m=p.stated_limit_m,
                   min_worst_case_m=round(float(p.clearance_m[i]) - p.dem_accuracy_m, 3))
    return out
