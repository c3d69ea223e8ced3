"""ArduPilot's terrain grid (`AP_Terrain`), as the vehicle lays it out: where each height it asks for lies.

AP_Terrain keeps heights on a grid of `spacing` metres (TERRAIN_SPACING, 100 by default) anchored
on whole degrees: a point's grid indices are its north and east distances from the south-west
corner of its whole-degree square (`calculate_grid_info`), measured with ArduPilot's own flat-earth
formulas (`Location::get_distance_NE`: latitude difference times LOCATION_SCALING_FACTOR, longitude
difference scaled by the cosine of the *mean* latitude of the two points). The heights travel in
blocks of 28 x 32 points (north x east), one block every 24 x 28 points (one row and one column
overlap the next block), each block split into 7 x 8 pieces of 4 x 4 heights: bit `b` of a
TERRAIN_REQUEST's 56-bit mask is the piece `b // 8` pieces north and `b % 8` east of the block's
south-west corner, and TERRAIN_DATA's `data[4 i + j]` is the height `i` rows north and `j` columns
east within it (TerrainGCS.cpp `handle_terrain_data`; AP_Terrain.h: "array[x][y]: x is increasing
north, y is increasing east").

A height the vehicle stores at grid index (X, Y) is the terrain at the point whose distance from
the degree corner is exactly (X spacing, Y spacing) by those formulas, so `piece_points` inverts
them from the degree corner, not from the block's corner: MAVProxy's terrain module offsets each
point from the block's corner with its own spherical formula instead, which puts points up to
metres away from where the vehicle reads them. The constants are ArduPilot's single-precision
floats (AP_Common/Location.h), rounded here as the C++ rounds them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PIECE = 4  # TERRAIN_GRID_MAVLINK_SIZE: one TERRAIN_DATA carries 4 x 4 heights
PIECES_NORTH, PIECES_EAST = 7, 8  # TERRAIN_GRID_BLOCK_MUL_X, _Y: pieces in a block
BITS = PIECES_NORTH * PIECES_EAST  # 56 bits in a TERRAIN_REQUEST mask
FULL_MASK = (1 << BITS) - 1
STRIDE_NORTH = (PIECES_NORTH - 1) * PIECE  # 24: TERRAIN_GRID_BLOCK_SPACING_X, points between blocks
STRIDE_EAST = (PIECES_EAST - 1) * PIECE  # 28: TERRAIN_GRID_BLOCK_SPACING_Y
BLOCK_NORTH, BLOCK_EAST = PIECE * PIECES_NORTH, PIECE * PIECES_EAST  # 28 x 32 points in a block
DEFAULT_SPACING_M = 100  # TERRAIN_SPACING's default
E7 = 10_000_000

LOCATION_SCALING_FACTOR = float(np.float32(0.011131884502145034))  # metres per 1e-7 degree of latitude
LOCATION_SCALING_FACTOR_INV = float(np.float32(89.83204953368922))


def longitude_scale(lat_e7: int) -> float:
    """`Location::longitude_scale`: cos(latitude), at least 0.01."""
    return max(math.cos(math.radians(lat_e7 * 1e-7)), 0.01)


def _c_div(a: int, b: int) -> int:
    """C's integer division (truncates toward zero)."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


def distance_ne(lat1: int, lon1: int, lat2: int, lon2: int) -> tuple[float, float]:
    """`Location::get_distance_NE` from point 1 to point 2 (1e-7 degrees): metres north and east."""
    dlon = lon2 - lon1
    if dlon > 180 * E7:
        dlon -= 360 * E7
    elif dlon < -180 * E7:
        dlon += 360 * E7
    return ((lat2 - lat1) * LOCATION_SCALING_FACTOR,
            dlon * LOCATION_SCALING_FACTOR * longitude_scale(_c_div(lat1 + lat2, 2)))


def offset(lat: int, lon: int, north_m: float, east_m: float) -> tuple[int, int]:
    """`Location::offset_latlng`: the point north_m and east_m from (lat, lon), whole 1e-7 degrees
    (truncated toward zero, as the C++ casts)."""
    dlat = int(north_m * LOCATION_SCALING_FACTOR_INV)
    dlon = int(east_m * LOCATION_SCALING_FACTOR_INV / longitude_scale(lat + _c_div(dlat, 2)))
    return lat + dlat, lon + dlon


def degree_corner(v_e7: int) -> int:
    """The whole degree at or below a coordinate, as `calculate_grid_info` rounds it (in degrees)."""
    return _c_div(v_e7 - 9_999_999 if v_e7 < 0 else v_e7, E7)


@dataclass(frozen=True)
class GridInfo:
    """`AP_Terrain::grid_info`: which block holds a point, and where in it."""

    block_lat: int  # the block's south-west corner, 1e-7 degrees (what TERRAIN_REQUEST carries)
    block_lon: int
    block_north: int  # the block's index north and east of the degree corner (grid_idx_x, grid_idx_y)
    block_east: int
    row: int  # the point's grid cell in the block: rows north (0..23), columns east (0..27)
    col: int
    frac_north: float  # where in that cell (0..1)
    frac_east: float

    @property
    def bit(self) -> int:
        """The mask bit of the piece holding the cell's south-west height (`grid_bitnum`)."""
        return piece_bit(self.row, self.col)


def piece_bit(row: int, col: int) -> int:
    """`AP_Terrain::grid_bitnum`: the mask bit of the 4 x 4 piece holding block point (row, col)."""
    return (col // PIECE) + PIECES_EAST * (row // PIECE)


def grid_info(lat: int, lon: int, spacing_m: int) -> GridInfo:
    """`AP_Terrain::calculate_grid_info` for a point in 1e-7 degrees."""
    ref_lat, ref_lon = degree_corner(lat) * E7, degree_corner(lon) * E7
    north, east = distance_ne(ref_lat, ref_lon, lat, lon)
    idx_n, idx_e = int(north / spacing_m), int(east / spacing_m)
    block_n, block_e = idx_n // STRIDE_NORTH, idx_e // STRIDE_EAST
    corner = offset(ref_lat, ref_lon, block_n * STRIDE_NORTH * float(spacing_m), block_e * STRIDE_EAST * float(spacing_m))
    return GridInfo(corner[0], corner[1], block_n, block_e, idx_n % STRIDE_NORTH, idx_e % STRIDE_EAST,
                    (north - idx_n * spacing_m) / spacing_m, (east - idx_e * spacing_m) / spacing_m)


def block_index(block_lat: int, block_lon: int, spacing_m: int) -> tuple[int, int]:
    """The (north, east) block index of a block's south-west corner, as `grid_info` made it: its
    distance from its degree corner in block strides (whole, up to ArduPilot's rounding)."""
    ref_lat, ref_lon = degree_corner(block_lat) * E7, degree_corner(block_lon) * E7
    north, east = distance_ne(ref_lat, ref_lon, block_lat, block_lon)
    return round(north / (STRIDE_NORTH * spacing_m)), round(east / (STRIDE_EAST * spacing_m))


def piece_points(block_lat: int, block_lon: int, spacing_m: int, bit: int) -> tuple[np.ndarray, np.ndarray]:
    """WGS84 (lat, lon) degrees of the 16 heights of piece `bit` of a block, in TERRAIN_DATA's order
    (data[4 i + j]: i rows north, j columns east): the points the vehicle's grid indices stand
    for, `distance_ne` inverted from the degree corner (exactly, in doubles)."""
    if not 0 <= bit < BITS:
        raise ValueError(f"gridbit {bit} is outside 0..{BITS - 1}")
    block_n, block_e = block_index(block_lat, block_lon, spacing_m)
    ref_lat, ref_lon = degree_corner(block_lat) * E7, degree_corner(block_lon) * E7
    i, j = np.divmod(np.arange(PIECE * PIECE), PIECE)
    rows = block_n * STRIDE_NORTH + (bit // PIECES_EAST) * PIECE + i
    cols = block_e * STRIDE_EAST + (bit % PIECES_EAST) * PIECE + j
    lat_e7 = ref_lat + rows * spacing_m / LOCATION_SCALING_FACTOR
    # the east distance is scaled at the mean of the corner's and the point's latitude (whole 1e-7)
    mean = np.trunc((ref_lat + np.trunc(lat_e7)) / 2.0)
    scale = np.maximum(np.cos(np.radians(mean * 1e-7)), 0.01)
    lon_e7 = ref_lon + cols * spacing_m / (LOCATION_SCALING_FACTOR * scale)
    return lat_e7 * 1e-7, lon_e7 * 1e-7
