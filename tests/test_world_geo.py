"""Issue 11's must-shows: WGS84 scenarios, terrain through rasterio in any CRS, no-fly zones imported.

Expected values come from outside the code under test: pyproj's geodesic (`Geod.fwd`) for
where an azimuthal-equidistant point lies, a smooth analytic surface for terrain heights,
shapely for polygon geometry, and hand-made files for the refusals.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.checks.path import check_path
from gcs_planner.data import scenario_path
from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.files import read_mission
from gcs_planner.mission.items import CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
from gcs_planner.planning.pipeline import plan_path
from gcs_planner.world.georef import GeoReference
from gcs_planner.world.loader import load_scenario
from gcs_planner.world.terrain import load_terrain

RIDGE = scenario_path("ridge_nofly")
DEFAULT = scenario_path(None)


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def assert_one_line_error(proc: subprocess.CompletedProcess, *texts: str) -> None:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gcs-planner: error: "), proc.stderr
    assert all(t in lines[0] for t in texts), proc.stderr


# ----- WGS84 scenarios -------------------------------------------------------------------
def _metric_twin(tmp_path: Path) -> Path:
    """The default scenario with every WGS84 position replaced by its planning-frame x, y."""
    s = load_scenario(DEFAULT)
    text = DEFAULT.read_text()
    text = text.replace('file = "../dem/', f'file = "{DEFAULT.parent.parent}/dem/')
    for key, p in (("start", s.start), ("goal", s.goal)):
        text = re.sub(rf"^{key} = \{{.*\}}", f"{key} = [{float(p[0])!r}, {float(p[1])!r}, {float(p[2])!r}]", text, flags=re.M)
    blocks = text.split("[[threats]]")
    for i, (x, y) in enumerate(s.threats.centers, start=1):
        radius = re.search(r"radius_m = .*", blocks[i]).group(0)
        blocks[i] = f"\ncenter = [{float(x)!r}, {float(y)!r}, 0.0]\n{radius}\n\n"
    twin = tmp_path / "twin.toml"
    twin.write_text("[[threats]]".join(blocks))
    return twin


def test_wgs84_scenario_and_its_metric_twin_plan_the_same_path(tmp_path):
    wgs, metric = load_scenario(DEFAULT), load_scenario(_metric_twin(tmp_path))
    assert "lat =" in DEFAULT.read_text() and "lat =" not in _metric_twin(tmp_path).read_text()
    a = plan_path(wgs, pop_size=30, iters=8, seed=2)
    b = plan_path(metric, pop_size=30, iters=8, seed=2)
    assert np.abs(a.waypoints - b.waypoints).max() < 0.5


def test_mission_waypoints_land_where_pyproj_places_the_planned_points():
    from pyproj import CRS, Geod

    s = load_scenario(RIDGE)
    W = plan_path(s, pop_size=20, iters=5, seed=1).waypoints
    mission = path_to_mission(s, W)
    got = np.array([[it.x / 1e7, it.y / 1e7] for it in mission.items[2:-1]])
    # the planned points in the local frame's CRS, then along the geodesic from its centre:
    # an azimuthal-equidistant (X, Y) is at distance hypot(X, Y), azimuth atan2(X, Y) from it
    frame = CRS.from_user_input(s.terrain.crs).to_dict()
    assert frame["proj"] == "aeqd"
    col, row = s.terrain.to_index(W[:, 0], W[:, 1])
    a, b, c, d, e, f = s.terrain.index_to_crs
    X, Y = a * col + b * row + c, d * col + e * row + f
    lon, lat, _ = Geod(ellps="WGS84").fwd(np.full(len(X), frame["lon_0"]), np.full(len(X), frame["lat_0"]),
                                          np.degrees(np.arctan2(X, Y)), np.hypot(X, Y))
    _, _, miss = Geod(ellps="WGS84").inv(got[:, 1], got[:, 0], lon, lat)
    assert np.max(miss) < 1.0


# ----- terrain in any CRS ----------------------------------------------------------------
AREA = (-84.35, 36.52, -84.15, 36.68)  # lon_min, lat_min, lon_max, lat_max
STEP = 1.0 / 1200  # 3 arc-seconds: SRTM3's lattice


def _surface(lon, lat):
    """Smooth hills: 10 km east-west, 12 km north-south wavelengths, 150 m amplitude."""
    east = (np.asarray(lon) + 84.25) * 111_320 * np.cos(np.radians(36.6))
    north = (np.asarray(lat) - 36.6) * 110_950
    return 600.0 + 150.0 * np.sin(2 * np.pi * east / 10_000) * np.cos(2 * np.pi * north / 12_000)


def _write(path: Path, grid: np.ndarray, transform, crs) -> Path:
    import rasterio

    kwargs = {"crs": crs} if crs else {}
    with rasterio.open(path, "w", driver="GTiff", width=grid.shape[1], height=grid.shape[0], count=1,
                       dtype="float32", transform=transform, **kwargs) as ds:
        ds.write(grid.astype(np.float32), 1)
    return path


def _lattice_tiff(path: Path, i0: int, i1: int, j0: int, j1: int, crs="EPSG:4326") -> Path:
    """Rows i0:i1, columns j0:j1 of the N36W085 SRTM lattice (lat 37 - i/1200, lon -85 + j/1200)."""
    from rasterio.transform import from_origin

    i, j = np.mgrid[i0:i1, j0:j1]
    grid = _surface(-85 + j * STEP, 37 - i * STEP)
    return _write(path, grid, from_origin(-85 + (j0 - 0.5) * STEP, 37 - (i0 - 0.5) * STEP, STEP, STEP), crs)


@pytest.fixture(scope="module")
def rasters(tmp_path_factory):
    from pyproj import Transformer
    from rasterio.transform import from_origin

    d = tmp_path_factory.mktemp("rasters")
    out = {"geographic": _lattice_tiff(d / "geo.tif", 300, 660, 660, 1140)}
    out["tiles"] = [_lattice_tiff(d / "west.tif", 300, 660, 660, 900), _lattice_tiff(d / "east.tif", 300, 660, 900, 1140)]
    # UTM zone 16N, 60 m cells, each cell the surface at its own centre's latitude/longitude
    ce, cn = Transformer.from_crs("EPSG:4326", "EPSG:32616", always_xy=True).transform(
        [AREA[0], AREA[2], AREA[0], AREA[2]], [AREA[1], AREA[1], AREA[3], AREA[3]])
    cell = 60.0
    e0, n0 = np.floor(min(ce) / 1000) * 1000 - 2000, np.ceil(max(cn) / 1000) * 1000 + 2000
    cols, rows = int((max(ce) + 2000 - e0) // cell) + 1, int((n0 - min(cn) + 2000) // cell) + 1
    E, N = np.meshgrid(e0 + (np.arange(cols) + 0.5) * cell, n0 - (np.arange(rows) + 0.5) * cell)
    lon, lat = Transformer.from_crs("EPSG:32616", "EPSG:4326", always_xy=True).transform(E, N)
    assert lon.min() < AREA[0] and lon.max() > AREA[2] and lat.min() < AREA[1] and lat.max() > AREA[3]
    out["utm"] = _write(d / "utm.tif", _surface(lon, lat), from_origin(e0, n0, cell, cell), "EPSG:32616")
    # the same UTM grid turned 20 degrees about the area's centre: a rotated raster
    from affine import Affine

    mid_e, mid_n = (min(ce) + max(ce)) / 2, (min(cn) + max(cn)) / 2
    side = 34_000.0 / cell
    turned = (Affine.translation(mid_e, mid_n) * Affine.rotation(20.0) * Affine.translation(-side * cell / 2, side * cell / 2)
              * Affine.scale(cell, -cell))
    cc, rr = np.meshgrid(np.arange(int(side)) + 0.5, np.arange(int(side)) + 0.5)
    E, N = turned.a * cc + turned.b * rr + turned.c, turned.d * cc + turned.e * rr + turned.f
    lon, lat = Transformer.from_crs("EPSG:32616", "EPSG:4326", always_xy=True).transform(E, N)
    out["rotated"] = _write(d / "rotated.tif", _surface(lon, lat), turned, "EPSG:32616")
    # the whole SRTM3 tile, int16 metres as SRTM stores them
    i, j = np.mgrid[0:1201, 0:1201]
    hgt = np.round(_surface(-85 + j * STEP, 37 - i * STEP)).astype(">i2")
    hgt.tofile(d / "N36W085.hgt")
    out["hgt"] = d / "N36W085.hgt"
    return out


def _heights(source, lat, lon, clip=AREA):
    t = load_terrain(source, clip_wgs84=clip)
    x, y = GeoReference.from_terrain(t).from_wgs84(lat, lon)
    return t, t.height(x, y, "bilinear")


def test_same_terrain_in_four_forms_gives_the_same_heights(rasters):
    rng = np.random.default_rng(11)
    lat = rng.uniform(AREA[1], AREA[3], 1000)
    lon = rng.uniform(AREA[0], AREA[2], 1000)
    t_geo, ref = _heights(rasters["geographic"], lat, lon)
    assert t_geo.crs.startswith("+proj=aeqd")  # degrees are reprojected into the local frame
    assert np.abs(ref - _surface(lon, lat)).max() < 0.2  # and still the surface
    t_utm, utm = _heights(rasters["utm"], lat, lon)
    assert t_utm.crs == "EPSG:32616" and t_utm.cell_size_m == (60.0, 60.0)  # true to scale: used as stored
    _, hgt = _heights(rasters["hgt"], lat, lon)
    t_tiles, tiles = _heights(rasters["tiles"], lat, lon)
    assert "+1 tiles" in t_tiles.source
    t_rot, rotated = _heights(rasters["rotated"], lat, lon)
    assert t_rot.crs.startswith("+proj=aeqd") and t_rot.cell_size_m == pytest.approx((60.0, 60.0), rel=1e-3)
    t_utm_local = load_terrain(rasters["utm"], clip_wgs84=AREA, local_frame="aeqd")  # resampled on request
    assert t_utm_local.crs.startswith("+proj=aeqd")
    x, y = GeoReference.from_terrain(t_utm_local).from_wgs84(lat, lon)
    utm_local = t_utm_local.height(x, y, "bilinear")
    for name, h in (("utm", utm), ("utm in aeqd", utm_local), ("rotated", rotated), ("hgt", hgt), ("tiles", tiles)):
        assert np.abs(h - ref).max() < 0.5, name


def test_geographic_cells_are_measured_from_the_raster(rasters):
    from pyproj import Geod

    t = load_terrain(rasters["geographic"])
    dx, dy = t.cell_size_m
    # one 3" cell at the raster's centre latitude, measured on the ellipsoid
    lat = 37 - 480 * STEP
    _, _, east = Geod(ellps="WGS84").inv(-84.25, lat, -84.25 + STEP, lat)
    _, _, north = Geod(ellps="WGS84").inv(-84.25, lat, -84.25, lat + STEP)
    assert dx == pytest.approx(east, rel=1e-3) and dy == pytest.approx(north, rel=1e-3)


# ----- no-fly polygons -------------------------------------------------------------------
def _straight(s, n: int) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n + 2)[:, None]
    return s.start + t * (s.goal - s.start)


def test_the_ridge_scenario_straight_line_crosses_its_polygon():
    s = load_scenario(RIDGE)
    kinds = {v.kind for v in check_path(s, _straight(s, s.n_waypoints))}
    assert "no-fly" in kinds and len(s.keep_outs) == 1 and len(s.threats) == 1  # the Point became a cylinder


@pytest.mark.parametrize("algorithm", ["rwoa", "woa", "hho", "ga"])
def test_every_algorithm_keeps_out_of_the_polygon(algorithm):
    from shapely.geometry import LineString, Polygon

    s = load_scenario(RIDGE)
    W = plan_path(s, algorithm=algorithm, pop_size=30, iters=15, seed=1).waypoints
    zone = Polygon(s.keep_outs[0])
    assert LineString(W[:, :2]).distance(zone) > s.limits.drone_size_m
    assert not [v for v in check_path(s, W) if v.kind == "no-fly"]


def test_check_refuses_a_path_through_the_polygon(tmp_path):
    s = load_scenario(RIDGE)
    path = tmp_path / "through.json"
    path.write_text(json.dumps({"waypoints": _straight(s, 3).tolist()}))
    proc = run_cli("check", "ridge_nofly", str(path), "--json")
    assert proc.returncode == 1, proc.stderr
    assert any(v["kind"] == "no-fly" for v in json.loads(proc.stdout)["violations"])


def test_plan_fence_holds_the_polygon(tmp_path):
    out = tmp_path / "out"
    proc = run_cli("plan", "ridge_nofly", "--pop", "30", "--iters", "10", "--out", str(out), "--force")
    assert proc.returncode in (0, 1), proc.stderr
    geo = json.loads(RIDGE.with_suffix(".geojson").read_text())
    ring = np.array(geo["features"][0]["geometry"]["coordinates"][0][:-1])  # lon, lat; closing vertex dropped
    plan = json.loads((out / "mission.plan").read_text())["geoFence"]
    (polygon,) = plan["polygons"]
    assert polygon["inclusion"] is False
    np.testing.assert_allclose(np.array(polygon["polygon"])[:, ::-1], ring, atol=2e-7)
    assert len(plan["circles"]) == 1 and plan["circles"][0]["circle"]["radius"] == pytest.approx(602.0)
    vertices = [it for it in read_mission(out).fence if it.command == CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION]
    assert len(vertices) == len(ring) and all(it.param1 == len(ring) for it in vertices)


def test_no_fly_flag_adds_qgc_and_kml_zones(tmp_path):
    plan = {"fileType": "Plan", "version": 1, "geoFence": {"version": 2, "circles": [], "polygons": [
        {"inclusion": False, "version": 1, "polygon": [[36.60, -84.20], [36.61, -84.20], [36.61, -84.19]]}]}}
    (tmp_path / "fence.plan").write_text(json.dumps(plan))
    (tmp_path / "zone.kml").write_text(
        '<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon><outerBoundaryIs><LinearRing>'
        "<coordinates>-84.30,36.50,0 -84.29,36.50,0 -84.29,36.51,0 -84.30,36.50,0</coordinates>"
        "</LinearRing></outerBoundaryIs></Polygon></Placemark></kml>")
    s = load_scenario(RIDGE, no_fly=(tmp_path / "fence.plan", tmp_path / "zone.kml"))
    assert len(s.keep_outs) == 3
    lat, lon = s.georef.to_wgs84(s.keep_outs[2][:, 0], s.keep_outs[2][:, 1])
    np.testing.assert_allclose(np.column_stack([lat, lon]), [[36.50, -84.30], [36.50, -84.29], [36.51, -84.29]], atol=1e-9)


# ----- refusals --------------------------------------------------------------------------
def _bad_zone_files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    files = {}
    p = tmp_path / "nofence.plan"
    p.write_text(json.dumps({"fileType": "Plan", "mission": {"items": []}}))
    files["plan without geofence"] = (p, "no geofence")
    p = tmp_path / "bowtie.geojson"
    p.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [
        [[-84.30, 36.55], [-84.25, 36.60], [-84.25, 36.55], [-84.30, 36.60], [-84.30, 36.55]]]}}))
    files["self-intersecting polygon"] = (p, "Self-intersection")
    p = tmp_path / "line.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
                             "geometry": {"type": "LineString", "coordinates": [[-84.3, 36.5], [-84.2, 36.6]]}}]}))
    files["GeoJSON LineString"] = (p, "a LineString is not a zone")
    return files


@pytest.mark.parametrize("case", ["plan without geofence", "self-intersecting polygon", "GeoJSON LineString"])
def test_bad_no_fly_files_exit_2_naming_the_file(tmp_path, case):
    path, reason = _bad_zone_files(tmp_path)[case]
    assert_one_line_error(run_cli("plan", "ridge_nofly", "--no-fly", str(path), "--out", str(tmp_path / "o")),
                          path.name, reason)
    assert not (tmp_path / "o").exists()


def _scenario_on(tmp_path: Path, terrain_file: str, area: str = "") -> Path:
    text = f"""
[terrain]
file = {terrain_file}
{area}
[route]
start = {{ lat = 36.56, lon = -84.30, agl = 150.0 }}
goal = {{ lat = 36.60, lon = -84.22, agl = 150.0 }}
[limits]
h_min_m = 100.0
h_max_m = 200.0
"""
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


def test_raster_without_crs_and_without_geo_exit_2(tmp_path):
    from rasterio.transform import from_origin

    _write(tmp_path / "bare.tif", np.zeros((50, 50)), from_origin(0, 5000, 100, 100), None)
    proc = run_cli("plan", str(_scenario_on(tmp_path, '"bare.tif"')), "--out", str(tmp_path / "o"))
    assert_one_line_error(proc, "bare.tif", "no CRS")


def test_tiles_with_a_hole_under_the_area_exit_2(tmp_path):
    west = _lattice_tiff(tmp_path / "west.tif", 300, 660, 660, 840)
    _lattice_tiff(tmp_path / "east.tif", 300, 660, 960, 1140)  # columns 840-960 are missing
    del west
    area = "[area]\nlat = [36.52, 36.68]\nlon = [-84.35, -84.15]\n"
    proc = run_cli("plan", str(_scenario_on(tmp_path, '["west.tif", "east.tif"]', area)), "--out", str(tmp_path / "o"))
    assert_one_line_error(proc, "west.tif", "nodata/NaN cells under the flight area")


# ----- scenarios and init ----------------------------------------------------------------
def test_scenarios_lists_what_ships():
    rows = json.loads(run_cli("scenarios", "--json").stdout)
    assert [r["name"] for r in rows][:1] == ["default"] and {"default", "ridge_nofly"} <= {r["name"] for r in rows}
    assert all(Path(r["path"]).is_file() for r in rows)


def test_init_writes_a_wgs84_scenario_that_loads(tmp_path):
    dem = DEFAULT.parent.parent / "dem" / "jacksboro_fault.asc"
    target = tmp_path / "mine.toml"
    proc = run_cli("init", str(target), "--start", "36.50,-84.36", "--goal", "36.63,-84.21", "--dem", str(dem),
                   "--no-fly", str(RIDGE.with_suffix(".geojson")))
    assert proc.returncode == 0, proc.stderr
    s = load_scenario(target)
    lat, lon = s.georef.to_wgs84(np.array([s.start[0], s.goal[0]]), np.array([s.start[1], s.goal[1]]))
    np.testing.assert_allclose(np.column_stack([lat, lon]), [[36.50, -84.36], [36.63, -84.21]], atol=1e-9)
    assert len(s.keep_outs) == 1 and "# " in target.read_text()  # commented for the operator
    again = run_cli("init", str(target), "--start", "36.50,-84.36", "--goal", "36.63,-84.21", "--dem", str(dem))
    assert_one_line_error(again, "mine.toml", "exists already")
    off_map = run_cli("init", str(tmp_path / "far.toml"), "--start", "40,-84.36", "--goal", "36.63,-84.21", "--dem", str(dem))
    assert_one_line_error(off_map, "far.toml", "route.start")
    assert not (tmp_path / "far.toml").exists() and not list(tmp_path.glob(".*check*"))


def test_inclusion_fence_bounds_the_search_and_the_check(tmp_path):
    from shapely.geometry import Point, Polygon

    ring = [[36.49, -84.37], [36.49, -84.20], [36.64, -84.20], [36.64, -84.37]]
    plan = {"fileType": "Plan", "geoFence": {"version": 2, "circles": [],
                                             "polygons": [{"inclusion": True, "version": 1, "polygon": ring}]}}
    (tmp_path / "area.plan").write_text(json.dumps(plan))
    s = load_scenario(RIDGE, no_fly=(tmp_path / "area.plan",))
    fence = Polygon(s.inclusions[0])
    x0, y0, x1, y1 = fence.bounds
    assert s.area == pytest.approx((x0, x1, y0, y1))
    # a dog-leg out of the fence's east side and back
    out_east = np.array([s.start, [x1 + 500.0, (y0 + y1) / 2, 150.0], s.goal])
    assert any(v.kind == "fence" for v in check_path(s, out_east))
    assert not Point(x1 + 500.0, (y0 + y1) / 2).within(fence)


def test_rrt_validity_keeps_d_from_the_polygon():
    from shapely.geometry import Polygon

    from gcs_planner.planning.problem import PathProblem

    s = load_scenario(RIDGE)
    zone = Polygon(s.keep_outs[0])
    inside = np.array([zone.representative_point().x, zone.representative_point().y, 150.0])
    edge_x, edge_y = (float(v) for v in s.keep_outs[0][np.argmax(s.keep_outs[0][:, 0])])  # the easternmost vertex
    near = np.array([edge_x + 0.5 * s.limits.drone_size_m, edge_y, 150.0])  # within D of it
    clear = np.array([edge_x + 3 * s.limits.drone_size_m, edge_y, 150.0])
    assert PathProblem(s).is_valid(np.stack([inside, near, clear])).tolist() == [False, False, True]


def test_start_inside_a_polygon_is_refused(tmp_path):
    s = load_scenario(RIDGE)
    from shapely.geometry import Polygon

    lat, lon = s.georef.to_wgs84(*(np.array([v]) for v in Polygon(s.keep_outs[0]).representative_point().coords[0]))
    text = RIDGE.read_text().replace("start = { lat = 36.5000, lon = -84.3600,",
                                     f"start = {{ lat = {float(lat[0])!r}, lon = {float(lon[0])!r},")
    text = text.replace('file = "../dem/', f'file = "{RIDGE.parent.parent}/dem/').replace(
        'no_fly = ["ridge_nofly.geojson"]', f'no_fly = ["{RIDGE.with_suffix(".geojson")}"]')
    (tmp_path / "in.toml").write_text(text)
    with pytest.raises(Exception, match="route.start: is inside no-fly polygon 0"):
        load_scenario(tmp_path / "in.toml")
