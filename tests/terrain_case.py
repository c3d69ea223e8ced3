"""The terrain-protocol tests' shared scenario (tests/test_terrain_protocol*.py), known by construction.

A 7 km square ramp DEM (ground = A + B x + C y metres AMSL in the planning frame, 10 m cells, so
bilinear sampling of the plane is exact) whose south-west corner is the [geo] origin; the route
runs from (3000, 3000) to (4000, 3500) at 100 m; one small threat far from it. `ramp_edit` is the
scenario's TOML edit (for `make_scenario`), `ramp_dem` its heights.
"""

from __future__ import annotations

import numpy as np

A, B, C = 300.0, 0.1, 0.2  # ground = A + B x + C y
CELL, N = 10.0, 701  # a 7 km square DEM
ORIGIN = (36.47, -84.23)  # planning (0, 0): the DEM's south-west corner


def ramp_dem() -> np.ndarray:
    r, c = np.mgrid[0:N, 0:N].astype(float)
    return A + B * (c + 0.5) * CELL + C * (N - r - 0.5) * CELL


def ramp_edit(d: dict) -> None:
    d["geo"] = {"origin_lat": ORIGIN[0], "origin_lon": ORIGIN[1]}
    d["terrain"]["cell_size_m"] = CELL
    d["route"] = {"start": [3000.0, 3000.0, 100.0], "goal": [4000.0, 3500.0, 100.0], "interior_waypoints": 1}
    d["threats"] = [{"center": [500.0, 6500.0, 0.0], "radius_m": 10.0}]
