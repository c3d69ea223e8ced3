"""Live alerts while a flight is followed: the plan's limits checked on every position sample.

Fed by the watcher's samples (`mavlink.flight.Sample`), so the MAVLink layer never needs the
scenario. An alert is said once when a limit starts being broken and once when it is clear
again, not on every sample. Threat keep-outs and no-fly polygons apply all flight; the altitude band and the terrain
clearance only in the cruise (from the first waypoint to the last), where the plan's check
applied it; the altitude band, as in the plan, where each waypoint is reached — between
waypoints the terrain rises and falls under a straight leg (takeoff and landing are below
the band by nature).
"""

from __future__ import annotations

import numpy as np

from ..checks.violation import (Ref, Scope, Violation, band_violations, keep_out_radii, no_fly_violations,
                                terrain_violations, threat_violations)
from ..mavlink.flight import FlightRecord, Sample
from ..mission.items import CMD_NAV_WAYPOINT
from ..world.scenario import Scenario
from .flight_report import cruise_waypoints, flight_frame, zone_distance

_HERE = Ref(Scope.SAMPLE)


class FlightAlerts:
    """`check(sample)` -> the alert lines this sample starts or ends."""

    def __init__(self, scenario: Scenario, record: FlightRecord) -> None:
        self.scenario = scenario
        self.record = record
        self.frame = flight_frame(record, scenario)
        self.keep_out = keep_out_radii(scenario.threats.radii, scenario.limits.drone_size_m)
        wps = cruise_waypoints(record)
        self._first_wp, self._last_wp = (wps[0], wps[-1]) if wps else (None, None)
        self._active: set[str] = set()
        self._seen: set[int] = set()

    def _cruising(self, s: Sample) -> bool:
        r = self.record.reached
        return (self._first_wp is not None and self._first_wp in r and self._last_wp not in r
                and s.armed)

    def broken(self, s: Sample) -> list[Violation]:
        """The limits this sample breaks now: keep-outs and no-fly polygons always, the terrain
        clearance in the cruise."""
        lim = self.scenario.limits
        x, y = self.frame.xy(s.lat, s.lon)
        d = np.hypot(self.scenario.threats.centers[:, 0] - x[0], self.scenario.threats.centers[:, 1] - y[0])
        found = threat_violations(d[None, :], self.keep_out, lambda _: _HERE)
        if self.scenario.keep_outs:
            dz = np.array([zone_distance(ring, np.array([[x[0], y[0]]])) for ring in self.scenario.keep_outs])
            found += no_fly_violations(dz[:, None], (dz == 0)[:, None], lim.drone_size_m, lambda _: _HERE)
        if self._cruising(s):
            found += terrain_violations(np.array([self._agl(s, x, y)]), lim.terrain_clearance_m, lambda _: _HERE)
        return found

    def _agl(self, s: Sample, x: np.ndarray, y: np.ndarray) -> float:
        return float(s.alt_m - self.frame.ground(x, y)[0])

    def check(self, s: Sample) -> list[str]:
        lim = self.scenario.limits
        now = {_key(v): v.message for v in self.broken(s)}
        lines = [f"ALERT t={s.t_s:.1f} s: {text}" for key, text in now.items() if key not in self._active]
        fresh = sorted(set(self.record.reached) - self._seen)
        if fresh:
            agl = self._agl(s, *self.frame.xy(s.lat, s.lon))
        for seq in fresh:  # the band is a waypoint limit, as planned
            self._seen.add(seq)
            if self.record.items[seq].command == CMD_NAV_WAYPOINT:
                lines += [f"ALERT t={s.t_s:.1f} s: {v.message}" for v in band_violations(
                    [agl], lim.h_min_m, lim.h_max_m, lambda _, seq=seq: Ref(Scope.SAMPLE, seq=seq))]
        lines += [f"clear t={s.t_s:.1f} s: {key} no longer broken" for key in sorted(self._active - set(now))]
        self._active = set(now)
        return lines


def _key(v: Violation) -> str:
    """What an alert is about, to say it once: "threat 2", "no-fly 0", "terrain"."""
    return str(v.kind) if v.subject is None else f"{v.kind} {v.subject}"
