"""The mission gate: one check of a mission as the vehicle will fly it, used by plan, check and upload.

A path that passed `checks.path` can still become an unsafe mission (the RTL return crosses a
threat), and a mission file can be edited by hand after planning (a 60-degree climb, latitude
95, NaN altitudes, a negative fence radius, no items at all). So every door checks the
mission items themselves, from their own lat/lon/alt in their own frames:

1. **Well-formed** (else `InputError`, exit 2, never overridable): at least one item after
   home (an empty upload would wipe the vehicle's mission; `clear` does that on purpose);
   positioned commands in a global frame, latitude in [-90, 90], longitude in [-180, 180],
   finite altitudes; params finite, except NaN in param4 of NAV_WAYPOINT, LOITER_UNLIM,
   LAND and TAKEOFF, as ArduPilot's `AP_Mission::sanity_check_params` allows; fence circle
   radii finite and positive, polygons of at least 3 vertices; rally points on Earth.
2. **Hard limits** (`Violation`s; the caller refuses with exit 1 unless forced): the route is
   rebuilt as the vehicle flies it and every leg is checked:

   - *takeoff*: a vertical climb at home to the takeoff altitude (Copter ignores the item's
     lat/lon); reported, not held to the climb limit (a multicopter takes off vertically);
   - *cruise*: from the top of the takeoff through every positioned item (lat/lon 0/0 means
     "here", as ArduPilot reads it); climb/descent angle of every leg and the turn at every
     point between two legs, against the scenario's limits (45 degrees without a scenario);
     a NAV_LAND's approach (flown at the current altitude to its lat/lon) is a cruise leg;
   - *landing*: the vertical descent of NAV_LAND; reported, not angle-checked;
   - *RTL*: NAV_RETURN_TO_LAUNCH climbs (vertically) to the RTL altitude if below it, flies
     straight home at max(current altitude, RTL altitude above home), and lands. The RTL
     altitude is the vehicle's parameter (ArduPilot `RTL_ALT`, default 15 m): an assumption
     the caller passes in, named in the report. The return leg is checked for threat and
     terrain clearance; its turn (a stop and climb at the goal) and its vertical parts are not.

   With a scenario (`upload --fence/--scenario`, `plan`, `check`), positions go through the
   scenario's georeference and every cruise point is also held to the area, the altitude
   band, threat and terrain clearance (`checks.path`), with the DEM resolving relative and
   terrain-frame altitudes. Without one, altitudes are resolved against home alone
   (terrain-frame altitudes are then taken as heights above home, and say so).

Item 0 is home (QGC WPL and ArduPilot's convention); relative altitudes are above it.
Nothing is flown after the first NAV_LAND or NAV_RETURN_TO_LAUNCH.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Sequence

import numpy as np

from ..cost.geometry import absolute_path_geometry
from ..errors import InputError
from ..mission.build import georeference
from ..mission.items import (CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                             CMD_NAV_LAND, CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT,
                             FENCE_CIRCLES, FRAME_GLOBAL, FRAME_GLOBAL_INT, FRAME_GLOBAL_TERRAIN_ALT,
                             FRAME_GLOBAL_TERRAIN_ALT_INT, GLOBAL_FRAMES, Mission, MissionItem)
from ..world.georef import GeoReference
from ..world.scenario import Scenario
from .path import Violation, angle_violations, check_path, clearance_violations

CMD_NAV_LOITER_UNLIM, CMD_NAV_LOITER_TURNS, CMD_NAV_LOITER_TIME = 17, 18, 19
POSITIONED = frozenset({CMD_NAV_WAYPOINT, CMD_NAV_LOITER_UNLIM, CMD_NAV_LOITER_TURNS, CMD_NAV_LOITER_TIME,
                        CMD_NAV_LAND, CMD_NAV_TAKEOFF})
NAN_PARAM4_ALLOWED = frozenset({CMD_NAV_WAYPOINT, CMD_NAV_LOITER_UNLIM, CMD_NAV_LAND, CMD_NAV_TAKEOFF})
DEFAULT_TURN_MAX_DEG = 45.0  # the project's limits when no scenario is given
DEFAULT_CLIMB_MAX_DEG = 45.0
DEFAULT_RTL_ALT_M = 15.0  # ArduPilot Copter RTL_ALT default (1500 cm above home)
_AMSL_FRAMES = (FRAME_GLOBAL, FRAME_GLOBAL_INT)
_TERRAIN_FRAMES = (FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT)
_SAME_POINT_M = 0.5  # a NAV_LAND this close to the current position descends where it is


@dataclass(frozen=True)
class Leg:
    """One stretch of the flight, for the report: what the vehicle does between two points."""

    kind: str  # "takeoff", "cruise", "landing", "rtl"
    where: str  # "item 1", "item 4 -> item 5", "item 17 -> home"
    horizontal_m: float
    climb_m: float  # altitude change, negative for a descent
    angle_deg: float | None  # climb angle of a cruise leg; None for a vertical one


@dataclass(frozen=True)
class MissionCheck:
    legs: list[Leg]
    violations: list[Violation]
    assumptions: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.violations

    def to_dict(self) -> dict:
        return {"passed": self.passed, "legs": [asdict(leg) for leg in self.legs],
                "violations": [v.to_dict() for v in self.violations], "assumptions": self.assumptions}


# ----------------------------------------------------------------------------- well-formed


def check_well_formed(mission: Mission, source: object = None) -> None:
    """InputError (exit 2) naming the item and field of the first malformed value, and how many more."""
    problems = [*_route_problems(mission.items), *_fence_problems(mission.fence),
                *(f"rally item {it.seq}: {p}" for it in mission.rally for p in _position_problems(it))]
    if len(mission.items) <= 1:
        problems.insert(0, "mission: no item to fly after home (uploading it would wipe the vehicle's mission; "
                           "use `gcs-planner clear` to clear it on purpose)")
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise InputError(source, None, problems[0] + more)


def _position_problems(it: MissionItem) -> list[str]:
    out = []
    if it.frame not in GLOBAL_FRAMES:
        return [f"command {it.command} needs a global frame (lat/lon), got frame {it.frame}"]
    if not -90 <= it.lat <= 90:
        out.append(f"latitude {it.lat:.7f} is outside [-90, 90]")
    if not -180 <= it.lon <= 180:
        out.append(f"longitude {it.lon:.7f} is outside [-180, 180]")
    if not math.isfinite(it.z):
        out.append(f"altitude {it.z} is not finite")
    return out


def _route_problems(items: Sequence[MissionItem]) -> list[str]:
    out = []
    for it in items:
        where = f"item {it.seq}"
        if it.command in POSITIONED or it.seq == 0:
            out += [f"{where}: {p}" for p in _position_problems(it)]
        elif not math.isfinite(it.z):
            out.append(f"{where}: param7/altitude {it.z} is not finite")
        for k, p in enumerate(it.params, start=1):
            if math.isinf(p) or (math.isnan(p) and not (k == 4 and it.command in NAN_PARAM4_ALLOWED)):
                out.append(f"{where}: param{k} {p} is not allowed (autopilots refuse non-finite params "
                           "except NaN in param4 of a waypoint, loiter, land or takeoff)")
    return out


def _fence_problems(fence: Sequence[MissionItem]) -> list[str]:
    out = []
    for it in fence:
        where = f"fence item {it.seq}"
        out += [f"{where}: {p}" for p in _position_problems(it)]
        if it.command in FENCE_CIRCLES and not (math.isfinite(it.param1) and it.param1 > 0):
            out.append(f"{where}: circle radius {it.param1} m must be a positive number")
        if (it.command in (CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
                and not (math.isfinite(it.param1) and it.param1 >= 3 and it.param1 == int(it.param1))):
            out.append(f"{where}: polygon vertex count {it.param1} must be an integer of at least 3")
    return out


# ----------------------------------------------------------------------------- the flown route


@dataclass
class _Route:
    """The route as flown, built item by item in the planning frame with AMSL altitudes."""

    ref: GeoReference
    scenario: Scenario | None
    home_xy: np.ndarray
    home_amsl: float
    xy: list[np.ndarray] = field(default_factory=list)  # cruise points
    z: list[float] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)
    legs: list[Leg] = field(default_factory=list)
    rtl: tuple[np.ndarray, float, str] | None = None  # start xy, altitude AMSL, label

    def ground(self, xy: np.ndarray) -> float:
        if self.scenario is None:
            return self.home_amsl
        return float(self.scenario.terrain.height(xy[0:1], xy[1:2], self.scenario.cost.terrain_sampling)[0])

    def position(self, it: MissionItem) -> np.ndarray:
        if it.x == 0 and it.y == 0 and self.xy:  # ArduPilot: lat/lon 0 means the current position
            return self.xy[-1]
        x, y = self.ref.from_wgs84(np.array([it.lat]), np.array([it.lon]))
        return np.array([float(x[0]), float(y[0])])

    def altitude(self, it: MissionItem, xy: np.ndarray) -> float:
        if it.frame in _AMSL_FRAMES:
            return it.z
        if it.frame in _TERRAIN_FRAMES:
            return it.z + self.ground(xy)
        return it.z + self.home_amsl

    def add(self, xy: np.ndarray, z: float, label: str) -> None:
        if self.xy:
            d = float(np.hypot(*(xy - self.xy[-1])))
            dz = z - self.z[-1]
            self.legs.append(Leg("cruise", f"{self.labels[-1]} -> {label}", d, dz, math.degrees(math.atan2(dz, d))))
        self.xy.append(xy)
        self.z.append(z)
        self.labels.append(label)


def _build_route(items: Sequence[MissionItem], ref: GeoReference, scenario: Scenario | None,
                 rtl_alt_m: float) -> _Route:
    home = items[0]
    home_xy = np.array([float(v[0]) for v in ref.from_wgs84(np.array([home.lat]), np.array([home.lon]))])
    route = _Route(ref, scenario, home_xy, 0.0)
    route.home_amsl = home.z if home.frame in _AMSL_FRAMES else route.ground(home_xy)
    route.add(home_xy, route.home_amsl, "home")
    for it in items[1:]:
        label = f"item {it.seq}"
        if it.command == CMD_NAV_TAKEOFF:
            z = route.altitude(it, route.xy[-1])
            route.legs.append(Leg("takeoff", label, 0.0, z - route.z[-1], None))
            route.xy[-1], route.z[-1], route.labels[-1] = route.xy[-1], z, f"{label} (takeoff)"
        elif it.command == CMD_NAV_LAND:
            xy = route.position(it)
            if float(np.hypot(*(xy - route.xy[-1]))) > _SAME_POINT_M:
                route.add(xy, route.z[-1], f"{label} (land approach)")
            ground = route.ground(xy)
            route.legs.append(Leg("landing", label, 0.0, ground - route.z[-1], None))
            break
        elif it.command == CMD_NAV_RETURN_TO_LAUNCH:
            z = max(route.z[-1], route.home_amsl + rtl_alt_m)
            here = route.xy[-1]
            route.rtl = (here, z, f"RTL (item {it.seq}) from {route.labels[-1]}")
            route.legs.append(Leg("rtl", f"{route.labels[-1]} -> home (item {it.seq})", float(np.hypot(*(home_xy - here))),
                                  z - route.z[-1], None))
            route.legs.append(Leg("landing", f"home (item {it.seq})", 0.0, route.home_amsl - z, None))
            break
        elif it.command in POSITIONED:
            xy = route.position(it)
            route.add(xy, route.altitude(it, xy), label)
    return route


def check_mission(mission: Mission, *, scenario: Scenario | None = None, rtl_alt_m: float = DEFAULT_RTL_ALT_M,
                  source: object = None) -> MissionCheck:
    """Check a mission before it is written or sent; InputError if malformed, else the legs and violations."""
    check_well_formed(mission, source)
    items = mission.items
    assumptions = []
    ref = georeference(scenario) if scenario is not None else GeoReference.from_origin(items[0].lat, items[0].lon)
    route = _build_route(items, ref, scenario, rtl_alt_m)
    if route.rtl is not None:
        assumptions.append(f"the RTL return flies at max(current altitude, {rtl_alt_m:g} m above home) (the vehicle's RTL_ALT)")
    if scenario is None and any(it.frame in _TERRAIN_FRAMES for it in items):
        assumptions.append("terrain-frame altitudes are heights above home (no DEM given: pass a scenario to check them over terrain)")

    xy = np.array(route.xy)
    z = np.array(route.z)
    if scenario is None:
        geo = absolute_path_geometry(xy, z)
        violations = angle_violations(geo, DEFAULT_TURN_MAX_DEG, DEFAULT_CLIMB_MAX_DEG, route.labels)
    else:
        ground = scenario.terrain.height(xy[:, 0], xy[:, 1], scenario.cost.terrain_sampling)
        W = np.column_stack([xy, z - ground])
        # without a takeoff the route starts at home on the ground, which is no cruise point
        cruise = slice(1, None) if route.labels[0] == "home" and len(W) > 2 else slice(None)
        violations = check_path(scenario, W[cruise], route.labels[cruise])
        if route.rtl is not None:
            start, alt, label = route.rtl
            ends = np.array([start, route.home_xy])
            h = alt - scenario.terrain.height(ends[:, 0], ends[:, 1], scenario.cost.terrain_sampling)
            violations += clearance_violations(scenario, np.column_stack([ends, h]), [label, "home"])
    return MissionCheck(route.legs, violations, assumptions)
