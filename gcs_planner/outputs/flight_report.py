"""Flown against planned: the flight record as a track, and the report of how it went.

A `FlightRecord` (mavlink.flight) holds what the vehicle said; here it meets the scenario the
plan was checked against. Every number is computed in the scenario's planning frame (metres),
where the plan's own checks were made: threat distances are 2-D, from each threat centre to
the flown polyline between two samples (as the planner measures a leg), terrain clearance is
the height above the DEM under each sample, cross-track error is the 3-D distance of each
sample from the planned leg. Segments that span a link gap are not used for distances: the
report says which legs had one.

What was planned is the route as flown (`mission.route`, the model the mission gate checked
and the simulator flies): where each item leaves the vehicle, and its legs for the planned time
and distance. Without a scenario, positions are metres in the local frame about home the gate
uses. Legs are mission legs: from the item reached before to the item reached now (the takeoff
climb, then waypoint to waypoint); a landing or RTL leg has no cross-track error (the vehicle
flies level, then descends). "Cruise" is from reaching the first waypoint to reaching the
last: there the altitude band and terrain clearance apply, as in the plan's checks, with the
checks' own rules (`checks.violation`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..checks.violation import (Ref, Scope, Violation, band_violations, keep_out_radii, no_fly_violations,
                                terrain_violations, threat_violations)
from ..cost.geometry import leg_terrain_margin, segment_distances
from ..fsutil import atomic_write_text
from ..mavlink.flight import FlightRecord
from ..mission.energy import FlightEstimate, Performance, estimate_flight, estimate_of
from ..mission.items import (CMD_NAV_LAND, CMD_NAV_LOITER_TIME, CMD_NAV_LOITER_TURNS, CMD_NAV_LOITER_UNLIM,
                             CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT)
from ..mission.route import FLY_TO_COMMANDS, LegKind, RouteFrame, build_route, ground_amsl  # noqa: F401  (ground_amsl: for `fly`'s simulator)
from ..world.scenario import Scenario

NAMES = {CMD_NAV_TAKEOFF: "takeoff", CMD_NAV_WAYPOINT: "waypoint", CMD_NAV_LAND: "land", CMD_NAV_RETURN_TO_LAUNCH: "RTL",
         CMD_NAV_LOITER_UNLIM: "loiter", CMD_NAV_LOITER_TURNS: "loiter turns", CMD_NAV_LOITER_TIME: "loiter time"}


def flight_frame(record: FlightRecord, scenario: Scenario | None) -> RouteFrame:
    """Where the flight is measured: the scenario's planning frame and DEM, else the local frame
    about the vehicle's home (HOME_POSITION, else the mission's item 0) without terrain."""
    if record.home is not None:
        lat, lon = record.home[:2]
    else:
        lat, lon = (record.items[0].lat, record.items[0].lon) if record.items else (0.0, 0.0)
    return RouteFrame.of(scenario, lat, lon)


def cruise_waypoints(record: FlightRecord) -> list[int]:
    """The NAV_WAYPOINTs flown: the cruise is from reaching the first to reaching the last."""
    return [seq for seq in record.nav_seqs if record.items[seq].command == CMD_NAV_WAYPOINT]


def planned_points(record: FlightRecord, frame: RouteFrame) -> dict[int, tuple[float, float, float]]:
    """(x, y, AMSL) where each navigation item leaves the vehicle on the route as flown
    (`mission.route`): a landing on the ground, RTL on the ground at home."""
    route = record.route(frame)
    points = {seq: route.target(seq) for seq in record.nav_seqs}
    return {seq: (p.x, p.y, p.z) for seq, p in points.items() if p is not None}


def zone_distance(ring: np.ndarray, xy: np.ndarray, broken: np.ndarray | None = None) -> float:
    """Distance from polygon `ring` to the polyline through points xy (n, 2), 0 where it enters;
    `broken[i]` leaves out the segment from point i to i + 1."""
    from shapely.geometry import LineString, Point, Polygon

    zone = Polygon(ring)
    cuts = np.flatnonzero(broken) + 1 if broken is not None and len(broken) else np.zeros(0, dtype=int)
    runs = np.split(xy, cuts)
    return min(float(zone.distance(LineString(r) if len(r) > 1 else Point(r[0]))) for r in runs if len(r))


def _segment_point_distance(P: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-D distance of points P (n, 3) from segment a-b."""
    ab = b - a
    denom = float(ab @ ab)
    t = np.clip(((P - a) @ ab) / denom, 0.0, 1.0) if denom > 0 else np.zeros(len(P))
    return np.linalg.norm(P - (a + t[:, None] * ab), axis=1)


def _reach_times(record: FlightRecord, P: np.ndarray, t: np.ndarray,
                 planned: dict[int, tuple[float, float, float]]) -> dict[int, float | None]:
    """When each item was reached: as the vehicle said, or for an item whose MISSION_ITEM_REACHED
    was lost (reached inferred from MISSION_CURRENT), the time of the closest sample between the
    neighbouring known times."""
    nav = record.nav_seqs
    times = {seq: (record.reached[seq].t_s if seq in record.reached else None) for seq in nav}
    for k, seq in enumerate(nav):
        if seq not in record.reached or times[seq] is not None or not len(t):
            continue
        lo = max([times[s] for s in nav[:k] if times[s] is not None], default=t[0])
        hi = min([times[s] for s in nav[k + 1:] if times[s] is not None], default=t[-1])
        idx = np.flatnonzero((t >= lo) & (t <= hi))
        if len(idx):
            times[seq] = float(t[idx[np.argmin(np.linalg.norm(P[idx] - planned[seq], axis=1))]])
    return times


def _num(v: float | None, nd: int = 2) -> float | None:
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


class _Track:
    """The flown samples as arrays in the planning frame, and the distances the report takes."""

    def __init__(self, record: FlightRecord, frame: Frame, scenario: Scenario | None) -> None:
        S = record.samples
        self.t = np.array([s.t_s for s in S])
        x, y = frame.xy(np.array([s.lat for s in S]), np.array([s.lon for s in S]))
        self.P = np.column_stack([x, y, [s.alt_m for s in S]]) if S else np.zeros((0, 3))
        ground = frame.ground(x, y) if S else None
        self.agl = self.P[:, 2] - ground if ground is not None else None
        self.armed = np.array([s.armed for s in S], dtype=bool)
        self.threats = scenario.threats if scenario is not None else None
        self.zones = scenario.keep_outs if scenario is not None else ()  # no-fly polygons (planning frame)
        # a segment spanning a link gap carries no distances
        self.gap_seg = np.zeros(max(len(S) - 1, 0), dtype=bool)
        for g in record.gaps:
            if g.last_t_s is not None:
                self.gap_seg |= (self.t[:-1] <= g.last_t_s + 1e-6) & (self.t[1:] > g.last_t_s + 1e-6)

    def __len__(self) -> int:
        return len(self.t)

    def window(self, t0: float | None, t1: float | None) -> np.ndarray:
        """Indices of the samples from t0 to t1 (vehicle time), both included."""
        if t0 is None or t1 is None:
            return np.zeros(0, dtype=np.intp)
        return np.flatnonzero((self.t >= t0 - 1e-9) & (self.t <= t1 + 1e-9))

    def threat_min(self, idx: np.ndarray) -> np.ndarray | None:
        """Least 2-D distance from each threat centre to the polyline through samples idx."""
        if self.threats is None or len(idx) == 0:
            return None
        if len(idx) == 1:
            return np.hypot(*(self.threats.centers - self.P[idx[0], :2]).T)
        d = segment_distances(self.P[idx], self.threats.centers)  # (n-1, K)
        return np.where(self.gap_seg[idx[:-1]][:, None], np.inf, d).min(axis=0)

    def zone_min(self, idx: np.ndarray) -> np.ndarray | None:
        """Least distance from each no-fly polygon to the flown track through samples idx (0 inside),
        measured with shapely as the plan's check measures it; link-gap segments are left out."""
        if not self.zones or len(idx) == 0:
            return None
        return np.array([zone_distance(ring, self.P[idx, :2], self.gap_seg[idx[:-1]]) for ring in self.zones])


def _waypoints_and_legs(record: FlightRecord, track: _Track, planned: dict[int, tuple[float, float, float]],
                        times: dict[int, float | None], scenario: Scenario | None) -> tuple[list[dict], list[dict]]:
    """Per navigation item: when it was reached and by how much it was missed; per leg into it:
    cross-track error, least distance to each threat and to the terrain, flown and planned."""
    waypoints, legs = [], []
    nav, P = record.nav_seqs, track.P
    prev_seq, prev_t = 0, next((s.t_s for s in record.samples if s.armed), track.t[0] if len(track) else None)
    for k, seq in enumerate(nav):
        item, r, target = record.items[seq], record.reached.get(seq), np.array(planned[seq])
        t_next = times.get(nav[k + 1]) if k + 1 < len(nav) else None
        around = track.window(prev_t, t_next if t_next is not None else (track.t[-1] if len(track) else None))
        around = around if len(around) else np.arange(len(track))
        miss = None
        if len(track) and (item.command == CMD_NAV_TAKEOFF or item.command in FLY_TO_COMMANDS):
            miss = float(np.linalg.norm(P[around] - target, axis=1).min())
        elif len(track) and r is not None:  # landing / RTL: horizontal distance of where it came down
            miss = float(np.hypot(*(P[-1, :2] - target[:2])))
        waypoints.append({"seq": seq, "command": NAMES[item.command], "reached": r is not None,
                          "t_s": _num(times.get(seq) if r else None, 1), "inferred": bool(r.inferred) if r else False,
                          "miss_m": _num(miss)})
        leg: dict[str, Any] = {"from_seq": prev_seq, "to_seq": seq, "command": NAMES[item.command]}
        idx = track.window(prev_t, times.get(seq))
        between = item.command in FLY_TO_COMMANDS and prev_seq in planned  # a straight leg the plan has
        if r is not None and len(idx):
            if item.command == CMD_NAV_TAKEOFF or between:
                # the takeoff is a vertical climb from where the vehicle stood
                a = np.array([target[0], target[1], P[idx[0], 2]]) if item.command == CMD_NAV_TAKEOFF \
                    else np.array(planned[prev_seq])
                e = _segment_point_distance(P[idx], a, target)
                leg["cross_track_max_m"] = _num(float(e.max()))
                leg["cross_track_rms_m"] = _num(float(np.sqrt(np.mean(e ** 2))))
            seg = np.array([planned[prev_seq], planned[seq]]) if between else None
            dmin = track.threat_min(idx)
            if dmin is not None:
                leg["threat_min_m"] = [_num(v, 1) for v in dmin]
                if seg is not None:
                    leg["planned_threat_min_m"] = [_num(v, 1) for v in segment_distances(seg, track.threats.centers)[0]]
            zmin = track.zone_min(idx)
            if zmin is not None:
                leg["no_fly_min_m"] = [_num(v, 1) for v in zmin]
                if seg is not None:
                    leg["planned_no_fly_min_m"] = [_num(zone_distance(ring, seg[:, :2]), 1) for ring in track.zones]
            if track.agl is not None:
                leg["terrain_min_m"] = _num(float(track.agl[idx].min()), 1)
                if seg is not None:
                    leg["planned_terrain_min_m"] = _num(float(leg_terrain_margin(
                        seg, seg[:, 2], scenario.terrain, scenario.cost.terrain_sampling)[0]), 1)
            leg["link_gap"] = bool(track.gap_seg[idx[:-1]].any()) if len(idx) > 1 else False
            leg["samples"] = int(len(idx))
            # lost packets (a full receive buffer, a lossy radio) thin the track: say how much
            leg["max_sample_interval_s"] = _num(float(np.diff(track.t[idx]).max()), 2) if len(idx) > 1 else None
        legs.append(leg)
        prev_seq, prev_t = seq, (times[seq] if times.get(seq) is not None else prev_t)
    return waypoints, legs


def _cruise_clearance(record: FlightRecord, track: _Track, times: dict[int, float | None],
                      scenario: Scenario | None) -> tuple[dict[str, Any], list[Violation]]:
    """The whole flight's least clearance against the plan's limits, from the first waypoint
    reached to the last, and the limits broken (the checks' own rules, `checks.violation`)."""
    clearance: dict[str, Any] = {}
    violations: list[Violation] = []
    wps = cruise_waypoints(record)
    if scenario is None or not len(track) or not wps or times.get(wps[0]) is None:
        return clearance, violations
    lim, t = scenario.limits, track.t
    cruise = track.window(times[wps[0]], times.get(wps[-1]) if times.get(wps[-1]) is not None else t[-1])
    if not len(cruise):
        return clearance, violations
    flown = Ref(Scope.FLIGHT)
    keep_out = keep_out_radii(scenario.threats.radii, lim.drone_size_m)
    dmin = track.threat_min(cruise)
    margin = dmin - keep_out
    k = int(np.argmin(margin))
    clearance["threat"] = {"least_margin_m": _num(float(margin[k]), 1), "threat": k,
                           "distance_m": _num(float(dmin[k]), 1), "keep_out_m": _num(float(keep_out[k]), 1),
                           "danger_distance_m": lim.danger_distance_m}
    violations += threat_violations(dmin[None, :], keep_out, lambda _: flown)
    zmin = track.zone_min(cruise)
    if zmin is not None:
        j = int(np.argmin(zmin))
        clearance["no_fly"] = {"least_margin_m": _num(float(zmin[j] - lim.drone_size_m), 1), "zone": j,
                               "distance_m": _num(float(zmin[j]), 1), "drone_size_m": lim.drone_size_m}
        violations += no_fly_violations(zmin[:, None], (zmin == 0)[:, None], lim.drone_size_m, lambda _: flown)
    agl = track.agl[cruise]
    lo = float(agl.min())
    clearance["terrain"] = {"least_m": _num(lo, 1), "limit_m": lim.terrain_clearance_m}
    violations += terrain_violations(np.array([lo]), lim.terrain_clearance_m, lambda _: flown)
    # the band is the plan's waypoint constraint (F3 and its check): the height where each was reached
    at_wp = {seq: float(track.agl[np.argmin(np.abs(t - times[seq]))]) for seq in wps if times.get(seq) is not None}
    clearance["altitude_band"] = {"min_m": _num(min(at_wp.values()), 1), "max_m": _num(max(at_wp.values()), 1),
                                  "band_m": [lim.h_min_m, lim.h_max_m],
                                  "between_waypoints_m": [_num(lo, 1), _num(float(agl.max()), 1)]}
    seqs = list(at_wp)
    violations += band_violations([at_wp[seq] for seq in seqs], lim.h_min_m, lim.h_max_m,
                                  lambda j: Ref(Scope.FLIGHT, seq=seqs[j]))
    return clearance, violations


def _prediction(record: FlightRecord, frame: RouteFrame, scenario: Scenario | None,
                performance: Performance) -> tuple[FlightEstimate, bool]:
    """The route's time (and energy) as `mission.energy` predicts it: with the scenario's airframe
    and wind when it declares a battery or a wind (True: the report compares energy), else with
    `performance` in still air (ArduCopter's WPNAV speeds by default)."""
    legs = record.route(frame).legs
    declared = estimate_of(legs, scenario)
    if declared is not None:
        return declared, True
    return estimate_flight(legs, performance), False


def _time_and_distance(record: FlightRecord, track: _Track, frame: RouteFrame,
                       predicted: FlightEstimate) -> tuple[dict[str, Any], dict[str, Any]]:
    """Flown (while armed) against planned: the route as flown (`mission.route`) from the ground
    at home, its time predicted along its legs (`mission.energy`), holds included (an RTL climbs, then returns)."""
    flown = np.flatnonzero(track.armed) if track.armed.any() else np.arange(len(track))
    distance = float(np.linalg.norm(np.diff(track.P[flown], axis=0), axis=1).sum()) if len(flown) > 1 else 0.0
    duration = float(track.t[flown[-1]] - track.t[flown[0]]) if len(flown) > 1 else 0.0
    plan_dist = 0.0
    for leg in record.route(frame).legs:
        hor, dz = leg.horizontal_m, leg.climb_m
        plan_dist += abs(dz) + hor if leg.kind is LegKind.RTL else math.hypot(hor, dz)  # an RTL: up (or level), then home
    p = predicted.performance
    time_ = {"flown_s": _num(duration, 1), "planned_s": _num(predicted.time_s, 1),
             "planned_at": {"cruise_mps": p.airspeed_m_s, "climb_mps": p.climb_m_s, "descent_mps": p.descent_m_s}}
    return time_, {"flown_m": _num(distance, 1), "planned_m": _num(plan_dist, 1)}


def _energy(record: FlightRecord, predicted: FlightEstimate, legs: list[dict[str, Any]],
            times: dict[int, float | None], track: _Track) -> dict[str, Any]:
    """Predicted and flown time and energy per mission leg (the route's legs of each item summed),
    and for the whole flight; flown energy from the battery telemetry (None without it)."""
    by_seq: dict[int, tuple[float, float]] = {}
    for f in predicted.legs:
        t, e = by_seq.get(f.leg.seq, (0.0, 0.0))
        by_seq[f.leg.seq] = (t + f.time_s, e + f.energy_wh)
    prev_t = next((s.t_s for s in record.samples if s.armed), track.t[0] if len(track) else None)
    for leg in legs:
        t1 = times.get(leg["to_seq"])
        t_pred, e_pred = by_seq.get(leg["to_seq"], (0.0, 0.0))
        used = record.energy_used_j(prev_t, t1) if prev_t is not None and t1 is not None else None
        leg.update(planned_time_s=_num(t_pred, 1), planned_energy_wh=_num(e_pred, 3),
                   time_s=_num(t1 - prev_t, 1) if prev_t is not None and t1 is not None else None,
                   energy_wh=_num(used / 3600.0, 3) if used is not None else None)
        prev_t = t1 if t1 is not None else prev_t
    armed = track.t[track.armed] if track.armed.any() else track.t
    used = record.energy_used_j(float(armed[0]), float(armed[-1])) if len(armed) > 1 else None
    p = predicted.performance
    return {"planned_wh": _num(predicted.energy_wh, 2), "flown_wh": _num(used / 3600.0, 2) if used is not None else None,
            "battery_wh": p.battery_wh, "reserve_wh": p.reserve_wh,
            "planned_left_wh": _num(predicted.battery_left_wh, 2) if predicted.battery_left_wh is not None else None,
            "wind": {"speed_m_s": predicted.weather.wind_m_s, "from_deg": predicted.weather.wind_from_deg}}


def flight_report(record: FlightRecord, scenario: Scenario | None = None, *,
                  performance: Performance = Performance()) -> dict[str, Any]:
    """The report as one JSON-able dict (flight.json); `flight_markdown` renders it."""
    frame = flight_frame(record, scenario)
    track = _Track(record, frame, scenario)
    planned = planned_points(record, frame)
    times = _reach_times(record, track.P, track.t, planned)
    waypoints, legs = _waypoints_and_legs(record, track, planned, times, scenario)
    clearance, violations = _cruise_clearance(record, track, times, scenario)
    predicted, declared = _prediction(record, frame, scenario, performance)
    time_, distance = _time_and_distance(record, track, frame, predicted)
    nav, reached = record.nav_seqs, record.reached_in_order()
    energy = _energy(record, predicted, legs, times, track) if declared else None  # only with a battery or wind declared
    report = {
        "outcome": record.outcome,
        "mission_items": len(record.items),
        "waypoints_reached": f"{len(reached)}/{len(nav)}",
        "all_reached_in_order": reached == nav and all(
            (times[a] or 0) <= (times[b] or math.inf) for a, b in zip(nav[:-1], nav[1:])),
        "samples": len(track),
        "link_gaps": [{"seconds": _num(g.seconds, 1), "vehicle_t_s": [_num(g.last_t_s, 1), _num(g.first_t_s, 1)]}
                      for g in record.gaps],
        "time": time_,
        "distance": distance,
        "clearance": clearance,
        "violations": [v.message for v in violations],
        "waypoints": waypoints,
        "legs": legs,
        "scenario": str(scenario.source) if scenario is not None else None,
        "statustext": [text for _, _, text in record.texts][-20:],
    }
    if energy is not None:
        report["energy"] = energy
    if record.versions:  # `fly --watch`: what was replanned in flight (a flight without it reports as before)
        report["replanning"] = _replanning(record, track, frame)
    return report


def _replanning(record: FlightRecord, track: _Track, frame: RouteFrame) -> dict[str, Any]:
    """Every plan version (when it became current, why, the planner's time and cost, the legs flown
    on it), every decision on announced zones, the zones with the least distance flown from each
    (a circle's from its edge, horizontal), and the fail-safes commanded."""
    nav, reached = record.nav_seqs, set(record.reached)
    ends = [v.first_seq for v in record.versions[1:]] + [max(nav, default=0) + 1]
    versions = []
    for v, end in zip(record.versions, ends):
        flown = [seq for seq in nav if v.first_seq <= seq < end and seq in reached]
        route = build_route(v.items, frame, home=record.home, first_seq=record.first_seq)
        points = [[round(q.lat, 7), round(q.lon, 7), round(q.z, 2)] for q in route.cruise
                  if q.seq is not None and q.seq >= v.first_seq]  # what this version flies from its junction on
        versions.append({"version": v.number, "t_s": _num(v.t_s, 1), "reason": v.reason, "first_seq": v.first_seq,
                         "items": len(v.items), "planning_s": _num(v.planning_s, 3), "cost": _num(v.cost, 1),
                         "legs_flown": len(flown), "reached": flown, "route": points})
    zones = []
    for z in record.zones:
        x, y = frame.xy(np.array(z.lat), np.array(z.lon))
        entry = {"t_s": _num(z.t_s, 1), "source": z.source, "kind": "circle" if z.circle else "polygon",
                 "lat": list(z.lat), "lon": list(z.lon)}
        if z.circle:
            entry["radius_m"] = z.radius_m
            if len(track):
                entry["least_distance_from_edge_m"] = _num(float(np.hypot(track.P[:, 0] - x[0], track.P[:, 1] - y[0]).min())
                                                           - z.radius_m, 1)
        zones.append(entry)
    return {
        "plan_versions": versions,
        "decisions": [{"t_s": _num(d.t_s, 1), "trigger": d.trigger, "outcome": d.outcome, "reason": d.reason,
                       "detect_s": _num(d.detect_s, 3), "latency_s": _num(d.latency_s, 3), "planning_s": _num(d.planning_s, 3), "gate_s": _num(d.gate_s, 3), "upload_s": _num(d.upload_s, 3),
                       "phases_s": {k: _num(v, 3) for k, v in d.phases_s.items()}} for d in record.decisions],
        "zones": zones,
        "fail_safes": [{"t_s": _num(f.t_s, 1), "action": f.action, "mode": f.mode, "reason": f.reason}
                       for f in record.fail_safes],
    }


def flight_markdown(r: dict[str, Any]) -> str:
    fmt = lambda v, unit="": "-" if v is None else f"{v:g}{unit}"  # noqa: E731
    lines = [
        "# Flight report", "",
        f"- outcome: **{r['outcome']}**; waypoints reached {r['waypoints_reached']}"
        f"{' in order' if r['all_reached_in_order'] else ''}; {r['samples']} position samples",
        f"- flight time {fmt(r['time']['flown_s'], ' s')} (plan {fmt(r['time']['planned_s'], ' s')} at "
        f"{r['time']['planned_at']['cruise_mps']:g} m/s cruise), distance {fmt(r['distance']['flown_m'], ' m')} "
        f"(plan {fmt(r['distance']['planned_m'], ' m')})",
        f"- link gaps: {len(r['link_gaps'])}" + "".join(
            f"; {fmt(g['seconds'], ' s')} (vehicle time {fmt(g['vehicle_t_s'][0])}-{fmt(g['vehicle_t_s'][1])} s)"
            for g in r["link_gaps"]),
        f"- scenario: `{r['scenario']}`" if r["scenario"] else "- no scenario: threat and terrain clearance not evaluated",
        "",
    ]
    c = r["clearance"]
    if c:
        lines += ["## Clearance over the cruise, against the plan's limits", "", "| what | flown | limit |", "|---|---|---|"]
        if "threat" in c:
            t = c["threat"]
            lines.append(f"| least distance to a threat's keep-out (threat {t['threat']}) | {fmt(t['least_margin_m'], ' m')} "
                         f"({fmt(t['distance_m'], ' m')} from its centre) | > 0 (keep-out {fmt(t['keep_out_m'], ' m')}) |")
        if "no_fly" in c:
            z = c["no_fly"]
            lines.append(f"| least distance to a no-fly polygon (polygon {z['zone']}) | {fmt(z['distance_m'], ' m')} | "
                         f"> {z['drone_size_m']:g} m (drone size) |")
        if "terrain" in c:
            lines.append(f"| least height above terrain | {fmt(c['terrain']['least_m'], ' m')} | ≥ {c['terrain']['limit_m']:g} m |")
            b = c.get("altitude_band")
            if b:
                lines.append(f"| height above terrain at the waypoints | {fmt(b['min_m'])}-{fmt(b['max_m'], ' m')} | "
                             f"{b['band_m'][0]:g}-{b['band_m'][1]:g} m |")
                lines.append(f"| height above terrain between waypoints (not a plan limit) | "
                             f"{fmt(b['between_waypoints_m'][0])}-{fmt(b['between_waypoints_m'][1], ' m')} | - |")
        lines.append("")
    lines += ["**Limits broken:** " + "; ".join(r["violations"]) if r["violations"] else "No limit broken in flight.", ""]
    lines += ["## Waypoints", "", "| seq | command | reached at (s) | miss (m) |", "|---|---|---|---|"]
    for w in r["waypoints"]:
        when = "no" if not w["reached"] else (f"{fmt(w['t_s'])} (inferred)" if w["inferred"] else fmt(w["t_s"]))
        lines.append(f"| {w['seq']} | {w['command']} | {when} | {fmt(w['miss_m'])} |")
    lines += ["", "## Legs", "",
              "| leg | cross-track max / RMS (m) | least threat distance flown (planned) (m) | least height above terrain flown (planned) (m) | gap |",
              "|---|---|---|---|---|"]
    for g in r["legs"]:
        xt = f"{fmt(g.get('cross_track_max_m'))} / {fmt(g.get('cross_track_rms_m'))}" if "cross_track_max_m" in g else "-"
        th = "-"
        if g.get("threat_min_m"):
            k = int(np.argmin([v if v is not None else math.inf for v in g["threat_min_m"]]))
            planned = g.get("planned_threat_min_m")
            th = f"threat {k}: {fmt(g['threat_min_m'][k])}" + (f" ({fmt(planned[k])})" if planned else "")
        te = fmt(g.get("terrain_min_m")) + (f" ({fmt(g['planned_terrain_min_m'])})" if "planned_terrain_min_m" in g else "")
        lines.append(f"| {g['from_seq']}→{g['to_seq']} {g['command']} | {xt} | {th} | {te} | {'yes' if g.get('link_gap') else ''} |")
    if "energy" in r:
        lines += ["", *_energy_markdown(r)]
    if "replanning" in r:
        lines += ["", *_replanning_markdown(r["replanning"])]
    lines += ["", "![flown over planned](flight.png)", ""]
    return "\n".join(lines)


def _replanning_markdown(p: dict[str, Any]) -> list[str]:
    """Plan versions, zones, decisions and fail-safes of a `fly --watch` flight."""
    fmt = lambda v, unit="": "-" if v is None else f"{v:g}{unit}"  # noqa: E731
    lines = ["## Plan versions (replanned in flight)", "",
             "| version | current from (vehicle s) | from item | reason | planning (s) | cost | legs flown |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| {v['version']} | {fmt(v['t_s'])} | {v['first_seq']} | {v['reason']} | {fmt(v['planning_s'])} | "
              f"{fmt(v['cost'])} | {v['legs_flown']} |" for v in p["plan_versions"]]
    if p["zones"]:
        lines += ["", "| zone appeared (vehicle s) | source | kind | least distance flown from its edge (m) |", "|---|---|---|---|"]
        lines += [f"| {fmt(z['t_s'])} | {z['source']} | {z['kind']} | {fmt(z.get('least_distance_from_edge_m'))} |"
                  for z in p["zones"]]
    if p["decisions"]:
        lines += ["", "| decided (vehicle s) | on | outcome | why | planning (s) | gate (s) | upload + verify + switch (s) |",
                  "|---|---|---|---|---|---|---|"]
        lines += [f"| {fmt(d['t_s'])} | {d['trigger']} | {d['outcome']} | {d['reason']} | {fmt(d['planning_s'])} | "
                  f"{fmt(d['gate_s'])} | {fmt(d['upload_s'])} |" for d in p["decisions"]]
    for f in p["fail_safes"]:
        lines += ["", f"**Fail-safe at t={fmt(f['t_s'])} s:** {f['action']} (mode {f['mode'] or 'not confirmed'}): {f['reason']}"]
    return lines


def _energy_markdown(r: dict[str, Any]) -> list[str]:
    """Predicted against flown, time and energy, leg by leg and in all (docs/energy.md)."""
    fmt = lambda v, unit="": "-" if v is None else f"{v:g}{unit}"  # noqa: E731
    e, w = r["energy"], r["energy"]["wind"]
    lines = ["## Time and energy, predicted against flown", "",
             f"Predicted in a {w['speed_m_s']:g} m/s wind from {w['from_deg']:g} deg; flown energy from the battery "
             f"telemetry (BATTERY_STATUS, else SYS_STATUS voltage × current).", "",
             "| leg | time predicted (s) | time flown (s) | energy predicted (Wh) | energy flown (Wh) |", "|---|---|---|---|---|"]
    lines += [f"| {g['from_seq']}→{g['to_seq']} {g['command']} | {fmt(g['planned_time_s'])} | {fmt(g['time_s'])} | "
              f"{fmt(g['planned_energy_wh'])} | {fmt(g['energy_wh'])} |" for g in r["legs"]]
    lines.append(f"| **total** | {fmt(r['time']['planned_s'])} | {fmt(r['time']['flown_s'])} | {fmt(e['planned_wh'])} | "
                 f"{fmt(e['flown_wh'])} |")
    if e["battery_wh"] is not None:
        lines += ["", f"Battery {e['battery_wh']:g} Wh, reserve {fmt(e['reserve_wh'])} Wh; predicted to land with "
                      f"{fmt(e['planned_left_wh'], ' Wh')}."]
    return lines


def track_rows(record: FlightRecord, scenario: Scenario | None) -> list[dict[str, Any]]:
    """The flown track, one row per position sample."""
    S = record.samples
    if not S:
        return []
    frame = flight_frame(record, scenario)
    x, y = frame.xy(np.array([s.lat for s in S]), np.array([s.lon for s in S]))
    ground = frame.ground(x, y)
    return [{"t_s": round(s.t_s, 3), "lat": f"{s.lat:.7f}", "lon": f"{s.lon:.7f}", "alt_amsl_m": round(s.alt_m, 3),
             "alt_rel_m": round(s.rel_alt_m, 3), "agl_m": round(float(s.alt_m - ground[i]), 2) if ground is not None else "",
             "ground_speed_mps": round(math.hypot(s.vn, s.ve), 2), "seq": s.seq, "mode": s.mode, "armed": int(s.armed)}
            for i, s in enumerate(S)]


def write_flight_files(out: Path, record: FlightRecord, scenario: Scenario | None, report: dict[str, Any]) -> list[str]:
    """track.csv, track.geojson, flight.json, flight.md (each written atomically); the names."""
    rows = track_rows(record, scenario)
    buf = io.StringIO()
    fields = ["t_s", "lat", "lon", "alt_amsl_m", "alt_rel_m", "agl_m", "ground_speed_mps", "seq", "mode", "armed"]
    writer = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / "track.csv", buf.getvalue())
    features = [{"type": "Feature", "properties": {"name": "flown track"},
                 "geometry": {"type": "LineString", "coordinates": [[round(s.lon, 7), round(s.lat, 7), round(s.alt_m, 2)]
                                                                    for s in record.samples]}}]
    for w in report["waypoints"]:
        if w["reached"] and record.samples:
            s = min(record.samples, key=lambda s: abs(s.t_s - (w["t_s"] if w["t_s"] is not None else math.inf)))
            features.append({"type": "Feature", "properties": {"name": f"reached {w['seq']}", **w},
                             "geometry": {"type": "Point", "coordinates": [round(s.lon, 7), round(s.lat, 7), round(s.alt_m, 2)]}})
    atomic_write_text(out / "track.geojson", json.dumps({"type": "FeatureCollection", "features": features}) + "\n")
    atomic_write_text(out / "flight.json", json.dumps(report, indent=1) + "\n")
    atomic_write_text(out / "flight.md", flight_markdown(report))
    return ["track.csv", "track.geojson", "flight.json", "flight.md"]
