"""A path as its mission stores it: what the planner returns, so that the gate checks that very path.

Why: MAVLink stores a waypoint's latitude and longitude as int32 degrees x 1e7 (`MissionItem.at`),
so the mission of a path W flies W moved by up to ~8 mm. The planner keeps that far from every
limit (`cost.margin.GateMargin`), and then hands back the stored positions themselves: the cost,
the path checks, `path.json` and the mission all describe the same points, and rebuilding the
mission from them gives the same integers again. Heights above terrain are kept, so the mission's
altitudes are computed from the stored positions' own ground.
"""

from __future__ import annotations

import numpy as np

from ..mission.items import CMD_NAV_WAYPOINT, MissionItem
from ..world.scenario import Scenario


def as_stored(scenario: Scenario, W: np.ndarray) -> np.ndarray:
    """W (N, 3) with each point's (x, y) replaced by where its mission item puts it; W itself
    without a georeference (such a scenario becomes no mission)."""
    ref = scenario.georef
    W = np.array(W, dtype=float)
    if ref is None:
        return W
    lat, lon = ref.to_wgs84(W[:, 0], W[:, 1])
    for j in range(len(W)):
        item = MissionItem.at(j, CMD_NAV_WAYPOINT, float(lat[j]), float(lon[j]), 0.0)
        # one point at a time, as the gate reads each item back (checks.mission)
        x, y = ref.from_wgs84(np.array([item.lat]), np.array([item.lon]))
        W[j, :2] = float(x[0]), float(y[0])
    return W
