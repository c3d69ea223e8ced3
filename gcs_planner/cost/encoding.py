"""Decision vector <-> waypoints.

A decision vector holds, for each of the n interior waypoints, an offset (dx, dy, dh) from a
base point, laid out as (n, 3) row-major. Two bases are offered (`[optimizer] encoding`):

* ``line-offset`` (default): the base is the evenly spaced point on the straight start->goal
  line at mid-band height, so the origin of the decision space is the direct path. R*WOA's
  inertia term w*x* pulls every update toward the origin (DESIGN §3); this makes that pull
  mean "straighter, better centred" instead of "toward the map's corner".
* ``absolute``: the base is (0, 0, 0), so the vector holds the waypoints' own (x, y, h): the
  paper's literal reading, kept to measure what the choice is worth (docs/results-maps.md).

With the scenario's `approach` point (replanning in flight) the decoded path is
``[approach, start, w1..wn, goal]``: the approach is a fixed point like start and goal, so every
cost term and `checks.path.check_path` see the junction leg into `start` and the turn at `start`
as an interior leg and turn; the decision vector is the same n interior waypoints either way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..world.choices import Encoding
from ..world.scenario import Scenario


@dataclass(frozen=True)
class WaypointEncoding:
    kind: str
    start: np.ndarray  # (3,) x, y, h
    goal: np.ndarray  # (3,)
    base: np.ndarray  # (n, 3) the waypoints the origin of the decision space stands for
    lower: np.ndarray  # (3n,) bounds that keep waypoints in the area and the band
    upper: np.ndarray  # (3n,)
    approach: np.ndarray | None = None  # (3,) the fixed point flown from into start, or None

    @classmethod
    def from_scenario(cls, scenario: Scenario, kind: str = "line-offset") -> "WaypointEncoding":
        if kind not in tuple(Encoding):
            raise ValueError(f"unknown encoding {kind!r}; expected one of {', '.join(Encoding)}")
        n = scenario.n_waypoints
        base = np.zeros((n, 3))
        if kind == "line-offset":
            frac = np.arange(1, n + 1)[:, None] / (n + 1)
            base[:, :2] = scenario.start[:2] + frac * (scenario.goal[:2] - scenario.start[:2])
            base[:, 2] = scenario.limits.h_mid_m
        x_min, x_max, y_min, y_max = scenario.area
        lo = np.array([x_min, y_min, scenario.limits.h_min_m]) - base
        hi = np.array([x_max, y_max, scenario.limits.h_max_m]) - base
        approach = None if scenario.approach is None else np.array(scenario.approach, dtype=float)
        return cls(kind, scenario.start.copy(), scenario.goal.copy(), base, lo.reshape(-1), hi.reshape(-1), approach)

    @property
    def dim(self) -> int:
        return self.base.size

    def decode(self, X: np.ndarray) -> np.ndarray:
        """(..., 3n) decision vectors -> (..., n + 2, 3) waypoints with start and goal, or
        (..., n + 3, 3) with the approach point first when there is one."""
        X = np.asarray(X, dtype=float)
        lead = X.shape[:-1]
        first = 0 if self.approach is None else 1
        W = np.empty((*lead, first + self.base.shape[0] + 2, 3))
        if self.approach is not None:
            W[..., 0, :] = self.approach
        W[..., first, :] = self.start
        W[..., -1, :] = self.goal
        W[..., first + 1:-1, :] = self.base + X.reshape(*lead, *self.base.shape)
        return W

    def encode(self, W: np.ndarray) -> np.ndarray:
        """(..., n + 2, 3) waypoints start..goal, or (..., n + 3, 3) approach..goal, -> (..., 3n)
        decision vectors: the n points before the goal (the fixed points dropped). Seeders build
        start->goal paths; a decoded path carries the approach too; both encode alike."""
        W = np.asarray(W, dtype=float)
        n = self.base.shape[0]
        return (W[..., -n - 1:-1, :] - self.base).reshape(*W.shape[:-2], -1)
