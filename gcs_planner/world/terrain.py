"""DEM grids: loading (GeoTIFF, SRTM .hgt, ESRI ASCII grid, .npy), frames and batched height lookup.

A `Terrain` holds the elevation grid exactly as stored (row 0 first) and two affine maps:

* planning frame (x, y) -> fractional array index (col, row), used by the cost model;
* array index (col, row) -> the DEM's own CRS coordinates, used to georeference missions.

Two planning frames exist, because the paper's numbers and a real flight need different ones:

* ``pixel`` (SPSO's MATLAB convention, for reproducing the paper): x is the 1-based column,
  y the 1-based row of the file as stored (no flip), one unit per pixel whatever the pixel
  size. Cell (row r, col c) has its centre at x = c + 1, y = r + 1.
* ``metric``: x east and y north in metres from the south-west corner of the grid. Cell
  (r, c) has its centre at x = (c + 0.5) * dx, y = (rows - r - 0.5) * dy.

Heights are metres above mean sea level. Lookups are vectorised over any leading shape.
"""

from __future__ import annotations

import logging
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

FRAMES = ("pixel", "metric")
SAMPLINGS = ("nearest", "bilinear")
FORMATS = ("geotiff", "hgt", "ascii", "npy")

# WGS84 radii of curvature, for the size of a geographic (degree) cell in metres.
_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class Terrain:
    """An elevation grid with its planning frame and georeference."""

    heights: np.ndarray  # (rows, cols) float64, metres AMSL, as stored (row 0 = first row)
    frame: str  # "pixel" or "metric"
    cell_size_m: tuple[float, float]  # (east, north) size of one cell in metres
    crs: str | None  # the grid's CRS as pyproj understands it ("EPSG:28348"), or None
    index_to_crs: tuple[float, float, float, float] | None  # (x0, dx, y0, dy): X = x0 + col*dx
    source: str

    @property
    def shape(self) -> tuple[int, int]:
        return self.heights.shape  # type: ignore[return-value]

    # ----- frame <-> index -------------------------------------------------------------
    def to_index(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fractional (col, row) of planning-frame points; integer values are cell centres."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if self.frame == "pixel":
            return x - 1.0, y - 1.0
        dx, dy = self.cell_size_m
        return x / dx - 0.5, (self.shape[0] - 0.5) - y / dy

    def from_index(self, col: np.ndarray, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Planning-frame (x, y) of fractional array indices (inverse of `to_index`)."""
        col = np.asarray(col, dtype=float)
        row = np.asarray(row, dtype=float)
        if self.frame == "pixel":
            return col + 1.0, row + 1.0
        dx, dy = self.cell_size_m
        return (col + 0.5) * dx, (self.shape[0] - 0.5 - row) * dy

    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the planning frame over which heights are defined.

        Pixel frame: [1, cols] x [1, rows] as SPSO's model bounds. Metric frame: between the
        outermost cell centres, so bilinear lookups never extrapolate.
        """
        rows, cols = self.shape
        x0, y0 = self.from_index(np.array(0.0), np.array(rows - 1.0))
        x1, y1 = self.from_index(np.array(cols - 1.0), np.array(0.0))
        return float(min(x0, x1)), float(max(x0, x1)), float(min(y0, y1)), float(max(y0, y1))

    # ----- height lookup ---------------------------------------------------------------
    def height(self, x: np.ndarray, y: np.ndarray, sampling: str = "bilinear") -> np.ndarray:
        """Terrain height (m AMSL) at planning-frame points; points outside are clamped to the edge.

        ``nearest`` reproduces MATLAB's ``H(round(y), round(x))`` (round half away from zero,
        which for non-negative indices is floor(v + 0.5)); ``bilinear`` interpolates between
        the four surrounding cell centres.
        """
        col, row = self.to_index(x, y)
        rows, cols = self.shape
        if sampling == "nearest":
            c = np.clip(np.floor(col + 0.5), 0, cols - 1).astype(np.intp)
            r = np.clip(np.floor(row + 0.5), 0, rows - 1).astype(np.intp)
            return self.heights[r, c]
        if sampling != "bilinear":
            raise ValueError(f"unknown terrain sampling {sampling!r}")
        col = np.clip(col, 0.0, cols - 1.0)
        row = np.clip(row, 0.0, rows - 1.0)
        c0 = np.minimum(np.floor(col).astype(np.intp), cols - 2)
        r0 = np.minimum(np.floor(row).astype(np.intp), rows - 2)
        fc = col - c0
        fr = row - r0
        h = self.heights
        top = h[r0, c0] * (1.0 - fc) + h[r0, c0 + 1] * fc
        bottom = h[r0 + 1, c0] * (1.0 - fc) + h[r0 + 1, c0 + 1] * fc
        return top * (1.0 - fr) + bottom * fr

    def sample_step(self) -> float:
        """Step along a leg for terrain checks: half the smallest cell, so that every cell a leg
        crosses is sampled, and a one-cell ridge is seen near its centre, not only at its edges."""
        return 0.5 if self.frame == "pixel" else 0.5 * min(self.cell_size_m)

    def check_finite(self, x_range: tuple[float, float], y_range: tuple[float, float]) -> None:
        """Reject NaN or nodata (stored as NaN) anywhere under the flight area."""
        col0, row0 = self.to_index(np.array(x_range[0]), np.array(y_range[0]))
        col1, row1 = self.to_index(np.array(x_range[1]), np.array(y_range[1]))
        rows, cols = self.shape
        c_lo = int(np.clip(np.floor(min(col0, col1)), 0, cols - 1))
        c_hi = int(np.clip(np.ceil(max(col0, col1)), 0, cols - 1))
        r_lo = int(np.clip(np.floor(min(row0, row1)), 0, rows - 1))
        r_hi = int(np.clip(np.ceil(max(row0, row1)), 0, rows - 1))
        window = self.heights[r_lo : r_hi + 1, c_lo : c_hi + 1]
        bad = ~np.isfinite(window)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise InputError(
                self.source,
                "elevation",
                f"{int(bad.sum())} nodata/NaN cells under the flight area "
                f"(first at row {r + r_lo}, column {c + c_lo})",
            )


# ----- loading ---------------------------------------------------------------------------
def detect_format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in (".tif", ".tiff"):
        return "geotiff"
    if suffix == ".hgt":
        return "hgt"
    if suffix in (".asc", ".grd"):
        return "ascii"
    if suffix == ".npy":
        return "npy"
    raise InputError(path, "terrain.format", f"cannot tell the DEM format from suffix {suffix!r}; set one of {', '.join(FORMATS)}")


def load_terrain(
    path: str | Path,
    *,
    frame: str = "metric",
    fmt: str | None = None,
    cell_size_m: float | None = None,
    nodata: float | None = None,
    crs: str | None = None,
) -> Terrain:
    """Load a DEM file into a `Terrain`; every failure is an `InputError` naming the file.

    `cell_size_m` and `crs` are needed only where the file has no georeference (.npy) or to
    override it; `nodata` adds a nodata value to the one the file declares.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "terrain.file", "no such file")
    fmt = fmt or detect_format(path)
    loaders = {"geotiff": _read_geotiff, "hgt": _read_hgt, "ascii": _read_ascii, "npy": _read_npy}
    if fmt not in loaders:
        raise InputError(path, "terrain.format", f"unknown format {fmt!r}; expected one of {', '.join(FORMATS)}")
    if frame not in FRAMES:
        raise InputError(path, "terrain.frame", f"unknown frame {frame!r}; expected one of {', '.join(FRAMES)}")
    try:
        heights, file_nodata, file_crs, transform = loaders[fmt](path)
    except InputError:
        raise
    except Exception as exc:  # a corrupt or foreign file: say so in one line
        raise InputError(path, "terrain.file", f"unreadable as {fmt}: {exc}") from None
    heights = np.array(heights, dtype=np.float64)
    if heights.ndim != 2 or min(heights.shape) < 2:
        raise InputError(path, "terrain.file", f"expected a 2-D grid of at least 2x2, got shape {heights.shape}")
    for value in (file_nodata, nodata):
        if value is not None:
            heights[np.isclose(heights, value, rtol=1e-6, atol=0.0)] = np.nan
    crs = crs or file_crs
    cell = _cell_size_m(path, heights.shape, crs, transform, cell_size_m)
    heights.setflags(write=False)
    return Terrain(heights=heights, frame=frame, cell_size_m=cell, crs=crs, index_to_crs=transform, source=str(path))


def _cell_size_m(path: Path, shape, crs, transform, cell_size_m) -> tuple[float, float]:
    if cell_size_m is not None:
        if not cell_size_m > 0:
            raise InputError(path, "terrain.cell_size_m", f"must be positive, got {cell_size_m}")
        return float(cell_size_m), float(cell_size_m)
    if transform is None:
        raise InputError(path, "terrain.cell_size_m", "the file has no georeference: give the cell size in metres")
    _, dx, y0, dy = transform
    if crs is not None and _is_geographic(crs):
        lat = math.radians(y0 + dy * shape[0] / 2.0)
        s = math.sin(lat) ** 2
        north = _WGS84_A * (1 - _WGS84_E2) / (1 - _WGS84_E2 * s) ** 1.5  # meridian radius
        east = _WGS84_A / math.sqrt(1 - _WGS84_E2 * s) * math.cos(lat)
        return abs(dx) * math.radians(1) * east, abs(dy) * math.radians(1) * north
    return abs(dx), abs(dy)


def _is_geographic(crs: str) -> bool:
    from pyproj import CRS

    return CRS.from_user_input(crs).is_geographic


def _read_npy(path: Path):
    return np.load(path, allow_pickle=False), None, None, None


def _read_hgt(path: Path):
    """SRTM tile: big-endian int16, square, void -32768; the name gives the SW corner (N36W084)."""
    raw = np.fromfile(path, dtype=">i2")
    side = int(round(math.sqrt(raw.size)))
    if side * side != raw.size:
        raise InputError(path, "terrain.file", f"{raw.size} samples is not a square SRTM tile")
    m = re.match(r"([NS])(\d{2})([EW])(\d{3})", path.stem.upper())
    if not m:
        raise InputError(path, "terrain.file", "SRTM file name must encode its corner, like N36W084.hgt")
    lat = int(m.group(2)) * (1 if m.group(1) == "N" else -1)
    lon = int(m.group(4)) * (1 if m.group(3) == "E" else -1)
    step = 1.0 / (side - 1)  # samples sit on the tile edges (pixel is point)
    return raw.reshape(side, side), -32768.0, "EPSG:4326", (float(lon), step, float(lat + 1), -step)


def _read_ascii(path: Path):
    """ESRI ASCII grid, with an optional `.prj` sidecar (WKT) for its CRS."""
    header: dict[str, float] = {}
    with path.open("r", encoding="ascii", errors="replace") as fh:
        lines_read = 0
        while True:
            pos = fh.tell()
            line = fh.readline()
            parts = line.split()
            if len(parts) == 2 and parts[0][0].isalpha():
                header[parts[0].lower()] = float(parts[1])
                lines_read += 1
                continue
            fh.seek(pos)
            break
        data = np.loadtxt(fh, dtype=np.float64, ndmin=2)
    for key in ("ncols", "nrows"):
        if key not in header:
            raise InputError(path, key, "missing from the ESRI ASCII header")
    rows, cols = int(header["nrows"]), int(header["ncols"])
    if data.shape != (rows, cols):
        raise InputError(path, "nrows/ncols", f"header says {rows}x{cols} but the file holds {data.shape[0]}x{data.shape[1]}")
    dx = header.get("dx", header.get("cellsize"))
    dy = header.get("dy", header.get("cellsize"))
    if dx is None or dy is None:
        raise InputError(path, "cellsize", "missing from the ESRI ASCII header")
    x0 = _lower_left_centre(path, header, "x", dx)
    y_bottom = _lower_left_centre(path, header, "y", dy)
    crs = None
    prj = path.with_suffix(".prj")
    if prj.is_file():
        from pyproj import CRS

        crs = CRS.from_wkt(prj.read_text()).to_string()
    # transform maps cell-centre indices: row 0 is the northern edge
    transform = (x0, dx, y_bottom + dy * (rows - 1), -dy)
    return data, header.get("nodata_value"), crs, transform


def _lower_left_centre(path: Path, header: dict[str, float], axis: str, cell: float) -> float:
    """Centre of the lower-left cell along `axis`, from either xllcenter or xllcorner (likewise y)."""
    if f"{axis}llcenter" in header:
        return header[f"{axis}llcenter"]
    if f"{axis}llcorner" in header:
        return header[f"{axis}llcorner"] + cell / 2
    raise InputError(path, f"{axis}llcorner", "missing from the ESRI ASCII header")


# GeoTIFF ProjectionGeoKey codes for UTM zones: 16001-16060 north, 16101-16160 south.
_DATUM_UTM_EPSG = {6326: (32600, 32700), 6283: (28300, None), 6269: (26900, None), 6258: (25800, None)}


def _read_geotiff(path: Path):
    import tifffile

    log = logging.getLogger("tifffile")
    level = log.level
    log.setLevel(logging.ERROR)  # tifffile warns about float32 nodata tags it cannot cast
    try:
        with tifffile.TiffFile(path) as tif:
            page = tif.pages[0]
            heights = page.asarray()
            if heights.ndim == 3:
                heights = heights[..., 0] if heights.shape[-1] <= 4 else heights[0]
            nodata_tag = page.tags.get("GDAL_NODATA")
            nodata = float(str(nodata_tag.value).strip().strip("\x00")) if nodata_tag is not None else None
            geo = tif.geotiff_metadata or {}
    finally:
        log.setLevel(level)
    transform = None
    if "ModelPixelScale" in geo and "ModelTiepoint" in geo:
        sx, sy = geo["ModelPixelScale"][:2]
        i, j, _, tx, ty = geo["ModelTiepoint"][:5]
        pixel_is_area = int(geo.get("GTRasterTypeGeoKey", 1)) == 1
        half = 0.5 if pixel_is_area else 0.0  # move the tie point to the centre of cell (0, 0)
        transform = (tx + (half - i) * sx, sx, ty - (half - j) * sy, -sy)
    return heights, nodata, _geotiff_crs(path, geo), transform


def _geotiff_crs(path: Path, geo: dict) -> str | None:
    for key in ("ProjectedCSTypeGeoKey", "GeographicTypeGeoKey"):
        code = geo.get(key)
        if code is not None and 1024 <= int(code) < 32767:
            return f"EPSG:{int(code)}"
    projection = geo.get("ProjectionGeoKey")
    datum = geo.get("GeogGeodeticDatumGeoKey")
    if projection is not None and datum is not None:
        code = int(projection)
        zone, south = (code - 16000, False) if 16001 <= code <= 16060 else (code - 16100, True)
        bases = _DATUM_UTM_EPSG.get(int(datum))
        if 1 <= zone <= 60 and bases is not None:
            base = bases[1] if south and bases[1] is not None else bases[0]
            return f"EPSG:{base + zone}"
    if int(geo.get("GTModelTypeGeoKey", 0) or 0) == 2:
        return "EPSG:4326"
    return None
