"""A planned path (and the scenario's threats) as MAVLink mission items in WGS84.

Sequence, as ArduPilot and QGroundControl expect it: seq 0 home (on the ground under the
start; ArduPilot overwrites it with the real home, and the link leaves it out for PX4),
NAV_TAKEOFF to the start's altitude, DO_CHANGE_SPEED items when the scenario sets speeds, one
NAV_WAYPOINT per path point (start and goal included), then NAV_LAND at the goal or
NAV_RETURN_TO_LAUNCH. Threat cylinders become NAV_FENCE_CIRCLE_EXCLUSION fence items, no-fly
polygons NAV_FENCE_POLYGON_VERTEX_EXCLUSION vertices (inclusion fences ..._INCLUSION), polygons first.

The waypoint at the start repeats the takeoff position on purpose: a copter's NAV_TAKEOFF
climbs where the vehicle stands (ArduPilot ignores its lat/lon), so the vehicle may be metres
from the checked start; the waypoint brings it there before leg 0, which is what was checked.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from ..world.georef import GeoReference
from ..world.scenario import Scenario
from .items import (CMD_DO_CHANGE_SPEED, CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
                    CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, CMD_NAV_LAND, CMD_NAV_RETURN_TO_LAUNCH,
                    CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT, FRAME_GLOBAL, FRAME_MISSION, MISSION_TYPE_FENCE,
                    SPEED_TYPE_CLIMB, SPEED_TYPE_GROUND, YAW_UNCHANGED, AltFrame, Mission, MissionItem, home_item,
                    parse_choice)
from .route import georeference, ground_amsl  # noqa: F401  (ground_amsl: re-exported for the plan's GeoJSON)


class Finish(StrEnum):
    """How a planned mission ends at the goal."""

    LAND = "land"  # NAV_LAND at the goal
    RTL = "rtl"  # NAV_RETURN_TO_LAUNCH


ALT_FRAMES = tuple(AltFrame)  # the choices, in the order the CLI lists them
FINISHES = tuple(Finish)
_NAV_PARAMS = (0.0, 0.0, 0.0, YAW_UNCHANGED)  # no hold time, default radius, keep the yaw mode


@dataclass(frozen=True)
class ThreatCircle:
    """A threat cylinder in WGS84, for GIS: radius R, and R + D, what the fence keeps out."""

    lat: float
    lon: float
    radius_m: float
    keep_out_m: float


def path_to_mission(scenario: Scenario, W: np.ndarray, *, alt_frame: AltFrame | str = AltFrame.RELATIVE,
                    finish: Finish | str = Finish.LAND, with_fence: bool = True) -> Mission:
    """Mission items for path W (N, 3) of (x, y, h).

    Altitudes per `alt_frame`: "amsl" = terrain + h; "relative" = terrain + h - home, home
    being the ground under the start; "terrain" = h itself (the vehicle then follows its own
    terrain data, which may differ from this DEM). The landing item is the ground under the
    goal in the same frame: goal ground AMSL, goal ground - home, or 0 above terrain. Both
    choices take the enum or its name (InputError naming the field for any other value).
    """
    alt_frame = AltFrame.parse(alt_frame, "alt_frame")
    finish = parse_choice(Finish, finish, "finish")
    ref = georeference(scenario)
    W = np.asarray(W, dtype=float)
    ground = scenario.terrain.height(W[:, 0], W[:, 1], scenario.cost.terrain_sampling)
    lat, lon = ref.to_wgs84(W[:, 0], W[:, 1])
    home_alt = float(ground[0])
    datum = {AltFrame.AMSL: 0.0, AltFrame.RELATIVE: home_alt, AltFrame.TERRAIN: None}[alt_frame]
    # AMSL minus the frame's datum; above terrain, the datum is the ground under each point
    alt = W[:, 2] if datum is None else ground + W[:, 2] - datum
    land_alt = 0.0 if datum is None else float(ground[-1]) - datum
    frame = alt_frame.mav_frame

    items = [home_item(float(lat[0]), float(lon[0]), home_alt)]
    items.append(MissionItem.at(1, CMD_NAV_TAKEOFF, float(lat[0]), float(lon[0]), float(alt[0]), frame=frame,
                                params=_NAV_PARAMS))
    items += speed_items(len(items), scenario)
    for la, lo, a in zip(lat, lon, alt):
        items.append(MissionItem.at(len(items), CMD_NAV_WAYPOINT, float(la), float(lo), float(a), frame=frame,
                                    params=_NAV_PARAMS))
    if finish is Finish.LAND:
        items.append(MissionItem.at(len(items), CMD_NAV_LAND, float(lat[-1]), float(lon[-1]), land_alt, frame=frame,
                                    params=_NAV_PARAMS))
    else:
        items.append(MissionItem(seq=len(items), frame=FRAME_MISSION, command=CMD_NAV_RETURN_TO_LAUNCH))
    fence = fence_items_from_scenario(scenario) if with_fence else []
    return Mission(items=tuple(items), fence=tuple(fence))


def speed_items(seq: int, scenario: Scenario) -> list[MissionItem]:
    """DO_CHANGE_SPEED for each speed the scenario sets (none: the vehicle keeps its own)."""
    v = scenario.vehicle
    wanted = [(SPEED_TYPE_GROUND, v.cruise_m_s), (SPEED_TYPE_CLIMB, v.climb_m_s)]
    # param3 -1: throttle unchanged (MAVLink); no position, so the MISSION frame
    return [MissionItem(seq=seq + k, frame=FRAME_MISSION, command=CMD_DO_CHANGE_SPEED, param1=float(kind),
                        param2=float(speed), param3=-1.0)
            for k, (kind, speed) in enumerate((kind, s) for kind, s in wanted if s is not None)]


def _threat_scale(scenario: Scenario) -> float:
    """Metres per model unit: the DEM's cell size in the paper's pixel frame, else 1."""
    return float(np.mean(scenario.terrain.cell_size_m)) if scenario.terrain.frame == "pixel" else 1.0


def threat_circles(scenario: Scenario) -> list[ThreatCircle]:
    """Each threat's centre in WGS84 with R and R + D in metres (for GeoJSON)."""
    t = scenario.threats
    lat, lon = georeference(scenario).to_wgs84(t.centers[:, 0], t.centers[:, 1])
    scale = _threat_scale(scenario)
    return [ThreatCircle(float(la), float(lo), float(r * scale), float((r + scenario.limits.drone_size_m) * scale))
            for la, lo, r in zip(lat, lon, t.radii)]


def fence_items_from_scenario(scenario: Scenario) -> list[MissionItem]:
    """One exclusion circle per threat, radius R + D in metres (what the planner keeps out of).

    In the paper's pixel frame a radius is in pixels; it is scaled by the DEM's cell size so
    that the fence covers the same cells on the ground as the cylinder does in the model.
    """
    polygons = polygon_fence_items(scenario, georeference(scenario))  # first, in QGroundControl's upload order
    return polygons + [
        MissionItem.at(len(polygons) + i, CMD_NAV_FENCE_CIRCLE_EXCLUSION, c.lat, c.lon, 0.0, frame=FRAME_GLOBAL,
                       params=(c.keep_out_m,), mission_type=MISSION_TYPE_FENCE)
        for i, c in enumerate(threat_circles(scenario))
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
                                            frame=FRAME_GLOBAL, params=(float(len(ring)),),
                                            mission_type=MISSION_TYPE_FENCE))
    return items
