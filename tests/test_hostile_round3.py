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
