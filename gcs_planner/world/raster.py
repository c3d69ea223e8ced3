"""Rasters through rasterio/GDAL: read one file or merge tiles, then lay the grid in a local metric frame.

Why rasterio: GDAL already reads every elevation format an operator meets (GeoTIFF in any CRS,
rotated grids, SRTM .hgt, ESRI ASCII with its .prj, VRT mosaics) with their nodata and
georeference; hand-parsing four of them, with datum tables and Earth radii, got cell sizes and
CRSs subtly wrong. The cell size and georeference here come only from the raster's transform
and CRS.

The metric frame needs a grid that is north-up and true to scale, so that distances, turn and
climb angles are right on the ground (`local_grid`):

* a raster already in a projected, metre-based, north-up CRS whose scale factor at the area's
  centre is within `NATIVE_SCALE_TOL` of 1 (UTM, national grids) is used as stored: no
  resampling, the heights are the file's own;
* anything else (geographic degrees, rotated grids, Web Mercator's 1/cos(lat) stretch, feet)
  is resampled (bilinear, each cell centre transformed exactly, `_resample`) into an azimuthal-equidistant frame centred on the area, at the
  source's own resolution measured there, clipped to the area (plus a margin) when one is
  given, else to the largest centred box inside the raster's footprint.

The pixel frame (the paper's) never resamples: heights are returned exactly as stored.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..errors import InputError
from .datum import declared_datum
from .georef import _transformer as _cached_transformer

NATIVE_SCALE_TOL = 1e-3  # UTM's worst case inside its zone; Web Mercator at 36 deg is 0.24
RASTER_SUFFIXES = (".tif", ".tiff", ".hgt", ".asc", ".grd", ".vrt", ".img", ".dem", ".bil", ".dt0", ".dt1", ".dt2")
CLIP_MARGIN_CELLS = 4  # around a clipped area: a bilinear lookup at its edge reads inside the grid
# Ground read around a clipped area for the vehicle's terrain database (`mavlink.terrain` serves it):
# ArduPilot's AP_Terrain loads, around home and wherever it is, the blocks of nine points 0.7 of a
# block (28 x 32 grid points, north x east) away, and a block reaches from its corner up to 24
# (north) and 28 (east) points below a point in it to 27 and 31 above (blocks start every 24 x 28
# points: TerrainUtil.cpp calculate_grid_info); the widest reach, east, is 0.7 x 32 + 31 = 53.4
# grid spacings, 5.34 km at TERRAIN_SPACING's default 100 m. (A waypoint's own check reaches less:
# 10 spacings at 45 deg, 7.1 + 31.) Read only when serving (`loader.terrain_around`), never for planning.
TERRAIN_REACH_M = (0.7 * 32 + 31) * 100.0

Affine6 = tuple[float, float, float, float, float, float]


def expand_tiles(path: str | Path | list) -> list[Path]:
    """The files a terrain entry names: one file, a list of tiles, or every raster in a folder."""
    paths = [Path(p) for p in path] if isinstance(path, (list, tuple)) else [Path(path)]
    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted(f for f in p.iterdir() if f.suffix.lower() in RASTER_SUFFIXES)
            if not found:
                raise InputError(p, "terrain.file", f"the folder holds no raster ({', '.join(RASTER_SUFFIXES)})")
            files.extend(found)
        elif not p.is_file():  # a device or a fifo exists but is no raster: say so, not "no such file"
            raise InputError(p, "terrain.file", "not a regular file" if p.exists() else "no such file")
        else:
            files.append(p)
    if not files:
        raise InputError(None, "terrain.file", "no terrain file given")
    return files


def crs_string(crs) -> str:
    """An EPSG code where the CRS has one (readable in reports), else its WKT, for pyproj."""
    epsg = crs.to_epsg()
    return f"EPSG:{epsg}" if epsg else crs.to_wkt()


MAX_GRID_CELLS = 50_000_000  # any grid read or resampled: 400 MB as float64 (a 7,000 x 7,000 window)
SOURCE_MARGIN_CELLS = 2 * CLIP_MARGIN_CELLS + 2  # source cells kept around a clipped area: the target's margin, bilinear's neighbour, distortion


def check_grid_size(file: object, rows: int, cols: int, what: str) -> None:
    """Refuse a grid whose cells would exhaust memory, before a byte of it is allocated: a 75 KB
    sparse GeoTIFF can claim 40,000 x 40,000 cells (12 GiB as float64) in its header."""
    if rows * cols > MAX_GRID_CELLS:
        raise InputError(file, "terrain.file", f"{what} is {rows:,} x {cols:,} cells ({rows * cols:,}), more than the "
                         f"{MAX_GRID_CELLS:,} a terrain grid may hold; give an [area] in lat/lon to read only its window, "
                         "or a coarser DEM")


def _clip_bounds(clip_wgs84: tuple[float, float, float, float], crs) -> tuple[np.ndarray, np.ndarray]:
    """The WGS84 box's edges (densified: they curve in most CRSs) as points in `crs`."""
    lo_lon, lo_lat, hi_lon, hi_lat = clip_wgs84
    t = np.linspace(0.0, 1.0, 33)
    lon = np.concatenate([lo_lon + t * (hi_lon - lo_lon), np.full(33, hi_lon), hi_lon - t * (hi_lon - lo_lon), np.full(33, lo_lon)])
    lat = np.concatenate([np.full(33, lo_lat), lo_lat + t * (hi_lat - lo_lat), np.full(33, hi_lat), hi_lat - t * (hi_lat - lo_lat)])
    X, Y = _transformer("EPSG:4326", crs).transform(lon, lat)
    return np.asarray(X), np.asarray(Y)


def _window(ds, X: np.ndarray, Y: np.ndarray):
    """The dataset's window (whole cells, any affine, rotated too) covering the points plus a margin."""
    from rasterio.windows import Window

    cols, rows = ~ds.transform @ (X, Y)
    cols, rows = np.asarray(cols), np.asarray(rows)
    if not (np.isfinite(cols).all() and np.isfinite(rows).all()):
        return None
    m = SOURCE_MARGIN_CELLS
    c0, c1 = max(int(np.floor(cols.min())) - m, 0), min(int(np.ceil(cols.max())) + m, ds.width)
    r0, r1 = max(int(np.floor(rows.min())) - m, 0), min(int(np.ceil(rows.max())) + m, ds.height)
    if c1 - c0 < 2 or r1 - r0 < 2:
        return None
    return Window(c0, r0, c1 - c0, r1 - r0)


CELL_RANGE_M = (0.01, 1e6)  # a cell's ground size: finer than any survey, coarser than nothing useful


def _check_header(f: Path, ds) -> None:
    """What the header claims, checked before it is used: a band of real numbers (a complex or
    0-band raster is no DEM) and a georeference that is one (finite, invertible, and for degrees
    on the globe): a zero or 1e300-degree cell used to end in a ZeroDivisionError or a PROJ error."""
    if ds.count < 1:
        raise InputError(f, "terrain.file", "the raster has no band")
    kind = np.dtype(ds.dtypes[0]).kind
    if kind not in "iuf":
        raise InputError(f, "terrain.file", f"band 1 holds {ds.dtypes[0]} values, not heights (integers or floats)")
    t = ds.transform
    coefficients = (t.a, t.b, t.c, t.d, t.e, t.f)
    det = t.a * t.e - t.b * t.d
    if not all(np.isfinite(coefficients)) or not np.isfinite(det) or det == 0:
        raise InputError(f, "terrain.file", f"the raster's geotransform {tuple(float(v) for v in coefficients)} is "
                         "degenerate (a zero, infinite or NaN cell size or origin)")
    if ds.crs is not None and ds.crs.is_geographic:
        left, bottom, right, top = ds.bounds
        if not (-540 <= min(left, right) and max(left, right) <= 540 and -90.001 <= min(bottom, top)
                and max(bottom, top) <= 90.001):
            raise InputError(f, "terrain.file", f"the raster's footprint {tuple(float(v) for v in ds.bounds)} "
                             "is not on the globe (degrees)")


ASCII_CHUNK_BYTES = 1 << 20  # an ESRI ASCII grid is scanned a megabyte at a time: memory stays bounded
_ASCII_NUMBER = rb"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_ASCII_FLOAT_WORD = rb"|[+-]?(?:nan|inf|infinity)"  # what GDAL reads as NaN/inf in a float grid


def check_ascii_numbers(f: Path, allow_nan: bool) -> None:
    """Refuse an ESRI ASCII grid whose cells hold a token that is no number: GDAL's AAIGrid
    driver reads `nan`, `abc` or `1.2.3` silently as 0 m in an integer grid (and as 0 for
    anything but nan/inf in a float one), so a DEM of holes passed every check as sea level.
    Streams the file `ASCII_CHUNK_BYTES` at a time; names the first bad cell's row and column."""
    import re

    token = _ASCII_NUMBER + (_ASCII_FLOAT_WORD if allow_nan else b"")
    # a token (whitespace before it) that is not a number ending at whitespace: lookarounds, no backtracking blow-up
    bad = re.compile(rb"(?<!\S)(?!(?:" + token + rb")(?!\S))\S+", re.IGNORECASE)
    with open(f, "rb") as fh:
        ncols, data_start = None, 0
        while True:  # header: lines whose first token is a keyword (ncols, nrows, ..., NODATA_value)
            line = fh.readline(4096)
            words = line.split()
            if not words or not words[0][:1].isalpha() or words[0].lower() in (b"nan", b"inf", b"infinity"):
                break
            if words[0].lower() == b"ncols" and len(words) > 1 and words[1].isdigit():
                ncols = int(words[1])
            data_start = fh.tell()
        fh.seek(data_start)
        seen, carry = 0, b""
        while True:
            block = fh.read(ASCII_CHUNK_BYTES)
            text = carry + block
            cut = len(text) if not block else max(text.rfind(b" "), text.rfind(b"\n"), text.rfind(b"\t"),
                                                   text.rfind(b"\r")) + 1
            head, carry = text[:cut], text[cut:]
            found = bad.search(head)
            if found is not None:
                at = seen + len(head[:found.start()].split())
                where = f"row {at // ncols}, column {at % ncols}" if ncols else f"value {at}"
                raise InputError(f, "terrain.file", f"the ASCII grid's cell at {where} holds "
                                 f"{found.group()[:20].decode('latin-1')!r}, not a number (GDAL would read it as 0 m)")
            seen += len(head.split())
            if not block:
                return


def check_cell_size(file: object, dx: float, dy: float) -> None:
    """A cell's ground size within CELL_RANGE_M: legs are sampled every half cell, so a
    nanometre cell would make every check a memory bomb."""
    low, high = CELL_RANGE_M
    if not (low <= dx <= high and low <= dy <= high):
        raise InputError(file, "terrain.file", f"cells of {dx:.3g} x {dy:.3g} m are outside [{low:g}, {high:g}] m")


def _open_all(files: list[Path], crs: str | None, clip_wgs84: tuple[float, float, float, float] | None = None):
    """(heights float64 with NaN nodata, rasterio Affine of the whole raster's cell corners, horizontal
    CRS or None, (column, row) of the heights' first cell in the whole raster, the vertical datum
    the CRS declares or None: `datum.declared_datum`), tiles merged.

    Each raster is sized from its header before a cell is read, and only the window under
    `clip_wgs84` (plus a margin) is read when the area is given: a continent-sized mosaic
    costs what the flight area costs. The whole raster's affine and the window's offset, not
    the window's own affine, so that every index computed from them is bit for bit what it was
    when the whole raster was read (the integer offset subtracts exactly)."""
    import rasterio
    from rasterio.crs import CRS
    from rasterio.errors import NotGeoreferencedWarning

    datasets = []
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            for f in files:
                try:
                    datasets.append(rasterio.open(f))
                except Exception as exc:  # GDAL's own reason, on one line
                    raise InputError(f, "terrain.file", f"unreadable as a raster: {str(exc).splitlines()[0]}") from None
                _check_header(f, datasets[-1])
                if datasets[-1].driver == "AAIGrid":
                    check_ascii_numbers(f, allow_nan=np.dtype(datasets[-1].dtypes[0]).kind == "f")
            try:
                given = CRS.from_user_input(crs) if crs else None
            except Exception as exc:
                raise InputError(files[0], "terrain.crs", f"not a CRS pyproj/GDAL knows: {exc}") from None
            ref = given or datasets[0].crs
            for f, ds in zip(files, datasets):
                if not given and (ds.crs or None) != (ref or None):
                    raise InputError(f, "terrain.file", f"tile CRS {ds.crs} differs from {files[0].name}'s {ref}")
            vertical = None
            if ref:  # a compound or 3-D CRS: its horizontal part places the grid, its vertical part says what the heights are
                horizontal, vertical = declared_datum(ref.to_wkt(), files[0])
                ref = ref if vertical is None else CRS.from_wkt(horizontal)
            clip = _clip_bounds(clip_wgs84, ref) if clip_wgs84 is not None and ref else None
            if len(datasets) == 1:
                ds = datasets[0]
                window = _window(ds, *clip) if clip is not None else None
                if clip is not None and window is None:
                    raise InputError(files[0], "terrain.file", "the raster does not cover the [area] box")
                rows, cols = (window.height, window.width) if window is not None else (ds.height, ds.width)
                check_grid_size(files[0], rows, cols, "the raster's window under the area" if window else "the raster")
                try:
                    heights = ds.read(1, window=window, masked=True).astype(np.float64).filled(np.nan)
                except Exception as exc:  # truncated data: GDAL's reason is in the chained error
                    reason = str(exc.__cause__ or exc).splitlines()[0]
                    raise InputError(files[0], "terrain.file", f"unreadable as a raster: {reason}") from None
                transform = ds.transform
                offset = (int(window.col_off), int(window.row_off)) if window is not None else (0, 0)
            else:
                heights, transform, offset = _merge(files, datasets, clip)
    finally:
        for ds in datasets:
            ds.close()
    return heights, transform, ref or None, offset, vertical


def _merge(files: list[Path], datasets: list, clip) -> tuple[np.ndarray, object, tuple[int, int]]:
    """Tiles merged with rasterio.merge, over the area's box (whole cells of the mosaic's own
    lattice, so no cell is resampled) only when one is given; the size of the result checked
    before merging. Returns as `_open_all`: the whole mosaic's affine and the window's offset."""
    from rasterio.transform import Affine
    from rasterio.errors import MergeError
    from rasterio.merge import merge

    if any(ds.transform.b != 0 or ds.transform.d != 0 for ds in datasets):
        raise InputError(files[0], "terrain.file", "rotated tiles cannot be merged; mosaic them into a VRT")
    # the mosaic rasterio.merge makes without bounds: the union, at the first tile's resolution
    left, top = min(ds.bounds.left for ds in datasets), max(ds.bounds.top for ds in datasets)
    right, bottom = max(ds.bounds.right for ds in datasets), min(ds.bounds.bottom for ds in datasets)
    res_x, res_y = datasets[0].res
    whole = Affine.translation(left, top) @ Affine.scale(res_x, -res_y)
    width, height = int(round((right - left) / res_x)), int(round((top - bottom) / res_y))
    bounds, (c0, r0, cols, rows) = None, (0, 0, width, height)
    if clip is not None:
        X, Y = clip
        cols_f, rows_f = (np.asarray(v) for v in ~whole @ (X, Y))
        m = SOURCE_MARGIN_CELLS
        c0, c1 = max(int(np.floor(cols_f.min())) - m, 0), min(int(np.ceil(cols_f.max())) + m, width)
        r0, r1 = max(int(np.floor(rows_f.min())) - m, 0), min(int(np.ceil(rows_f.max())) + m, height)
        if c1 - c0 < 2 or r1 - r0 < 2:
            raise InputError(files[0], "terrain.file", "the tiles do not cover the [area] box")
        cols, rows = c1 - c0, r1 - r0
        bounds = (left + c0 * res_x, top - r1 * res_y, left + c1 * res_x, top - r0 * res_y)
    check_grid_size(files[0], rows, cols, f"the merge of {len(files)} tiles" + (" under the area" if bounds else ""))
    try:
        merged, _ = merge(datasets, bounds=bounds, dtype="float64", nodata=np.nan, masked=True)
    except MergeError as exc:  # flipped tiles and the like: rasterio's reason, on one line
        raise InputError(files[0], "terrain.file", f"the tiles cannot be merged: {exc}") from None
    return np.ma.filled(merged[0], np.nan).astype(np.float64), whole, (c0, r0)


def _centres(transform) -> Affine6:
    """The affine of cell-centre indices (col, row integers) from rasterio's cell-corner affine."""
    t = transform  # written out, not composed, so a 5 m grid's centres stay exact (566712.5, not ...0009)
    return (t.a, t.b, t.c + 0.5 * t.a + 0.5 * t.b, t.d, t.e, t.f + 0.5 * t.d + 0.5 * t.e)


def _transformer(src, dst):
    """pyproj's transformer between two CRSs (rasterio CRS objects as WKT), built once per pair."""
    return _cached_transformer(*(c if isinstance(c, str) else c.to_wkt() for c in (src, dst)))


def _aeqd(lat: float, lon: float) -> str:
    return f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"


def _index_points(a6: Affine6, cols: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a, b, c, d, e, f = a6
    return a * cols + b * rows + c, d * cols + e * rows + f


def _true_to_scale(crs, transform, lon: float, lat: float) -> bool:
    """Projected in metres, north-up, and scale factor at the area's centre within NATIVE_SCALE_TOL."""
    from pyproj import CRS, Proj

    pc = CRS.from_user_input(crs.to_wkt())
    if not pc.is_projected or transform.b != 0 or transform.d != 0 or transform.a <= 0 or transform.e >= 0:
        return False
    if any(ax.unit_name not in ("metre", "meter") for ax in pc.axis_info[:2]):
        return False
    f = Proj(pc).get_factors(lon, lat)
    return max(abs(f.meridional_scale - 1.0), abs(f.parallel_scale - 1.0)) <= NATIVE_SCALE_TOL


def _footprint_centre(heights, a6: Affine6, crs, file: object = None) -> tuple[float, float]:
    rows, cols = heights.shape
    x, y = _index_points(a6, np.array((cols - 1) / 2), np.array((rows - 1) / 2))
    lon, lat = _transformer(crs, "EPSG:4326").transform(x, y)
    if not (np.isfinite(lon) and np.isfinite(lat) and abs(lat) <= 90 and abs(lon) <= 540):
        raise InputError(file, "terrain.file", f"the raster's centre ({float(x):g}, {float(y):g}) in its CRS is not "
                         "on the globe (a georeference off the CRS's area of use)")
    return float(lon), float(lat)


LOCAL_FRAMES = ("auto", "aeqd")  # auto: a true-to-scale projected raster as stored; aeqd: always resample


def read_grid(files: list[Path], *, frame: str, nodata: float | None, crs: str | None, cell_size_m: float | None,
              clip_wgs84: tuple[float, float, float, float] | None, local_frame: str = "auto"):
    """(heights, CRS string or None, cell-centre index -> CRS affine or None, (dx, dy) metres, the
    vertical datum the raster's CRS declares or None)."""
    heights, transform, src_crs, offset, vertical = _open_all(files, crs, clip_wgs84 if frame == "metric" else None)
    if nodata is not None:
        heights[np.isclose(heights, nodata, rtol=1e-6, atol=0.0)] = np.nan
    a6 = _centres(transform)  # of the whole raster; the heights start at `offset` in it
    if src_crs is None:  # a bare grid: the frame's metres are given, the scenario's [geo] places it
        if cell_size_m is None:
            raise InputError(files[0], "terrain.file", "the raster has no CRS: give terrain.crs, or cell_size_m and "
                             "a [geo] origin")
        return heights, None, None, (float(cell_size_m), float(cell_size_m)), None
    if clip_wgs84 is not None:
        lon, lat = 0.5 * (clip_wgs84[0] + clip_wgs84[2]), 0.5 * (clip_wgs84[1] + clip_wgs84[3])
    else:
        lon, lat = _footprint_centre(heights, a6, src_crs, files[0])
    if frame == "pixel" or (local_frame == "auto" and _true_to_scale(src_crs, transform, lon, lat)):
        a6 = _centres(transform @ transform.translation(*offset)) if offset != (0, 0) else a6  # the window's own
        cell = _cell_metres(heights.shape, a6, src_crs, lon, lat) if cell_size_m is None else (cell_size_m,) * 2
        if frame == "metric":  # the pixel frame counts pixels, whatever their ground size
            check_cell_size(files[0], *cell)
        return heights, crs_string(src_crs), a6, (float(cell[0]), float(cell[1])), vertical
    return (*_reproject_local(files[0], heights, offset, a6, src_crs, lon, lat, clip_wgs84, cell_size_m), vertical)


def _cell_metres(shape, a6: Affine6, crs, lon: float, lat: float) -> tuple[float, float]:
    """Ground size of one cell (column step, row step) at the area's centre (lon, lat), measured
    in an azimuthal-equidistant frame there (exact distances from its centre)."""
    from pyproj import CRS

    pc = CRS.from_user_input(crs.to_wkt())
    a, b, c, d, e, f = a6
    if pc.is_projected and all(ax.unit_name in ("metre", "meter") for ax in pc.axis_info[:2]) and b == d == 0:
        return abs(a), abs(e)  # a metre grid: its own cell size
    X, Y = _transformer("EPSG:4326", crs).transform(lon, lat)  # the source cell under the centre
    det = a * e - b * d
    c0 = float(np.clip(np.round((e * (X - c) - b * (Y - f)) / det), 0, shape[1] - 2))
    r0 = float(np.clip(np.round((a * (Y - f) - d * (X - c)) / det), 0, shape[0] - 2))
    x, y = _index_points(a6, np.array([c0, c0 + 1, c0]), np.array([r0, r0, r0 + 1]))
    lon_, lat_ = _transformer(crs, "EPSG:4326").transform(x, y)
    ex, ny = _transformer("EPSG:4326", _aeqd(float(lat_[0]), float(lon_[0]))).transform(lon_, lat_)
    return float(np.hypot(ex[1] - ex[0], ny[1] - ny[0])), float(np.hypot(ex[2] - ex[0], ny[2] - ny[0]))


def _reproject_local(file: Path, heights, offset: tuple[int, int], a6: Affine6, src_crs, lon: float, lat: float,
                     clip_wgs84, cell_size_m):
    """Bilinear reprojection into an azimuthal-equidistant frame centred at (lat, lon), north-up."""
    from rasterio.transform import from_origin
    from shapely.geometry import Polygon

    dst = _aeqd(lat, lon)
    to_dst = _transformer(src_crs, dst)
    # a window's shape is its own; _cell_metres clips its probe cell to the whole raster it was read from
    shape = (heights.shape[0] + offset[1], heights.shape[1] + offset[0])
    dx, dy = _cell_metres(shape, a6, src_crs, lon, lat) if cell_size_m is None else (cell_size_m,) * 2
    check_cell_size(file, dx, dy)
    if clip_wgs84 is not None:
        bx, by = _clip_bounds(clip_wgs84, dst)
        m = CLIP_MARGIN_CELLS
        x0, x1, y0, y1 = bx.min() - m * dx, bx.max() + m * dx, by.min() - m * dy, by.max() + m * dy
    else:  # the whole raster was read (offset 0)
        rows, cols = heights.shape
        # the ring of outermost cell centres, densified: inside it bilinear reads only real cells
        cs, rs = np.arange(cols, dtype=float), np.arange(rows, dtype=float)
        ring_c = np.concatenate([cs, np.full(rows, cols - 1.0), cs[::-1], np.zeros(rows)])
        ring_r = np.concatenate([np.zeros(cols), rs, np.full(cols, rows - 1.0), rs[::-1]])
        ex, ny = to_dst.transform(*_index_points(a6, ring_c, ring_r))
        x0, y0, x1, y1 = _inner_box(Polygon(np.column_stack([ex, ny])))
    ncols, nrows = int(np.floor((x1 - x0) / dx)), int(np.floor((y1 - y0) / dy))
    if ncols < 2 or nrows < 2:
        raise InputError(file, "terrain.file", f"the raster covers less than 2x2 cells of the area ({nrows}x{ncols})")
    check_grid_size(file, nrows, ncols, f"the area's grid at the raster's {dx:.3g} x {dy:.3g} m cells")
    dst_transform = from_origin(x0, y0 + nrows * dy, dx, dy)
    out = _resample(heights, offset, a6, src_crs, dst, _centres(dst_transform), (nrows, ncols))
    return out, dst, _centres(dst_transform), (float(dx), float(dy))


RESAMPLE_ROWS = 256  # target rows per block: bounds the temporaries for large tiles


def _resample(heights: np.ndarray, offset: tuple[int, int], src: Affine6, src_crs, dst_crs: str, dst: Affine6,
              shape) -> np.ndarray:
    """Bilinear heights at every target cell centre, each centre transformed exactly by pyproj.

    Not `rasterio.warp.reproject`: GDAL's warper approximates the transform to 1/8 of a cell,
    which moved heights by up to 0.27 m on a smooth 150 m-amplitude test surface where this
    exact version stays at the interpolation's own 0.08 m. NaN (nodata, or outside the source)
    propagates: a target cell is a hole when any of its four source neighbours is. `src` is the
    whole raster's affine and `offset` the (column, row) of `heights`' first cell in it (a window).
    """
    inv = _transformer(dst_crs, src_crs)
    a, b, c, d, e, f = src
    det = a * e - b * d
    rows_s, cols_s = heights.shape
    out = np.empty(shape)
    for r0 in range(0, shape[0], RESAMPLE_ROWS):
        rr, cc = np.mgrid[r0: min(r0 + RESAMPLE_ROWS, shape[0]), 0: shape[1]].astype(float)
        X, Y = inv.transform(*_index_points(dst, cc, rr))
        X, Y = np.asarray(X) - c, np.asarray(Y) - f
        col, row = (e * X - b * Y) / det - offset[0], (a * Y - d * X) / det - offset[1]
        inside = (col >= 0) & (col <= cols_s - 1) & (row >= 0) & (row <= rows_s - 1)
        c0 = np.clip(np.floor(col), 0, cols_s - 2).astype(np.intp)
        r0_ = np.clip(np.floor(row), 0, rows_s - 2).astype(np.intp)
        fc, fr = col - c0, row - r0_
        top = heights[r0_, c0] * (1 - fc) + heights[r0_, c0 + 1] * fc
        bottom = heights[r0_ + 1, c0] * (1 - fc) + heights[r0_ + 1, c0 + 1] * fc
        out[r0: r0 + rr.shape[0]] = np.where(inside, top * (1 - fr) + bottom * fr, np.nan)
    return out


def _inner_box(footprint) -> tuple[float, float, float, float]:
    """The largest box around the footprint's centre, a scaled copy of its bounding box, that the
    footprint contains (bisection on the scale): the default grid of a reprojected raster."""
    from shapely.geometry import box

    bx0, by0, bx1, by1 = footprint.bounds
    cx, cy = footprint.centroid.x, footprint.centroid.y
    hw, hh = max(cx - bx0, bx1 - cx), max(cy - by0, by1 - cy)
    lo, hi = 0.0, 1.0
    for _ in range(40):
        s = 0.5 * (lo + hi)
        if footprint.contains(box(cx - s * hw, cy - s * hh, cx + s * hw, cy + s * hh)):
            lo = s
        else:
            hi = s
    s = lo
    return cx - s * hw, cy - s * hh, cx + s * hw, cy + s * hh
