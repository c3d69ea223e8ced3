"""DEM loading in every supported format, frames, and nearest vs bilinear lookup by hand."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.errors import InputError
from gcs_planner.world.georef import GeoReference
from gcs_planner.world.terrain import load_terrain

GRID = np.array([[0.0, 10.0, 20.0], [30.0, 40.0, 50.0], [60.0, 70.0, 80.0]])


def test_pixel_frame_nearest_is_matlab_round(tmp_path):
    np.save(tmp_path / "g.npy", GRID)
    t = load_terrain(tmp_path / "g.npy", frame="pixel", cell_size_m=5.0)
    # H(round(y), round(x)), 1-based: (x=1.5, y=1.5) rounds half up to (2, 2) -> 40
    assert t.height(np.array(1.5), np.array(1.5), "nearest") == 40.0
    assert t.height(np.array(1.4), np.array(1.0), "nearest") == 0.0
    assert t.height(np.array(3.0), np.array(1.0), "nearest") == 20.0  # x is the column
    assert t.height(np.array(1.0), np.array(3.0), "nearest") == 60.0  # y is the row, no flip


def test_pixel_frame_bilinear(tmp_path):
    np.save(tmp_path / "g.npy", GRID)
    t = load_terrain(tmp_path / "g.npy", frame="pixel", cell_size_m=5.0)
    assert t.height(np.array(1.5), np.array(1.5), "bilinear") == pytest.approx(20.0)
    assert t.height(np.array(1.4), np.array(1.0), "bilinear") == pytest.approx(4.0)
    assert t.height(np.array(3.0), np.array(3.0), "bilinear") == pytest.approx(80.0)
    xs = np.array([[1.5, 2.25], [3.0, 1.0]])
    assert t.height(xs, xs, "bilinear").shape == (2, 2)


def test_metric_frame_is_north_up(tmp_path):
    np.save(tmp_path / "g.npy", GRID)
    t = load_terrain(tmp_path / "g.npy", frame="metric", cell_size_m=10.0)
    # cell centres at 5, 15, 25 m; y north means the last stored row is the southern one
    assert t.height(np.array(5.0), np.array(5.0), "nearest") == 60.0
    assert t.height(np.array(25.0), np.array(25.0), "nearest") == 20.0
    assert t.height(np.array(10.0), np.array(20.0), "bilinear") == pytest.approx(20.0)
    assert t.extent() == (5.0, 25.0, 5.0, 25.0)


def test_ascii_grid_with_prj(tmp_path):
    asc = tmp_path / "g.asc"
    asc.write_text("ncols 3\nnrows 3\nxllcorner 500000\nyllcorner 4000000\ncellsize 30\nNODATA_value -9999\n"
                   "0 10 20\n30 40 50\n60 70 -9999\n")
    from pyproj import CRS

    (tmp_path / "g.prj").write_text(CRS.from_epsg(32617).to_wkt("WKT1_ESRI"))  # what GIS tools write
    t = load_terrain(asc)
    assert t.cell_size_m == (30.0, 30.0)
    assert np.isnan(t.heights[2, 2])
    assert t.index_to_crs == (30.0, 0.0, 500015.0, 0.0, -30.0, 4000075.0)
    ref = GeoReference.from_terrain(t)
    lat, lon = ref.to_wgs84(np.array(15.0), np.array(15.0))  # centre of the SW cell
    x, y = ref.from_wgs84(lat, lon)
    assert (float(x), float(y)) == pytest.approx((15.0, 15.0), abs=1e-6)
    from pyproj import Transformer

    e, n = Transformer.from_crs("EPSG:4326", "EPSG:32617", always_xy=True).transform(lon, lat)
    assert (float(e), float(n)) == pytest.approx((500015.0, 4000015.0), abs=1e-4)


def test_srtm_hgt(tmp_path):
    side = 1201  # GDAL knows SRTM tiles by their size: 3 arc-seconds, samples on the tile edges
    data = (np.arange(side * side) % 1000).astype(">i2").reshape(side, side)
    data[0, 0] = -32768
    f = tmp_path / "N36W084.hgt"
    data.tofile(f)
    t = load_terrain(f, frame="pixel")  # as stored: the file's own grid and georeference
    assert t.crs == "EPSG:4326" and np.isnan(t.heights[0, 0]) and t.heights[4, 4] == data[4, 4]
    assert t.index_to_crs == pytest.approx((1 / 1200, 0.0, -84.0, 0.0, -1 / 1200, 37.0), abs=1e-12)


def test_geotiff_roundtrip_with_geokeys(tmp_path):
    import rasterio
    from rasterio.transform import from_origin

    f = tmp_path / "g.tif"
    with rasterio.open(f, "w", driver="GTiff", width=3, height=3, count=1, dtype="float32", crs="EPSG:32617",
                       transform=from_origin(500000.0, 4000090.0, 30.0, 30.0)) as ds:
        ds.write(GRID.astype(np.float32), 1)
    t = load_terrain(f)
    assert t.crs == "EPSG:32617"
    assert t.index_to_crs == (30.0, 0.0, 500015.0, 0.0, -30.0, 4000075.0)
    assert t.height(np.array(15.0), np.array(15.0), "nearest") == 60.0


def test_paper_dem_georeference(paper_dem):
    t = load_terrain(paper_dem, frame="pixel")
    assert t.shape == (879, 1045) and t.crs == "EPSG:28348" and t.cell_size_m == (5.0, 5.0)
    assert t.height(np.array(200.0), np.array(100.0), "nearest") == pytest.approx(216.92612, abs=1e-4)


@pytest.mark.parametrize("name, content, message", [
    ("missing.npy", None, "no such file"),
    ("bad.tif", b"not a tiff", "unreadable as a raster"),
    ("bad.xyz", b"", "unreadable as a raster"),
    ("short.asc", b"ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n", "unreadable as a raster"),
])
def test_load_errors_name_the_file(tmp_path, name, content, message):
    f = tmp_path / name
    if content is not None:
        f.write_bytes(content)
    with pytest.raises(InputError) as err:
        load_terrain(f, cell_size_m=1.0)
    assert message in str(err.value) and name in str(err.value)


def test_npy_needs_cell_size(tmp_path):
    np.save(tmp_path / "g.npy", GRID)
    with pytest.raises(InputError, match="cell_size_m"):
        load_terrain(tmp_path / "g.npy")


def test_nodata_under_flight_area_is_refused(tmp_path):
    grid = GRID.copy()
    grid[1, 1] = np.nan
    np.save(tmp_path / "g.npy", grid)
    t = load_terrain(tmp_path / "g.npy", cell_size_m=1.0)
    with pytest.raises(InputError, match="nodata/NaN cells under the flight area"):
        t.check_finite((0.5, 2.5), (0.5, 2.5))
