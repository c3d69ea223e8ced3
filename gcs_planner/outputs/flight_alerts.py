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

from ..mavlink.flight import FlightRecord, Sample
from ..mission.items import CMD_NAV_WAYPOINT
from ..world.scenario import Scenario
from .flight_report import Frame, zone_distance


class FlightAlerts:
    """`check(sample)` -> the alert lines this sample starts or ends."""

    def __init__(self, scenario: Scenario, record: FlightRecord) -> None:
        self.scenario = scenario
        self.record = record
        self.frame = Frame(scenario, record.items, record.items[0].z if record.items else 0.0)
        self.keep_out = scenario.threats.radii + scenario.limits.drone_size_m
        wps = [s for s in record.nav_seqs if record.items[s].command == CMD_NAV_WAYPOINT]
        self._first_wp, self._last_wp = (wps[0], wps[-1]) if wps else (None, None)
        self._active: set[str] = set()
        self._seen: set[int] = set()

    def _cruising(self, s: Sample) -> bool:
        r = self.record.reached
        return (self._first_wp is not None and self._first_wp in r and self._last_wp not in r
                and s.armed)

    def check(self, s: Sample) -> list[str]:
        lim = self.scenario.limits
        x, y = self.frame.xy(np.array([s.lat]), np.array([s.lon]))
        agl = float(s.alt_m - self.frame.ground(x, y)[0])
        d = np.hypot(self.scenario.threats.centers[:, 0] - x[0], self.scenario.threats.centers[:, 1] - y[0])
        now: dict[str, str] = {}
        for k in np.flatnonzero(d <= self.keep_out):
            now[f"threat {k}"] = (f"inside threat {k}'s keep-out: {d[k]:.0f} m from its centre, keep-out "
                                  f"{self.keep_out[k]:g} m")
        for k, ring in enumerate(self.scenario.keep_outs):
            dz = zone_distance(ring, np.array([[x[0], y[0]]]))
            if dz <= lim.drone_size_m:
                now[f"no-fly {k}"] = (f"inside no-fly polygon {k}" if dz == 0 else
                                      f"{dz:.1f} m from no-fly polygon {k}, within the drone size {lim.drone_size_m:g} m")
        if self._cruising(s) and agl < lim.terrain_clearance_m:
            now["terrain"] = f"below the terrain clearance: {agl:.1f} m above the DEM, limit {lim.terrain_clearance_m:g} m"
        lines = [f"ALERT t={s.t_s:.1f} s: {text}" for key, text in now.items() if key not in self._active]
        for seq in sorted(set(self.record.reached) - self._seen):  # the band is a waypoint limit, as planned
            self._seen.add(seq)
            if self.record.items[seq].command == CMD_NAV_WAYPOINT and not lim.h_min_m <= agl <= lim.h_max_m:
                lines.append(f"ALERT t={s.t_s:.1f} s: reached item {seq} {agl:.1f} m above terrain, outside the "
                             f"altitude band [{lim.h_min_m:g}, {lim.h_max_m:g}] m")
        lines += [f"clear t={s.t_s:.1f} s: {key} no longer broken" for key in sorted(self._active - set(now))]
        self._active = set(now)
        return lines
