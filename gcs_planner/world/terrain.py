"""DEM grids: loading (any raster GDAL reads, through `raster`; bare .npy arrays), frames and batched lookup.

A `Terrain` holds the elevation grid exactly as stored (row 0 first) and two affine maps:

* planning frame (x, y) -> fractional array index (col, row), used by the cost model;
* array index (col, row) -> the DEM's own CRS coordinates, used to georeference missions.

Two planning frames exist, because the paper's numbers and a real flight need different ones:

* ``pixel`` (SPSO's MATLAB convention, for reproducing the paper): x is the 1-based column,
  y the 1-based row of the file as stored (no flip), one unit per pixel whatever the pixel
  size. Cell (row r, col c) has its centre at x = c + 1, y = r + 1.
* ``metric``: x east and y north in metres from the south-west corner of the grid. Cell
  (r, c) has its centre at x = (c + 0.5) * dx, y = (rows - r - 0.5) * dy.

Heights are metres above mean sea level: a DEM declared in another vertical datum (its CRS, or
`vertical_datum`) is converted when it is loaded (`world.datum`), or refused. Lookups are
vectorised over any leading shape.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .choices import TerrainFrame, TerrainSampling, VerticalDatum
from .datum import SOURCE_CRS, msl_offset

# "raster" is anything GDAL reads (GeoTIFF, SRTM .hgt, ESRI ASCII, VRT, ...); the older names
# are kept as synonyms so that existing scenario files still load.
FORMATS = ("raster", "geotiff", "hgt", "ascii", "vrt", "npy")
# Heights a DEM may hold (metres AMSL): below the Mariana Trench and above Everest with room to
# spare; a mission's altitude (terrain + at most 10 km) then keeps centimetres in float32.
HEIGHT_RANGE_M = (-12_000.0, 12_000.0)


@dataclass(frozen=True)
class Terrain:
    """An elevation grid with its planning frame and georeference."""

    heights: np.ndarray  # (rows, cols) float64, metres AMSL, as stored (row 0 = first row)
    frame: str  # "pixel" or "metric"
    cell_size_m: tuple[float, float]  # (east, north) size of one cell in metres
    crs: str | None  # the grid's CRS as pyproj understands it ("EPSG:28348"), or None
    # cell-centre index -> CRS, rasterio's order: X = a*col + b*row + c, Y = d*col + e*row + f
    index_to_crs: tuple[float, float, float, float, float, float] | None
    source: str
    vertical_datum: VerticalDatum | None = None  # what the file's heights were measured from; None: taken as MSL

    @property
    def datum_note(self) -> str | None:
        """The datum in words for the report, when one was declared (the raster's CRS or the scenario)."""
        if self.vertical_datum is None:
            return None
        if self.vertical_datum in SOURCE_CRS:
            return f"{self.vertical_datum}, converted to EGM96 mean sea level (MAVLink's AMSL) with PROJ's geoid grid"
        return f"{self.vertical_datum} (mean sea level, MAVLink's AMSL: used as is)"

    @property
    def shape(self) -> tuple[int, int]:
        return self.heights.shape  # type: ignore[return-value]

    # ----- frame <-> index -------------------------------------------------------------
    def to_index(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fractional (col, row) of planning-frame points; integer values are cell centres."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if self.frame == TerrainFrame.PIXEL:
            return x - 1.0, y - 1.0
        dx, dy = self.cell_size_m
        return x / dx - 0.5, (self.shape[0] - 0.5) - y / dy

    def from_index(self, col: np.ndarray, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Planning-frame (x, y) of fractional array indices (inverse of `to_index`)."""
        col = np.asarray(col, dtype=float)
        row = np.asarray(row, dtype=float)
        if self.frame == TerrainFrame.PIXEL:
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
        if sampling == TerrainSampling.NEAREST:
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
        return 0.5 if self.frame == TerrainFrame.PIXEL else 0.5 * min(self.cell_size_m)

    def check_finite(self, x_range: tuple[float, float], y_range: tuple[float, float]) -> None:
        """Reject NaN or nodata (stored as NaN) anywhere under the flight area, and heights outside
        `HEIGHT_RANGE_M`: ±1e30 made every path "break 9 hard limits" (blaming the path, not the
        DEM), and 1e9 m lost 30 m of altitude in a mission's float32 on the wire."""
        col0, row0 = self.to_index(np.array(x_range[0]), np.array(y_range[0]))
        col1, row1 = self.to_index(np.array(x_range[1]), np.array(y_range[1]))
        rows, cols = self.shape
        c_lo = int(np.clip(np.floor(min(col0, col1)), 0, cols - 1))
        c_hi = int(np.clip(np.ceil(max(col0, col1)), 0, cols - 1))
        r_lo = int(np.clip(np.floor(min(row0, row1)), 0, rows - 1))
        r_hi = int(np.clip(np.ceil(max(row0, row1)), 0, rows - 1))
        window = self.heights[r_lo : r_hi + 1, c_lo : c_hi + 1]
        bad = np.isnan(window)  # ±inf is no nodata: the range below names it
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise InputError(
                self.source,
                "elevation",
                f"{int(bad.sum())} nodata/NaN cells under the flight area "
                f"(first at row {r + r_lo}, column {c + c_lo})",
            )
        low, high = HEIGHT_RANGE_M
        wild = ~((window >= low) & (window <= high))
        if wild.any():
            r, c = np.argwhere(wild)[0]
            raise InputError(
                self.source, "elevation",
                f"{int(wild.sum())} cells under the flight area hold heights outside [{low:g}, {high:g}] m AMSL "
                f"(first at row {r + r_lo}, column {c + c_lo}: {window[r, c]:g}); a nodata value the file does not "
                "declare? give terrain.nodata",
            )


# ----- loading ---------------------------------------------------------------------------
def detect_format(path: Path) -> str:
    """"npy" for bare arrays, "raster" for everything else (GDAL recognises files by content)."""
    return "npy" if path.suffix.lower() == ".npy" else "raster"


def load_terrain(
    path: str | Path | list[Path],
    *,
    frame: str = "metric",
    fmt: str | None = None,
    cell_size_m: float | None = None,
    nodata: float | None = None,
    crs: str | None = None,
    clip_wgs84: tuple[float, float, float, float] | None = None,
    local_frame: str = "auto",
    vertical_datum: VerticalDatum | None = None,
) -> Terrain:
    """Load a DEM (a file, several tiles, or a folder of tiles) into a `Terrain`.

    Every failure is an `InputError` naming the file. `cell_size_m` is needed only for a grid
    without georeference (.npy, a raster without CRS); `crs` gives or overrides the file's
    CRS; `nodata` adds a nodata value to the one the file declares; `clip_wgs84` (lon_min,
    lat_min, lon_max, lat_max) keeps only the area of interest of large tiles (metric frame);
    `local_frame` "aeqd" resamples even a true-to-scale projected raster (`raster.read_grid`);
    `vertical_datum` says what the heights are measured from when the raster's CRS does not (a
    different declaration is refused), and heights in a datum other than mean sea level are
    converted to it (`world.datum`).
    """
    from . import raster

    files = raster.expand_tiles(path)
    first = files[0]
    fmt = fmt or detect_format(first)
    if fmt not in FORMATS:
        raise InputError(first, "terrain.format", f"unknown format {fmt!r}; expected one of {', '.join(FORMATS)}")
    if frame not in tuple(TerrainFrame):
        raise InputError(first, "terrain.frame", f"unknown frame {frame!r}; expected one of {', '.join(TerrainFrame)}")
    if cell_size_m is not None and not cell_size_m > 0:
        raise InputError(first, "terrain.cell_size_m", f"must be positive, got {cell_size_m}")
    source = str(first) if len(files) == 1 else f"{first} (+{len(files) - 1} tiles)"
    if fmt == "npy":
        grid = _read_npy(first)
        if cell_size_m is None:
            raise InputError(first, "terrain.cell_size_m", "the file has no georeference: give the cell size in metres")
        cell, grid_crs, transform, declared = (float(cell_size_m), float(cell_size_m)), crs, None, None
    else:
        grid, grid_crs, transform, cell, declared = raster.read_grid(files, frame=frame, nodata=nodata, crs=crs,
                                                                     cell_size_m=cell_size_m, clip_wgs84=clip_wgs84,
                                                                     local_frame=local_frame)
    heights = np.array(grid, dtype=np.float64)
    if heights.ndim != 2 or min(heights.shape) < 2:
        raise InputError(first, "terrain.file", f"expected a 2-D grid of at least 2x2, got shape {heights.shape}")
    if nodata is not None:
        heights[np.isclose(heights, nodata, rtol=1e-6, atol=0.0)] = np.nan
    datum = _datum(first, declared, vertical_datum)
    terrain = Terrain(heights=heights, frame=frame, cell_size_m=cell, crs=grid_crs, index_to_crs=transform, source=source,
                      vertical_datum=datum)
    if datum in SOURCE_CRS:
        heights += _msl_offsets(terrain, first)
    heights.setflags(write=False)
    return terrain


def _datum(file: Path, declared: VerticalDatum | None, given: VerticalDatum | None) -> VerticalDatum | None:
    """The heights' datum: the raster's own, or the scenario's; both, only when they agree (an
    unspecified `msl` agrees with EGM96, which is mean sea level)."""
    if declared is None or given is None or given == declared or {given, declared} == {VerticalDatum.MSL, VerticalDatum.EGM96}:
        return declared or given
    raise InputError(file, "terrain.vertical_datum", f"is {given}, but the raster's CRS declares {declared} heights: "
                     "remove one (the two are never mixed)")


CONVERT_ROWS = 256  # grid rows per block of datum offsets: bounds the temporaries for large grids


def _msl_offsets(terrain: Terrain, file: Path) -> np.ndarray:
    """Metres to add to every cell to make its height mean sea level, at the cell centre's WGS84 position."""
    from .georef import _transformer

    if terrain.crs is None or terrain.index_to_crs is None:
        raise InputError(file, "terrain.vertical_datum", f"converting {terrain.vertical_datum} heights to mean sea level "
                         "needs the DEM's CRS (terrain.crs): where each cell lies on the Earth")
    a, b, c, d, e, f = terrain.index_to_crs
    to_wgs84 = _transformer(terrain.crs, "EPSG:4326")
    rows, cols = terrain.shape
    out = np.empty((rows, cols))
    for r0 in range(0, rows, CONVERT_ROWS):
        rr, cc = np.mgrid[r0: min(r0 + CONVERT_ROWS, rows), 0:cols].astype(float)
        lon, lat = to_wgs84.transform(a * cc + b * rr + c, d * cc + e * rr + f)
        out[r0: r0 + rr.shape[0]] = msl_offset(terrain.vertical_datum, lat, lon, file, "terrain.vertical_datum")
    return out


def _read_npy(path: Path) -> np.ndarray:
    """The array, sized from its header (memory-mapped) before a byte of it is copied."""
    from .raster import check_grid_size

    if not path.is_file():
        raise InputError(path, "terrain.file", "no such file")
    try:
        grid = np.load(path, allow_pickle=False, mmap_mode="r")
    except Exception as exc:  # a corrupt or foreign file: say so in one line
        raise InputError(path, "terrain.file", f"unreadable as npy: {exc}") from None
    if not isinstance(grid, np.ndarray) or grid.dtype.kind not in "iuf":
        raise InputError(path, "terrain.file", f"holds {getattr(grid, 'dtype', type(grid).__name__)} values, not heights")
    if grid.ndim != 2 or min(grid.shape) < 2:
        raise InputError(path, "terrain.file", f"expected a 2-D grid of at least 2x2, got shape {grid.shape}")
    check_grid_size(path, *grid.shape, "the array")
    return grid
