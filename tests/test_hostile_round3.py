"""Hostile input, round three (issue 21): files, rasters and links that lie.

Every hostile input is built here, in tmp_path, and run through the real CLI (in-process
`gcs_planner.cli.main`, where a traceback would escape and fail the test, or `python -m
gcs_planner` where the process itself matters) or the core function. Each refusal is exit 2 (1
for an unreachable goal) and one line naming the file, the field and the reason, and nothing is
written.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.data import scenario_path
from gcs_planner.errors import GoalUnreachable, InputError
from gcs_planner.world.loader import load_scenario
from test_hostile_inputs import assert_refused, run

RIDGE = scenario_path("ridge_nofly")
SQUARE = [[-84.30, 36.55], [-84.29, 36.55], [-84.29, 36.56], [-84.30, 36.56], [-84.30, 36.55]]  # lon, lat


def _cli(*argv: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *argv], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def _feature(props, geometry=None) -> dict:
    return {"type": "Feature", "properties": props, "geometry": geometry or {"type": "Polygon", "coordinates": [SQUARE]}}


def _collection(*features) -> dict:
    return {"type": "FeatureCollection", "features": list(features)}


def _plan_fence(polygons=(), circles=()) -> dict:
    return {"fileType": "Plan", "version": 1, "geoFence": {"version": 2, "polygons": list(polygons), "circles": list(circles)}}


SQUARE_LATLON = [[lat, lon] for lon, lat in SQUARE[:-1]]
CIRCLE = {"circle": {"center": [36.555, -84.295], "radius": 300.0}, "inclusion": False, "version": 1}


# ----- safety: every field of every zone file typed strictly -----------------------------------
ZONE_CASES = {
    # GeoJSON: the flag that turned an exclusion into the only place allowed, and its cousins
    "inclusion a string": (".geojson", _collection(_feature({"inclusion": "false"})),
                           "features[0].properties.inclusion", "must be true or false (a JSON boolean), got a string"),
    "inclusion a number": (".geojson", _collection(_feature({"inclusion": 0})),
                           "features[0].properties.inclusion", "got a number 0"),
    "inclusion null": (".geojson", _collection(_feature({"inclusion": None})),
                       "features[0].properties.inclusion", "got null"),
    "properties a list": (".geojson", _collection(_feature(["inclusion", False])),
                          "features[0].properties", "must be an object, got a list"),
    "properties a string": (".geojson", _collection(_feature("no-fly")), "features[0].properties",
                            "must be an object, got a string"),
    "inclusion given twice": (".geojson", None, "inclusion", "given twice in one object"),
    "features not a list": (".geojson", {"type": "FeatureCollection", "features": {"0": _feature({})}},
                            "features", "must be a list, got an object"),
    "feature a string": (".geojson", _collection("polygon"), "features[0]", "must be an object, got a string"),
    "feature of another type": (".geojson", _collection({**_feature({}), "type": "Zone"}), "features[0].type",
                                'must be "Feature"'),
    "geometry missing": (".geojson", _collection({"type": "Feature", "properties": {}}), "features[0].geometry",
                         "must be an object, got null"),
    "radius a string": (".geojson", _collection(_feature({"radius_m": "600"}, {"type": "Point", "coordinates": [-84.29, 36.55]})),
                        "features[0].properties.radius_m", "must be a finite number, got a string"),
    "radius a boolean": (".geojson", _collection(_feature({"radius": True}, {"type": "Point", "coordinates": [-84.29, 36.55]})),
                         "features[0].properties.radius", "must be a finite number, got a boolean"),
    "radius negative": (".geojson", _collection(_feature({"radius_m": -5}, {"type": "Point", "coordinates": [-84.29, 36.55]})),
                        "features[0].properties.radius_m", "must be a radius in metres in (0, 1e+06], got -5.0"),
    "radius beyond range": (".geojson", _collection(_feature({"radius_m": 2e6}, {"type": "Point", "coordinates": [-84.29, 36.55]})),
                            "features[0].properties.radius_m", "in (0, 1e+06]"),
    "two radii": (".geojson", _collection(_feature({"radius_m": 5, "radius": 6}, {"type": "Point", "coordinates": [-84.29, 36.55]})),
                  "features[0].properties", "gives both radius_m and radius"),
    "radius on a polygon": (".geojson", _collection(_feature({"radius_m": 50})), "features[0].properties.radius_m",
                            "a radius belongs to a Point"),
    "vertex a string": (".geojson", _collection(_feature({}, {"type": "Polygon", "coordinates": [[*SQUARE[:2], "36.5,-84.2", *SQUARE[2:]]]})),
                        "features[0].ring[2]", "a vertex must be [lon,lat, alt] numbers, got a string"),
    "vertex NaN": (".geojson", None, "features[0].ring[1]", "must be a finite number, got a number nan"),
    "vertex latitude 95": (".geojson", _collection(_feature({}, {"type": "Polygon", "coordinates": [[[-84.3, 95.0], *SQUARE[1:]]]})),
                           "features[0].ring[0]", "latitude must be within [-90, 90]"),
    "vertex of four numbers": (".geojson", _collection(_feature({}, {"type": "Polygon", "coordinates": [[[-84.3, 36.55, 0, 1], *SQUARE[1:]]]})),
                               "features[0].ring[0]", "a vertex must be"),
    "altitude a string": (".geojson", _collection(_feature({}, {"type": "Polygon", "coordinates": [[[-84.3, 36.55, "high"], *SQUARE[1:]]]})),
                          "features[0].ring[0]", "must be a finite number, got a string"),
    "point of one number": (".geojson", _collection(_feature({"radius_m": 50}, {"type": "Point", "coordinates": [-84.29]})),
                            "features[0].geometry.coordinates[0]", "a vertex must be"),
    "multipolygon not a list": (".geojson", _collection(_feature({}, {"type": "MultiPolygon", "coordinates": "x"})),
                                "features[0].geometry.coordinates", "must be a list, got a string"),
    "not GeoJSON": (".geojson", {"zones": []}, "type", "not a GeoJSON FeatureCollection"),
    # QGroundControl .plan geofences
    "plan polygon inclusion a string": (".plan", _plan_fence([{"polygon": SQUARE_LATLON, "inclusion": "false", "version": 1}]),
                                        "geoFence.polygons[0].inclusion", "must be true or false"),
    "plan circle inclusion a string": (".plan", _plan_fence(circles=[{**CIRCLE, "inclusion": "true"}]),
                                       "geoFence.circles[0].inclusion", "must be true or false"),
    "plan geofence a list": (".plan", {"fileType": "Plan", "geoFence": []}, "geoFence", "must be an object, got a list"),
    "plan polygons an object": (".plan", {"fileType": "Plan", "geoFence": {"polygons": {"a": 1}}}, "geoFence.polygons",
                                "must be a list"),
    "plan polygon entry a list": (".plan", _plan_fence([SQUARE_LATLON]), "geoFence.polygons[0]", "must be an object"),
    "plan polygon without vertices": (".plan", _plan_fence([{"inclusion": False}]), "geoFence.polygons[0].polygon", "missing"),
    "plan vertex of three numbers": (".plan", _plan_fence([{"polygon": [[36.55, -84.30, 5.0], *SQUARE_LATLON[1:]]}]),
                                     "geoFence.polygons[0].polygon[0]", "a vertex must be [lat,lon] numbers"),
    "plan circle radius a string": (".plan", _plan_fence(circles=[{**CIRCLE, "circle": {"center": [36.55, -84.29], "radius": "300"}}]),
                                    "geoFence.circles[0].circle.radius", "must be a finite number, got a string"),
    "plan circle radius zero": (".plan", _plan_fence(circles=[{**CIRCLE, "circle": {"center": [36.55, -84.29], "radius": 0}}]),
                                "geoFence.circles[0].circle.radius", "in (0, 1e+06]"),
    "plan circle centre of three": (".plan", _plan_fence(circles=[{**CIRCLE, "circle": {"center": [36.55, -84.29, 0], "radius": 9}}]),
                                    "geoFence.circles[0].circle.center", "must be [lat, lon]"),
    "plan circle centre a string": (".plan", _plan_fence(circles=[{**CIRCLE, "circle": {"center": ["36.55", -84.29], "radius": 9}}]),
                                    "geoFence.circles[0].circle.center", "must be a finite number, got a string"),
    "plan circle not an object": (".plan", _plan_fence(circles=[{"circle": [36.55, -84.29, 9], "inclusion": False}]),
                                  "geoFence.circles[0].circle", "must be an object, got a list"),
}


def _write_zone(tmp_path: Path, case: str) -> tuple[Path, str, str]:
    suffix, doc, field, reason = ZONE_CASES[case]
    path = tmp_path / f"zones{suffix}"
    if case == "inclusion given twice":
        path.write_text('{"type": "Feature", "properties": {"inclusion": true, "inclusion": false}, '
                        f'"geometry": {{"type": "Polygon", "coordinates": [{json.dumps(SQUARE)}]}}}}')
    elif case == "vertex NaN":
        path.write_text(json.dumps(_collection(_feature({}, {"type": "Polygon", "coordinates": [
            [SQUARE[0], [float("nan"), 36.55], *SQUARE[2:]]]}))))  # json writes NaN, which Python's json reads
    else:
        path.write_text(json.dumps(doc))
    return path, field, reason


@pytest.mark.parametrize("case", sorted(ZONE_CASES))
def test_zone_file_fields_are_typed_strictly(tmp_path, capsys, case):
    """Each malformed field: exit 2 naming the file, the feature's field and the reason, before planning."""
    path, field, reason = _write_zone(tmp_path, case)
    out = tmp_path / "out"
    assert_refused(capsys, ["plan", str(RIDGE), "--no-fly", str(path), "--out", str(out)], 2,
                   f"{path}: {field}", reason)
    assert not out.exists()


def test_a_string_false_never_makes_an_inclusion_and_check_refuses_it_too(tmp_path, capsys):
    """The safety case: `"inclusion": "false"` used to turn this exclusion into the only place
    allowed, and `check` passed a path inside it. The JSON boolean false is an exclusion."""
    zone = tmp_path / "zone.geojson"
    zone.write_text(json.dumps(_collection(_feature({"inclusion": False}))))
    s = load_scenario(RIDGE, no_fly=(zone,))
    assert len(s.keep_outs) == 2 and not s.inclusions  # the shipped polygon and this one, both exclusions
    zone.write_text(json.dumps(_collection(_feature({"inclusion": "false"}))))
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"waypoints": [s.start.tolist(), s.goal.tolist()]}))
    assert_refused(capsys, ["check", str(RIDGE), str(path), "--no-fly", str(zone)], 2,
                   "features[0].properties.inclusion", "must be true or false")


KML_CASES = {
    "a coordinate of words": ("<coordinates>-84.30,36.55 east,north -84.29,36.56 -84.30,36.55</coordinates>",
                              "Polygon[0].coordinates[1]", "must be lon,lat[,alt] numbers"),
    "a coordinate of four numbers": ("<coordinates>-84.30,36.55,0,9 -84.29,36.55 -84.29,36.56</coordinates>",
                                     "Polygon[0].coordinates[0]", "must be lon,lat[,alt] numbers"),
    "latitude 95": ("<coordinates>-84.30,95 -84.29,36.55 -84.29,36.56</coordinates>",
                    "Polygon[0].coordinates[0]", "latitude must be within [-90, 90]"),
    "an infinite altitude": ("<coordinates>-84.30,36.55,inf -84.29,36.55 -84.29,36.56</coordinates>",
                             "Polygon[0].coordinates[0]", "must be a finite number"),
    "a NaN longitude": ("<coordinates>nan,36.55 -84.29,36.55 -84.29,36.56</coordinates>",
                        "Polygon[0].coordinates[0]", "must be a finite number"),
    "an underscore in a number": ("<coordinates>-84.3_0,36.55 -84.29,36.55 -84.29,36.56</coordinates>",
                                  "Polygon[0].coordinates[0]", "must be lon,lat[,alt] numbers"),
    "two boundaries": ("<coordinates>-84.30,36.55 -84.29,36.55 -84.29,36.56</coordinates>"
                       "<coordinates>-84.30,36.55 -84.29,36.55 -84.29,36.56</coordinates>",
                       "Polygon[0]", "needs exactly one outerBoundaryIs"),
}


@pytest.mark.parametrize("case", sorted(KML_CASES))
def test_kml_coordinates_are_typed_strictly(tmp_path, capsys, case):
    coords, field, reason = KML_CASES[case]
    path = tmp_path / "zone.kml"
    path.write_text('<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon><outerBoundaryIs><LinearRing>'
                    f"{coords}</LinearRing></outerBoundaryIs></Polygon></Placemark></kml>")
    assert_refused(capsys, ["plan", str(RIDGE), "--no-fly", str(path), "--out", str(tmp_path / "o")], 2,
                   f"{path}: {field}", reason)


def test_zone_file_bombs_are_refused_before_parsing(tmp_path, capsys):
    """An XML entity bomb (billion laughs) and a file beyond the 64 MiB cap: refused unread."""
    lol = '<!DOCTYPE kml [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]><kml>&b;</kml>'
    bomb = tmp_path / "bomb.kml"
    bomb.write_text(lol)
    assert_refused(capsys, ["plan", str(RIDGE), "--no-fly", str(bomb), "--out", str(tmp_path / "o")], 2,
                   str(bomb), "DOCTYPE or ENTITY declaration")
    huge = tmp_path / "huge.geojson"
    with open(huge, "wb") as fh:  # sparse: 65 MiB on paper, nothing on disk
        fh.truncate(65 << 20)
    assert_refused(capsys, ["plan", str(RIDGE), "--no-fly", str(huge), "--out", str(tmp_path / "o")], 2,
                   f"{huge}: no_fly", "65 MiB, more than the 64 MiB")
    assert not (tmp_path / "o").exists()


JUNK = ["false", "", 0, -1, 1e400, float("nan"), 10**400, True, None, [], {}, [1, 2], {"a": 1}, "36.5", [[0, 0]]]


def _mutations(doc, rng: np.random.Generator, count: int):
    """`count` copies of `doc`, each with one value somewhere in its tree replaced by junk (seeded)."""
    def places(node, path=()):
        yield path
        children = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for key, child in children:
            yield from places(child, (*path, key))

    spots = list(places(doc))[1:]
    for _ in range(count):
        copy = json.loads(json.dumps(doc))
        *parent, last = spots[rng.integers(len(spots))]
        holder = copy
        for key in parent:
            holder = holder[key]
        holder[last] = JUNK[rng.integers(len(JUNK))]
        yield copy


def test_zone_files_fuzzed_give_zones_or_one_input_error(tmp_path):
    """600 seeded one-value mutations of a valid GeoJSON and a valid .plan fence: each either
    loads or is one InputError naming the file; never another exception (a traceback)."""
    from gcs_planner.world.nofly import read_zones

    rng = np.random.default_rng(21)
    valid = {".geojson": _collection(_feature({"inclusion": False, "name": "a"}),
                                     _feature({"radius_m": 50}, {"type": "Point", "coordinates": [-84.29, 36.55]}),
                                     _feature({}, {"type": "MultiPolygon", "coordinates": [[SQUARE]]})),
             ".plan": _plan_fence([{"polygon": SQUARE_LATLON, "inclusion": False, "version": 1}], [CIRCLE])}
    refused = 0
    for suffix, doc in valid.items():
        for k, mutated in enumerate(_mutations(doc, rng, 300)):
            path = tmp_path / f"m{k}{suffix}"
            path.write_text(json.dumps(mutated))
            try:
                zones = read_zones(path)
            except InputError as exc:
                assert str(exc).startswith(str(path)) and "\n" not in str(exc)
                refused += 1
            else:
                assert all(z.kind in ("circle", "polygon") and isinstance(z.inclusion, bool) for z in zones)
    assert refused > 300  # most junk is refused; what loads is typed


def test_scenarios_fuzzed_load_or_give_one_input_error(make_scenario, tmp_path):
    """300 seeded one-value mutations of a scenario (junk where numbers, lists and tables go): each
    loads or is one InputError, never another exception."""
    import tomllib

    from conftest import BASE, to_toml

    rng = np.random.default_rng(3)
    base = json.loads(json.dumps({**BASE, "vehicle": {"cruise_m_s": 5.0}}))
    make_scenario()  # writes flat.npy
    for k, mutated in enumerate(_mutations(base, rng, 300)):
        path = tmp_path / f"m{k}.toml"
        try:
            text = to_toml(mutated)
            tomllib.loads(text)
        except (tomllib.TOMLDecodeError, TypeError, ValueError):
            continue  # not writable as TOML (None, NaN keys): not a scenario a user can give
        path.write_text(text)
        try:
            load_scenario(path)
        except InputError as exc:
            assert "\n" not in str(exc)


# ----- memory and size bombs: every raster sized from its header, read through the area's window --
CELL_DEG = 1.0 / 40_000  # a 40,000 x 40,000 grid over one degree: 2.8 m cells
WEST, NORTH = -85.0, 37.0
RAMP_PER_DEG = 20_000.0  # heights rise 20 m per 0.001 degree of longitude (0.5 m per cell)


def _ramp(lon: np.ndarray) -> np.ndarray:
    return 100.0 + RAMP_PER_DEG * (lon - WEST)


def _sparse_tiff(path: Path, width: int, height: int, west: float, written: tuple[float, float, float, float]) -> None:
    """A tiled sparse GeoTIFF whose header claims width x height cells; only the block under
    `written` (lon_min, lat_min, lon_max, lat_max) holds data, the ramp in longitude."""
    import rasterio
    from rasterio.transform import from_origin
    from rasterio.windows import Window

    with rasterio.open(path, "w", driver="GTiff", width=width, height=height, count=1, dtype="float32",
                       crs="EPSG:4326", transform=from_origin(west, NORTH, CELL_DEG, CELL_DEG), nodata=-9999.0,
                       tiled=True, blockxsize=512, blockysize=512, sparse_ok=True, compress="deflate", predictor=3) as ds:
        c0, c1 = int((written[0] - west) / CELL_DEG), int((written[2] - west) / CELL_DEG)
        r0, r1 = int((NORTH - written[3]) / CELL_DEG), int((NORTH - written[1]) / CELL_DEG)
        lon = west + (np.arange(c0, c1) + 0.5) * CELL_DEG
        ds.write(np.tile(_ramp(lon), (r1 - r0, 1)).astype(np.float32)[None], window=Window(c0, r0, c1 - c0, r1 - r0))


def _raster_scenario(tmp_path: Path, files: str, area: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(f"""
[terrain]
file = {files}
{area}
[route]
start = {{ lat = 36.503, lon = -84.597, agl = 150.0 }}
goal = {{ lat = 36.517, lon = -84.583, agl = 150.0 }}
[limits]
h_min_m = 100.0
h_max_m = 200.0
""")
    return p


AREA = "[area]\nlat = [36.50, 36.52]\nlon = [-84.60, -84.58]\n"
WRITTEN = (-84.61, 36.49, -84.57, 36.53)


def test_a_sparse_40000_square_geotiff_is_refused_by_its_header_and_read_by_its_window(tmp_path, capsys):
    """The 75 KB file that ran `plan` to 4 GiB: without an area it is refused naming its size
    (before a cell is read); with a lat/lon area only the window under it is read, and the
    heights there are the file's (a ramp in longitude, exact under bilinear resampling)."""
    tif = tmp_path / "big.tif"
    _sparse_tiff(tif, 40_000, 40_000, WEST, WRITTEN)
    assert tif.stat().st_size < 2_000_000  # tiny on disk, 40,000 x 40,000 in its header
    scenario = _raster_scenario(tmp_path, '"big.tif"', "")
    assert_refused(capsys, ["plan", str(scenario), "--out", str(tmp_path / "o")], 2, f"{tif}: terrain.file",
                   "the raster is 40,000 x 40,000 cells (1,600,000,000), more than the 50,000,000")
    assert not (tmp_path / "o").exists()
    s = load_scenario(_raster_scenario(tmp_path, '"big.tif"', AREA))
    assert s.terrain.heights.size < 2_000_000  # the window: ~720 x 900 target cells, not 1.6e9
    for point in (s.start, s.goal):
        lat, lon = s.georef.to_wgs84(point[0], point[1])
        assert float(s.terrain.height(point[0], point[1])) == pytest.approx(float(_ramp(lon)), abs=1e-3)


def test_merged_sparse_tiles_are_sized_before_merging(tmp_path, capsys):
    """Two 20,000 x 40,000 tiles side by side: their merge is refused by its size, unless the
    area asks for a window of it; then the window is merged, heights as the file's."""
    _sparse_tiff(tmp_path / "west.tif", 20_000, 40_000, WEST, WRITTEN)
    _sparse_tiff(tmp_path / "east.tif", 20_000, 40_000, WEST + 0.5, (-84.4, 36.4, -84.39, 36.41))
    files = '["west.tif", "east.tif"]'
    assert_refused(capsys, ["plan", str(_raster_scenario(tmp_path, files, "")), "--out", str(tmp_path / "o")], 2,
                   "terrain.file", "the merge of 2 tiles is 40,000 x 40,000 cells")
    s = load_scenario(_raster_scenario(tmp_path, files, AREA))
    lat, lon = s.georef.to_wgs84(s.start[0], s.start[1])
    assert float(s.terrain.height(s.start[0], s.start[1])) == pytest.approx(float(_ramp(lon)), abs=1e-3)


def test_npy_and_odd_rasters_are_sized_and_typed_from_their_header(tmp_path, make_scenario, capsys):
    """A .npy header claiming 40,000 x 40,000 (a sparse file), a 3-D array, a complex-valued
    GeoTIFF: exit 2 naming the file, nothing allocated."""
    import rasterio
    from rasterio.transform import from_origin

    path = tmp_path / "p.json"
    path.write_text(json.dumps({"waypoints": [[10, 10, 150], [210, 10, 150]]}))
    scenario = make_scenario()
    grid = tmp_path / "flat.npy"
    with open(grid, "wb") as fh:
        np.lib.format.write_array_header_1_0(fh, {"descr": "<f8", "fortran_order": False, "shape": (40_000, 40_000)})
        fh.truncate(fh.tell() + 8 * 40_000 * 40_000)  # sparse
    assert_refused(capsys, ["evaluate", str(scenario), str(path)], 2, f"{grid}: terrain.file",
                   "the array is 40,000 x 40,000 cells")
    np.save(grid, np.zeros((3, 301, 301)))
    assert_refused(capsys, ["evaluate", str(scenario), str(path)], 2, f"{grid}: terrain.file", "expected a 2-D grid")
    tif = tmp_path / "complex.tif"
    with rasterio.open(tif, "w", driver="GTiff", width=8, height=8, count=1, dtype="complex64", crs="EPSG:32617",
                       transform=from_origin(500000, 4000000, 10, 10)) as ds:
        ds.write(np.ones((1, 8, 8), dtype=np.complex64))
    assert_refused(capsys, ["plan", str(_raster_scenario(tmp_path, '"complex.tif"', "")), "--out", str(tmp_path / "o")],
                   2, f"{tif}: terrain.file", "band 1 holds complex64 values, not heights")


GEOTRANSFORMS = {  # (a, b, c, d, e, f), CRS, area given?, the refusal
    "zero cell": ((0, 0, -84.61, 0, 0, 36.53), "EPSG:4326", False, "is degenerate (a zero, infinite or NaN cell"),
    "1e300-degree cell": ((1e300, 0, -84.61, 0, -1e300, 36.53), "EPSG:4326", True, "is degenerate"),
    "NaN origin": ((0.001, 0, float("nan"), 0, -0.001, 36.53), "EPSG:4326", True, "is degenerate"),
    "degrees off the globe": ((10.0, 0, -84.61, 0, -10.0, 36.53), "EPSG:4326", False, "is not on the globe (degrees)"),
    "1e150 m cells": ((1e150, 0, 500000, 0, -1e150, 4000000), "EPSG:32617", False, "is not on the globe"),
    "1 mm cells": ((1e-3, 0, 500000, 0, -1e-3, 4000000), "EPSG:32617", False,
                   "cells of 0.001 x 0.001 m are outside [0.01, 1e+06] m"),
    "an origin 1e12 m east": ((30, 0, 1e12, 0, -30, 4000000), "EPSG:32617", False, "is not on the globe"),
}


@pytest.mark.parametrize("case", sorted(GEOTRANSFORMS))
def test_degenerate_geotransforms_are_refused_from_the_header(tmp_path, capsys, case):
    """A zero, NaN or absurd cell size or origin in a raster's header: exit 2 naming the file
    (they were ZeroDivisionError, TransformNotInvertibleError or PROJ's CRSError tracebacks)."""
    import rasterio
    from rasterio.transform import Affine

    coefficients, crs, with_area, reason = GEOTRANSFORMS[case]
    with rasterio.open(tmp_path / "r.tif", "w", driver="GTiff", width=40, height=40, count=1, dtype="float32",
                       crs=crs, transform=Affine(*coefficients)) as ds:
        ds.write(np.full((1, 40, 40), 300, np.float32))
    scenario = _raster_scenario(tmp_path, '"r.tif"', AREA if with_area else "")
    assert_refused(capsys, ["plan", str(scenario), "--out", str(tmp_path / "o")], 2, f"{tmp_path / 'r.tif'}: terrain.file",
                   reason)


# ----- degenerate values: every number that enters has a range, named where it is broken ---------
@pytest.mark.parametrize("value", [1e30, -1e30, 1e9, 12_000.5, -12_000.5, float("inf"), float("-inf")])
def test_heights_beyond_the_documented_range_are_refused_naming_the_cell(make_scenario, tmp_path, capsys, value):
    """±1e30 used to read as 'the path breaks 9 hard limits', 1e9 planned with altitudes that lose
    30 m in float32: now exit 2 naming the DEM, the cell and the value."""
    terrain = np.zeros((301, 301))
    terrain[200, 37] = value  # one cell under the area: row 200, column 37
    scenario = make_scenario(terrain=terrain)
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"waypoints": [[10, 10, 150], [210, 10, 150]]}))
    assert_refused(capsys, ["evaluate", str(scenario), str(path)], 2, "flat.npy: elevation",
                   "1 cells under the flight area hold heights outside [-12000, 12000] m AMSL",
                   f"first at row 200, column 37: {value:g}")


def test_heights_at_the_range_limits_are_flown(make_scenario, tmp_path, capsys):
    terrain = np.zeros((301, 301))
    terrain[200, 37], terrain[10, 10] = 12_000.0, -12_000.0
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"waypoints": [[10, 10, 150], [210, 10, 150]]}))
    code, lines = run(capsys, "evaluate", str(make_scenario(terrain=terrain)), str(path))
    assert code in (0, 1) and not any("error" in line for line in lines)


@pytest.mark.parametrize("home, reason", [
    ("nan,nan,nan", "latitude must be a finite number in [-90, 90], got nan"),
    ("91,200,0", "latitude must be a finite number in [-90, 90], got 91.0"),
    ("47,200,0", "longitude must be a finite number in [-180, 180], got 200.0"),
    ("47,8,inf", "altitude must be a finite number in [-12000, 12000], got inf"),
    ("47,8,1e9", "altitude must be a finite number in [-12000, 12000]"),
    ("47,8", "expected LAT,LON,ALT (three numbers)"),
    ("47,8,4x", "expected LAT,LON,ALT (three numbers)"),
])
def test_mock_vehicle_home_is_checked(capsys, home, reason):
    """`--home nan,nan,nan` printed a traceback and exited 0; `91,200,0` was accepted."""
    assert_refused(capsys, ["mock-vehicle", "--listen", "udpin:127.0.0.1:9", "--sim", "--home", home, "--duration", "1"],
                   2, "--home:", reason)


def test_mock_vehicle_home_nan_through_the_real_cli():
    proc = _cli("mock-vehicle", "--listen", "udpin:127.0.0.1:9", "--sim", "--home", "nan,nan,nan", "--duration", "1")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip() == ("gcs-planner: error: --home: latitude must be a finite number in [-90, 90], "
                                   "got nan in 'nan,nan,nan'")


# ----- scale: zones far from the route cost nothing -------------------------------------------
def test_threats_beyond_reach_of_the_area_are_pruned_and_identical_ones_kept_once():
    """By hand: area [0, 100]^2, reach D + S = 11. A threat of R 5 at x = -15.9 is 15.9 from the box
    (<= 16: kept), at x = -16.1 (> 16: pruned); corners measure diagonally; duplicates once."""
    from gcs_planner.world.zones import threats_kept

    centers = np.array([[-15.9, 50], [-16.1, 50], [50, 50], [50, 50], [111.0, 111.0], [111.4, 111.4], [50, 50]])
    radii = np.array([5.0, 5.0, 3.0, 3.0, 5.0, 5.0, 4.0])
    # (111, 111) is 11 * sqrt(2) = 15.56 from the corner (kept); (111.4, 111.4) 16.12 (pruned)
    keep, pruned, duplicates = threats_kept(centers, radii, (0.0, 100.0, 0.0, 100.0), 11.0)
    assert keep.tolist() == [0, 2, 4, 6] and pruned == 2 and duplicates == 1


def test_two_thousand_identical_cylinders_and_far_ones_load_as_what_a_leg_can_meet(make_scenario):
    far = [{"center": [150.0, 700.0, 0.0], "radius_m": 100.0}]  # 700 - 100 - (1 + 10) > 300: beyond the area
    same = [{"center": [150.0, 250.0, 0.0], "radius_m": 10.0}] * 2000
    s = load_scenario(make_scenario(edit=lambda d: d.update(threats=[*same, *far])))
    assert s.threats.centers.tolist() == [[150.0, 250.0]] and s.threats.radii.tolist() == [10.0]


def _circle_lonlat(s, centre_xy, radius: float, n: int, noise: float = 0.0) -> list[list[float]]:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = radius + np.random.default_rng(3).uniform(-noise, noise, n)
    lat, lon = s.georef.to_wgs84(centre_xy[0] + r * np.cos(t), centre_xy[1] + r * np.sin(t))
    ring = [[float(a), float(b)] for a, b in zip(lon, lat)]
    return ring + ring[:1]


def test_a_dense_polygon_is_simplified_without_ever_shrinking(tmp_path):
    """A 100,000-vertex keep-out (a noisy 1.5 km circle) 6 km off the route loads as a few dozen
    vertices whose polygon contains the original and exceeds it by at most 2.02 times the tolerance
    (1 % of its 4.5 km distance from the start-goal line: 45 m, so 91 m: t + t / cos(pi/16))."""
    import shapely
    from shapely.geometry import LineString, Polygon

    base = load_scenario(RIDGE)
    a, b = base.start[:2], base.goal[:2]
    d = (b - a) / np.linalg.norm(b - a)
    centre = 0.5 * (a + b) + 6000.0 * np.array([d[1], -d[0]])
    zone = tmp_path / "dense.geojson"
    zone.write_text(json.dumps(_feature({}, {"type": "Polygon", "coordinates": [_circle_lonlat(base, centre, 1500.0, 100_000, 0.3)]})))
    s = load_scenario(RIDGE, no_fly=(zone,))
    original = np.column_stack(s.georef.from_wgs84(*np.array(json.loads(zone.read_text())["geometry"]["coordinates"][0])[:-1, ::-1].T))
    kept = s.keep_outs[1]
    assert len(kept) < 200
    assert shapely.contains(Polygon(kept), Polygon(original))
    tolerance = 0.01 * LineString([a, b]).distance(Polygon(original))
    assert 40 < tolerance < 50
    assert Polygon(kept).hausdorff_distance(Polygon(original)) <= (1 + 1 / np.cos(np.pi / 16)) * tolerance
    np.testing.assert_array_equal(s.keep_outs[0], base.keep_outs[0])  # the shipped 5-vertex polygon: as drawn


def test_a_polygon_beyond_the_drone_size_from_the_area_is_pruned(tmp_path):
    base = load_scenario(RIDGE)
    x0, x1, y0, y1 = base.area
    zone = tmp_path / "far.geojson"
    zone.write_text(json.dumps(_feature({}, {"type": "Polygon", "coordinates": [
        _circle_lonlat(base, (x1 + 500.0, 0.5 * (y0 + y1)), 400.0, 40)]})))  # 100 m beyond the box > D = 2
    assert len(load_scenario(RIDGE, no_fly=(zone,)).keep_outs) == 1


def _ring_of_threats(goal, n: int, ring_r: float, r: float) -> list[dict]:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return [{"center": [float(goal[0] + ring_r * np.cos(a)), float(goal[1] + ring_r * np.sin(a)), 0.0], "radius_m": r}
            for a in t]


def test_a_goal_ringed_by_threats_is_unreachable_before_planning(make_scenario, tmp_path, capsys):
    """12 threats on a 40 m ring around the goal: neighbours 2 * 40 * sin(15 deg) = 20.7 m apart.
    With R = 12 (keep-outs 2 * (12 + 1) = 26 m wide) the ring is closed: exit 1 naming the goal and
    the 12 threats, nothing planned or written. With R = 8 (18 m) a 2.7 m gap stays: reachable."""
    def edit(r):
        def apply(d):
            d["route"]["goal"] = [200.0, 150.0, 150.0]
            d["threats"] = _ring_of_threats((200.0, 150.0), 12, 40.0, r)
        return apply

    out = tmp_path / "out"
    assert_refused(capsys, ["plan", str(make_scenario(edit=edit(12.0))), "--out", str(out)], 1,
                   "route.goal is unreachable from route.start: threats 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11 "
                   "(radius + drone size) close a ring around it; no route exists")
    assert not out.exists()
    from gcs_planner.world.reachability import check_reachable

    check_reachable(load_scenario(make_scenario(edit=edit(8.0))))  # the gap: no refusal


def test_a_start_walled_in_against_the_area_edge_by_a_polygon_is_unreachable(tmp_path):
    """A no-fly polygon from the south edge to the north edge of the box between start and goal."""
    from gcs_planner.planning.pipeline import plan_path

    base = load_scenario(RIDGE)
    x0, x1, y0, y1 = base.area
    xm = 0.5 * (base.start[0] + base.goal[0])
    wall = np.array([[xm - 50, y0 - 100], [xm + 50, y0 - 100], [xm + 50, y1 + 100], [xm - 50, y1 + 100]])
    lat, lon = base.georef.to_wgs84(wall[:, 0], wall[:, 1])
    zone = tmp_path / "wall.geojson"
    ring = [[float(b), float(a)] for a, b in zip(lat, lon)]
    zone.write_text(json.dumps(_feature({}, {"type": "Polygon", "coordinates": [ring + ring[:1]]})))
    s = load_scenario(RIDGE, no_fly=(zone,))
    with pytest.raises(GoalUnreachable) as err:
        plan_path(s, pop_size=10, iters=1)
    assert 1 in err.value.polygons and err.value.edge and err.value.end in ("route.goal", "route.start")
    assert "(+ drone size) with the search area's edge or an inclusion fence close a ring" in str(err.value)


# ----- output folders: whole or not at all, no collisions, no devices -------------------------
def GEO(d: dict) -> None:
    d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}  # missions need WGS84


def _tree(folder: Path) -> dict[str, bytes | None]:
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None) for p in sorted(folder.rglob("*"))}


@pytest.fixture
def planned(make_scenario, tmp_path, capsys) -> tuple[Path, Path]:
    """(scenario, plan folder) of one small plan."""
    scenario = make_scenario(edit=GEO)
    out = tmp_path / "plan"
    code, lines = run(capsys, "plan", str(scenario), "--pop", "10", "--iters", "2", "--out", str(out))
    assert code == 0, lines
    return scenario, out


def test_a_plan_folder_is_replaced_whole_or_not_at_all(planned, capsys):
    """An old plan whose report.md is now a folder: exit 2 naming it, and not one of the new files
    moved in (6 were); the user's own file and the old plan untouched; no staging folder left."""
    scenario, out = planned
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]
    (out / "report.md").unlink()
    (out / "report.md").mkdir()
    (out / "report.md" / "keep.txt").write_text("mine")
    (out / "notes.txt").write_text("mine too")
    before = _tree(out)
    assert_refused(capsys, ["plan", str(scenario), "--pop", "10", "--iters", "2", "--seed", "7", "--out", str(out)], 2,
                   f"{out / 'report.md'}: a folder stands where the plan's file goes; nothing was replaced")
    assert _tree(out) == before


def test_a_failed_move_puts_every_old_file_back(tmp_path, monkeypatch):
    """The commit's rollback, at the core: the third rename fails (an I/O error) after two new
    files moved in; the old files are all back, none of the new ones stays, no staging folder."""
    from gcs_planner import fsutil

    out = tmp_path / "out"
    out.mkdir()
    for name in "abc":
        (out / f"{name}.txt").write_text(f"old {name}")
    real, calls = os.replace, []

    def flaky(src, dst):
        calls.append(dst)
        if len(calls) == 4:  # a.txt aside, a.txt in, b.txt aside, then b.txt in fails
            raise OSError(5, "Input/output error", str(dst))
        real(src, dst)

    with pytest.raises(OSError, match="Input/output error"):
        with fsutil.atomic_directory(out) as stage:
            for name in "abc":
                (stage / f"{name}.txt").write_text(f"new {name}")
            monkeypatch.setattr(fsutil.os, "replace", flaky)
    monkeypatch.setattr(fsutil.os, "replace", real)
    assert _tree(out) == {f"{n}.txt": f"old {n}".encode() for n in "abc"}


@pytest.fixture
def tiny_disk(tmp_path):
    """A 1 MiB tmpfs (a full disk for a plan: view.html alone is ~5 MB); skipped where mounting is not allowed."""
    mount = tmp_path / "disk"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here (not root?)")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_full_disk_names_the_file_and_leaves_nothing(make_scenario, tiny_disk, capsys):
    import re

    out = tiny_disk / "plan"
    code, lines = run(capsys, "plan", str(make_scenario(edit=GEO)), "--pop", "10", "--iters", "2", "--out", str(out))
    assert code == 2 and len(lines) == 1, lines
    assert re.fullmatch(rf"gcs-planner: error: {re.escape(str(out))}/[\w.]+: No space left on device", lines[0]), lines
    assert list(tiny_disk.iterdir()) == []  # no staging folder, no temporary file


def test_init_never_touches_a_file_named_like_its_probe(tmp_path, capsys):
    """`init mine.toml` used to delete an existing `.mine.toml.check.toml` (its probe's name)."""
    dem = Path(scenario_path("default")).parent.parent / "dem" / "jacksboro_fault.asc"
    mine = tmp_path / ".mine.toml.check.toml"
    mine.write_text("my notes\n")
    code, lines = run(capsys, "init", str(tmp_path / "mine.toml"), "--start", "36.52,-84.19", "--goal", "36.59,-84.32",
                      "--dem", str(dem))
    assert code == 0, lines
    assert mine.read_text() == "my notes\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".mine.toml.check.toml", "mine.toml"]
    load_scenario(tmp_path / "mine.toml")


def test_device_files_are_never_replaced(planned, tmp_path, capsys):
    """`view ... --out /dev/null` and `init /dev/null --force` replaced /dev/null with a regular file
    (we run as root); a FIFO and a link to /dev/null are refused the same way."""
    dem = Path(scenario_path("default")).parent.parent / "dem" / "jacksboro_fault.asc"
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    link = tmp_path / "null-link"
    link.symlink_to("/dev/null")
    _, plan = planned
    for target, kind in (("/dev/null", "a device"), (str(fifo), "a FIFO or socket"), (str(link), "a device")):
        assert_refused(capsys, ["view", str(plan), "--out", target], 2, f"{target}: is {kind}, not a regular file")
        assert_refused(capsys, ["init", target, "--force", "--start", "36.52,-84.19", "--goal", "36.59,-84.32",
                                "--dem", str(dem)], 2, f"{target}: is {kind}, not a regular file")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and stat.S_ISFIFO(os.stat(fifo).st_mode) and link.is_symlink()
    assert not [p for p in Path("/dev").iterdir() if p.name.startswith(".null.")]


# ----- flight after a link loss -----------------------------------------------------------------
def test_ctrl_c_is_a_flag_wherever_it_lands(monkeypatch):
    """The first SIGINT sets the flag even when it lands in a finalizer, where Python swallows a
    KeyboardInterrupt ("Exception ignored in ..."), which let `fly` run on after the vehicle
    vanished; the second one interrupts at once."""
    import gc
    import signal

    from gcs_planner.mavlink.flight import first_interrupt_stops

    class Dies:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            sum(range(1000))  # bytecode after the signal: where a KeyboardInterrupt would be raised and lost

    with first_interrupt_stops() as stop:
        assert not stop()
        Dies()
        gc.collect()
        assert stop()
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            sum(range(1000))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_the_state_after_a_link_loss_is_the_last_heard_with_its_age():
    from gcs_planner import mission as m
    from gcs_planner.mavlink.flight import FlightRecord, LinkGap

    items = (m.home_item(47.0, 8.0, 400.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, 47.0, 8.0, 30.0),
             m.MissionItem.at(2, m.CMD_NAV_LAND, 47.0, 8.0, 0.0))
    record = FlightRecord(items, armed=True, mode="AUTO", seq=1, last_heard_s=100.0)
    assert record.state(101.0) == "armed, mode AUTO, mission item 1 of 2"  # fresh: as the link says
    assert record.state(103.5) == "armed, mode AUTO, mission item 1 of 2, as last heard 3.5 s ago"
    record.gaps.append(LinkGap(0.0, 12.0))
    assert record.state(101.0) == "armed, mode AUTO, mission item 1 of 2, as last heard 1.0 s ago before the link was lost"
    assert FlightRecord(items).state(5.0) == "disarmed, mode unknown, mission item 0 of 2"  # never heard


@pytest.mark.parametrize("after_loss_s", [0.0, 0.3, 0.7])
def test_ctrl_c_once_after_the_vehicle_vanished_ends_fly_with_the_whole_record(tmp_path, after_loss_s):
    """The vehicle stops mid-flight; one SIGINT at several moments of fly's reconnect cycle (link
    timeout 0.5 s): exit 130, every record file, and the vehicle's last heard state, armed in AUTO."""
    import signal
    import threading
    import time

    from gcs_planner import mission as m
    from gcs_planner.sim.flight_sim import FlightModel
    from gcs_planner.sim.vehicle import MockVehicle

    lat0, lon0 = 47.3977419, 8.5455938
    items = [m.home_item(lat0, lon0, 488.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, lat0, lon0, 30.0)]
    items += [m.MissionItem.at(1 + k, m.CMD_NAV_WAYPOINT, lat0 + k * 0.002, lon0 + k * 0.002, 30.0) for k in range(1, 6)]
    items.append(m.MissionItem.at(7, m.CMD_NAV_LAND, lat0 + 0.01, lon0 + 0.01, 0.0))
    folder, out = tmp_path / "plan", tmp_path / "flight"
    m.write_plan(folder / "mission.plan", m.Mission(tuple(items)))
    sim = FlightModel(speedup=10)
    vehicle = MockVehicle(sim=sim).start()
    proc = subprocess.Popen([sys.executable, "-m", "gcs_planner", "--quiet", "fly", str(folder), "--connect", vehicle.url,
                             "--arm", "--out", str(out), "--link-timeout", "0.5", "--item-timeout", "0.1", "--retries", "10"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stderr.readline, "")), daemon=True)
    reader.start()

    def wait_for(condition, what: str) -> None:
        end = time.monotonic() + 60  # generous: the machine is shared
        while not condition():
            assert time.monotonic() < end and proc.poll() is None, what
            time.sleep(0.02)

    try:
        wait_for(lambda: sim.mission_running and sim.seq >= 2, "the flight never started")
        vehicle.stop()  # the vehicle vanishes
        wait_for(lambda: any("link lost" in line for line in lines), "fly never saw the link lost")
        time.sleep(after_loss_s)  # somewhere in its reconnect cycle
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)  # a hang would be a timeout here
        reader.join(timeout=10)
        stderr = "".join(lines)
    finally:
        if proc.poll() is None:
            proc.kill()
        vehicle.stop()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert sorted(p.name for p in out.iterdir()) == ["flight.json", "flight.md", "flight.png", "flight.tlog",
                                                     "track.csv", "track.geojson"]
    assert json.loads((out / "flight.json").read_text())["outcome"] == "interrupted"
    last = stderr.strip().splitlines()[-1]
    assert "left as it is (armed, mode AUTO, mission item " in last and " s ago before the link was lost)" in last, last


def test_monitor_timeout_bounds_the_wait_for_a_heartbeat(tmp_path):
    """A silent port: `monitor --timeout 2` gives up on the HEARTBEAT after its 2 s, not the link's 10 s."""
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    proc = _cli("monitor", "--connect", f"udpin:127.0.0.1:{port}", "--timeout", "2", "--out", str(tmp_path / "m"))
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == (f"gcs-planner: error: no HEARTBEAT from a vehicle on "
                                                    f"udpin:127.0.0.1:{port} within 2 s")


def test_a_python_warning_is_one_line_of_ours(tmp_path):
    """A UserWarning raised while a verb runs ("RRT* hit its wall-time cap") printed its source file,
    line and code on stderr; the process now prints one line."""
    code = ("import sys, warnings; sys.argv = ['gcs-planner', 'scenarios']\n"
            "import gcs_planner.data as data\n"
            "listed = data.shipped_scenarios\n"
            "def warned():\n"
            "    warnings.warn('RRT* hit its wall-time cap: this path is not reproducible')\n"
            "    return listed()\n"
            "data.shipped_scenarios = warned\n"
            "from gcs_planner.cli import run; run()\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == ["gcs-planner: warning: RRT* hit its wall-time cap: this path is not reproducible"]


def test_a_staged_folder_replaces_a_folder_and_a_kind_mismatch_moves_nothing(tmp_path, capsys):
    from gcs_planner import fsutil

    out = tmp_path / "out"
    for k in range(2):
        with fsutil.atomic_directory(out) as stage:
            (stage / "runs").mkdir()
            (stage / "runs" / f"r{k}.txt").write_text("x")
            (stage / "a.txt").write_text(str(k))
    assert _tree(out) == {"a.txt": b"1", "runs": None, "runs/r1.txt": b"x"}
    (out / "b.txt").mkdir()
    with pytest.raises(InputError, match="a folder stands where the plan's file goes"):
        with fsutil.atomic_directory(out) as stage:
            (stage / "a.txt").write_text("2")
            (stage / "b.txt").write_text("2")
    assert (out / "a.txt").read_text() == "1"
