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
MAX_ZONE_FILE_BYTES = 64 << 20  # 64 MiB: a million-vertex GeoJSON is ~40 MB; beyond this is a bomb, not a fence
MAX_ZONE_RADIUS_M = 1e6  # as a threat's radius (docs/scenario.md, "Ranges")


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
        raise InputError(path, "no_fly", "no such no-fly file (or not a regular file)")
    size = path.stat().st_size
    if size > MAX_ZONE_FILE_BYTES:
        raise InputError(path, "no_fly", f"the file is {size / 2**20:.0f} MiB, more than the "
                         f"{MAX_ZONE_FILE_BYTES >> 20} MiB a zone file may hold")
    suffix = path.suffix.lower()
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(path, "no_fly", "not a UTF-8 text file") from None
    if suffix == ".kml":
        zones = _from_kml(path, text)
    elif suffix in (".plan", ".geojson", ".json"):
        try:
            doc = json.loads(text, object_pairs_hook=_unique_keys(path))
        except json.JSONDecodeError as exc:
            raise InputError(path, None, f"not valid JSON: {exc}") from None
        except RecursionError:
            raise InputError(path, None, "not valid JSON: nested too deeply") from None
        except ValueError:  # Python's int() refuses a 4,300-digit literal: no zone has such a number
            raise InputError(path, None, "not valid JSON: an integer of more than 4300 digits") from None
        zones = _from_plan(path, doc) if suffix == ".plan" else _from_geojson(path, doc)
    else:
        raise InputError(path, "no_fly", f"unknown no-fly format {suffix!r}; expected .plan, .geojson, .json or .kml")
    if not zones:
        raise InputError(path, "no_fly", "holds no circle or polygon zone")
    return zones


# ----- strict JSON fields: a zone file that says something ambiguous is refused, never guessed ----
def _unique_keys(path: Path):
    """json's object hook refusing a key given twice: `{"inclusion": true, "inclusion": false}`
    would otherwise mean whichever came last, silently."""

    def hook(pairs: list[tuple[str, object]]) -> dict:
        seen: dict = {}
        for key, value in pairs:
            if key in seen:
                raise InputError(path, key, "given twice in one object; a zone file must say one thing")
            seen[key] = value
        return seen

    return hook


def _kind(value: object) -> str:
    return "null" if value is None else {bool: "a boolean", str: "a string", list: "a list", dict: "an object"}.get(
        type(value), "a number" if isinstance(value, (int, float)) else type(value).__name__)


def _object(path: Path, where: str, value: object) -> dict:
    if not isinstance(value, dict):
        raise InputError(path, where, f"must be an object, got {_kind(value)} {_short(value)}")
    return value


def _list(path: Path, where: str, value: object) -> list:
    if not isinstance(value, list):
        raise InputError(path, where, f"must be a list, got {_kind(value)} {_short(value)}")
    return value


def _short(value: object) -> str:
    text = json.dumps(value) if not isinstance(value, float) or np.isfinite(value) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _inclusion(path: Path, where: str, holder: dict) -> bool:
    """The `inclusion` flag: a JSON boolean, false when absent. `"false"` (a string) read as
    Python truth turned a 20 km exclusion into the only place allowed (issue 21)."""
    value = holder.get("inclusion", False)
    if not isinstance(value, bool):
        raise InputError(path, f"{where}.inclusion", f"must be true or false (a JSON boolean), got {_kind(value)} "
                         f"{_short(value)}")
    return value


def _number(path: Path, where: str, value: object) -> float:
    if not is_finite_number(value):
        raise InputError(path, where, f"must be a finite number, got {_kind(value)} {_short(value)}")
    return float(value)


def _lat_lon(path: Path, where: str, lat: object, lon: object) -> tuple[float, float]:
    lat_, lon_ = _number(path, where, lat), _number(path, where, lon)
    if abs(lat_) > 90 or abs(lon_) > 180:
        raise InputError(path, where, f"latitude must be within [-90, 90] and longitude within [-180, 180], "
                         f"got {lat_!r}, {lon_!r}")
    return lat_, lon_


def _radius(path: Path, where: str, value: object) -> float:
    r = _number(path, where, value)
    if not 0 < r <= MAX_ZONE_RADIUS_M:
        raise InputError(path, where, f"must be a radius in metres in (0, {MAX_ZONE_RADIUS_M:g}], got {r!r}")
    return r


def _polygon(path: Path, where: str, lat_lon: list[tuple[float, float]], inclusion: bool) -> Zone:
    """A polygon from checked (lat, lon) vertices (closing vertex optional), checked to be a simple ring."""
    from shapely.geometry import Polygon

    pts = np.array(lat_lon, dtype=float).reshape(-1, 2)
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise InputError(path, where, f"a polygon needs at least 3 vertices, got {len(pts)}")
    ring = Polygon(pts[:, ::-1])
    if not ring.is_valid or ring.area == 0:
        from shapely.validation import explain_validity

        raise InputError(path, where, f"the polygon is not a simple ring ({explain_validity(ring)}); a fence must not cross itself")
    return Zone("polygon", inclusion, pts[:, 0], pts[:, 1], 0.0, where)


def _circle(path: Path, where: str, lat: float, lon: float, radius: float, inclusion: bool) -> Zone:
    return Zone("circle", inclusion, np.array([lat]), np.array([lon]), radius, where)


def _pairs(path: Path, where: str, value: object, *, order: str) -> list[tuple[float, float]]:
    """A ring's vertices as (lat, lon): QGC writes [lat, lon] pairs, GeoJSON [lon, lat(, alt)] positions."""
    vertices = _list(path, where, value)
    out = []
    for i, v in enumerate(vertices):
        w = f"{where}[{i}]"
        allowed = (2,) if order == "lat,lon" else (2, 3)
        if not isinstance(v, list) or len(v) not in allowed:
            raise InputError(path, w, f"a vertex must be [{order}{', alt' if 3 in allowed else ''}] numbers, got "
                             f"{_kind(v)} {_short(v)}")
        if len(v) == 3:
            _number(path, w, v[2])  # an altitude, unused, but not a string or NaN either
        out.append(_lat_lon(path, w, *(v[:2] if order == "lat,lon" else (v[1], v[0]))))
    return out


def _from_plan(path: Path, doc) -> list[Zone]:
    """QGroundControl's `geoFence` (version 2): polygons [[lat, lon], ...] and circles {center, radius}."""
    doc = _object(path, "plan", doc)
    if "geoFence" not in doc:
        raise InputError(path, "geoFence", "the plan has no geofence (no polygons or circles)")
    fence = _object(path, "geoFence", doc["geoFence"])
    polygons = _list(path, "geoFence.polygons", fence.get("polygons", []))
    circles = _list(path, "geoFence.circles", fence.get("circles", []))
    if not (polygons or circles):
        raise InputError(path, "geoFence", "the plan has no geofence (no polygons or circles)")
    zones = []
    for k, poly in enumerate(polygons):
        where = f"geoFence.polygons[{k}]"
        poly = _object(path, where, poly)
        if "polygon" not in poly:
            raise InputError(path, f"{where}.polygon", "missing: a fence polygon needs its [[lat, lon], ...] vertices")
        inclusion = _inclusion(path, where, poly)
        zones.append(_polygon(path, where, _pairs(path, f"{where}.polygon", poly["polygon"], order="lat,lon"), inclusion))
    for k, entry in enumerate(circles):
        where = f"geoFence.circles[{k}]"
        entry = _object(path, where, entry)
        inclusion = _inclusion(path, where, entry)
        circle = _object(path, f"{where}.circle", entry.get("circle"))
        center = circle.get("center")
        if not isinstance(center, list) or len(center) != 2:
            raise InputError(path, f"{where}.circle.center", f"must be [lat, lon], got {_kind(center)} {_short(center)}")
        lat, lon = _lat_lon(path, f"{where}.circle.center", *center)
        radius = _radius(path, f"{where}.circle.radius", circle.get("radius"))
        zones.append(_circle(path, where, lat, lon, radius, inclusion))
    return zones


def _from_geojson(path: Path, doc) -> list[Zone]:
    """Polygon / MultiPolygon features (outer rings; holes refused) and Point features with a radius."""
    doc = _object(path, "GeoJSON", doc)
    kind = doc.get("type")
    if kind == "FeatureCollection":
        features = [(f"features[{i}]", f) for i, f in enumerate(_list(path, "features", doc.get("features", [])))]
    elif kind == "Feature":
        features = [("feature", doc)]
    elif kind in ("Polygon", "MultiPolygon", "Point"):
        features = [("geometry", {"type": "Feature", "geometry": doc, "properties": {}})]
    else:
        raise InputError(path, "type", f"not a GeoJSON FeatureCollection, Feature or Polygon/MultiPolygon/Point "
                         f"geometry, got type {_short(kind)}")
    zones = []
    for where, feature in features:
        feature = _object(path, where, feature)
        if feature.get("type") != "Feature":
            raise InputError(path, f"{where}.type", f"must be \"Feature\", got {_short(feature.get('type'))}")
        props = feature.get("properties")
        props = {} if props is None else _object(path, f"{where}.properties", props)  # RFC 7946: an object or null
        geom = _object(path, f"{where}.geometry", feature.get("geometry"))
        kind, coords = geom.get("type"), geom.get("coordinates")
        inclusion = _inclusion(path, f"{where}.properties", props)
        given = [k for k in RADIUS_KEYS if k in props]
        if kind == "Point":
            if not given:
                raise InputError(path, where, "a Point no-fly zone needs a radius_m property (metres)")
            if len(given) > 1:
                raise InputError(path, f"{where}.properties", "gives both radius_m and radius; give one")
            radius = _radius(path, f"{where}.properties.{given[0]}", props[given[0]])
            (lat, lon), = _pairs(path, f"{where}.geometry.coordinates", [coords], order="lon,lat")
            zones.append(_circle(path, where, lat, lon, radius, inclusion))
        elif kind in ("Polygon", "MultiPolygon"):
            if given:
                raise InputError(path, f"{where}.properties.{given[0]}", f"a radius belongs to a Point, not a {kind}")
            polygons = [coords] if kind == "Polygon" else _list(path, f"{where}.geometry.coordinates", coords)
            for j, rings in enumerate(polygons):
                w = where if kind == "Polygon" else f"{where}.coordinates[{j}]"
                rings = _list(path, f"{w}.geometry.coordinates" if kind == "Polygon" else w, rings)
                if not rings:
                    raise InputError(path, w, "a polygon needs an outer ring")
                if len(rings) > 1:
                    raise InputError(path, w, "polygons with holes are not supported; draw the keep-out without holes")
                zones.append(_polygon(path, w, _pairs(path, f"{w}.ring", rings[0], order="lon,lat"), inclusion))
        else:
            raise InputError(path, where, f"a {kind} is not a zone; no-fly zones are Polygon, MultiPolygon or Point with radius_m")
    return zones


def _from_kml(path: Path, text: str) -> list[Zone]:
    """Every <Polygon>'s outer boundary (lon,lat[,alt] tuples); <Point>s are not zones in KML."""
    if "<!DOCTYPE" in text or "<!ENTITY" in text:  # KML needs neither; entities are how XML bombs expand
        raise InputError(path, None, "a DOCTYPE or ENTITY declaration is not KML; refused (entity expansion)")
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
        if len(coords) != 1:
            raise InputError(path, where, "needs exactly one outerBoundaryIs/LinearRing/coordinates")
        pts = []
        for i, t in enumerate(coords[0].split()):
            parts = t.split(",")
            try:
                values = [] if "_" in t else [float(v) for v in parts]  # Python's float takes 1_0; KML's numbers do not
            except ValueError:
                values = []
            if len(values) not in (2, 3):
                raise InputError(path, f"{where}.coordinates[{i}]", f"must be lon,lat[,alt] numbers, got {t[:40]!r}")
            if len(values) == 3:
                _number(path, f"{where}.coordinates[{i}]", values[2])
            pts.append(_lat_lon(path, f"{where}.coordinates[{i}]", values[1], values[0]))
        zones.append(_polygon(path, where, pts, False))
    return zones
