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
2. **Hard limits** (`Violation`s; the caller refuses with exit 1 unless forced): the route as
   the vehicle flies it (`mission.route`, the model the simulator flies and the flight report
   reads) and every leg of it is checked:

   - *takeoff*: a vertical climb at home to the takeoff altitude (Copter ignores the item's
     lat/lon); reported, not held to the climb limit (a multicopter takes off vertically);
   - *cruise*: from the top of the takeoff through every positioned item (lat/lon 0/0 means
     "here" and altitude 0 "at the current altitude", as ArduPilot reads them; LOITER_UNLIM
     ends the route); climb/descent angle of every leg and the turn at every point between two
     legs, against the scenario's limits (45 degrees without a scenario); a NAV_LAND's approach
     (flown at the current altitude to its lat/lon) is a cruise leg;
   - *circle*: a LOITER_TURNS circle (radius param3, CIRCLE_RADIUS 10 m when 0) is checked for
     threat and terrain clearance all round; its turns are not held to the turn limit;
   - *landing*: the vertical descent of NAV_LAND; reported, not angle-checked;
   - *RTL*: NAV_RETURN_TO_LAUNCH climbs (vertically) to the RTL altitude if below it, flies
     straight home at max(current altitude, RTL altitude above home), and lands. The RTL
     altitude is the vehicle's parameter (ArduPilot `RTL_ALT`, default 15 m): an assumption
     the caller passes in, named in the report. The return leg is checked for threat and
     terrain clearance; its turn (a stop and climb at the goal) and its vertical parts are not.

   With a scenario (`upload --fence/--scenario`, `plan`, `check`), positions go through the
   scenario's georeference and every cruise point is also held to the area, the altitude
   band, threat and terrain clearance (`checks.path`), with the DEM resolving relative and
   terrain-frame altitudes. A cruise leg to a terrain-frame item is flown following the
   terrain (`mission.route.LegProfile`: the DEM along the track plus the height above it
   interpolated between the ends), so its climb angle is the steepest between two of the
   profile's samples (every half DEM cell, where the clearance is sampled) and its terrain
   clearance the profile's least height; its band holds where its ends hold (the height is
   linear between them). AMSL and relative legs are checked as the straight lines they are; a
   terrain-frame circle at its centre's height above the ground all round. Without a scenario,
   positions are metres in a local frame about home and altitudes are resolved against home
   alone (terrain-frame altitudes are then taken as heights above home, and say so).

   With a scenario the mission must also fly from its start to its goal (`Kind.ENDPOINT`): the
   first place a navigation item sends the vehicle must be the start and the last the goal,
   within `checks.violation.ENDPOINT_TOLERANCE_M` horizontally. A takeoff at home is not a
   place (the vehicle climbs where it stands) and an RTL after the goal is the finish, so the
   planner's missions (takeoff, start, ..., goal, land or RTL) pass. When the scenario has an
   approach point (replanned in flight, `Scenario.approach`), the mission may reach the start
   after other places: the items flown before the new route joins the mission at its start.

3. **Energy** (only when the scenario declares `[vehicle] battery_wh` or a `[weather]` wind):
   `mission.energy` estimates every leg's time, energy and the battery left; a leg the aircraft
   cannot fly against the wind and a mission that would land below the reserve are
   `Violation`s too (`checks.energy`), refused like the others. Without either, nothing changes.

Item 0 is home (QGC WPL and ArduPilot's convention); relative altitudes are above it.
Nothing is flown after the first NAV_LAND, NAV_RETURN_TO_LAUNCH or NAV_LOITER_UNLIM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from ..cost.geometry import absolute_path_geometry
from ..errors import InputError
from ..mission.items import (CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                             CMD_NAV_LAND, CMD_NAV_LOITER_UNLIM, CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT,
                             FENCE_CIRCLES, GLOBAL_FRAMES, AltFrame, Mission, MissionItem)
from ..mission.energy import FlightEstimate, estimate_of
from ..mission.route import (DEFAULT_RTL_ALT_M, POSITIONED_COMMANDS, Circle, Leg, LegKind, LegProfile, Route,
                             RouteFrame, RoutePoint, Stop, build_route)
from ..world.scenario import Limits, Scenario
from .energy import energy_violations
from .path import Violation, angle_violations, check_path, clearance_violations, start_goal_violations
from .violation import Kind, Ref, Refs, Scope, terrain_violations

__all__ = ["DEFAULT_RTL_ALT_M", "MissionCheck", "check_mission", "check_well_formed", "route_violations"]

NAN_PARAM4_ALLOWED = frozenset({CMD_NAV_WAYPOINT, CMD_NAV_LOITER_UNLIM, CMD_NAV_LAND, CMD_NAV_TAKEOFF})
DEFAULT_TURN_MAX_DEG = 45.0  # the project's limits when no scenario is given
DEFAULT_CLIMB_MAX_DEG = 45.0


@dataclass(frozen=True)
class MissionCheck:
    """The gate's verdict: the route's legs (for the report), the limits broken, what was assumed,
    and each leg's time and energy when the scenario declares a battery or a wind."""

    legs: list[Leg]
    violations: list[Violation]
    assumptions: list[str] = field(default_factory=list)
    flight: FlightEstimate | None = None
    terrain_profiles: dict[int, LegProfile] = field(default_factory=dict)  # legs[i] flown following the terrain

    @property
    def passed(self) -> bool:
        return not self.violations

    def _leg_dict(self, i: int, leg: Leg) -> dict:
        out = {"kind": str(leg.kind), "where": leg.where, "horizontal_m": leg.horizontal_m,
               "climb_m": leg.climb_m, "angle_deg": leg.angle_deg}
        profile = self.terrain_profiles.get(i)
        if profile is not None:  # only then: missions without terrain-frame legs keep report.json as it was
            out.update(follows_terrain=True, steepest_deg=profile.steepest_deg, least_height_m=profile.least_height_m)
        return out

    def to_dict(self) -> dict:
        out = {"passed": self.passed, "legs": [self._leg_dict(i, leg) for i, leg in enumerate(self.legs)],
               "violations": [v.to_dict() for v in self.violations], "assumptions": self.assumptions}
        if self.flight is not None:  # only then: without a battery or wind, report.json stays as it was
            out["energy"] = self.flight.to_dict()
        return out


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
        if it.command in POSITIONED_COMMANDS or it.seq == 0:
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


def check_mission(mission: Mission, *, scenario: Scenario | None = None, rtl_alt_m: float = DEFAULT_RTL_ALT_M,
                  source: object = None) -> MissionCheck:
    """Check a mission before it is written or sent; InputError if malformed, else the legs and violations."""
    check_well_formed(mission, source)
    items = mission.items
    assumptions = []
    route = build_route(items, RouteFrame.of(scenario, items[0].lat, items[0].lon), rtl_alt_m=rtl_alt_m)
    if route.rtl_return is not None:
        assumptions.append(f"the RTL return flies at max(current altitude, {rtl_alt_m:g} m above home) (the vehicle's RTL_ALT)")
    if scenario is None and any(AltFrame.of_mav(it.frame) is AltFrame.TERRAIN for it in items):
        assumptions.append("terrain-frame altitudes are heights above home (no DEM given: pass a scenario to check them over terrain)")
    profiles = {} if scenario is None else {i: p for i, leg in enumerate(route.legs) if (p := route.profile(leg)) is not None}
    if profiles:
        assumptions.append(f"terrain-frame legs are flown following the terrain (ArduPilot's terrain_alt legs: the height "
                           f"above the DEM interpolated between their ends), checked every {scenario.terrain.sample_step():.1f} "
                           "m along the track (docs/mission-files.md)")
    violations = [] if scenario is None else _start_goal(route, scenario)
    violations += route_violations(route, scenario)
    flight = estimate_of(route.legs, scenario)
    if flight is not None:
        violations += energy_violations(flight)
        assumptions.append(f"the energy estimate flies at {flight.performance.speed_phrase} in a steady "
                           f"{flight.weather.wind_m_s:g} m/s wind from {flight.weather.wind_from_deg:g} deg (docs/energy.md)")
    return MissionCheck(list(route.legs), violations, assumptions, flight, profiles)


def route_violations(route: Route, scenario: Scenario | None) -> list[Violation]:
    """The path checks on the route's cruise points; with a scenario, clearance on the RTL return and round every circle.

    The mission gate's check of a built route; `planning.replan` holds a flying vehicle's remaining
    route (built from its position) to it too."""
    if scenario is None:
        points = route.cruise
        geo = absolute_path_geometry(np.array([[p.x, p.y] for p in points]), np.array([p.z for p in points]))
        return angle_violations(geo, DEFAULT_TURN_MAX_DEG, DEFAULT_CLIMB_MAX_DEG, [p.label for p in points],
                                [p.seq for p in points])
    points = route.checked_points()
    labels, seqs = [p.label for p in points], [p.seq for p in points]
    violations = check_path(scenario, _above_terrain(scenario, [(p.x, p.y, p.z) for p in points]), labels, seqs)
    profiles = _terrain_following(route, points)
    if profiles:
        violations = _as_flown(violations, profiles, scenario.limits, Refs(labels, seqs))
    if route.rtl_return is not None:
        start, home = route.rtl_return
        violations += clearance_violations(scenario, _above_terrain(scenario, [(p.x, p.y, p.z) for p in (start, home)]),
                                           [start.label, home.label], [start.seq, home.seq])
    for c in route.circles:
        violations += _round_circle(clearance_violations(scenario, _above_terrain(scenario, route.flown_ring(c))), c)
    return violations


def _terrain_following(route: Route, points: Sequence[RoutePoint]) -> dict[int, LegProfile]:
    """The profile of every leg of the checked polyline `points` that the vehicle flies following the terrain."""
    following = {(id(leg.start), id(leg.end)): leg for leg in route.legs if leg.follows_terrain}  # the very points flown
    if not following:
        return {}
    legs = {i: following.get((id(a), id(b))) for i, (a, b) in enumerate(zip(points, points[1:]))}
    return {i: route.profile(leg) for i, leg in legs.items() if leg is not None}


# the order check_path lists its verdicts in, kind by kind
_PATH_ORDER = (Kind.AREA, Kind.TURN, Kind.CLIMB, Kind.ALTITUDE, Kind.THREAT, Kind.NO_FLY, Kind.FENCE, Kind.TERRAIN)


def _as_flown(found: list[Violation], profiles: dict[int, LegProfile], lim: Limits, refs: Refs) -> list[Violation]:
    """`check_path`'s verdicts on the straight polyline, with the climb and the terrain clearance of
    each terrain-following leg (polyline leg i in `profiles`) judged on its flown profile instead;
    the area, turns, band and zones are the polyline's own (the track is the same straight line)."""
    kept = [v for v in found if not (v.kind in (Kind.CLIMB, Kind.TERRAIN) and v.at.leg in profiles)]
    legs = sorted(profiles)
    climbs = [Violation(Kind.CLIMB, refs.leg(i), profiles[i].steepest_deg, lim.climb_max_deg)
              for i in legs if abs(profiles[i].steepest_deg) > lim.climb_max_deg]
    low = terrain_violations(np.array([profiles[i].least_height_m for i in legs]), lim.terrain_clearance_m,
                             lambda k: refs.leg(legs[k]))
    by_leg = (Kind.CLIMB, Kind.TERRAIN)  # listed leg by leg; the sort is stable for the others
    return sorted(kept + climbs + low, key=lambda v: (_PATH_ORDER.index(v.kind), v.at.leg if v.kind in by_leg else 0))


def _start_goal(route: Route, scenario: Scenario) -> list[Violation]:
    """The whole mission against the scenario's start and goal (`checks.path.start_goal_violations`),
    at the places its navigation items send the vehicle, in order. A takeoff's top is not one
    (Copter climbs where it stands, home, whatever the item's lat/lon), nor is the RTL's home; a
    circle's is its centre; a mission that flies to no place is measured where its climb ends.
    Not part of `route_violations`: replanning holds a flying vehicle's remaining route to that,
    which begins wherever the vehicle is."""
    ends = [leg.circle.centre if leg.kind is LegKind.CIRCLE else leg.end for leg in route.legs
            if leg.kind is LegKind.CIRCLE or (leg.kind is LegKind.CRUISE and leg.end.stop in (Stop.ITEM, Stop.LAND_APPROACH))]
    ends = ends or [route.cruise[-1]]
    return start_goal_violations(scenario, np.array([[p.x, p.y] for p in ends]), [p.label for p in ends],
                                 [p.seq for p in ends], joined_in_flight=True)


def _round_circle(found: list[Violation], circle: Circle) -> list[Violation]:
    """The worst violation of each limit and subject round a circle, referred to the circle itself."""
    at = Ref(Scope.ROUTE, seq=circle.centre.seq, names=(f"circle of item {circle.centre.seq}",))
    worst: dict[tuple, Violation] = {}
    for v in found:  # a distance is worst least, the length outside an inclusion fence largest
        key = (v.kind, v.subject)
        if key not in worst or (v.value > worst[key].value if v.kind is Kind.FENCE else v.value < worst[key].value):
            worst[key] = v
    return [replace(v, at=at) for v in worst.values()]


def _above_terrain(scenario: Scenario, points: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """(x, y, AMSL) points as the path checks take them: (x, y, height above the DEM)."""
    P = np.asarray(points, dtype=float)
    ground = scenario.terrain.height(P[:, 0], P[:, 1], scenario.cost.terrain_sampling)
    return np.column_stack([P[:, :2], P[:, 2] - ground])
