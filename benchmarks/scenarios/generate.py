"""Writes the benchmark suite's scenario files and its synthetic DEM (issue 25, item 1).

    python -m benchmarks.scenarios.generate          # rewrites every *.toml and *.geojson here

The scenarios are committed (small text files); the synthetic 130 km × 50 km DEM is not
(a few MB): `benchmarks.scenarios.ensure_dem()` writes it on first use, from a seeded generator, so it is
the same file on every machine. Everything is placed in metres in the frame the loader will
plan in (an azimuthal-equidistant frame at the `[area]` box's centre on the shipped Jacksboro
terrain; the synthetic DEM's own UTM grid) and written as WGS84 degrees, as an operator
would write them. Threats are drawn from seeded generators and rejected where they would
close every passage (keep-outs kept apart by a gap) or cover the start or goal.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pyproj import Transformer

from . import HERE, SYNTHETIC_DEM

JACKSBORO = "../../gcs_planner/data/dem/jacksboro_fault.asc"
RIDGE_NOFLY_ZONES = "../../gcs_planner/data/scenarios/ridge_nofly.geojson"

# The synthetic DEM: UTM 16N (true to scale near its central meridian, so the loader plans on
# the grid as stored), south-west corner, size and cell.
SYN_CRS = "EPSG:32616"
SYN_X0, SYN_Y0 = 435_000.0, 3_960_000.0
SYN_COLS, SYN_ROWS, SYN_CELL = 1300, 500, 100.0
SYN_SEED = 20261217

# Jacksboro: the largest area box well inside the DEM's footprint (docs/scenario.md).
JB_LAT, JB_LON = (36.455, 36.725), (-84.405, -84.087)
DRONE_M, DANGER_M = 2.0, 150.0


@dataclass
class Frame:
    """Metres in the loader's planning frame <-> WGS84 degrees."""

    to_geo: Transformer
    offset: tuple[float, float] = (0.0, 0.0)  # planning-frame metres of the CRS origin

    @classmethod
    def aeqd(cls, lat: tuple[float, float], lon: tuple[float, float]) -> "Frame":
        crs = f"+proj=aeqd +lat_0={sum(lat) / 2} +lon_0={sum(lon) / 2} +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"
        return cls(Transformer.from_crs(crs, "EPSG:4326", always_xy=True))

    def lat_lon(self, x: float, y: float) -> tuple[float, float]:
        lon, lat = self.to_geo.transform(x + self.offset[0], y + self.offset[1])
        return round(float(lat), 6), round(float(lon), 6)


SYN_FRAME = Frame(Transformer.from_crs(SYN_CRS, "EPSG:4326", always_xy=True), (SYN_X0, SYN_Y0))
SYN_LAT_LON = (SYN_FRAME.lat_lon(0.0, 0.0), SYN_FRAME.lat_lon(SYN_COLS * SYN_CELL, SYN_ROWS * SYN_CELL))


@dataclass
class Spec:
    """One scenario, in planning-frame metres (x east, y north)."""

    name: str
    description: str
    terrain: str
    frame: Frame
    start: tuple[float, float]
    goal: tuple[float, float]
    waypoints: int
    area: tuple[tuple[float, float], tuple[float, float]] | None = None  # (lat, lon) boxes
    threats: list[tuple[float, float, float]] = field(default_factory=list)  # x, y, R
    no_fly: list[str] = field(default_factory=list)
    band: tuple[float, float] = (60.0, 200.0)
    clearance_m: float = 30.0
    agl_m: float = 100.0


def _clear(x: float, y: float, r: float, placed: list[tuple[float, float, float]], gap_m: float,
           ends: list[tuple[float, float]]) -> bool:
    """A threat at (x, y) of radius r keeps `gap_m` between keep-outs and leaves the ends free."""
    keep = r + DRONE_M
    for ex, ey in ends:
        if math.hypot(x - ex, y - ey) <= keep + DANGER_M + 600.0:
            return False
    if not placed:
        return True
    p = np.asarray(placed)  # thousands of threats: one array test, not a Python loop
    return bool((np.hypot(x - p[:, 0], y - p[:, 1]) > keep + p[:, 2] + DRONE_M + gap_m).all())


def threats_near_line(rng: np.random.Generator, start, goal, count: int, radii: tuple[float, float],
                      spread_m: float, gap_m: float, box: tuple[float, float, float, float],
                      placed: list | None = None) -> list[tuple[float, float, float]]:
    """`count` cylinders spread along the start->goal line, lateral offsets N(0, spread_m)."""
    placed = list(placed or [])
    own: list[tuple[float, float, float]] = []
    sx, sy = start
    dx, dy = goal[0] - sx, goal[1] - sy
    length = math.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    for _ in range(200 * count):
        if len(own) == count:
            break
        t = rng.uniform(0.05, 0.95) * length
        off = rng.normal(0.0, spread_m)
        r = float(rng.uniform(*radii))
        x, y = sx + t * ux - off * uy, sy + t * uy + off * ux
        inside = box[0] + r < x < box[1] - r and box[2] + r < y < box[3] - r
        if inside and _clear(x, y, r, placed + own, gap_m, [start, goal]):
            own.append((round(x, 1), round(y, 1), round(r, 1)))
    if len(own) < count:
        raise RuntimeError(f"only {len(own)} of {count} threats fit")
    return own


def threats_uniform(rng: np.random.Generator, count: int, radii: tuple[float, float], gap_m: float,
                    box: tuple[float, float, float, float], ends) -> list[tuple[float, float, float]]:
    own: list[tuple[float, float, float]] = []
    for _ in range(200 * count):
        if len(own) == count:
            break
        r = float(rng.uniform(*radii))
        x, y = rng.uniform(box[0] + r, box[1] - r), rng.uniform(box[2] + r, box[3] - r)
        if _clear(x, y, r, own, gap_m, ends):
            own.append((round(x, 1), round(y, 1), round(r, 1)))
    if len(own) < count:
        raise RuntimeError(f"only {len(own)} of {count} threats fit")
    return own


def wall(x: float, y_from: float, y_to: float, radius: float, spacing: float, gap_y: float,
         gap_width_m: float) -> list[tuple[float, float, float]]:
    """Overlapping cylinders (centres `spacing` < 2R apart) on the line x = const from y_from to
    y_to, leaving exactly `gap_width_m` between the keep-outs (R + D) either side of y = gap_y."""
    edge = gap_width_m / 2 + radius + DRONE_M
    south = np.arange(gap_y - edge, y_from - 1e-9, -spacing)
    north = np.arange(gap_y + edge, y_to + 1e-9, spacing)
    return [(round(x, 1), round(float(y), 1), radius) for y in np.concatenate([south[::-1], north])]


def jacksboro_box() -> tuple[Frame, tuple[float, float, float, float]]:
    frame = Frame.aeqd(JB_LAT, JB_LON)
    from_geo = Transformer.from_crs("EPSG:4326", frame.to_geo.source_crs, always_xy=True)
    xs, ys = from_geo.transform([JB_LON[0], JB_LON[1], JB_LON[0], JB_LON[1]], [JB_LAT[0], JB_LAT[0], JB_LAT[1], JB_LAT[1]])
    # the inscribed box, 1 km inside, where threats may go
    return frame, (max(xs[0], xs[2]) + 1000, min(xs[1], xs[3]) - 1000, max(ys[0], ys[1]) + 1000, min(ys[2], ys[3]) - 1000)


def narrow_passage_zones(frame: Frame) -> dict:
    """Two barriers of no-fly polygons across a 26 km route and the whole area (beyond its north
    and south edges), each leaving one 300 m channel, the channels 5 km apart sideways (a chicane)."""
    features = []

    def block(name: str, x0: float, x1: float, y0: float, y1: float) -> None:
        ring = [frame.lat_lon(x, y) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0))]
        features.append({"type": "Feature", "properties": {"name": name, "inclusion": False},
                         "geometry": {"type": "Polygon", "coordinates": [[[lon, lat] for lat, lon in ring]]}})

    half = 150.0  # half the channel's width
    for label, x, channel in (("west barrier", -4000.0, 2500.0), ("east barrier", 4000.0, -2500.0)):
        block(f"{label}, south block", x - 600, x + 600, -17000, channel - half)
        block(f"{label}, north block", x - 600, x + 600, channel + half, 17000)
    return {"type": "FeatureCollection", "features": features}


def specs() -> list[Spec]:
    frame, box = jacksboro_box()
    out = []

    s, g = (-12400.0, -12400.0), (12400.0, 12400.0)
    out.append(Spec("jb_diag35_t30", "35 km diagonal across the Jacksboro ridges, 30 threat cylinders near the line, "
                    "20 waypoints (issue 25's first scenario)", JACKSBORO, frame, s, g, 20, (JB_LAT, JB_LON),
                    threats_near_line(np.random.default_rng(1), s, g, 30, (400.0, 900.0), 2500.0, 400.0, box)))

    s, g = (-10000.0, -3000.0), (9500.0, 1500.0)
    wall_threats = wall(0.0, -9000.0, 9000.0, 600.0, 1000.0, 3000.0, 500.0)
    out.append(Spec("jb_wall_gap", "20 km across a wall of threat cylinders (R 600 m, 18 km long) with one 500 m gap "
                    "3 km north of the line, 16 waypoints (issue 25's second scenario)", JACKSBORO, frame, s, g, 16,
                    (JB_LAT, JB_LON), wall_threats))

    rn_lat, rn_lon = (36.47, 36.70), (-84.40, -84.16)
    rn_frame = Frame.aeqd(rn_lat, rn_lon)
    to_local = Transformer.from_crs("EPSG:4326", rn_frame.to_geo.source_crs, always_xy=True)
    s = tuple(float(v) for v in to_local.transform(-84.36, 36.50))
    g = tuple(float(v) for v in to_local.transform(-84.21, 36.63))
    # the ridge_nofly zones as planned: keep the new threats off the polygon and the quarry circle
    zones = json.loads((HERE / RIDGE_NOFLY_ZONES).read_text())
    poly = [to_local.transform(lon, lat) for lon, lat in zones["features"][0]["geometry"]["coordinates"][0]]
    qx, qy = to_local.transform(*zones["features"][1]["geometry"]["coordinates"])
    import shapely

    ridge = shapely.Polygon(poly)
    rng = np.random.default_rng(3)
    placed = [(qx, qy, 600.0)]
    near: list[tuple[float, float, float]] = []
    while len(near) < 10:
        cand = threats_near_line(rng, s, g, 1, (300.0, 600.0), 1500.0, 400.0, (-9700.0, 9700.0, -11700.0, 11700.0), placed + near)[0]
        if shapely.distance(ridge, shapely.Point(cand[:2])) > cand[2] + 400.0:
            near.append(cand)
    out.append(Spec("jb_ridge_nofly_t10", "ridge_nofly (an 18 km flight around a GIS no-fly polygon and a no-fly circle) "
                    "plus 10 threat cylinders near the line (issue 25's third scenario)", JACKSBORO, rn_frame, s, g, 10,
                    (rn_lat, rn_lon), near, [RIDGE_NOFLY_ZONES]))

    s, g = (-10500.0, -12500.0), (10500.0, 12500.0)
    out.append(Spec("jb_dense_t300", "33 km south-west to north-east through a field of 300 threat cylinders "
                    "(R 150-350 m, at least 250 m between keep-outs), 20 waypoints", JACKSBORO, frame, s, g, 20,
                    (JB_LAT, JB_LON), threats_uniform(np.random.default_rng(4), 300, (150.0, 350.0), 250.0, box, [s, g])))

    s, g = (-13000.0, 500.0), (13000.0, -500.0)
    out.append(Spec("jb_nofly_narrow", "26 km west to east through two barriers of no-fly polygons, each with one 300 m "
                    "channel, the channels 5 km apart sideways (a chicane), 14 waypoints", JACKSBORO, frame, s, g, 14,
                    (JB_LAT, JB_LON), no_fly=["jb_nofly_narrow.geojson"]))

    vl_lat, vl_lon = (36.455, 36.66), (-84.23, -84.09)
    vl_frame = Frame.aeqd(vl_lat, vl_lon)
    to_local = Transformer.from_crs("EPSG:4326", vl_frame.to_geo.source_crs, always_xy=True)
    s = tuple(float(v) for v in to_local.transform(-84.12, 36.465))
    g = tuple(float(v) for v in to_local.transform(-84.20, 36.645))
    out.append(Spec("jb_valley_low", "21 km up the Powell valley (south-east of the ridges) in a low band, "
                    "30-90 m above terrain with 20 m clearance along every leg, 6 threats, 12 waypoints", JACKSBORO,
                    vl_frame, s, g, 12, (vl_lat, vl_lon),
                    threats_near_line(np.random.default_rng(6), s, g, 6, (300.0, 500.0), 1200.0, 400.0,
                                      (-5500, 5500, -10000, 10000)),
                    band=(30.0, 90.0), clearance_m=20.0, agl_m=60.0))

    syn_box = (2000.0, SYN_COLS * SYN_CELL - 2000.0, 2000.0, SYN_ROWS * SYN_CELL - 2000.0)
    s, g = (10000.0, 20000.0), (60000.0, 30000.0)
    out.append(Spec("syn_long50_t30", "51 km over the synthetic ridges, 30 threat cylinders near the line, 20 waypoints",
                    SYNTHETIC_DEM, SYN_FRAME, s, g, 20, None,
                    threats_near_line(np.random.default_rng(7), s, g, 30, (400.0, 900.0), 3000.0, 400.0, syn_box)))

    s, g = (20000.0, 25000.0), (80000.0, 25000.0)
    walls = (wall(35000.0, -2000.0, 52000.0, 500.0, 900.0, 33000.0, 600.0)
             + wall(50000.0, -2000.0, 52000.0, 500.0, 900.0, 17000.0, 600.0)
             + wall(65000.0, -2000.0, 52000.0, 500.0, 900.0, 30000.0, 600.0))
    out.append(Spec("syn_walls60", "60 km over the synthetic ridges through three walls of threat cylinders "
                    "(R 500 m) across the whole area, each with one 600 m gap, the gaps 8-16 km off the line, "
                    "20 waypoints", SYNTHETIC_DEM, SYN_FRAME, s, g, 20, None, walls))

    s, g = (8000.0, 12000.0), (120000.0, 38000.0)
    out.append(Spec("syn_long115_t300", "115 km over the synthetic ridges, 300 threat cylinders near the line "
                    "(R 200-600 m), 40 waypoints (issue 25 item 6: flyable within 10 s)", SYNTHETIC_DEM, SYN_FRAME, s, g,
                    40, None, threats_near_line(np.random.default_rng(8), s, g, 300, (200.0, 600.0), 6000.0, 300.0,
                                                syn_box)))
    return out


def toml_text(spec: Spec) -> str:
    lines = [f"# generated by `python -m benchmarks.scenarios.generate` (seeded): edit the generator, not this file",
             f'name = "{spec.name}"', f'description = "{spec.description}"']
    if spec.no_fly:
        lines.append("no_fly = [" + ", ".join(f'"{f}"' for f in spec.no_fly) + "]")
    lines += ["", "[terrain]", f'file = "{spec.terrain}"', 'frame = "metric"', 'sampling = "bilinear"']
    if spec.area:
        (la0, la1), (lo0, lo1) = spec.area
        lines += ["", "[area]", f"lat = [{la0}, {la1}]", f"lon = [{lo0}, {lo1}]"]
    lines += ["", "[route]"]
    for key, (x, y) in (("start", spec.start), ("goal", spec.goal)):
        lat, lon = spec.frame.lat_lon(x, y)
        lines.append(f"{key} = {{ lat = {lat}, lon = {lon}, agl = {spec.agl_m} }}")
    lines.append(f"interior_waypoints = {spec.waypoints}")
    lines += ["", "[limits]", f"h_min_m = {spec.band[0]}", f"h_max_m = {spec.band[1]}", "turn_max_deg = 45.0",
              "climb_max_deg = 45.0", f"terrain_clearance_m = {spec.clearance_m}", f"drone_size_m = {DRONE_M}",
              f"danger_distance_m = {DANGER_M}"]
    lines += ["", "[optimizer]", 'algorithm = "hybrid"', "population = 500", "iterations = 200", "seed = 1"]
    for x, y, r in spec.threats:
        lat, lon = spec.frame.lat_lon(x, y)
        lines += ["", "[[threats]]", f"lat = {lat}", f"lon = {lon}", f"radius_m = {r}"]
    return "\n".join(lines) + "\n"


def synthetic_heights() -> np.ndarray:
    """(rows, cols) metres AMSL, row 0 the northern edge: ridges and valleys from a seeded sum of
    waves (wavelengths 4-40 km), 150-950 m, slopes under ~25 %, like a dissected plateau."""
    rng = np.random.default_rng(SYN_SEED)
    x = (np.arange(SYN_COLS) + 0.5) * SYN_CELL
    y = (np.arange(SYN_ROWS)[::-1] + 0.5) * SYN_CELL
    X, Y = np.meshgrid(x, y)
    Z = np.zeros_like(X)
    for _ in range(24):
        wavelength = rng.uniform(4000.0, 40000.0)
        angle = rng.uniform(0.0, np.pi)
        amp = 0.006 * wavelength * rng.uniform(0.3, 1.0)
        phase = rng.uniform(0.0, 2 * np.pi)
        u = (X * np.cos(angle) + Y * np.sin(angle)) * (2 * np.pi / wavelength) + phase
        Z += amp * (np.abs(np.sin(u)) if rng.random() < 0.5 else np.sin(u))  # |sin|: sharp valleys
    Z = (Z - Z.min()) / (Z.max() - Z.min())
    return (150.0 + 800.0 * Z).astype(np.float32)


def write_dem(path: Path) -> None:
    """The synthetic DEM as a compressed GeoTIFF (written to a temporary name, then renamed)."""
    import rasterio
    from rasterio.transform import from_origin

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.tif")
    profile = dict(driver="GTiff", width=SYN_COLS, height=SYN_ROWS, count=1, dtype="float32", crs=SYN_CRS,
                   transform=from_origin(SYN_X0, SYN_Y0 + SYN_ROWS * SYN_CELL, SYN_CELL, SYN_CELL),
                   compress="deflate", predictor=3)
    with rasterio.open(tmp, "w", **profile) as dst:
        dst.write(synthetic_heights(), 1)
    tmp.replace(path)


def main() -> None:
    frame, _ = jacksboro_box()
    (HERE / "jb_nofly_narrow.geojson").write_text(json.dumps(narrow_passage_zones(frame), indent=1) + "\n")
    for spec in specs():
        (HERE / f"{spec.name}.toml").write_text(toml_text(spec))
        print(f"{spec.name}: {len(spec.threats)} threats")


if __name__ == "__main__":
    main()
