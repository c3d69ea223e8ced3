"""A DEM's vertical datum: ellipsoidal heights are converted to mean sea level, or refused; never used as MSL.

The expected geoid undulations are NGA's published EGM96 test values (the OUTINTPT.DAT check
points shipped with NGA's EGM96 15-minute interpolation program INTPT), not pyproj's output: at
38.628155 N, 90.220845 W the geoid lies 31.628 m below the WGS 84 ellipsoid, so a height of 100 m
above the ellipsoid is 131.63 m above mean sea level. PROJ interpolates the same 15' grid
bilinearly where NGA's program uses splines: they agree within 0.06 m at NGA's six points.
"""

from __future__ import annotations

import numpy as np
import pytest
import rasterio
from rasterio.crs import CRS
from rasterio.transform import from_origin

from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.world.choices import VerticalDatum
from gcs_planner.world.datum import MSL_CRS, geoid_transformation, msl_offset
from gcs_planner.world.georef import GeoReference
from gcs_planner.world.loader import load_scenario
from gcs_planner.world.terrain import load_terrain

LAT, LON, N_EGM96 = 38.6281550, -90.2208450, -31.628  # NGA's first EGM96 check point (269.779155 E)
NGA_POINTS = [  # lat, lon (east), EGM96 geoid undulation N (m), from NGA's OUTINTPT.DAT
    (38.6281550, 269.7791550, -31.628), (-14.6212170, 305.0211140, -2.969), (46.8743190, 102.4487290, -43.575),
    (-23.6174460, 133.8747120, 15.871), (38.6254730, 359.9995000, 50.066), (-0.4667440, 0.0023000, 17.329)]
TOLERANCE_M = 0.1  # bilinear (PROJ) against spline (NGA) interpolation of the same grid: 0.06 m at worst here


def geotiff(path, crs: str, height: float = 100.0):
    """A 60 x 60 grid of 0.005-degree cells around the check point, every height `height`."""
    with rasterio.open(path, "w", driver="GTiff", height=60, width=60, count=1, dtype="float32",
                       crs=CRS.from_user_input(crs), transform=from_origin(LON - 0.15, LAT + 0.15, 0.005, 0.005)) as ds:
        ds.write(np.full((1, 60, 60), height, dtype="float32"))
    return path


def height_at(terrain, lat=LAT, lon=LON) -> float:
    x, y = GeoReference.from_terrain(terrain).from_wgs84(np.array(lat), np.array(lon))
    return float(terrain.height(x, y))


@pytest.mark.parametrize("lat, lon_east, n", NGA_POINTS)
def test_the_geoid_undulation_is_ngas(lat, lon_east, n):
    """Ellipsoidal height h becomes h - N: the offset added is -N."""
    lon = lon_east - 360.0 if lon_east > 180 else lon_east
    offset = msl_offset(VerticalDatum.ELLIPSOID, np.array([lat]), np.array([lon]), "f", "terrain.vertical_datum")
    assert float(offset[0]) == pytest.approx(-n, abs=TOLERANCE_M)


def test_a_raster_declaring_ellipsoidal_heights_is_converted(tmp_path):
    """EPSG:4979 (WGS 84 3-D) holds ellipsoidal heights: 100 m there is 131.63 m above mean sea level."""
    terrain = load_terrain(geotiff(tmp_path / "ellipsoidal.tif", "EPSG:4979"))
    assert terrain.vertical_datum is VerticalDatum.ELLIPSOID and terrain.crs is not None and "4979" not in terrain.crs
    assert height_at(terrain) == pytest.approx(100.0 - N_EGM96, abs=TOLERANCE_M)
    assert "converted to EGM96 mean sea level" in terrain.datum_note


def test_the_scenario_can_declare_it_for_a_raster_that_does_not(tmp_path):
    plain = geotiff(tmp_path / "plain.tif", "EPSG:4326")
    assert height_at(load_terrain(plain)) == pytest.approx(100.0, abs=1e-4)  # undeclared: taken as MSL, as before
    assert load_terrain(plain).vertical_datum is None and load_terrain(plain).datum_note is None
    converted = load_terrain(plain, vertical_datum=VerticalDatum.ELLIPSOID)
    assert height_at(converted) == pytest.approx(100.0 - N_EGM96, abs=TOLERANCE_M)


def test_egm96_heights_are_mean_sea_level_already(tmp_path):
    terrain = load_terrain(geotiff(tmp_path / "egm96.tif", "EPSG:4326+5773"))
    assert terrain.vertical_datum is VerticalDatum.EGM96 and "5773" not in terrain.crs  # the horizontal part places it
    assert height_at(terrain) == pytest.approx(100.0, abs=1e-4)
    assert load_terrain(geotiff(tmp_path / "egm96.tif", "EPSG:4326+5773"), vertical_datum=VerticalDatum.MSL).vertical_datum \
        is VerticalDatum.EGM96  # "msl" agrees with EGM96


def test_two_declarations_that_differ_are_refused(tmp_path):
    with pytest.raises(InputError, match="terrain.vertical_datum: is egm96, but the raster's CRS declares ellipsoid"):
        load_terrain(geotiff(tmp_path / "ellipsoidal.tif", "EPSG:4979"), vertical_datum=VerticalDatum.EGM96)


@pytest.mark.parametrize("datum, grid", [("egm2008", "us_nga_egm08_25.tif"), ("navd88", "geoid")])
def test_a_datum_whose_grid_is_missing_is_refused_in_one_line(tmp_path, make_scenario, capsys, datum, grid):
    """Neither grid is in pyproj's wheel or Debian's proj-data: refused (exit 2), never used as MSL."""
    tif = geotiff(tmp_path / "d.tif", "EPSG:4326")

    def edit(d):
        d["terrain"] = {"file": str(tif), "vertical_datum": datum}
        d["route"] = {"start": {"lat": LAT - 0.05, "lon": LON - 0.05, "agl": 150.0},
                      "goal": {"lat": LAT + 0.05, "lon": LON + 0.05, "agl": 150.0}}
    scenario = make_scenario(edit=edit)
    with pytest.raises(InputError, match=f"terrain.vertical_datum: heights in {datum} need PROJ's grid .*{grid}"):
        load_scenario(scenario)
    path = tmp_path / "path.json"
    path.write_text('{"waypoints": [[0, 0, 150], [10, 10, 150]]}')
    assert main(["check", str(scenario), str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "never used as mean sea level unconverted" in err[0] and "d.tif" in err[0]


def test_a_grid_without_a_crs_cannot_be_converted(tmp_path):
    np.save(tmp_path / "g.npy", np.zeros((5, 5)))
    with pytest.raises(InputError, match="needs the DEM's CRS"):
        load_terrain(tmp_path / "g.npy", cell_size_m=10.0, vertical_datum=VerticalDatum.ELLIPSOID)
    assert load_terrain(tmp_path / "g.npy", cell_size_m=10.0, vertical_datum=VerticalDatum.MSL).heights.max() == 0.0


def test_an_unknown_vertical_crs_is_refused(tmp_path):
    with pytest.raises(InputError, match="vertical CRS .* is not one gcs-planner converts"):
        load_terrain(geotiff(tmp_path / "ngvd.tif", "EPSG:4269+7968"))  # NGVD29 height (m)


def test_the_scenario_key_is_validated(make_scenario):
    def edit(d):
        d["terrain"]["vertical_datum"] = "wgs84"
    with pytest.raises(InputError, match="terrain.vertical_datum: unknown value 'wgs84'; expected one of msl, egm96"):
        load_scenario(make_scenario(edit=edit))


def test_a_ballpark_transformation_is_never_taken_for_a_conversion():
    """PROJ knows no real transformation from Baltic 1977 heights to EGM96: its only one is a
    "ballpark" zero shift, which must not count as converting (nor would it for a missing grid)."""
    import warnings

    from pyproj.transformer import TransformerGroup

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        baltic = TransformerGroup("EPSG:4326+5705", MSL_CRS, always_xy=True)
    assert baltic.transformers and geoid_transformation(baltic) is None


def test_the_report_states_the_datum(tmp_path, make_scenario):
    from gcs_planner.api.planner import PlanOptions, plan
    from gcs_planner.outputs.report import plan_report_dict, plan_report_markdown

    tif = geotiff(tmp_path / "e.tif", "EPSG:4979")

    def edit(d):
        d["terrain"] = {"file": str(tif)}
        d["route"] = {"start": {"lat": LAT - 0.05, "lon": LON - 0.05, "agl": 150.0},
                      "goal": {"lat": LAT + 0.05, "lon": LON + 0.05, "agl": 150.0}, "interior_waypoints": 1}
        d["threats"] = []
    result = plan(load_scenario(make_scenario(edit=edit)), PlanOptions(algorithm="rwoa", population=4, iterations=2,
                                                                         seed=1, force=True))
    report = plan_report_dict(result.outcome, alt_frame="relative", finish="land")
    assert report["scenario"]["vertical_datum"].startswith("ellipsoid, converted to EGM96 mean sea level")
    assert "Vertical datum: ellipsoid, converted to EGM96" in plan_report_markdown(report)
