"""`interior_waypoints = "auto"`: the waypoint count chosen from the route's length and turns.

Why not "as many as possible": every interior waypoint adds three dimensions to the search and an
F3 term, and at a fixed budget the result gets worse past a route's need (measured at 2 s, seeds
1-3, docs/algorithms.md: a 35 km diagonal through 30 threats 186,665 / 186,132 / 188,132 /
196,053 with 14 / 20 / 28 / 40 waypoints; a 20 km wall with a gap 111,894 with 10, 115,924 with
20). What a route needs: waypoints to follow it over the terrain, about one per 2.5 km, and to
turn around what stands on the straight line, about one per two keep-outs it meets (a detour
around a cylinder takes two or three turns shared with its neighbours). So the count is

    ceil(length / 2.5 km) + ceil(keep-outs on the line / 2), within [AUTO_MIN, AUTO_MAX_WAYPOINTS]

with the length of the straight start-goal line in metres and "on the line" meaning within a
threat's R + D + S (where it costs) or a no-fly polygon's D.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..cost.geometry import segment_distances
from ..world.scenario import AUTO_MAX_WAYPOINTS, Scenario
from ..world.choices import TerrainFrame

AUTO_MIN = 6
LEG_M = 2500.0  # metres of route per waypoint


def metres_per_unit(scenario: Scenario) -> float:
    """Planning-frame units in metres: 1 in the metric frame, the DEM's cell in the pixel frame."""
    t = scenario.terrain
    return float(np.mean(t.cell_size_m)) if t.frame == TerrainFrame.PIXEL else 1.0


def keep_outs_on_line(scenario: Scenario) -> int:
    """Threats whose R + D + S and no-fly polygons whose D the straight start-goal leg meets."""
    line = np.stack([scenario.start, scenario.goal])
    lim = scenario.limits
    d = segment_distances(line, scenario.threats.centers)[0]
    count = int((d <= scenario.threats.radii + lim.drone_size_m + lim.danger_distance_m).sum())
    if scenario.keep_outs:
        from shapely.geometry import LineString, Polygon

        leg = LineString(line[:, :2])
        count += sum(Polygon(ring).distance(leg) <= lim.drone_size_m for ring in scenario.keep_outs)
    return count


def auto_waypoints(scenario: Scenario) -> int:
    """The count `interior_waypoints = "auto"` stands for (module docstring)."""
    length_m = float(np.hypot(*(scenario.goal[:2] - scenario.start[:2]))) * metres_per_unit(scenario)
    n = math.ceil(length_m / LEG_M) + math.ceil(keep_outs_on_line(scenario) / 2)
    return int(min(max(n, AUTO_MIN), AUTO_MAX_WAYPOINTS))


def resolve_waypoints(scenario: Scenario) -> Scenario:
    """The scenario with its waypoint count chosen, if it asked for "auto"; else itself."""
    if not scenario.waypoints_auto:
        return scenario
    return dataclasses.replace(scenario, n_waypoints=auto_waypoints(scenario), waypoints_auto=False)
