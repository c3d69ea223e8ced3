"""No-fly zones from the operator's tools: QGroundControl `.plan` geofences, GeoJSON, KML.

Everything is read into WGS84 `Zone`s (a circle: centre + radius in metres; a polygon: its
vertices) flagged exclusion or inclusion, as QGroundControl and ArduPilot/PX4 fences mean them.
The loader then places them in the planning frame: exclusion circles become threat cylinders,
exclusion polygons hard keep-outs, inclusion zones bound the search. Every malformed file is
one `InputError` naming the file, the feature and the reason.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..values import is_finite_number

RADIUS_KEYS = ("radius_m", "radius")  # a GeoJSON Point's radius property, as our own geojson writer and QGC name it


@dataclass(frozen=True)
class Zone:
    kind: str  # "circle" or "polygon"
    inclusion: bool
    lat: np.ndarray  # circle: (1,) centre; polygon: (M,) vertices, ring not repeated
    lon: np.ndarray
    radius_m: float  # circles only (0 for polygons)
    where: str  # the feature's place in its file, for error messages ("features[2]")


def read_zones(path: str | Path) -> list[Zone]:
    """Every zone in a `.plan`, `.geojson`/`.json` or `.kml` file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "no_fly", "no such no-fly file")
    suffix = path.suffix.lower()
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(path, "no_fly", "not a UTF-8 text file") from None
    if suffix == ".kml":
        zones = _from_kml(path, text)
    elif suffix in (".plan", ".geojson", ".json"):
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(path, None, f"not valid JSON: {exc}") from None
        zones = _from_plan(path, doc) if suffix == ".plan" else _from_geojson(path, doc)
    else:
        raise InputError(path, "no_fly", f"unknown no-fly format {suffix!r}; expected .plan, .geojson, .json or .kml")
    if not zones:
        raise InputError(path, "no_fly", "holds no circle or polygon zone")
    return zones


def _polygon(path: Path, where: str, lat_lon: list, inclusion: bool) -> Zone:
    """A polygon from [[lat, lon], ...] (closing vertex optional), checked to be a simple ring."""
    from shapely.geometry import Polygon

    if not isinstance(lat_lon, list) or not all(
        isinstance(v, (list, tuple)) and len(v) >= 2 and is_finite_number(v[0]) and is_finite_number(v[1]) for v in lat_lon
    ):
        raise InputError(path, where, "vertices must be [lat, lon] pairs of numbers")
    pts = np.array([[float(v[0]), float(v[1])] for v in lat_lon])
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise InputError(path, where, f"a polygon needs at least 3 vertices, got {len(pts)}")
    if (np.abs(pts[:, 0]) > 90).any() or (np.abs(pts[:, 1]) > 180).any():
        raise InputError(path, where, "latitude must be within [-90, 90] and longitude within [-180, 180]")
    ring = Polygon(pts[:, ::-1])
    if not ring.is_valid or ring.area == 0:
        from shapely.validation import explain_validity

        raise InputError(path, where, f"the polygon is not a simple ring ({explain_validity(ring)}); a fence must not cross itself")
    return Zone("polygon", inclusion, pts[:, 0], pts[:, 1], 0.0, where)


def _circle(path: Path, where: str, lat, lon, radius, inclusion: bool) -> Zone:
    if not (is_finite_number(lat) and is_finite_number(lon)) or abs(lat) > 90 or abs(lon) > 180:
        raise InputError(path, where, f"centre must be a latitude/longitude, got {lat!r}, {lon!r}")
    if not is_finite_number(radius) or radius <= 0:
        raise InputError(path, where, f"radius must be a positive number of metres, got {radius!r}")
    return Zone("circle", inclusion, np.array([float(lat)]), np.array([float(lon)]), float(radius), where)


def _from_plan(path: Path, doc) -> list[Zone]:
    """QGroundControl's `geoFence` (version 2): polygons [[lat, lon], ...] and circles {center, radius}."""
    fence = doc.get("geoFence") if isinstance(doc, dict) else None
    if not isinstance(fence, dict) or not (fence.get("polygons") or fence.get("circles")):
        raise InputError(path, "geoFence", "the plan has no geofence (no polygons or circles)")
    zones = []
    for k, poly in enumerate(fence.get("polygons") or []):
        where = f"geoFence.polygons[{k}]"
        if not isinstance(poly, dict):
            raise InputError(path, where, "must be an object")
        zones.append(_polygon(path, where, poly.get("polygon"), bool(poly.get("inclusion", False))))
    for k, entry in enumerate(fence.get("circles") or []):
        where = f"geoFence.circles[{k}]"
        circle = entry.get("circle") if isinstance(entry, dict) else None
        center = circle.get("center") if isinstance(circle, dict) else None
        if not isinstance(center, list) or len(center) < 2:
            raise InputError(path, where, "needs circle.center [lat, lon] and circle.radius")
        zones.append(_circle(path, where, center[0], center[1], circle.get("radius"), bool(entry.get("inclusion", False))))
    return zones


def _from_geojson(path: Path, doc) -> list[Zone]:
    """Polygon / MultiPolygon features (outer rings; holes refused) and Point features with a radius."""
    if not isinstance(doc, dict):
        raise InputError(path, None, "not a GeoJSON object")
    if doc.get("type") == "FeatureCollection":
        features = [(f"features[{i}]", f) for i, f in enumerate(doc.get("features") or [])]
    elif doc.get("type") == "Feature":
        features = [("feature", doc)]
    else:
        features = [("geometry", {"type": "Feature", "geometry": doc, "properties": {}})]
    zones = []
    for where, feature in features:
        geom = feature.get("geometry") if isinstance(feature, dict) else None
        props = (feature.get("properties") or {}) if isinstance(feature, dict) else {}
        if not isinstance(geom, dict):
            raise InputError(path, where, "a feature needs a geometry")
        kind, coords = geom.get("type"), geom.get("coordinates")
        inclusion = bool(props.get("inclusion", False))
        if kind == "Point":
            radius = next((props[k] for k in RADIUS_KEYS if k in props), None)
            if radius is None:
                raise InputError(path, where, "a Point no-fly zone needs a radius_m property (metres)")
            if not isinstance(coords, list) or len(coords) < 2:
                raise InputError(path, where, "Point coordinates must be [lon, lat]")
            zones.append(_circle(path, where, coords[1], coords[0], radius, inclusion))
        elif kind in ("Polygon", "MultiPolygon"):
            polygons = [coords] if kind == "Polygon" else (coords or [])
            for j, rings in enumerate(polygons):
                w = where if kind == "Polygon" else f"{where}.coordinates[{j}]"
                if not isinstance(rings, list) or not rings:
                    raise InputError(path, w, "a polygon needs an outer ring")
                if len(rings) > 1:
                    raise InputError(path, w, "polygons with holes are not supported; draw the keep-out without holes")
                ring = rings[0] if isinstance(rings[0], list) else []
                zones.append(_polygon(path, w, [[v[1], v[0]] if isinstance(v, list) and len(v) >= 2 else v for v in ring],
                                      inclusion))
        else:
            raise InputError(path, where, f"a {kind} is not a zone; no-fly zones are Polygon, MultiPolygon or Point with radius_m")
    return zones


def _from_kml(path: Path, text: str) -> list[Zone]:
    """Every <Polygon>'s outer boundary (lon,lat[,alt] tuples); <Point>s are not zones in KML."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(path, None, f"not valid KML/XML: {exc}") from None
    zones = []
    polygons = [el for el in root.iter() if el.tag.rsplit("}", 1)[-1] == "Polygon"]
    for k, poly in enumerate(polygons):
        where = f"Polygon[{k}]"
        outer = [el for el in poly.iter() if el.tag.rsplit("}", 1)[-1] == "outerBoundaryIs"]
        inner = [el for el in poly.iter() if el.tag.rsplit("}", 1)[-1] == "innerBoundaryIs"]
        if inner:
            raise InputError(path, where, "polygons with holes are not supported; draw the keep-out without holes")
        coords = [el.text or "" for o in outer for el in o.iter() if el.tag.rsplit("}", 1)[-1] == "coordinates"]
        if not coords:
            raise InputError(path, where, "needs outerBoundaryIs/LinearRing/coordinates")
        try:
            pts = [[float(t.split(",")[1]), float(t.split(",")[0])] for t in coords[0].split()]
        except (IndexError, ValueError):
            raise InputError(path, where, "coordinates must be lon,lat[,alt] tuples") from None
        zones.append(_polygon(path, where, pts, False))
    return zones
