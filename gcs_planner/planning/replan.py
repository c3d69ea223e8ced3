"""Replanning in flight: a new zone appeared; does the vehicle's remaining route still pass, and
if not, which route from where it is to the goal does?

`replan_from` is the planning half of `fly --watch` (issue 22); the flight side (watching the
files, the in-flight upload, MISSION_SET_CURRENT, the fail-safe hold) calls it and acts on the
typed decision it returns:

1. **Decide.** The remaining route, as `mission.route` flies it from the vehicle's position
   through the current item on, is held to every limit of the scenario with the new zones
   (`checks.mission.route_violations`, the mission gate's own check). No violation: `Unchanged`.
2. **Where the new route starts.** The vehicle does not stop while the ground plans and uploads:
   it flies on along its route for the planning budget plus `lead_s` (upload, verify, set
   current). The new route starts at that *lead point*; the stretch up to it is flown as planned
   and is checked against the new zones first (a zone that close cannot be avoided by a new
   route: `NoRoute`). The point before the lead point on that stretch is the scenario's
   `approach`: the planner sees ``[approach, lead, w1..wn, goal]`` and holds the turn at the lead
   point to the turn limit like any interior turn (the junction with the leg being flown).
3. **Replan.** The anytime planner (`pipeline.plan_path`, hybrid, wall-time budget) from the
   lead point to the original goal; its route passed `check_path` (with the junction) or it is
   `NoRoute` with the reason. A vehicle flying away from its goal is first turned round in fixed
   steps within the turn limit (`turn_in`): the planner's seeds know nothing of the heading.

Obvious impossibilities (the goal inside a new keep-out, the lead stretch through one) are said
before any planning, in microseconds rather than a budget. The first plan in a process is slow
(numba loads): `warm_up` before take-off. docs/algorithms.md, "Replanning from the air".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from enum import StrEnum

import numpy as np

from ..checks.mission import route_violations
from ..checks.path import Violation, angle_violations, clearance_violations
from ..checks.violation import Kind
from ..cost.geometry import path_geometry
from ..cost.margin import GATE_MARGIN
from ..cost.model import CostBreakdown, CostModel
from ..errors import GoalUnreachable
from ..mission.route import Route, Stop
from ..world.scenario import Scenario, Threats
from ..world.zones import with_zones
from .pipeline import PlanOutcome, plan_path
from .stored import as_stored
from .turn_in import turn_in

__all__ = ["DEFAULT_BUDGET_S", "DEFAULT_LEAD_S", "HOVER_SPEED_M_S", "WAYPOINT_RADIUS_M", "VehicleState", "Timings", "NoRouteCause",
           "Unchanged", "NewRoute", "NoRoute", "ReplanDecision", "LeadPoint", "lead_point", "remaining_violations", "replan_from", "warm_up"]

DEFAULT_BUDGET_S = 1.0  # `fly --replan-budget`'s default: the planning wall time
DEFAULT_LEAD_S = 1.0  # upload + verify + set current on a local link (replan-fly measures it: bench_replan)
HOVER_SPEED_M_S = 0.5  # below this ground speed the vehicle has no course to keep: no junction turn
# ArduPilot's waypoint acceptance radius (WPNAV_RADIUS, default 2 m; the mission's items leave
# their own acceptance radius 0, which means that): the vehicle counts a waypoint reached anywhere
# within it. So the lead point's height is held this far inside the band when the vehicle is
# outside it or near its edge: the flight is judged by the vehicle's height where it reached the
# item, and a lead point 0.01 m inside the band (the gate's margin, cut for the float32 altitude
# only) was "reached" at 99.5 m of a 100 m floor and reported as breaking the band at the junction.
WAYPOINT_RADIUS_M = 2.0
UNCHANGED_REASON = "remaining route clear of the new zones"


@dataclass(frozen=True)
class VehicleState:
    """Where the vehicle is and how it moves, in the scenario's planning frame.

    `course_deg` is the direction of travel over the ground, degrees clockwise from the frame's
    +y axis (grid north), as MAVLink's `cog` (the lead point follows it when no remaining route is
    given, else the route); `seq` is MISSION_CURRENT's item. The altitude is
    AMSL, as GLOBAL_POSITION_INT reports it (the planner turns it into height above the terrain).
    """

    x_m: float
    y_m: float
    alt_amsl_m: float
    course_deg: float
    ground_speed_m_s: float
    seq: int


@dataclass(frozen=True)
class Timings:
    """Wall time of one replan, seconds: the decision, the planner (its check of the new route
    included), that check alone, and the whole call."""

    decide_s: float
    plan_s: float = 0.0
    gate_s: float = 0.0
    total_s: float = 0.0


class NoRouteCause(StrEnum):
    """Why no new route was returned (the flight side holds the vehicle in every case)."""

    GOAL_IN_ZONE = "goal in zone"  # the goal lies inside a keep-out: no route can end there
    LEAD_IN_ZONE = "lead in zone"  # the vehicle meets a keep-out before a new route can be in place
    LEAD_PAST_ROUTE = "lead past route"  # the vehicle reaches the end of its route before then
    LEAD_OUTSIDE_AREA = "lead outside area"  # the vehicle will be outside the search area by then
    LEAD_CLIMB = "lead climb"  # the climb or descent from the vehicle's height into the band at the lead point is too steep
    UNREACHABLE = "unreachable"  # the keep-outs ring the goal off from the lead point
    NO_FLYABLE_ROUTE = "no flyable route"  # the planner's best route in the budget breaks a limit


@dataclass(frozen=True)
class Unchanged:
    """The remaining route passes every limit with the new zones: fly on, upload nothing."""

    reason: str
    timings: Timings


@dataclass(frozen=True)
class NewRoute:
    """A route from the lead point to the goal that passed every hard limit, the junction turn included.

    `waypoints` (n + 2, 3) x, y, h above terrain, lead point first and goal last, as the new
    mission stores them (the mission to upload is built from these); `approach` the fixed point
    flown from into the lead point; `scenario` the one planned on (new zones, lead point as start,
    approach) for gating and drawing; `blocked_by` what the remaining route broke.
    """

    waypoints: np.ndarray
    approach: np.ndarray | None
    cost: CostBreakdown
    outcome: PlanOutcome
    scenario: Scenario
    blocked_by: tuple[Violation, ...]
    timings: Timings
    lead: LeadPoint | None = None  # where the route starts, what is flown until then, the item it joins at

    @property
    def reason(self) -> str:
        """Why the route changed, for the flight record: the first limit the old route broke."""
        if not self.blocked_by:
            return "no remaining route was given"
        more = f" (and {len(self.blocked_by) - 1} more)" if len(self.blocked_by) > 1 else ""
        return f"remaining route: {self.blocked_by[0].message}{more}"


@dataclass(frozen=True)
class NoRoute:
    """No route passes: the flight side must hold (issue 22, fail safe). `reason` is one line."""

    cause: NoRouteCause
    reason: str
    blocked_by: tuple[Violation, ...]
    timings: Timings


ReplanDecision = Unchanged | NewRoute | NoRoute


@dataclass(frozen=True)
class LeadPoint:
    """Where the new route starts and what the vehicle flies until then.

    `stretch` (k, 3) x, y, AMSL: the vehicle's position, every route point it passes, and the lead
    point (the last row). The row before the lead point is the approach, the point the vehicle
    flies from into the lead point; a hovering vehicle (one row) has none: it can turn any way."""

    stretch: np.ndarray
    seq: int  # the mission item the vehicle flies to at the lead point: where the new route joins the mission
    past_route: bool = False  # the route ends before the lead distance is flown

    @property
    def xy(self) -> np.ndarray:
        return self.stretch[-1, :2]

    @property
    def alt_amsl_m(self) -> float:
        return float(self.stretch[-1, 2])

    @property
    def approach(self) -> np.ndarray | None:
        """(3,) x, y, AMSL of the point flown from into the lead point, or None."""
        return self.stretch[-2] if len(self.stretch) > 1 else None


def lead_point(state: VehicleState, remaining: Route | None, lead_time_s: float) -> LeadPoint:
    """Where the vehicle is after `lead_time_s` more seconds at its ground speed: along its
    remaining route's cruise polyline when there is one (it keeps flying its mission), else
    straight on along its course at its altitude."""
    here = np.array([state.x_m, state.y_m, state.alt_amsl_m])
    if state.ground_speed_m_s < HOVER_SPEED_M_S:
        return LeadPoint(here[None], state.seq)
    left = state.ground_speed_m_s * max(lead_time_s, 0.0)
    if remaining is None:
        c = math.radians(state.course_deg)
        return LeadPoint(np.stack([here, here + left * np.array([math.sin(c), math.cos(c), 0.0])]), state.seq)
    stretch = [here]
    for target in remaining.cruise[1:]:  # stretch[k] is cruise[k]: the points passed, in order
        a, b = stretch[-1], np.array([target.x, target.y, target.z])
        length = float(np.hypot(*(b[:2] - a[:2])))
        if left <= length and length > 0.0:
            stretch.append(a + (left / length) * (b - a))
            return LeadPoint(np.stack(stretch), target.seq)
        left -= length
        stretch.append(b)
    return LeadPoint(np.stack(stretch), remaining.cruise[-1].seq, past_route=True)


def remaining_violations(remaining: Route, scenario: Scenario) -> list[Violation]:
    """The mission gate's violations of the remaining route (`checks.mission.route_violations`),
    but for the band at the vehicle's own position: a vehicle between two waypoints is where the
    gated leg puts it, and the band bounds the waypoints a plan chooses, not every point of a leg
    (over a valley a gated leg is higher above the ground than at its ends)."""
    found = route_violations(remaining, scenario)
    if remaining.cruise[0].stop is not Stop.POSITION:
        return found
    return [v for v in found if not (v.kind is Kind.ALTITUDE and v.at.waypoint == 0)]


def _height(scenario: Scenario, xy: np.ndarray, alt_amsl_m: float, margin_m: float) -> float:
    """AMSL -> height above the scenario's terrain, held inside the band by `margin_m` (at most
    half the band)."""
    ground = float(scenario.terrain.height(np.array([xy[0]]), np.array([xy[1]]), scenario.cost.terrain_sampling)[0])
    lim = scenario.limits
    margin = min(margin_m, 0.5 * (lim.h_max_m - lim.h_min_m))
    return float(np.clip(alt_amsl_m - ground, lim.h_min_m + margin, lim.h_max_m - margin))


def _above_terrain(scenario: Scenario, point: np.ndarray) -> np.ndarray:
    """(3,) x, y, AMSL -> x, y, height above the scenario's terrain, unclipped."""
    ground = scenario.terrain.height(np.array([point[0]]), np.array([point[1]]), scenario.cost.terrain_sampling)[0]
    return np.array([point[0], point[1], float(point[2]) - float(ground)])


def _junction_climb(scenario: Scenario, lead: LeadPoint, start: np.ndarray) -> str | None:
    """Why the leg into the lead point is too steep, or None: the vehicle flies it from the
    approach at its own height (not held in the band) to the lead point at the height the new
    route gives it (held in the band), so the climb or descent into the band is flown on that leg
    and must keep the climb limit like any other (`checks.path.angle_violations`)."""
    if lead.approach is None:  # hovering: it climbs or descends where it is, no leg to keep an angle on
        return None
    leg = np.vstack([_above_terrain(scenario, lead.approach), start])
    lim = scenario.limits
    steep = angle_violations(path_geometry(leg, scenario.terrain, scenario.cost.terrain_sampling),
                             lim.turn_max_deg, lim.climb_max_deg)
    if not steep:
        return None
    return (f"the vehicle at {leg[0, 2]:.1f} m above terrain cannot reach the band at the lead point "
            f"({start[2]:.1f} m) within the climb limit: {abs(steep[0].value):.1f} deg > {lim.climb_max_deg:g} deg")


def _goal_in_zone(scenario: Scenario) -> str | None:
    """A line naming the keep-out the goal lies in, or None."""
    from shapely.geometry import Point, Polygon

    g = scenario.goal[:2]
    lim = scenario.limits
    dist = np.hypot(*(scenario.threats.centers - g).T)
    inside = np.flatnonzero(dist <= scenario.threats.radii + lim.drone_size_m)
    if inside.size:
        k = int(inside[0])
        return (f"goal inside threat {k}'s keep-out (distance {dist[k]:.1f} m <= radius + drone size "
                f"{scenario.threats.radii[k] + lim.drone_size_m:.1f} m)")
    for k, ring in enumerate(scenario.keep_outs):
        d = Polygon(ring).distance(Point(float(g[0]), float(g[1])))
        if d <= lim.drone_size_m:
            return f"goal inside no-fly polygon {k}'s keep-out (distance {d:.1f} m <= drone size {lim.drone_size_m:g} m)"
    return None


def _obvious_no_route(zoned: Scenario, lead: LeadPoint) -> tuple[NoRouteCause, str] | None:
    """Why no new route can exist, seen without planning: the goal in a keep-out, the lead point
    past the route's end or outside the area, the stretch flown until then through a keep-out or
    too near the terrain (it is flown as planned, whatever is uploaded); None if none of these."""
    in_zone = _goal_in_zone(zoned)
    if in_zone is not None:
        return NoRouteCause.GOAL_IN_ZONE, in_zone
    if lead.past_route:
        return NoRouteCause.LEAD_PAST_ROUTE, "the vehicle reaches the end of its route before a new one can be uploaded"
    x_min, x_max, y_min, y_max = zoned.area
    if not (x_min <= lead.xy[0] <= x_max and y_min <= lead.xy[1] <= y_max):
        return NoRouteCause.LEAD_OUTSIDE_AREA, (f"the vehicle will be at ({lead.xy[0]:.1f}, {lead.xy[1]:.1f}) when a new "
                                               f"route can be uploaded, outside the search area x {[x_min, x_max]}, "
                                               f"y {[y_min, y_max]}")
    if len(lead.stretch) > 1:
        ground = zoned.terrain.height(lead.stretch[:, 0], lead.stretch[:, 1], zoned.cost.terrain_sampling)
        hit = clearance_violations(zoned, np.column_stack([lead.stretch[:, :2], lead.stretch[:, 2] - ground]))
        if hit:
            return NoRouteCause.LEAD_IN_ZONE, f"the vehicle meets a keep-out before a new route can be uploaded: {hit[0].message}"
    return None


def warm_up(scenario: Scenario, budget_s: float = 0.2) -> float:
    """Plan once, briefly, before take-off; the seconds it took.

    Why: the first plan in a process imports numba and loads the compiled cost kernel inside its
    budget (about 1 s here, with six other engineers on two cores): cold, the first replan overran
    its 1 s budget (1.6-1.8 s) and found no route in 3 of 3 fresh processes; after `warm_up`, 3 of 3
    within it (benchmarks/bench_replan.py, "cold"). A late plan also misplaces the lead point. The
    flight side calls it before the first replan can be needed (before arming)."""
    started = time.perf_counter()
    plan_path(scenario, algorithm="hybrid", time_budget_s=budget_s)
    return time.perf_counter() - started


def replan_from(scenario: Scenario, state: VehicleState, *, remaining: Route | None,
                new_threats: Threats = Threats(), new_keep_outs: tuple[np.ndarray, ...] = (),
                budget_s: float = DEFAULT_BUDGET_S, lead_s: float = DEFAULT_LEAD_S,
                seed: int | None = None, iterations: int | None = None) -> ReplanDecision:
    """Decide whether the vehicle's remaining route still passes with the new zones, else plan a
    new one from the lead point to the goal within `budget_s` of wall time (this call's whole
    time; `seed` None is the scenario's seed: same seed, same state, same route).

    `remaining` is the route as flown from the vehicle's position through MISSION_CURRENT on
    (`mission.route.build_route(items, RouteFrame.for_scenario(scenario), first_seq=state.seq,
    start=(lat, lon, AMSL))`); None plans without deciding. The lead point lies
    ``ground_speed * (budget_s + lead_s)`` metres on along it: `lead_s` is the time after planning
    until the new mission is current (upload, verify, MISSION_SET_CURRENT).

    `iterations` replaces the wall-time budget by the scenario's population for that many
    iterations: the same route on any machine, however loaded (tests, comparisons); a flight
    plans against the clock. The lead point is placed by `budget_s` either way.
    """
    t0 = time.perf_counter()
    zoned = with_zones(scenario, new_threats, new_keep_outs)
    blocked: tuple[Violation, ...] = ()
    if remaining is not None:
        blocked = tuple(remaining_violations(remaining, zoned))
        if not blocked:
            return Unchanged(UNCHANGED_REASON, Timings(decide_s=time.perf_counter() - t0, total_s=time.perf_counter() - t0))

    def refuse(cause: NoRouteCause, reason: str, plan_s: float = 0.0, gate_s: float = 0.0) -> NoRoute:
        now = time.perf_counter()
        return NoRoute(cause, reason, blocked, Timings(t_decided - t0, plan_s, gate_s, now - t0))

    t_decided = time.perf_counter()
    lead = lead_point(state, remaining, budget_s + lead_s)
    obvious = _obvious_no_route(zoned, lead)
    if obvious is not None:
        return refuse(*obvious)
    start = as_stored(zoned, np.array([[*lead.xy, _height(zoned, lead.xy, lead.alt_amsl_m, WAYPOINT_RADIUS_M)]]))[0]
    steep = _junction_climb(zoned, lead, start)  # the start as its mission item holds it
    if steep is not None:
        return refuse(NoRouteCause.LEAD_CLIMB, steep)
    a = lead.approach
    approach = None if a is None else np.array([a[0], a[1], _height(zoned, a[:2], float(a[2]), GATE_MARGIN.height_m)])
    fixed = np.zeros((0, 3)) if approach is None else turn_in(zoned, approach, start)
    if fixed is None:  # turning in on either side meets a limit: the planner tries from the lead point
        fixed = np.zeros((0, 3))
    joined = np.vstack([start, fixed])  # the fixed points; the plan starts at the last, flown into from the one before
    planned = replace(zoned, start=joined[-1], approach=joined[-2] if len(joined) > 1 else approach)
    left = budget_s - (time.perf_counter() - t0)
    if left <= 0.0 and iterations is None:
        return refuse(NoRouteCause.NO_FLYABLE_ROUTE, f"no time left to plan in {budget_s:g} s")
    try:
        outcome = plan_path(planned, algorithm="hybrid", seed=seed, iters=iterations,
                            time_budget_s=None if iterations is not None else left)
    except GoalUnreachable as exc:
        return refuse(NoRouteCause.UNREACHABLE, str(exc))
    plan_s, gate_s = outcome.timings_s["total"], outcome.timings_s["check"]
    if outcome.no_route is not None:
        return refuse(NoRouteCause.NO_FLYABLE_ROUTE, outcome.no_route.message, plan_s, gate_s)
    # the turn-in's legs passed check_path (turn_in), the plan's from the last turn-in point on
    # passed it in plan_path, every point as its mission stores it: together, the whole route
    W = np.vstack([joined[:-1], outcome.waypoints[0 if planned.approach is None else 1:]])
    route = replace(outcome.scenario, start=W[0], approach=approach, n_waypoints=len(W) - 2)
    cost = CostModel.from_scenario(route).evaluate(W if approach is None else np.vstack([approach, W])) if len(fixed) else outcome.cost
    timings = Timings(t_decided - t0, plan_s, gate_s, time.perf_counter() - t0)
    return NewRoute(W, approach, cost, outcome, route, blocked, timings, lead)
