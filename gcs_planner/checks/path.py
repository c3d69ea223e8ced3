"""Hard limits on one path: what a vehicle must never be asked to fly.

Unlike the cost model, which scores, this module refuses: every broken limit becomes a
`Violation` naming the waypoint or leg (0-based; waypoint 0 is the start, leg i joins
waypoints i and i + 1), the measured value and the limit. The safety gate in `plan` writes no
mission while this list is non-empty (unless forced).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from ..cost.geometry import PathGeometry, leg_terrain_margin, path_geometry, segment_distances
from ..world.scenario import Scenario


@dataclass(frozen=True)
class Violation:
    kind: str  # "turn", "climb", "altitude", "threat", "no-fly", "fence", "terrain", "area"
    where: str  # "waypoint 3" or "leg 4 (waypoints 4-5)"
    value: float
    limit: float
    message: str

    def to_dict(self) -> dict:
        return asdict(self)


class _Names:
    """How violations name points and legs: path indices, or labels such as `item 5` (the mission gate)."""

    def __init__(self, labels: Sequence[str] | None):
        self.labels = labels

    def point(self, j: int) -> str:
        return f"waypoint {j}" if self.labels is None else self.labels[j]

    def leg(self, i: int) -> str:
        if self.labels is None:
            return f"leg {i} (waypoints {i}-{i + 1})"
        return f"leg {self.labels[i]} -> {self.labels[i + 1]}"


def check_path(scenario: Scenario, W: np.ndarray, labels: Sequence[str] | None = None) -> list[Violation]:
    """All hard-limit violations of one path W of shape (N, 3), in path order within each kind.

    `labels` name the points in messages (default `waypoint j`, legs `leg i (waypoints i-i+1)`).
    """
    W = np.asarray(W, dtype=float)
    names = _Names(labels)
    lim = scenario.limits
    sampling = scenario.cost.terrain_sampling
    geo = path_geometry(W, scenario.terrain, sampling)
    out: list[Violation] = []

    x_min, x_max, y_min, y_max = scenario.area
    for axis, (low, high) in enumerate(((x_min, x_max), (y_min, y_max))):
        for j in np.flatnonzero((W[:, axis] < low) | (W[:, axis] > high)):
            value = float(W[j, axis])
            out.append(Violation("area", names.point(j), value, low if value < low else high,
                                 f"{names.point(j)} at ({W[j, 0]:.1f}, {W[j, 1]:.1f}) is outside the flight area "
                                 f"({'xy'[axis]} {value:.1f} not in [{low:g}, {high:g}])"))

    out += angle_violations(geo, lim.turn_max_deg, lim.climb_max_deg, labels)

    for j, h in enumerate(W[:, 2]):
        if not lim.h_min_m <= h <= lim.h_max_m:
            bound = lim.h_min_m if h < lim.h_min_m else lim.h_max_m
            out.append(Violation("altitude", names.point(j), float(h), bound,
                                 f"height {h:.1f} m above terrain at {names.point(j)} is outside [{lim.h_min_m:g}, {lim.h_max_m:g}] m"))
    return out + clearance_violations(scenario, W, labels)


def angle_violations(geo: PathGeometry, turn_max_deg: float, climb_max_deg: float,
                     labels: Sequence[str] | None = None) -> list[Violation]:
    """Turns over `turn_max_deg` at interior points and climbs or descents over `climb_max_deg`
    on legs, of one path's geometry (the planner's path or a mission's flown route)."""
    names = _Names(labels)
    out: list[Violation] = []
    for i, angle in enumerate(geo.turn_deg, start=1):
        if angle > turn_max_deg:
            out.append(Violation("turn", names.point(i), float(angle), turn_max_deg,
                                 f"turn of {angle:.1f} deg at {names.point(i)} exceeds {turn_max_deg:g} deg"))
    for i, angle in enumerate(geo.leg_climb_deg):
        if abs(angle) > climb_max_deg:
            word = "climb" if angle > 0 else "descent"
            out.append(Violation("climb", names.leg(i), float(angle), climb_max_deg,
                                 f"{word} of {abs(angle):.1f} deg on {names.leg(i)} exceeds {climb_max_deg:g} deg"))
    return out


def clearance_violations(scenario: Scenario, W: np.ndarray, labels: Sequence[str] | None = None) -> list[Violation]:
    """Threat and terrain clearance of every leg of W (N, 3): the part of the limits that holds
    on any leg the vehicle flies, turns and climbs aside (the mission gate's RTL return leg)."""
    W = np.asarray(W, dtype=float)
    names = _Names(labels)
    lim = scenario.limits
    sampling = scenario.cost.terrain_sampling
    out: list[Violation] = []
    d = segment_distances(W, scenario.threats.centers)  # (L, K)
    keep_out = scenario.threats.radii + lim.drone_size_m
    for i, k in zip(*np.nonzero(d <= keep_out)):
        out.append(Violation("threat", names.leg(int(i)), float(d[i, k]), float(keep_out[k]),
                             f"{names.leg(int(i))} passes {d[i, k]:.1f} m from threat {k}'s centre, "
                             f"within radius + drone size {keep_out[k]:g} m"))

    out.extend(zone_violations(scenario, W, labels))

    z_abs = W[:, 2] + scenario.terrain.height(W[:, 0], W[:, 1], sampling)
    margin = leg_terrain_margin(W, z_abs, scenario.terrain, sampling)
    for i in np.flatnonzero(margin < lim.terrain_clearance_m):
        out.append(Violation("terrain", names.leg(int(i)), float(margin[i]), lim.terrain_clearance_m,
                             f"{names.leg(int(i))} comes within {margin[i]:.1f} m of the terrain "
                             f"(clearance {lim.terrain_clearance_m:g} m)"))
    return out


def zone_violations(scenario: Scenario, W: np.ndarray, labels: Sequence[str] | None = None) -> list[Violation]:
    """Legs within D of a no-fly polygon (or inside it), and legs leaving an inclusion fence.

    Measured with shapely, independently of the cost model's own polygon arithmetic.
    """
    if not (scenario.keep_outs or scenario.inclusions):
        return []
    from shapely.geometry import LineString, Polygon

    names = _Names(labels)
    drone = scenario.limits.drone_size_m
    out: list[Violation] = []
    legs = [LineString(W[i: i + 2, :2]) if np.any(W[i, :2] != W[i + 1, :2]) else LineString([W[i, :2], W[i, :2] + 1e-9])
            for i in range(len(W) - 1)]
    for k, ring in enumerate(scenario.keep_outs):
        zone = Polygon(ring)
        for i, leg in enumerate(legs):
            d = float(zone.distance(leg))
            if d <= drone:
                how = "enters" if leg.intersects(zone) else f"passes {d:.1f} m from"
                out.append(Violation("no-fly", names.leg(i), d, drone,
                                     f"{names.leg(i)} {how} no-fly polygon {k} (must stay more than drone size {drone:g} m away)"))
    for k, ring in enumerate(scenario.inclusions):
        fence = Polygon(ring)
        for i, leg in enumerate(legs):
            if not fence.contains(leg):
                out.append(Violation("fence", names.leg(i), float(leg.difference(fence).length), 0.0,
                                     f"{names.leg(i)} leaves inclusion fence {k}"))
    return out
