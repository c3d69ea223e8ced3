"""Replanning in flight: a followed flight that takes new zones and avoids them without leaving AUTO.

    flight = gp.InflightFlight(vehicle, record, scenario, watch=["tfr.geojson"])
    for event in flight.follow():
        ...                              # the vehicle's events and the replanner's (InflightEvent)
    flight.add_zones("radar.geojson")    # integrators: zones from code, between events
    flight.failure                       # None, or why a fail-safe was commanded (the CLI's exit 1)

Between the vehicle's telemetry messages (`Vehicle.follow`, the record filled as ever) the watched
files are polled (`zone_watch`). Zones that appear join the scenario for the rest of the flight;
while the vehicle flies a mission leg in AUTO the replanner then

1. decides and replans (`planning.replan.replan_from`) from the vehicle's state: position, course
   and speed from the record's last GLOBAL_POSITION_INT, the current item from MISSION_CURRENT;
2. splices the new route onto the mission after the items already flown (`mission.splice`: the
   junction is where the vehicle will be when the upload ends), gates the whole mission as every
   upload is gated (`gate_upload`), uploads the mission list alone (the fence and rally points
   stay), reads it back, and makes the item being flown current again so the vehicle re-reads it
   from the new mission (`UploadOptions.set_current`; docs/flight.md says why this is safe on
   ArduPilot and PX4), and records a new `PlanVersion`;
3. when there is no route, the gate refuses, or the upload, read-back or switch fails, commands
   the fail-safe (`ReplanOptions.on_no_route`: hold, RTL or land) and keeps following. After that
   nothing is decided or uploaded again and AUTO is never resumed: after a failed in-flight upload
   the vehicle's mission is unknown, and only the operator can judge a new one.

Nothing here is sent before the vehicle is armed and flying a mission leg in AUTO: zones announced
on the ground or while the operator flies another mode are decided once it is. The constructor
plans once, briefly (`planning.replan.warm_up`): build the flight object on the ground, before
the start, so that the first replan in the air does not pay the process's cold start out of its budget.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Callable, Iterator, Sequence

import numpy as np

from ..checks.mission import DEFAULT_RTL_ALT_M
from ..errors import CheckFailed, InputError, LinkError
from ..mavlink.flight import (Event, EventKind, FailSafe, FailSafeTaken, FlightRecord, PlanVersion, ReplanDecided,
                              Sample, ZoneAppeared)
from ..mission.build import path_to_mission
from ..mission.items import CMD_NAV_WAYPOINT, MISSION_TYPE_MISSION, AltFrame, Mission, home_item, renumber
from ..mission.route import Route, RouteFrame, build_route
from ..mission.splice import splice_mission
from ..planning.replan import (DEFAULT_BUDGET_S, DEFAULT_LEAD_S, HOVER_SPEED_M_S, WAYPOINT_RADIUS_M, LeadPoint,
                               NewRoute, NoRoute, VehicleState, replan_from, warm_up)
from ..world.loader import load_zone_files
from ..world.nofly import read_zones
from ..world.scenario import Scenario, Threats
from ..world.zones import with_zones
from .vehicle import Vehicle, gate_upload
from .zone_watch import ZoneUpdate, ZoneWatch, signature_of

DEFAULT_POLL_S = 0.2  # wall seconds between looks at the watched files


class InflightKind(StrEnum):
    """What the replanner did (`InflightEvent.kind`)."""

    ZONES = "zones"  # new zones announced (a watched file, add_zones)
    MALFORMED = "malformed"  # a watched file could not be read: reported, its last good zones kept
    DEFERRED = "deferred"  # not flying a mission leg in AUTO: decided once it is
    UNCHANGED = "unchanged"  # the remaining route passes with the new zones: nothing uploaded
    SWITCHED = "switched"  # a new mission went up, was read back and is being flown
    FAIL_SAFE = "fail-safe"  # no route, or the switch failed: the fail-safe was commanded


@dataclass(frozen=True)
class InflightEvent:
    kind: InflightKind
    text: str


@dataclass(frozen=True)
class ReplanOptions:
    """How the replanner works. `budget_s`: the planner's wall time (`fly --replan-budget`);
    `lead_s`: the time from the end of planning until the new mission is current (upload, read-back,
    set current), which with the budget sets where the new route starts; `on_no_route`: the
    fail-safe (`fly --on-no-route`); `speedup`: a simulator's SIM_SPEEDUP (its vehicle flies that
    many times farther per wall second, which the lead distance must cover); `rtl_alt_m`: the
    vehicle's RTL altitude, for the gate; `seed`: the planner's (None: the scenario's)."""

    budget_s: float = DEFAULT_BUDGET_S
    lead_s: float = DEFAULT_LEAD_S
    on_no_route: FailSafe = FailSafe.HOLD
    speedup: float = 1.0
    rtl_alt_m: float = DEFAULT_RTL_ALT_M
    seed: int | None = None
    poll_s: float = DEFAULT_POLL_S


class JunctionPassed(LinkError):
    """The vehicle flew past the new route's first point before the new mission was on board, or
    is where turning onto it would break the turn limit: the switch fails (fail-safe)."""


def junction_refusal(seq: int, lead: LeadPoint, here: VehicleState, turn_max_deg: float) -> str | None:
    """Why the new mission must not be made current with the vehicle at `here` (its recorded
    position and course when the mission is on board, MISSION_CURRENT `seq`), or None when it may.

    Making it current sends a vehicle on the leg to the junction (`lead.seq`) to the lead point,
    the new route's first item. That is safe only while the lead point lies ahead of it: once it
    has passed the lead point along that leg (the planning and upload took longer than the lead),
    the lead point is behind it and the vehicle would turn back, up to 180 degrees, over ground
    it has just left. Nor may the turn from its course to the lead point exceed the turn limit (a
    vehicle blown off its track, close to the lead point). Within the waypoint acceptance radius
    short of the lead point it counts as there, and turns onto the new route as planned.

    No later item is made current instead: the leg from the vehicle straight to it was never
    checked (it may cut through the keep-out the new route bends round); the switch fails and the
    fail-safe holds the vehicle where it is (docs/flight.md)."""
    if seq < lead.seq:  # on an unchanged item before the junction: made current again, the same leg
        return None
    if seq > lead.seq:
        return (f"the vehicle passed item {lead.seq}, where the new route joins, before the new mission was on board "
                "(planning and upload took longer than the lead)")
    ahead = lead.xy - np.array([here.x_m, here.y_m])
    if lead.approach is not None:  # a hovering vehicle (no approach) had no leg to pass the lead point on
        leg = lead.xy - lead.approach[:2]
        past = -float(ahead @ leg) / max(float(np.hypot(*leg)), 1e-9)
        if past >= 0.0:
            return (f"the vehicle passed the new route's first point (on the leg to item {lead.seq}, {past:.1f} m past "
                    "it) before the new mission was on board (planning and upload took longer than the lead)")
    if float(np.hypot(*ahead)) <= WAYPOINT_RADIUS_M or here.ground_speed_m_s < HOVER_SPEED_M_S:
        return None
    bearing = math.degrees(math.atan2(float(ahead[0]), float(ahead[1])))
    turn = abs((bearing - here.course_deg + 180.0) % 360.0 - 180.0)
    if turn > turn_max_deg:
        return (f"the turn from the vehicle's course to the new route's first point (on the leg to item "
                f"{lead.seq}) would be {turn:.1f} deg, over the {turn_max_deg:g} deg limit")
    return None


@dataclass
class _Zones:
    """The zones announced so far, in the planning frame, once each."""

    circles: list[tuple[float, float, float]] = field(default_factory=list)  # x, y, radius
    rings: list[np.ndarray] = field(default_factory=list)

    def threats(self) -> Threats:
        c = np.array(self.circles, dtype=float).reshape(-1, 3)
        return Threats(centers=c[:, :2].copy(), z=np.zeros(len(c)), radii=c[:, 2].copy())

    def add(self, circles: list, rings: list) -> tuple[int, int]:
        """Add what is not there yet; how many cylinders and polygons were new."""
        new_circles = [c for c in circles if c not in self.circles]
        new_rings = [r for r in rings if not any(r.shape == o.shape and np.array_equal(r, o) for o in self.rings)]
        self.circles += new_circles
        self.rings += new_rings
        return len(new_circles), len(new_rings)


class InflightFlight:
    """A flight followed with new zones watched and avoided (module docstring)."""

    def __init__(self, vehicle: Vehicle, record: FlightRecord, scenario: Scenario, *,
                 watch: Sequence[str | os.PathLike] = (), options: ReplanOptions = ReplanOptions()) -> None:
        if scenario.georef is None:
            raise InputError(scenario.source, "terrain", "replanning in flight needs a georeferenced scenario "
                             "(a DEM with a CRS or a [geo] origin)")
        self.vehicle, self.record, self.scenario, self.options = vehicle, record, scenario, options
        self.watch = ZoneWatch(watch)
        self.failure: str | None = None  # why a fail-safe was commanded: the flight failed its mission
        self._zones = _Zones()
        self._queued: list[ZoneUpdate] = []
        self._undecided: list[tuple[str, float, float]] = []  # zones not decided on: (file, change seen, zones read)
        self._stopped = False  # a fail-safe was taken: nothing is decided or uploaded again
        self._deferred = False  # said that a decision waits for a mission leg
        self._timing = (0.0, 0.0)  # of the decision under way: (change seen, perf_counter; detect seconds)
        self._frame = RouteFrame.for_scenario(scenario)
        if not record.versions:
            record.versions.append(PlanVersion(1, record.items, record.first_seq, "planned before take-off"))
        warm_up(scenario)  # the first replan in the air must not pay the process's cold start out of its budget

    # ------------------------------------------------------------------ zones

    def add_zones(self, path: str | os.PathLike) -> None:
        """Announce the zones of a zone file (GeoJSON, .plan geofence, KML), as if a watched file had
        changed: an `InputError` now when it is malformed; decided on at the next event of `follow`."""
        path = Path(path)
        zones = tuple(read_zones(path))
        self._queued.append(ZoneUpdate(path, zones, signature=signature_of(path), seen_s=time.perf_counter()))

    def _announce(self, update: ZoneUpdate) -> Iterator[InflightEvent]:
        """One file's zones into the flight's: the new ones recorded and queued for a decision."""
        if update.error is None:
            try:
                threats, rings = load_zone_files(self.scenario, [update.path])  # the planning frame, as --no-fly
            except InputError as exc:
                update = ZoneUpdate(update.path, error=str(exc))
        if update.error is not None:
            yield InflightEvent(InflightKind.MALFORMED, f"{update.error}; ignored, the zones announced before stay")
            return
        if not update.unchanged():  # replaced while it was read twice: the watch reads it again
            self.watch.forget(update.path)
            return
        circles = [(float(x), float(y), float(rad)) for (x, y), rad in zip(threats.centers, threats.radii)]
        added = self._zones.add(circles, list(rings))
        if added == (0, 0):
            return
        name = update.path.name
        known = {(z.circle, z.lat, z.lon, z.radius_m) for z in self.record.zones}
        for z in update.zones:
            appeared = ZoneAppeared(self.record.t_s, f"{name} {z.where}", z.kind == "circle", tuple(map(float, z.lat)),
                                    tuple(map(float, z.lon)), float(z.radius_m))
            if not z.inclusion and (appeared.circle, appeared.lat, appeared.lon, appeared.radius_m) not in known:
                self.record.zones.append(appeared)  # a file rewritten with more zones: only the new ones appear
        self._undecided.append((name, update.seen_s, time.perf_counter()))
        yield InflightEvent(InflightKind.ZONES, f"{name}: {added[0]} new cylinder(s), {added[1]} new polygon(s) "
                            f"at t={self.record.t_s or 0:.1f} s")

    def zoned_scenario(self) -> Scenario:
        """The scenario with every zone announced so far: what the flight is reported against (a
        vehicle that came within a new zone's keep-out broke a limit, as with the plan's own)."""
        return with_zones(self.scenario, self._zones.threats(), tuple(self._zones.rings))

    # ------------------------------------------------------------------ following

    def follow(self, *, link_timeout_s: float = 3.0, deadline: float | None = None,
               stop: Callable[[], bool] | None = None) -> Iterator[Event | InflightEvent]:
        """The vehicle's events (`Vehicle.follow`) and the replanner's, until the flight ends."""
        next_poll = 0.0
        for event in self.vehicle.follow(self.record, link_timeout_s=link_timeout_s, deadline=deadline, stop=stop):
            yield event
            if event.kind == EventKind.DONE:
                return
            now = time.monotonic()
            if now >= next_poll:
                next_poll = now + self.options.poll_s
                self._queued += self.watch.poll()
            while self._queued:
                yield from self._announce(self._queued.pop(0))
            if self._undecided and not self._stopped:
                yield from self._decide()

    def _trigger(self) -> str:
        return ", ".join(dict.fromkeys(u[0] for u in self._undecided))

    def _flying_a_leg(self) -> bool:
        r = self.record
        return (r.armed and r.mode == "AUTO" and bool(r.samples) and 0 <= r.seq < len(r.items)
                and r.items[r.seq].command == CMD_NAV_WAYPOINT and r.seq >= r.first_seq)

    def _state(self, s: Sample) -> VehicleState:
        """The vehicle as the planner sees it: planning-frame position, grid course, and the speed
        in metres per wall second (a simulator's speedup included: the lead is wall time)."""
        georef = self.scenario.georef
        x, y = georef.from_wgs84(np.array([s.lat]), np.array([s.lon]))
        speed = math.hypot(s.vn, s.ve)
        course = 0.0
        if speed > 0.1:  # the grid direction of a point 10 m along the velocity
            dlat = math.degrees(10.0 * s.vn / speed / 6_371_000.0)
            dlon = math.degrees(10.0 * s.ve / speed / (6_371_000.0 * math.cos(math.radians(s.lat))))
            x1, y1 = georef.from_wgs84(np.array([s.lat + dlat]), np.array([s.lon + dlon]))
            course = math.degrees(math.atan2(float(x1[0] - x[0]), float(y1[0] - y[0]))) % 360.0
        return VehicleState(float(x[0]), float(y[0]), s.alt_m, course, speed * self.options.speedup, self.record.seq)

    def _remaining(self, s: Sample) -> Route:
        r = self.record
        return build_route(r.items, self._frame, rtl_alt_m=self.options.rtl_alt_m, home=r.home, first_seq=r.seq,
                           start=(s.lat, s.lon, s.alt_m))

    def _decide(self) -> Iterator[InflightEvent]:
        if not self._flying_a_leg():
            if not self._deferred:
                self._deferred = True
                yield InflightEvent(InflightKind.DEFERRED, f"{self._trigger()}: the vehicle "
                                    "is not flying a mission leg in AUTO; decided once it is")
            return
        self._deferred = False
        trigger = self._trigger()
        seen, read = min(u[1] for u in self._undecided), max(u[2] for u in self._undecided)
        self._undecided = []
        self._timing = (seen, read - seen)  # the latency starts when the change was seen
        r, opts = self.record, self.options
        s = r.samples[-1]
        state, remaining = self._state(s), self._remaining(s)
        decision = replan_from(self.scenario, state, remaining=remaining, new_threats=self._zones.threats(),
                               new_keep_outs=tuple(self._zones.rings), budget_s=opts.budget_s, lead_s=opts.lead_s,
                               seed=opts.seed)
        planning_s = decision.timings.total_s
        if isinstance(decision, NoRoute):
            yield from self._fail_safe(trigger, f"no route: {decision.reason}", planning_s)
            return
        if not isinstance(decision, NewRoute):
            r.decisions.append(ReplanDecided(r.t_s, trigger, "unchanged", decision.reason, self._timing[1],
                                             planning_s=planning_s))
            yield InflightEvent(InflightKind.UNCHANGED, f"{trigger}: {decision.reason}; nothing uploaded")
            return
        yield from self._switch(trigger, decision)

    def _switch(self, trigger: str, decision: NewRoute) -> Iterator[InflightEvent]:
        """Splice, gate, upload the mission list, read it back, make the item being flown current."""
        r, opts = self.record, self.options
        offset = 0 if r.home_at_seq0 else 1  # PX4 holds no home item: the mission as planned has one
        lead = decision.lead
        junction = lead.seq  # the item flown to at the lead point
        route = [it for it in path_to_mission(decision.scenario, decision.waypoints, alt_frame=AltFrame.AMSL,
                                              with_fence=False).items[1:] if it.command == CMD_NAV_WAYPOINT]
        planned = r.items if offset == 0 else (home_item(*r.home), *r.items)
        t0 = time.perf_counter()
        try:
            spliced = splice_mission(planned, junction + offset, route)
            upload = gate_upload(Mission(spliced), scenario=decision.scenario, rtl_alt_m=opts.rtl_alt_m,
                                 source="the replanned mission")
        except (CheckFailed, InputError) as exc:
            yield from self._fail_safe(trigger, f"the replanned mission was refused: {exc}", decision.timings.total_s)
            return
        gate_s = time.perf_counter() - t0

        def item_to_fly() -> int:
            """The item the vehicle flies now, in the new mission (the same one on the unchanged
            items, the lead point on the junction's leg), checked at the vehicle's position when the
            mission is on board (`junction_refusal`); never one behind or past the vehicle."""
            refusal = junction_refusal(r.seq, lead, self._state(r.samples[-1]), decision.scenario.limits.turn_max_deg)
            if refusal is not None:
                raise JunctionPassed(refusal)
            return r.seq + offset

        t1 = time.perf_counter()
        try:
            sent = self.vehicle.upload(upload, verify=True, set_current=item_to_fly)
        except LinkError as exc:
            yield from self._fail_safe(trigger, f"the in-flight upload failed ({exc}): the vehicle's mission is unknown",
                                       decision.timings.total_s)
            return
        items = renumber(sent.lists[MISSION_TYPE_MISSION], MISSION_TYPE_MISSION)
        cost = float(np.asarray(decision.cost.total).reshape(-1)[0])
        version = PlanVersion(len(r.versions) + 1, items, junction, f"{trigger}: {decision.reason}", r.t_s,
                              decision.timings.plan_s, cost)
        r.switch_to(version)
        done = time.perf_counter()
        seen, detect_s = self._timing
        r.decisions.append(ReplanDecided(r.t_s, trigger, "new route", decision.reason, detect_s,
                                         done - sent.phases_s.get("set current", 0.0) - seen, decision.timings.total_s,
                                         gate_s=gate_s, upload_s=done - t1, phases_s=sent.phases_s))
        yield InflightEvent(InflightKind.SWITCHED, f"{trigger}: plan version {version.number} uploaded, verified and "
                            f"current from item {junction} ({decision.reason}; planned in {decision.timings.total_s:.2f} s)")

    def _fail_safe(self, trigger: str, reason: str, planning_s: float | None) -> Iterator[InflightEvent]:
        r, action = self.record, self.options.on_no_route
        self._stopped = True
        self.failure = self.failure or f"{trigger}: {reason}"
        r.decisions.append(ReplanDecided(r.t_s, trigger, "fail-safe", reason, self._timing[1], planning_s=planning_s))
        try:
            mode = self.vehicle.fail_safe(action)
        except LinkError as exc:
            r.fail_safes.append(FailSafeTaken(r.t_s, str(action), "", reason))
            yield InflightEvent(InflightKind.FAIL_SAFE, f"{trigger}: {reason}; commanding {action} FAILED ({exc}): "
                                "take control of the vehicle")
            return
        r.fail_safes.append(FailSafeTaken(r.t_s, str(action), mode, reason))
        yield InflightEvent(InflightKind.FAIL_SAFE, f"{trigger}: {reason}; commanded {action} (mode {mode}); AUTO is "
                            "not resumed: nothing is uploaded or commanded any more")
