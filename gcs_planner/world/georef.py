"""Planning frame (x, y) <-> WGS84 (lat, lon), for writing and reading missions.

Two ways to tie the frame to the Earth, in this order of precedence:

1. an explicit scenario origin: the WGS84 position of planning point (0, 0); x is metres east
   and y metres north of it on an azimuthal-equidistant projection centred there (exact
   distances from the origin, < 1 cm distortion over the tens of km a mission spans);
2. the DEM's own CRS: planning point -> array index -> CRS coordinates -> WGS84. In the
   ``pixel`` frame this puts each waypoint over the very cell whose height the cost model
   used, even though the paper's "1 pixel = 1 m" then understates ground distances by the
   DEM's pixel size (5 m for ChrismasTerrain).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .terrain import Terrain


@functools.lru_cache(maxsize=16)
def _transformer(source: str, target: str):
    """pyproj transformers are costly to build (CRS database look-ups): build each pair once."""
    from pyproj import Transformer

    return Transformer.from_crs(source, target, always_xy=True)


@dataclass(frozen=True)
class GeoReference:
    """A frozen transform between the planning frame and WGS84."""

    description: str
    _crs: str  # the CRS in which (X, Y) below are expressed
    _affine: tuple[float, float, float, float, float, float]  # X = a + b*x + c*y ; Y = d + e*x + f*y

    @classmethod
    def from_origin(cls, lat: float, lon: float) -> "GeoReference":
        crs = f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"
        return cls(f"origin lat {lat:.7f}, lon {lon:.7f} (local east/north metres)", crs, (0.0, 1.0, 0.0, 0.0, 0.0, 1.0))

    @classmethod
    def from_terrain(cls, terrain: Terrain) -> "GeoReference | None":
        if terrain.crs is None or terrain.index_to_crs is None:
            return None
        a, b, c, d, e, f = terrain.index_to_crs
        # planning (x, y) -> index (col, row) is affine and axis-aligned: col = c0 + sx*x, row = r0 + sy*y
        c0, r0 = terrain.to_index(np.array(0.0), np.array(0.0))
        c1, r1 = terrain.to_index(np.array(1.0), np.array(1.0))
        c0, r0, sx, sy = float(c0), float(r0), float(c1 - c0), float(r1 - r0)
        affine = (c + a * c0 + b * r0, a * sx, b * sy, f + d * c0 + e * r0, d * sx, e * sy)
        return cls(f"DEM CRS {terrain.crs} ({terrain.frame} frame)", terrain.crs, affine)

    def to_wgs84(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lat, lon) in degrees of planning-frame points."""
        a, b, c, d, e, f = self._affine
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        lon, lat = _transformer(self._crs, "EPSG:4326").transform(a + b * x + c * y, d + e * x + f * y)
        return np.asarray(lat), np.asarray(lon)

    def from_wgs84(self, lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Planning-frame (x, y) of WGS84 points (inverse of `to_wgs84`)."""
        a, b, c, d, e, f = self._affine
        X, Y = _transformer("EPSG:4326", self._crs).transform(np.asarray(lon, dtype=float), np.asarray(lat, dtype=float))
        det = b * f - c * e
        X = np.asarray(X) - a
        Y = np.asarray(Y) - d
        return (f * X - c * Y) / det, (b * Y - e * X) / det
