"""A DEM's vertical datum, and its heights made the mean-sea-level heights MAVLink's AMSL frames use.

Why: MAVLink's AMSL altitudes (MAV_FRAME_GLOBAL, a GPS's "MSL altitude", ArduPilot's terrain data,
which is SRTM's) are heights above the EGM96 geoid; a DEM of ellipsoidal heights reads tens of
metres off it (-31.6 m at 38.6 N, 90.2 W: the geoid lies that far below the WGS 84 ellipsoid), and
NAVD88 or EGM2008 heights a metre or so. So a DEM's datum is read once, where the DEM enters
(`world.loader`): the raster's own vertical CRS (a compound CRS such as EPSG:32617+5773, or a 3-D
geographic one such as EPSG:4979, which holds ellipsoidal heights), else `[terrain] vertical_datum`;
heights in another datum are converted to EGM96 with PROJ's geoid grids, or refused with one line
naming the grid that is missing. PROJ would otherwise fall back silently on a "ballpark" vertical
transformation, a zero shift: mixing datums without a word, which is what this module exists to
prevent. Without either declaration the heights are taken as mean sea level, as before (stated
in docs/scenario.md).

The grids: pyproj's wheel ships none; Debian's `proj-data` package ships EGM96's
(/usr/share/proj/egm96_15.gtx, PROJ's `us_nga_egm96_15.tif` under its old name), so ellipsoidal
heights convert wherever it is installed (.ci/run installs it). EGM2008 (`us_nga_egm08_25.tif`) and
NAVD88 (NOAA's GEOID18, `us_noaa_g2018u0.tif`) are in no Debian package: a DEM in either is
refused until the grid is put in PROJ's data directory (`pyproj.datadir.get_data_dir()`).
"""

from __future__ import annotations

import functools
import os
import warnings
from pathlib import Path

import numpy as np

from ..errors import InputError
from .choices import VerticalDatum

__all__ = ["VerticalDatum", "MSL_CRS", "declared_datum", "msl_offset", "grid_dirs", "geoid_transformation"]

MSL_CRS = "EPSG:4326+5773"  # WGS 84 + EGM96 height: mean sea level as MAVLink's AMSL frames read it
# the compound CRS whose heights each datum is; the MSL datums need no conversion
SOURCE_CRS = {VerticalDatum.ELLIPSOID: "EPSG:4979", VerticalDatum.EGM2008: "EPSG:4326+3855",
              VerticalDatum.NAVD88: "EPSG:4269+5703"}
_OF_VERTICAL_EPSG = {5773: VerticalDatum.EGM96, 3855: VerticalDatum.EGM2008, 5703: VerticalDatum.NAVD88,
                     5714: VerticalDatum.MSL}  # EPSG vertical CRSs a raster may declare
GRID_DIRS = (Path("/usr/share/proj"),)  # Debian's proj-data: egm96_15.gtx


def grid_dirs() -> tuple[Path, ...]:
    """The folders beside pyproj's own where PROJ looks for geoid grids (those that exist)."""
    return tuple(d for d in GRID_DIRS if d.is_dir())


def declared_datum(crs_wkt: str, file: object) -> tuple[str, VerticalDatum | None]:
    """(the horizontal CRS as WKT, the vertical datum it declares or None) of a raster's CRS.

    A compound CRS declares its vertical part's datum, a 3-D geographic CRS ellipsoidal heights,
    a 2-D CRS nothing. A vertical CRS that is none of `VerticalDatum`'s is refused (naming it):
    its heights cannot be made mean sea level here.
    """
    from pyproj import CRS

    crs = CRS.from_wkt(crs_wkt)
    if crs.is_compound:
        horizontal, vertical = crs.sub_crs_list[0], crs.sub_crs_list[-1]
        datum = _OF_VERTICAL_EPSG.get(vertical.to_epsg())
        if datum is None:
            raise InputError(file, "terrain.file", f"the raster's vertical CRS {vertical.name!r} is not one gcs-planner "
                             f"converts ({', '.join(VerticalDatum)}); give terrain.crs (its horizontal CRS) and "
                             "[terrain] vertical_datum to say what its heights are")
        return horizontal.to_wkt(), datum
    if crs.is_geographic and len(crs.axis_info) == 3:  # ellipsoidal height as the third axis
        return crs.to_2d().to_wkt(), VerticalDatum.ELLIPSOID
    return crs_wkt, None


@functools.lru_cache(maxsize=8)
def _transformer(datum: VerticalDatum):
    """PROJ's best transformation from `datum`'s heights to EGM96's, or the reason there is none:
    (Transformer, None) or (None, the missing grids)."""
    import pyproj
    from pyproj.transformer import TransformerGroup

    for d in grid_dirs():
        if str(d) not in pyproj.datadir.get_data_dir().split(os.pathsep):
            pyproj.datadir.append_data_dir(str(d))
    with warnings.catch_warnings():  # pyproj warns of a missing grid: it is refused below, in one line
        warnings.simplefilter("ignore", UserWarning)
        group = TransformerGroup(SOURCE_CRS[datum], MSL_CRS, always_xy=True)
    found = geoid_transformation(group)
    if found is not None:
        return found, None
    return None, [g.short_name for op in group.unavailable_operations[:1] for g in op.grids if not g.available]


def geoid_transformation(group):
    """The most accurate of a pyproj `TransformerGroup`'s available transformations that really
    shifts heights, or None: a "ballpark" vertical transformation (PROJ's fallback when the grid is
    missing, or when it knows no other) is a zero shift that would pass one datum off as another."""
    for transformer in group.transformers:  # best first
        steps = transformer.operations or ()
        if not (any(op.has_ballpark_transformation for op in steps) or "ballpark" in transformer.description.lower()):
            return transformer
    return None


def msl_offset(datum: VerticalDatum, lat: np.ndarray, lon: np.ndarray, file: object, field: str) -> np.ndarray:
    """Metres to add to heights in `datum` at these WGS84 points to make them EGM96 mean sea level
    (0 for the MSL datums); InputError naming `file` and `field` when PROJ lacks the grid."""
    lat, lon = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    if datum not in SOURCE_CRS:
        return np.zeros(np.broadcast(lat, lon).shape)
    transformer, missing = _transformer(datum)
    if transformer is None:
        grids = ", ".join(missing) or "a geoid grid"
        raise InputError(file, field, f"heights in {datum} need PROJ's grid {grids} to become mean sea level and PROJ "
                         "cannot find it (Debian's proj-data ships EGM96's; put others in pyproj.datadir.get_data_dir()): "
                         "they are never used as mean sea level unconverted")
    _, _, z = transformer.transform(lon, lat, np.zeros(lat.shape), errcheck=False)
    z = np.asarray(z, dtype=float)
    if not np.isfinite(z).all():
        raise InputError(file, field, f"the {datum} to mean-sea-level grid does not cover the DEM's area")
    return z
