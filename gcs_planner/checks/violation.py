"""A broken hard limit as data: what was broken, where, the measured value and the limit.

Every check (a planned path, a mission's flown route at the gate, a flown track in the flight
report, one position sample in the live alerts) returns `Violation`s; none writes English.
The sentence an operator reads is rendered from the fields only at the edge, by `message`,
in the words each of those places has always used, so the CLI prints what it printed before.

The rules themselves (R + D around a threat, D from a no-fly polygon, the altitude band, the
terrain clearance) are applied in one place each, `limits`-style functions below, whatever
measured the distances.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Callable, Sequence

import numpy as np

# How far (horizontally, in the planning frame's metres) a route's first and last positions may lie
# from the scenario's start and goal and still be them, and why (the sentence `check` prints).
ENDPOINT_TOLERANCE_M = 1.0
ENDPOINT_TOLERANCE_WHY = ("a mission file's 1e-7-degree positions and frame conversions move a point by about a "
                          "centimetre; ArduPilot counts a waypoint reached within 2 m, its default radius")


class Kind(StrEnum):
    """Which hard limit (the values are the names report.json and the CLI print)."""

    AREA = "area"
    TURN = "turn"
    CLIMB = "climb"
    ALTITUDE = "altitude"  # the altitude band, as height above terrain
    THREAT = "threat"  # within radius + drone size of a threat's centre
    NO_FLY = "no-fly"  # within drone size of a no-fly polygon, or inside it
    FENCE = "fence"  # leaving an inclusion fence
    TERRAIN = "terrain"  # closer to the terrain than the clearance
    WIND = "wind"  # a leg the aircraft cannot fly against the wind (mission.energy)
    RESERVE = "reserve"  # the mission would land below the battery reserve
    ENDPOINT = "endpoint"  # the route does not begin at the scenario's start or end at its goal (`endpoint_violations`)


class End(StrEnum):
    """Which end of a route an endpoint violation is about."""

    START = "start"
    GOAL = "goal"


class Scope(StrEnum):
    """What was checked, which decides how a reference is read and a sentence worded."""

    PATH = "path"  # a planned path: waypoint j (0 = start), leg i joins waypoints i and i + 1
    ROUTE = "route"  # a mission's flown route: its points as the route names them ("item 5")
    FLIGHT = "flight"  # a flown track, over the cruise (the flight report)
    SAMPLE = "sample"  # one position sample (the live alerts)


@dataclass(frozen=True)
class Ref:
    """Where a violation sits: a point or a leg of the checked polyline, the mission item."""

    scope: Scope
    waypoint: int | None = None  # index of the point in the checked polyline
    leg: int | None = None  # index of the leg (from point `leg` to point `leg + 1`)
    seq: int | None = None  # the mission item: the point's, the leg's end's, or the waypoint reached
    names: tuple[str, ...] = ()  # route scope: the point's name, or the names of the leg's two ends

    @property
    def where(self) -> str:
        """The reference in words: "waypoint 3", "leg 4 (waypoints 4-5)", "item 5", "leg item 2 -> item 3"."""
        if self.scope is Scope.PATH:
            return f"waypoint {self.waypoint}" if self.leg is None else f"leg {self.leg} (waypoints {self.leg}-{self.leg + 1})"
        if self.scope is Scope.ROUTE:  # a point, a leg between two, or a stretch with one name (a circle)
            return f"leg {self.names[0]} -> {self.names[1]}" if len(self.names) == 2 else self.names[0]
        if self.scope is Scope.FLIGHT:
            return "the flown cruise" if self.seq is None else f"item {self.seq}"
        return "the vehicle's position" if self.seq is None else f"item {self.seq}"


class Refs:
    """The references of one checked polyline: path indices, or the route's names and item seqs."""

    def __init__(self, labels: Sequence[str] | None = None, seqs: Sequence[int | None] | None = None) -> None:
        self.labels = labels
        self.seqs = seqs

    def point(self, j: int) -> Ref:
        if self.labels is None:
            return Ref(Scope.PATH, waypoint=j)
        return Ref(Scope.ROUTE, waypoint=j, seq=self._seq(j), names=(self.labels[j],))

    def leg(self, i: int) -> Ref:
        if self.labels is None:
            return Ref(Scope.PATH, leg=i)
        return Ref(Scope.ROUTE, leg=i, seq=self._seq(i + 1), names=(self.labels[i], self.labels[i + 1]))

    def _seq(self, j: int) -> int | None:
        return None if self.seqs is None else self.seqs[j]


@dataclass(frozen=True)
class Violation:
    kind: Kind
    at: Ref
    value: float  # what was measured (a distance, an angle, a height; a coordinate for the area)
    limit: float  # the bound it broke
    subject: int | None = None  # the threat, no-fly polygon or inclusion fence
    bounds: tuple[float, float] | None = None  # the altitude band, or the flight area's range on `axis`
    axis: int | None = None  # the flight area: 0 for x, 1 for y
    position: tuple[float, float] | None = None  # the flight area: the point outside it
    entered: bool = False  # a no-fly polygon: the track goes into it (value 0)
    end: End | None = None  # an endpoint: which end; `position` is the route's point there, `target` the scenario's
    target: tuple[float, float] | None = None

    @property
    def where(self) -> str:
        return self.at.where

    @property
    def message(self) -> str:
        """The sentence an operator reads, in the words of the place that checked."""
        return _RENDER[self.at.scope](self)

    def to_dict(self) -> dict:
        """JSON for report.json and `--json`: kind, where, value, limit and the sentence."""
        return {"kind": str(self.kind), "where": self.where, "value": self.value, "limit": self.limit,
                "message": self.message}


def _route_sentence(v: Violation) -> str:
    w = v.where
    if v.kind is Kind.AREA:
        x, y = v.position
        low, high = v.bounds
        return (f"{w} at ({x:.1f}, {y:.1f}) is outside the flight area "
                f"({'xy'[v.axis]} {v.value:.1f} not in [{low:g}, {high:g}])")
    if v.kind is Kind.TURN:
        return f"turn of {v.value:.1f} deg at {w} exceeds {v.limit:g} deg"
    if v.kind is Kind.CLIMB:
        word = "climb" if v.value > 0 else "descent"
        return f"{word} of {abs(v.value):.1f} deg on {w} exceeds {v.limit:g} deg"
    if v.kind is Kind.ALTITUDE:
        return f"height {v.value:.1f} m above terrain at {w} is outside [{v.bounds[0]:g}, {v.bounds[1]:g}] m"
    if v.kind is Kind.THREAT:
        return f"{w} passes {v.value:.1f} m from threat {v.subject}'s centre, within radius + drone size {v.limit:g} m"
    if v.kind is Kind.NO_FLY:
        how = "enters" if v.entered else f"passes {v.value:.1f} m from"
        return f"{w} {how} no-fly polygon {v.subject} (must stay more than drone size {v.limit:g} m away)"
    if v.kind is Kind.FENCE:
        return f"{w} leaves inclusion fence {v.subject}"
    if v.kind is Kind.WIND:
        return (f"{w} cannot be flown against the wind: {v.value:g} m/s is more than the airspeed "
                f"{v.limit:g} m/s can hold on this track")
    if v.kind is Kind.ENDPOINT:
        (x, y), (tx, ty) = v.position, v.target
        return (f"{w} at ({x:.1f}, {y:.1f}) is {v.value:.1f} m from the scenario's {v.end} ({tx:.1f}, {ty:.1f}), "
                f"more than the tolerance {v.limit:g} m ({ENDPOINT_TOLERANCE_WHY}): the route must run from the start to the goal")
    if v.kind is Kind.RESERVE:
        return (f"the battery falls below the reserve of {v.limit:.1f} Wh on {w}: "
                f"the mission would land with {v.value:.1f} Wh")
    return f"{w} comes within {v.value:.1f} m of the terrain (clearance {v.limit:g} m)"


def _flight_sentence(v: Violation) -> str:
    if v.kind is Kind.THREAT:
        return f"entered threat {v.subject}'s keep-out: {v.value:.1f} m from its centre, keep-out {v.limit:g} m"
    if v.kind is Kind.NO_FLY:
        how = "entered" if v.entered else f"came within {v.value:.1f} m of"
        return f"{how} no-fly polygon {v.subject} (must stay more than drone size {v.limit:g} m away)"
    if v.kind is Kind.ALTITUDE:
        return (f"reached item {v.at.seq} {v.value:.1f} m above terrain, outside the band "
                f"[{v.bounds[0]:g}, {v.bounds[1]:g}] m")
    return f"came within {v.value:.1f} m of the terrain (clearance {v.limit:g} m)"


def _sample_sentence(v: Violation) -> str:
    if v.kind is Kind.THREAT:
        return f"inside threat {v.subject}'s keep-out: {v.value:.0f} m from its centre, keep-out {v.limit:g} m"
    if v.kind is Kind.NO_FLY:
        if v.entered:
            return f"inside no-fly polygon {v.subject}"
        return f"{v.value:.1f} m from no-fly polygon {v.subject}, within the drone size {v.limit:g} m"
    if v.kind is Kind.ALTITUDE:
        return (f"reached item {v.at.seq} {v.value:.1f} m above terrain, outside the altitude band "
                f"[{v.bounds[0]:g}, {v.bounds[1]:g}] m")
    return f"below the terrain clearance: {v.value:.1f} m above the DEM, limit {v.limit:g} m"


_RENDER: dict[Scope, Callable[[Violation], str]] = {Scope.PATH: _route_sentence, Scope.ROUTE: _route_sentence,
                                                    Scope.FLIGHT: _flight_sentence, Scope.SAMPLE: _sample_sentence}


# ----------------------------------------------------------------------------- the rules, once each


def threat_violations(distance_m: np.ndarray, keep_out_m: np.ndarray, ref: Callable[[int], Ref]) -> list[Violation]:
    """Within R + D of a threat's centre: `distance_m` (L, K) from each of L legs (or tracks, or
    samples) to each threat centre, `keep_out_m` (K,) = R + D; in leg order, then threat order."""
    d = np.asarray(distance_m, dtype=float)
    return [Violation(Kind.THREAT, ref(int(i)), float(d[i, k]), float(keep_out_m[k]), subject=int(k))
            for i, k in zip(*np.nonzero(d <= keep_out_m))]


def no_fly_violations(distance_m: np.ndarray, entered: np.ndarray, drone_size_m: float,
                      ref: Callable[[int], Ref]) -> list[Violation]:
    """Within D of a no-fly polygon, or inside it: `distance_m` and `entered` (Z, L) for each of Z
    polygons and L legs; in polygon order, then leg order."""
    d = np.asarray(distance_m, dtype=float)
    return [Violation(Kind.NO_FLY, ref(int(i)), float(d[k, i]), drone_size_m, subject=int(k), entered=bool(entered[k, i]))
            for k in range(d.shape[0]) for i in range(d.shape[1]) if d[k, i] <= drone_size_m]


def terrain_violations(margin_m: np.ndarray, clearance_m: float, ref: Callable[[int], Ref]) -> list[Violation]:
    """Closer to the terrain than the clearance: `margin_m` (L,), the least height above it on each leg."""
    margin_m = np.asarray(margin_m, dtype=float)
    return [Violation(Kind.TERRAIN, ref(int(i)), float(margin_m[i]), clearance_m)
            for i in np.flatnonzero(margin_m < clearance_m)]


def band_violations(height_m: Sequence[float], h_min_m: float, h_max_m: float,
                    ref: Callable[[int], Ref]) -> list[Violation]:
    """Outside the altitude band [h_min, h_max] (height above terrain) at each of these points."""
    out = []
    for j, h in enumerate(height_m):
        if not h_min_m <= h <= h_max_m:
            out.append(Violation(Kind.ALTITUDE, ref(j), float(h), h_min_m if h < h_min_m else h_max_m,
                                 bounds=(h_min_m, h_max_m)))
    return out


def endpoint_violations(points_xy: np.ndarray, start_xy: Sequence[float], goal_xy: Sequence[float],
                        ref: Callable[[int], Ref], *, approach_xy: Sequence[float] | None = None,
                        joined_in_flight: bool = False) -> list[Violation]:
    """A route that does not run from the start to the goal: `points_xy` (N, 2), the positions the
    route flies to in order, must begin within ENDPOINT_TOLERANCE_M of `start_xy` and end within
    it of `goal_xy`; otherwise the leg from where the vehicle is to the route's first point, or
    from its last to the goal, was never checked. A route may begin at `approach_xy` (a vehicle
    in the air flies from it into the start) and go on to the start; with `joined_in_flight` the
    start may come after any points (a mission replanned in flight: the items flown before the
    new route joins it). Horizontal only: the height at each end is held by the altitude band
    like every other point's."""
    P = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    start, goal = np.asarray(start_xy, dtype=float)[:2], np.asarray(goal_xy, dtype=float)[:2]
    at_start = np.flatnonzero(np.hypot(*(P - start).T) <= ENDPOINT_TOLERANCE_M)
    first = 0  # the point that must be the start
    if joined_in_flight and len(at_start):
        first = int(at_start[0])
    elif approach_xy is not None and len(P) > 2 and np.hypot(*(P[0] - np.asarray(approach_xy, dtype=float)[:2])) <= ENDPOINT_TOLERANCE_M:
        first = 1  # flown in from the approach: the next point must be the start
    out = []
    for end, j, target in ((End.START, first, start), (End.GOAL, len(P) - 1, goal)):
        off = float(np.hypot(*(P[j] - target)))
        if not off <= ENDPOINT_TOLERANCE_M:
            out.append(Violation(Kind.ENDPOINT, ref(j), off, ENDPOINT_TOLERANCE_M, end=end,
                                 position=(float(P[j, 0]), float(P[j, 1])), target=(float(target[0]), float(target[1]))))
    return out


def keep_out_radii(radii: np.ndarray, drone_size_m: float) -> np.ndarray:
    """R + D: how close to a threat's centre the vehicle may never come."""
    return np.asarray(radii, dtype=float) + drone_size_m
