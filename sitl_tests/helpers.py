"""Shared pieces of the integration tests: plan-like missions and fast link settings.

Every link here uses short timeouts: loopback answers in well under a millisecond.
"""

from __future__ import annotations

import subprocess
import threading

from gcs_planner import mission as m

FAST = {"item_timeout": 0.05, "retries": 10, "connect_timeout": 5.0}
TRANSPORTS = ["udpin:127.0.0.1:0", "tcpin:127.0.0.1:0"]


def plan_mission(waypoints: int = 12, start: tuple[float, float] = (47.3977419, 8.5455938)) -> tuple[m.MissionItem, ...]:
    """What the planner produces: home, takeoff, waypoints with 7-decimal positions, land."""
    lat0, lon0 = start
    items = [m.home_item(lat0, lon0, 488.0),
             m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, lat0, lon0, 30.0, params=(15.0,))]
    for k in range(waypoints):
        items.append(m.MissionItem.at(len(items), m.CMD_NAV_WAYPOINT, lat0 + 1.234567e-4 * (k + 1),
                                      lon0 - 7.654321e-5 * (k + 1), 35.0 + 0.25 * k, params=(0.0, 2.0)))  # float32-exact
    items.append(m.MissionItem.at(len(items), m.CMD_NAV_LAND, lat0 + 0.002, lon0 - 0.001, 0.0))
    return tuple(items)


def fence_circles() -> tuple[m.MissionItem, ...]:
    """Two exclusion circles, as mission_build makes from threat cylinders."""
    return tuple(m.MissionItem.at(i, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, lat, lon, 0.0, frame=m.FRAME_GLOBAL,
                                  params=(radius,), mission_type=m.MISSION_TYPE_FENCE)
                 for i, (lat, lon, radius) in enumerate([(47.3990001, 8.5470001, 35.5), (47.3960009, 8.5440009, 80.0)]))


class Lines:
    """A running process's stdout and stderr, read by threads: `wait_for(text)` blocks until a
    stderr line holds the text (or the process has ended), `finish(timeout)` waits for the end
    and returns (stdout, stderr). Events, not sleeps: the waits hold on a loaded machine."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        self.lines: list[str] = []
        self.ended = False
        self._out: list[str] = []
        self._cond = threading.Condition()
        self._threads = [threading.Thread(target=self._read_err, daemon=True),
                         threading.Thread(target=lambda: self._out.append(proc.stdout.read()), daemon=True)]
        for thread in self._threads:
            thread.start()

    def _read_err(self) -> None:
        for line in self.proc.stderr:
            with self._cond:
                self.lines.append(line.rstrip("\n"))
                self._cond.notify_all()
        with self._cond:
            self.ended = True
            self._cond.notify_all()

    def wait_for(self, text: str, timeout: float) -> None:
        seen = lambda: any(text in line for line in self.lines)  # noqa: E731
        with self._cond:
            self._cond.wait_for(lambda: seen() or self.ended, timeout)
            assert seen(), f"{text!r} never came within {timeout:g} s:\n" + "\n".join(self.lines[-20:])

    def finish(self, timeout: float) -> tuple[str, str]:
        self.proc.wait(timeout=timeout)
        for thread in self._threads:
            thread.join(timeout=30)
        return "".join(self._out), self.text()

    def text(self) -> str:
        with self._cond:
            return "\n".join(self.lines)
