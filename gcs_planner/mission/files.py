"""Mission files: QGC WPL 110 `.waypoints`, QGroundControl `.plan` and GeoJSON, read and written.

Readers refuse malformed files with one line naming the file, the line or item and the field;
writers are atomic. What an item *is* lives in `mission.items`; this module only moves items in
and out of the formats other ground stations read.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Callable, Sequence

from pyproj import Geod

from ..errors import InputError
from ..fsutil import atomic_write_text
from .validate import check_item_fields
from .items import (CMD_DO_CHANGE_SPEED, CMD_NAV_FENCE_CIRCLE_EXCLUSION, CMD_NAV_FENCE_CIRCLE_INCLUSION,
                    CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    CMD_NAV_RALLY_POINT, CMD_NAV_WAYPOINT, FENCE_CIRCLES, FENCE_POLYGONS, FRAME_GLOBAL,
                    FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_TERRAIN_ALT, GLOBAL_FRAMES, MISSION_TYPE_FENCE,
                    MISSION_TYPE_RALLY, SPEED_TYPE_CLIMB, AltFrame, Mission, MissionItem, coordinate_scale,
                    home_item, plain_frame)

__all__ = [
    "waypoints_text",
    "write_waypoints",
    "parse_waypoints",
    "plan_dict",
    "write_plan",
    "parse_plan",
    "geojson_dict",
    "write_geojson",
    "write_mission",
    "read_mission",
]

# QGroundControl's AltitudeMode per frame (1 relative, 2 AMSL, 4 terrain frame).
_QGC_ALT_MODE = {FRAME_GLOBAL: 2, FRAME_GLOBAL_RELATIVE_ALT: 1, FRAME_GLOBAL_TERRAIN_ALT: 4}
_QGC_FIRMWARE_ARDUPILOT = 3
_QGC_VEHICLE_QUADROTOR = 2
# QGC's defaults for a plan that sets no speed (its editor estimates flight time from them)
QGC_CRUISE_M_S = 15.0
QGC_HOVER_M_S = 5.0
# ----------------------------------------------------------------------------- .waypoints

_WPL_HEADER = "QGC WPL 110"


def _num(v: float) -> str:
    """Shortest text that parses back to the same float (params, altitudes); NaN as .NET and
    Mission Planner spell it, which Python's float() (MAVProxy, pymavlink) also reads."""
    return repr(float(v)) if not math.isnan(v) else "NaN"


def _xy_text(value: int, frame: int) -> str:
    scale = coordinate_scale(frame)
    return f"{value / scale:.7f}" if scale == 1e7 else _num(value / scale)


def waypoints_text(items: Sequence[MissionItem]) -> str:
    """QGC WPL 110 text: one tab-separated line per item, global frames in float spelling."""
    lines = [_WPL_HEADER]
    for it in items:
        frame = plain_frame(it.frame)
        lines.append("\t".join([
            str(it.seq), str(it.current), str(frame), str(it.command),
            *(_num(p) for p in it.params), _xy_text(it.x, frame), _xy_text(it.y, frame),
            _num(it.z), str(it.autocontinue)]))
    return "\n".join(lines) + "\n"


def write_waypoints(path: str | os.PathLike, mission: Mission) -> None:
    """Write the mission list (fence and rally are not part of QGC WPL) atomically."""
    atomic_write_text(path, waypoints_text(mission.items))


def parse_waypoints(text: str, source: str | os.PathLike = "<text>") -> Mission:
    """Read QGC WPL 110 (also 100/120 headers, spaces or tabs) into a Mission, frames as 0/3/10."""
    lines = text.splitlines()
    if not lines or not lines[0].strip().startswith("QGC WPL"):
        raise InputError(source, "line 1", "not a QGC WPL file (expected header 'QGC WPL 110')")
    items = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 12:
            raise InputError(source, f"line {number}", f"expected 12 tab-separated fields, got {len(fields)}")
        try:
            seq, current, frame, command = (int(f) for f in fields[:4])
            p1, p2, p3, p4, fx, fy, z = (float(f) for f in fields[4:11])
            autocontinue = int(float(fields[11]))
        except (ValueError, OverflowError) as exc:
            raise InputError(source, f"line {number}", f"not a number ({exc})") from None
        check_item_fields(source, f"line {number}", frame=frame, command=command, params=(p1, p2, p3, p4), x=fx, y=fy,
                          z=z, seq=seq, current=current, autocontinue=autocontinue)
        scale = coordinate_scale(frame)
        items.append(MissionItem(seq, plain_frame(frame), command, current, autocontinue,
                                 p1, p2, p3, p4, round(fx * scale), round(fy * scale), z))
    for expected, it in enumerate(items):
        if it.seq != expected:
            raise InputError(source, f"item {expected}", f"sequence number {it.seq}, expected {expected}")
    return Mission(tuple(items))


# ----------------------------------------------------------------------------- .plan


def _deg(v: int) -> float:
    return round(v / 1e7, 7)


def _plan_param(v: float) -> float | None:
    return None if math.isnan(v) else v


def _plan_item(it: MissionItem) -> dict[str, Any]:
    frame = plain_frame(it.frame)
    scale = coordinate_scale(frame)
    return {
        "AMSLAltAboveTerrain": None,
        "Altitude": it.z,
        "AltitudeMode": _QGC_ALT_MODE.get(frame, 1),
        "autoContinue": bool(it.autocontinue),
        "command": it.command,
        "doJumpId": it.seq,
        "frame": frame,
        "params": [*(_plan_param(p) for p in it.params), round(it.x / scale, 7), round(it.y / scale, 7), it.z],
        "type": "SimpleItem",
    }


def _plan_fence(fence: Sequence[MissionItem]) -> dict[str, Any]:
    circles, polygons, vertices = [], [], []
    for it in fence:
        if it.command in FENCE_CIRCLES:
            circles.append({"circle": {"center": [_deg(it.x), _deg(it.y)], "radius": it.param1},
                            "inclusion": it.command == CMD_NAV_FENCE_CIRCLE_INCLUSION, "version": 1})
        elif it.command in FENCE_POLYGONS:
            vertices.append([_deg(it.x), _deg(it.y)])
            if len(vertices) == int(it.param1):
                polygons.append({"inclusion": it.command == CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                                 "polygon": vertices, "version": 1})
                vertices = []
    return {"circles": circles, "polygons": polygons, "version": 2}


def _plan_speed(items: Sequence[MissionItem]) -> float | None:
    """The first horizontal DO_CHANGE_SPEED of the mission (QGC shows it as the plan's speed)."""
    return next((it.param2 for it in items if it.command == CMD_DO_CHANGE_SPEED and it.param1 < SPEED_TYPE_CLIMB
                 and it.param2 > 0), None)


def plan_dict(mission: Mission) -> dict[str, Any]:
    """The QGroundControl plan document: item 0 (home, by the convention of every Mission) becomes
    plannedHomePosition, the rest items; cruise/hover speed from the mission's DO_CHANGE_SPEED."""
    home = mission.items[0] if mission.items else MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT)
    speed = _plan_speed(mission.items)
    return {
        "fileType": "Plan",
        "geoFence": _plan_fence(mission.fence),
        "groundStation": "gcs-planner",
        "mission": {
            "cruiseSpeed": QGC_CRUISE_M_S if speed is None else speed,
            "firmwareType": _QGC_FIRMWARE_ARDUPILOT,
            "hoverSpeed": QGC_HOVER_M_S if speed is None else speed,
            "items": [_plan_item(it) for it in mission.items[1:]],
            "plannedHomePosition": [_deg(home.x), _deg(home.y), home.z],
            "vehicleType": _QGC_VEHICLE_QUADROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": [[_deg(it.x), _deg(it.y), it.z] for it in mission.rally], "version": 2},
        "version": 1,
    }


def write_plan(path: str | os.PathLike, mission: Mission) -> None:
    atomic_write_text(path, json.dumps(plan_dict(mission), indent=4, allow_nan=False) + "\n")


def _fence_from_plan(fence: dict[str, Any], source: str | os.PathLike) -> list[MissionItem]:
    """geoFence polygons then circles, as MAVLink fence items (QGC uploads them in this order)."""
    out: list[MissionItem] = []
    for k, poly in enumerate(fence.get("polygons", [])):
        vertices = poly.get("polygon", [])
        command = CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if poly.get("inclusion", True) else CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
        if len(vertices) < 3:
            raise InputError(source, f"geoFence.polygons[{k}]", "a polygon needs at least 3 vertices")
        for lat, lon in vertices:
            check_item_fields(source, f"geoFence.polygons[{k}]", frame=FRAME_GLOBAL, command=command, params=(), x=lat, y=lon, z=0.0)
            out.append(MissionItem.at(len(out), command, lat, lon, 0.0, frame=FRAME_GLOBAL,
                                      params=(len(vertices),), mission_type=MISSION_TYPE_FENCE))
    for k, circle in enumerate(fence.get("circles", [])):
        try:
            (lat, lon), radius = circle["circle"]["center"], float(circle["circle"]["radius"])
        except (KeyError, TypeError, ValueError):
            raise InputError(source, f"geoFence.circles[{k}]", "expected circle.center [lat, lon] and circle.radius") from None
        command = CMD_NAV_FENCE_CIRCLE_INCLUSION if circle.get("inclusion", True) else CMD_NAV_FENCE_CIRCLE_EXCLUSION
        check_item_fields(source, f"geoFence.circles[{k}]", frame=FRAME_GLOBAL, command=command, params=(radius,), x=lat, y=lon, z=0.0)
        out.append(MissionItem.at(len(out), command, lat, lon, 0.0, frame=FRAME_GLOBAL,
                                  params=(radius,), mission_type=MISSION_TYPE_FENCE))
    return out


def _item_from_plan(seq: int, raw: dict[str, Any], where: str, source: str | os.PathLike) -> MissionItem:
    if raw.get("type") != "SimpleItem":
        raise InputError(source, where, f"item type {raw.get('type')!r} is not supported (only SimpleItem; "
                         "re-save the plan with complex items converted to waypoints)")
    try:
        frame, command = int(raw["frame"]), int(raw["command"])
        params = [math.nan if p is None else float(p) for p in raw["params"]]
    except (KeyError, TypeError, ValueError):
        raise InputError(source, where, "expected integer frame and command and a params array") from None
    if len(params) != 7:
        raise InputError(source, f"{where}.params", f"expected 7 params, got {len(params)}")
    check_item_fields(source, where, frame=frame, command=command, params=params[:4], x=params[4], y=params[5], z=params[6])
    scale = coordinate_scale(frame)
    return MissionItem(seq, plain_frame(frame), command, 0, int(bool(raw.get("autoContinue", True))),
                       *params[:4], round(params[4] * scale), round(params[5] * scale), params[6])


def parse_plan(text: str, source: str | os.PathLike = "<text>") -> Mission:
    """Read a QGroundControl plan: plannedHomePosition becomes item 0 (frame GLOBAL, AMSL)."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(source, f"line {exc.lineno}", f"invalid JSON ({exc.msg})") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise InputError(source, "fileType", "not a QGroundControl plan (fileType must be 'Plan')")
    mission = doc.get("mission")
    if not isinstance(mission, dict) or not isinstance(mission.get("items"), list):
        raise InputError(source, "mission.items", "missing or not a list")
    try:
        lat, lon, alt = (float(v) for v in mission["plannedHomePosition"])
    except (KeyError, TypeError, ValueError):
        raise InputError(source, "mission.plannedHomePosition", "expected [lat, lon, alt]") from None
    check_item_fields(source, "mission.plannedHomePosition", frame=FRAME_GLOBAL, command=CMD_NAV_WAYPOINT, params=(), x=lat, y=lon, z=alt)
    items = [home_item(lat, lon, alt)]
    for k, raw in enumerate(mission["items"]):
        items.append(_item_from_plan(len(items), raw if isinstance(raw, dict) else {}, f"mission.items[{k}]", source))
    points = doc.get("rallyPoints", {}).get("points", [])
    for i, p in enumerate(points):
        check_item_fields(source, f"rallyPoints.points[{i}]", frame=FRAME_GLOBAL_RELATIVE_ALT, command=CMD_NAV_RALLY_POINT, params=(), x=p[0], y=p[1], z=p[2])
    rally = [MissionItem.at(i, CMD_NAV_RALLY_POINT, *p, mission_type=MISSION_TYPE_RALLY) for i, p in enumerate(points)]
    return Mission(tuple(items), tuple(_fence_from_plan(doc.get("geoFence", {}), source)), tuple(rally))


# ----------------------------------------------------------------------------- .geojson

_GEOD = Geod(ellps="WGS84")
CIRCLE_VERTICES = 72  # a 5-degree step: smooth at any zoom GIS users draw a fence at
Ground = Callable[[float, float], float]  # (lat, lon) -> terrain height AMSL


def ring_area(ring: Sequence[Sequence[float]]) -> float:
    """Signed shoelace area of a [lon, lat] ring: positive when counter-clockwise."""
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0, *_), (x1, y1, *_) in zip(ring, [*ring[1:], ring[0]]))


def exterior_ring(ring: Sequence[Sequence[float]]) -> list[list[float]]:
    """A closed, counter-clockwise ring: an exterior ring as RFC 7946 section 3.1.6 orders it."""
    open_ring = [list(p) for p in ring]
    if len(open_ring) > 1 and open_ring[0] == open_ring[-1]:
        open_ring.pop()
    if ring_area(open_ring) < 0:
        open_ring.reverse()
    return open_ring + open_ring[:1]


def geodesic_circle(lat: float, lon: float, radius_m: float, vertices: int = CIRCLE_VERTICES) -> list[list[float]]:
    """The exterior ring of a circle on the WGS84 ellipsoid, `vertices` points at `radius_m`."""
    azimuths = [360.0 * k / vertices for k in range(vertices)]
    lons, lats, _ = _GEOD.fwd([lon] * vertices, [lat] * vertices, azimuths, [radius_m] * vertices)
    return exterior_ring([[round(x, 7), round(y, 7)] for x, y in zip(lons, lats)])


def _amsl(it: MissionItem, home_amsl: float | None, ground: Ground | None) -> float | None:
    """The item's altitude in metres AMSL, or None where the mission alone cannot tell."""
    frame = AltFrame.of_mav(it.frame)
    if frame is None or (frame is AltFrame.RELATIVE and home_amsl is None) or (frame is AltFrame.TERRAIN and ground is None):
        return None
    return frame.to_amsl(it.z, home_amsl=home_amsl if home_amsl is not None else 0.0,
                         ground_amsl=ground(_deg(it.x), _deg(it.y)) if frame is AltFrame.TERRAIN else 0.0)


def _position(it: MissionItem, amsl: float | None) -> list[float]:
    xy = [_deg(it.y), _deg(it.x)]
    return xy if amsl is None else [*xy, round(amsl, 3)]


def _json_params(it: MissionItem) -> list[float | None]:
    return [_plan_param(p) for p in it.params]


def _point(it: MissionItem, kind: str, amsl: float | None) -> dict[str, Any]:
    frame = plain_frame(it.frame)
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": _position(it, amsl)},
            "properties": {"kind": kind, "seq": it.seq, "command": it.command, "frame": frame,
                           "params": _json_params(it), "altitude_m": it.z,
                           "altitude_frame": str(AltFrame.of_mav(frame) or "other"), "altitude_amsl_m": amsl}}


def _polygon(ring: list[list[float]], properties: dict[str, Any]) -> dict[str, Any]:
    return {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]}, "properties": properties}


def geojson_dict(mission: Mission, *, ground: Ground | None = None, threats: Sequence[Any] = ()) -> dict[str, Any]:
    """An RFC 7946 FeatureCollection; every z is metres AMSL (the mission frame's altitude is kept
    in `altitude_m`). Relative altitudes are converted through item 0 (home, AMSL); terrain-frame
    ones through `ground` (the DEM), and left 2-D without it.

    Features: the route LineString (when at least 2 items have a position), a Point per positioned
    item, fence circles as geodesic Polygons (`radius_m` = the fence radius), fence polygons with
    counter-clockwise rings, threats (objects with lat, lon, radius_m R, keep_out_m R + D) as
    geodesic Polygons of radius R, and rally Points.
    """
    home_amsl = mission.items[0].z if mission.items and plain_frame(mission.items[0].frame) == FRAME_GLOBAL else None
    positioned = [(it, _amsl(it, home_amsl, ground)) for it in mission.items
                  if it.frame in GLOBAL_FRAMES and (it.x or it.y)]
    features: list[dict[str, Any]] = []
    if len(positioned) >= 2:
        three_d = all(a is not None for _, a in positioned)  # one LineString, one dimension
        features.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": [
            _position(it, a if three_d else None) for it, a in positioned]},
            "properties": {"kind": "route", "items": len(mission.items), "z": "metres AMSL" if three_d else None}})
    features += [_point(it, "home" if it.seq == 0 else "item", a) for it, a in positioned]
    plan_fence = _plan_fence(mission.fence)
    for c in plan_fence["circles"]:
        (lat, lon), radius = c["circle"]["center"], c["circle"]["radius"]
        features.append(_polygon(geodesic_circle(lat, lon, radius),
                                 {"kind": "fence_circle", "radius_m": radius, "inclusion": c["inclusion"]}))
    for p in plan_fence["polygons"]:
        features.append(_polygon(exterior_ring([[lon, lat] for lat, lon in p["polygon"]]),
                                 {"kind": "fence_polygon", "inclusion": p["inclusion"]}))
    for k, t in enumerate(threats):
        features.append(_polygon(geodesic_circle(t.lat, t.lon, t.radius_m),
                                 {"kind": "threat", "index": k, "radius_m": t.radius_m, "keep_out_m": t.keep_out_m}))
    features += [_point(it, "rally", _amsl(it, home_amsl, ground)) for it in mission.rally]
    return {"type": "FeatureCollection", "features": features}


def write_geojson(path: str | os.PathLike, mission: Mission, *, ground: Ground | None = None,
                  threats: Sequence[Any] = ()) -> None:
    text = json.dumps(geojson_dict(mission, ground=ground, threats=threats), indent=2, allow_nan=False)
    atomic_write_text(path, text + "\n")


# ----------------------------------------------------------------------------- dispatch

_WRITERS = {".waypoints": write_waypoints, ".plan": write_plan, ".geojson": write_geojson}
_PARSERS = {".waypoints": parse_waypoints, ".plan": parse_plan}


def write_mission(path: str | os.PathLike, mission: Mission) -> None:
    """Write by extension: .waypoints, .plan or .geojson."""
    writer = _WRITERS.get(Path(path).suffix.lower())
    if writer is None:
        raise InputError(path, None, f"unknown mission format (use one of {', '.join(_WRITERS)})")
    writer(path, mission)


def read_mission(path: str | os.PathLike) -> Mission:
    """Read a `.waypoints` or `.plan` file, or a plan output folder (its `mission.plan`, else
    its `mission.waypoints`)."""
    p = Path(path)
    if p.is_dir():
        found = next((p / n for n in ("mission.plan", "mission.waypoints") if (p / n).is_file()), None)
        if found is None:
            raise InputError(p, None, "folder holds neither mission.plan nor mission.waypoints")
        p = found
    parser = _PARSERS.get(p.suffix.lower())
    if parser is None:
        raise InputError(p, None, "unknown mission format (expected .waypoints, .plan or a plan folder)")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(p, None, f"cannot read ({exc.__class__.__name__}: {getattr(exc, 'strerror', None) or exc})") from None
    try:
        return parser(text, p)
    except (TypeError, ValueError, AttributeError, KeyError, IndexError) as exc:
        # the parsers name the usual mistakes themselves; this catches the shapes they do not
        # expect (a null where a list belongs, NaN coordinates), so no file ever gives a traceback
        raise InputError(p, None, f"malformed {p.suffix} file ({exc.__class__.__name__}: {exc})") from None
