"""A planned path (and the scenario's threats) as MAVLink mission items in WGS84.

Sequence, as ArduPilot and QGroundControl expect it: seq 0 home (on the ground under the
start; ArduPilot overwrites it with the real home), NAV_TAKEOFF to the start's altitude, one
NAV_WAYPOINT per path point (start and goal included), then NAV_LAND at the goal or
NAV_RETURN_TO_LAUNCH. Threat cylinders become NAV_FENCE_CIRCLE_EXCLUSION fence items, no-fly
polygons NAV_FENCE_POLYGON_VERTEX_EXCLUSION vertices (inclusion fences ..._INCLUSION), polygons first.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..world.georef import GeoReference
from .items import (CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
                    CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, CMD_NAV_LAND, CMD_NAV_RETURN_TO_LAUNCH,
                    CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT,
                    FRAME_GLOBAL_TERRAIN_ALT_INT, MISSION_TYPE_FENCE, Mission, MissionItem, home_item)
from ..world.scenario import Scenario

ALT_FRAMES = {"amsl": FRAME_GLOBAL_INT, "relative": FRAME_GLOBAL_RELATIVE_ALT_INT, "terrain": FRAME_GLOBAL_TERRAIN_ALT_INT}
FINISHES = ("land", "rtl")


def georeference(scenario: Scenario) -> GeoReference:
    if scenario.georef is None:
        raise InputError(
            scenario.source, "geo",
            "the scenario has no georeference: add [geo] origin_lat/origin_lon or use a DEM with a CRS",
        )
    return scenario.georef


def path_to_mission(scenario: Scenario, W: np.ndarray, *, alt_frame: str = "relative", finish: str = "land",
                    with_fence: bool = True) -> Mission:
    """Mission items for path W (N, 3) of (x, y, h).

    Altitudes per `alt_frame`: "amsl" = terrain + h; "relative" = terrain + h - home, home
    being the ground under the start; "terrain" = h itself (the vehicle then follows its own
    terrain data, which may differ from this DEM).
    """
    if alt_frame not in ALT_FRAMES:
        raise InputError(None, "alt_frame", f"unknown value {alt_frame!r}; expected one of {', '.join(ALT_FRAMES)}")
    if finish not in FINISHES:
        raise InputError(None, "finish", f"unknown value {finish!r}; expected one of {', '.join(FINISHES)}")
    ref = georeference(scenario)
    W = np.asarray(W, dtype=float)
    ground = scenario.terrain.height(W[:, 0], W[:, 1], scenario.cost.terrain_sampling)
    lat, lon = ref.to_wgs84(W[:, 0], W[:, 1])
    home_alt = float(ground[0])
    alt = {"amsl": ground + W[:, 2], "relative": ground + W[:, 2] - home_alt, "terrain": W[:, 2]}[alt_frame]
    frame = ALT_FRAMES[alt_frame]

    items = [home_item(float(lat[0]), float(lon[0]), home_alt)]
    items.append(MissionItem.at(1, CMD_NAV_TAKEOFF, float(lat[0]), float(lon[0]), float(alt[0]), frame=frame))
    for la, lo, a in zip(lat, lon, alt):
        items.append(MissionItem.at(len(items), CMD_NAV_WAYPOINT, float(la), float(lo), float(a), frame=frame))
    if finish == "land":
        items.append(MissionItem.at(len(items), CMD_NAV_LAND, float(lat[-1]), float(lon[-1]), 0.0, frame=frame))
    else:
        items.append(MissionItem(seq=len(items), frame=frame, command=CMD_NAV_RETURN_TO_LAUNCH))
    fence = fence_items_from_scenario(scenario) if with_fence else []
    return Mission(items=tuple(items), fence=tuple(fence))


def fence_items_from_scenario(scenario: Scenario) -> list[MissionItem]:
    """One exclusion circle per threat, radius R + D in metres (what the planner keeps out of).

    In the paper's pixel frame a radius is in pixels; it is scaled by the DEM's cell size so
    that the fence covers the same cells on the ground as the cylinder does in the model.
    """
    ref = georeference(scenario)
    t = scenario.threats
    lat, lon = ref.to_wgs84(t.centers[:, 0], t.centers[:, 1])
    scale = float(np.mean(scenario.terrain.cell_size_m)) if scenario.terrain.frame == "pixel" else 1.0
    radius = (t.radii + scenario.limits.drone_size_m) * scale
    polygons = polygon_fence_items(scenario, ref)  # first, in QGroundControl's upload order
    return polygons + [
        MissionItem.at(len(polygons) + i, CMD_NAV_FENCE_CIRCLE_EXCLUSION, float(la), float(lo), 0.0,
                       frame=FRAME_GLOBAL_INT, params=(float(r),), mission_type=MISSION_TYPE_FENCE)
        for i, (la, lo, r) in enumerate(zip(lat, lon, radius))
    ]


def polygon_fence_items(scenario: Scenario, ref: GeoReference) -> list[MissionItem]:
    """Inclusion fences, then no-fly polygons, as vertex items (param1 = the polygon's vertex count).

    The polygons are the scenario's own, not widened by D: the planner keeps D from them, and
    the vehicle's fence margin is its own setting (FENCE_MARGIN / GF_...).
    """
    items: list[MissionItem] = []
    for command, rings in ((CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, scenario.inclusions),
                           (CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, scenario.keep_outs)):
        for ring in rings:
            lat, lon = ref.to_wgs84(ring[:, 0], ring[:, 1])
            for la, lo in zip(lat, lon):
                items.append(MissionItem.at(len(items), command, float(la), float(lo), 0.0,
                                            frame=FRAME_GLOBAL_INT, params=(float(len(ring)),),
                                            mission_type=MISSION_TYPE_FENCE))
    return items
