"""Hard limits on one path: what a vehicle must never be asked to fly.

Unlike the cost model, which scores, this module refuses: every broken limit becomes a
`Violation` (`checks.violation`) referring to the waypoint or leg (0-based; waypoint 0 is the
start, leg i joins waypoints i and i + 1), with the measured value and the limit. The safety gate in `plan` writes no
mission while this list is non-empty (unless forced).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..cost.geometry import PathGeometry, leg_terrain_margin, path_geometry, segment_distances
from ..world.scenario import Scenario
from .violation import (Kind, Refs, Violation, band_violations, endpoint_violations, keep_out_radii,
                        no_fly_violations, terrain_violations, threat_violations)

__all__ = ["Violation", "check_path", "angle_violations", "clearance_violations", "zone_violations",
           "start_goal_violations"]


def check_path(scenario: Scenario, W: np.ndarray, labels: Sequence[str] | None = None,
               seqs: Sequence[int | None] | None = None) -> list[Violation]:
    """All hard-limit violations of one path W of shape (N, 3), in path order within each kind.

    Violations refer to waypoint j and leg i of W; with `labels` (and `seqs`), to the points of a
    mission's flown route by their names (`item 5`) and mission items (the mission gate).
    """
    W = np.asarray(W, dtype=float)
    refs = Refs(labels, seqs)
    lim = scenario.limits
    sampling = scenario.cost.terrain_sampling
    geo = path_geometry(W, scenario.terrain, sampling)
    out: list[Violation] = []

    x_min, x_max, y_min, y_max = scenario.area
    for axis, (low, high) in enumerate(((x_min, x_max), (y_min, y_max))):
        for j in np.flatnonzero((W[:, axis] < low) | (W[:, axis] > high)):
            value = float(W[j, axis])
            out.append(Violation(Kind.AREA, refs.point(int(j)), value, low if value < low else high,
                                 bounds=(low, high), axis=axis, position=(float(W[j, 0]), float(W[j, 1]))))

    out += angle_violations(geo, lim.turn_max_deg, lim.climb_max_deg, labels, seqs)
    out += band_violations(W[:, 2], lim.h_min_m, lim.h_max_m, refs.point)
    return out + clearance_violations(scenario, W, labels, seqs)


def start_goal_violations(scenario: Scenario, W: np.ndarray, labels: Sequence[str] | None = None,
                          seqs: Sequence[int | None] | None = None, *, joined_in_flight: bool = False) -> list[Violation]:
    """The path W (N, 2+) against the scenario's start and goal (`violation.endpoint_violations`):
    its first point must be the start (or, with `Scenario.approach`, the approach and then the
    start) and its last the goal, or the legs from the start and to the goal were never checked.
    `joined_in_flight` (a mission gated against a scenario with an approach) lets the start come
    after other points: the items flown before the replanned route joins. Not part of
    `check_path`, which also holds routes that begin at a takeoff (the mission gate) and the
    research paths `evaluate` scores; the gates add it."""
    approach = None if scenario.approach is None else scenario.approach[:2]
    return endpoint_violations(np.asarray(W, dtype=float)[:, :2], scenario.start, scenario.goal, Refs(labels, seqs).point,
                               approach_xy=approach, joined_in_flight=joined_in_flight and approach is not None)


def angle_violations(geo: PathGeometry, turn_max_deg: float, climb_max_deg: float,
                     labels: Sequence[str] | None = None, seqs: Sequence[int | None] | None = None) -> list[Violation]:
    """Turns over `turn_max_deg` at interior points and climbs or descents over `climb_max_deg`
    on legs, of one path's geometry (the planner's path or a mission's flown route)."""
    refs = Refs(labels, seqs)
    out: list[Violation] = []
    for i, angle in enumerate(geo.turn_deg, start=1):
        if angle > turn_max_deg:
            out.append(Violation(Kind.TURN, refs.point(i), float(angle), turn_max_deg))
    for i, angle in enumerate(geo.leg_climb_deg):
        if abs(angle) > climb_max_deg:
            out.append(Violation(Kind.CLIMB, refs.leg(i), float(angle), climb_max_deg))
    return out


def clearance_violations(scenario: Scenario, W: np.ndarray, labels: Sequence[str] | None = None,
                         seqs: Sequence[int | None] | None = None) -> list[Violation]:
    """Threat and terrain clearance of every leg of W (N, 3): the part of the limits that holds
    on any leg the vehicle flies, turns and climbs aside (the mission gate's RTL return leg)."""
    W = np.asarray(W, dtype=float)
    refs = Refs(labels, seqs)
    lim = scenario.limits
    sampling = scenario.cost.terrain_sampling
    d = segment_distances(W, scenario.threats.centers)  # (L, K)
    out = threat_violations(d, keep_out_radii(scenario.threats.radii, lim.drone_size_m), refs.leg)
    out.extend(zone_violations(scenario, W, labels, seqs))
    z_abs = W[:, 2] + scenario.terrain.height(W[:, 0], W[:, 1], sampling)
    margin = leg_terrain_margin(W, z_abs, scenario.terrain, sampling)
    return out + terrain_violations(margin, lim.terrain_clearance_m, refs.leg)


def zone_violations(scenario: Scenario, W: np.ndarray, labels: Sequence[str] | None = None,
                    seqs: Sequence[int | None] | None = None) -> list[Violation]:
    """Legs within D of a no-fly polygon (or inside it), and legs leaving an inclusion fence.

    Measured with shapely, independently of the cost model's own polygon arithmetic.
    """
    if not (scenario.keep_outs or scenario.inclusions):
        return []
    from shapely.geometry import LineString, Polygon

    refs = Refs(labels, seqs)
    legs = [LineString(W[i: i + 2, :2]) if np.any(W[i, :2] != W[i + 1, :2]) else LineString([W[i, :2], W[i, :2] + 1e-9])
            for i in range(len(W) - 1)]
    zones = [Polygon(ring) for ring in scenario.keep_outs]
    distance = np.array([[zone.distance(leg) for leg in legs] for zone in zones]).reshape(len(zones), len(legs))
    entered = np.array([[leg.intersects(zone) for leg in legs] for zone in zones], dtype=bool).reshape(distance.shape)
    out = no_fly_violations(distance, entered, scenario.limits.drone_size_m, refs.leg)
    for k, ring in enumerate(scenario.inclusions):
        fence = Polygon(ring)
        for i, leg in enumerate(legs):
            if not fence.contains(leg):
                out.append(Violation(Kind.FENCE, refs.leg(i), float(leg.difference(fence).length), 0.0, subject=k))
    return out
