"""Decision vector <-> waypoints.

A decision vector holds, for each of the n interior waypoints, its offset (dx, dy) from the
evenly spaced point on the straight start->goal line and its offset dh from the middle of the
altitude band, laid out as (n, 3) row-major. The origin of the decision space is therefore
the direct path at mid-band height: R*WOA's inertia term w*x* pulls every update toward the
origin, and this makes that pull mean "straighter, better centred" instead of "toward the
map's corner" (DESIGN §3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scenario import Scenario


@dataclass(frozen=True)
class LineOffsetEncoding:
    start: np.ndarray  # (3,) x, y, h
    goal: np.ndarray  # (3,)
    base: np.ndarray  # (n, 3) the origin's waypoints: points on the line at mid-band height
    lower: np.ndarray  # (3n,) bounds that keep waypoints in the area and the band
    upper: np.ndarray  # (3n,)

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> "LineOffsetEncoding":
        n = scenario.n_waypoints
        frac = np.arange(1, n + 1)[:, None] / (n + 1)
        base = np.empty((n, 3))
        base[:, :2] = scenario.start[:2] + frac * (scenario.goal[:2] - scenario.start[:2])
        base[:, 2] = scenario.limits.h_mid_m
        x_min, x_max, y_min, y_max = scenario.area
        lo = np.array([x_min, y_min, scenario.limits.h_min_m]) - base
        hi = np.array([x_max, y_max, scenario.limits.h_max_m]) - base
        return cls(scenario.start.copy(), scenario.goal.copy(), base, lo.reshape(-1), hi.reshape(-1))

    @property
    def dim(self) -> int:
        return self.base.size

    def decode(self, X: np.ndarray) -> np.ndarray:
        """(..., 3n) decision vectors -> (..., n + 2, 3) waypoints with start and goal."""
        X = np.asarray(X, dtype=float)
        lead = X.shape[:-1]
        W = np.empty((*lead, self.base.shape[0] + 2, 3))
        W[..., 0, :] = self.start
        W[..., -1, :] = self.goal
        W[..., 1:-1, :] = self.base + X.reshape(*lead, *self.base.shape)
        return W

    def encode(self, W: np.ndarray) -> np.ndarray:
        """(..., n + 2, 3) waypoints -> (..., 3n) decision vectors (start and goal dropped)."""
        W = np.asarray(W, dtype=float)
        return (W[..., 1:-1, :] - self.base).reshape(*W.shape[:-2], -1)
