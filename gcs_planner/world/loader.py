"""Scenario files: TOML -> a frozen, validated `Scenario`.

Every problem in a file is reported as one `InputError` naming the file, the dotted field and
the reason, before any planning starts. Unknown keys are errors too: a misspelt `radius_m`
silently falling back to a default would be worse than a refusal. The format is documented
in docs/scenario.md.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from enum import StrEnum
from typing import Any

import numpy as np

from ..choices import Algorithm
from ..errors import InputError
from ..values import MAX_COORDINATE_M, is_finite_number
from .georef import GeoReference
from .scenario import (AUTO_MAX_WAYPOINTS, CostSettings, Limits, OptimizerSettings, Scenario,
                       Threats, VehicleSettings, Weather)
from .raster import CELL_RANGE_M, LOCAL_FRAMES, TERRAIN_REACH_M
from .choices import Encoding, Objective, Smoothness, TerrainFrame, TerrainSampling, VerticalDatum
from .terrain import FORMATS, Terrain, load_terrain


# ----- documented ranges (docs/scenario.md, "Ranges") ------------------------------------
# Far beyond any mission, near enough that no product of them overflows a float or memory.
MAX_DISTANCE_M = 1e6  # a radius, a cell, a drone size, a danger distance
MAX_HEIGHT_M = 1e4  # altitude band and terrain clearance
MAX_WEIGHT = 1e6
MAX_INTERIOR_WAYPOINTS = 1000  # a mission of 1004 items already exceeds most autopilots' storage
MAX_POPULATION = 1_000_000  # the memory estimate (checks.budget) usually refuses far less
MAX_ITERATIONS = 1_000_000
MAX_SEED = 2**32 - 1  # OMPL's and numpy's seeds are 32-bit here
MAX_SPEED_M_S = 1000.0  # [vehicle] speeds: a DO_CHANGE_SPEED's float32 param, three times a jet's approach speed


# ----- typed access with errors that name the field ---------------------------------------
class _Table:
    """A TOML table that remembers its dotted name and which keys were read."""

    def __init__(self, file: Path, name: str, data: Any):
        if not isinstance(data, dict):
            raise InputError(file, name, f"must be a table, got {type(data).__name__}")
        self.file, self.name, self.data, self.used = file, name, data, set()

    def _field(self, key: str) -> str:
        return f"{self.name}.{key}" if self.name else key

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = ...) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is ...:
                raise InputError(self.file, self._field(key), "missing required key")
            return default
        return self.data[key]

    def number(self, key: str, default: Any = ..., *, positive: bool = False, non_negative: bool = False,
               maximum: float | None = None) -> float:
        value = self.raw(key, default)
        if not is_finite_number(value):
            raise InputError(self.file, self._field(key), f"must be a finite number, got {value!r}")
        if positive and value <= 0:
            raise InputError(self.file, self._field(key), f"must be positive, got {value}")
        if non_negative and value < 0:
            raise InputError(self.file, self._field(key), f"must not be negative, got {value}")
        if maximum is not None and value > maximum:  # documented ranges: docs/scenario.md
            raise InputError(self.file, self._field(key), f"must be at most {maximum:g}, got {value}")
        return float(value)

    def integer(self, key: str, default: Any = ..., *, minimum: int | None = None, maximum: int | None = None) -> int:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(self.file, self._field(key), f"must be an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise InputError(self.file, self._field(key), f"must be at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            shown = value if abs(value) < 10**20 else f"an integer of {len(str(abs(value)))} digits"
            raise InputError(self.file, self._field(key), f"must be at most {maximum}, got {shown}")
        return value

    def string(self, key: str, default: Any = ..., *, choices: tuple[str, ...] | None = None) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise InputError(self.file, self._field(key), f"must be a string, got {value!r}")
        if choices is not None and value not in choices:
            raise InputError(self.file, self._field(key), f"unknown value {value!r}; expected one of {', '.join(choices)}")
        return value

    def choice(self, key: str, default: Any, kind: type[StrEnum]) -> StrEnum:
        """A string naming one of `kind`'s values, parsed once into the enum."""
        return kind(self.string(key, default, choices=tuple(kind)))

    def boolean(self, key: str, default: Any = ...) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise InputError(self.file, self._field(key), f"must be true or false, got {value!r}")
        return value

    def vector(self, key: str, length: int, default: Any = ...) -> np.ndarray:
        value = self.raw(key, default)
        if (
            not isinstance(value, list)
            or len(value) != length
            or not all(is_finite_number(v) and abs(v) <= MAX_COORDINATE_M for v in value)
        ):
            raise InputError(self.file, self._field(key),
                             f"must be a list of {length} finite numbers within ±{MAX_COORDINATE_M:g}, got {value!r}")
        return np.array(value, dtype=float)

    def table(self, key: str, required: bool = True) -> "_Table":
        value = self.raw(key, ... if required else {})
        return _Table(self.file, self._field(key), value)

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise InputError(self.file, self._field(unknown[0]), "unknown key (check its spelling in docs/scenario.md)")


# ----- loading ---------------------------------------------------------------------------
def load_scenario(path: str | Path, *, dem: str | Path | None = None, no_fly: tuple[str | Path, ...] = ()) -> Scenario:
    """Read and validate a scenario; `dem` replaces the terrain file (the CLI's --dem) and
    `no_fly` adds zone files to the scenario's own `no_fly` list (the CLI's --no-fly)."""
    path = Path(path)
    return scenario_from_data(_read_toml(path, "scenario file"), path, dem=dem, no_fly=no_fly)


def _read_toml(path: Path, what: str) -> Any:
    if not path.is_file():
        raise InputError(path, None, f"no such {what}")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(path, None, f"not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise InputError(path, None, "not a UTF-8 text file") from None
    except ValueError:  # Python's int() refuses a 4,300-digit literal: no scenario or vehicle file has such a number
        raise InputError(path, None, "not valid TOML: an integer of more than 4300 digits") from None


def load_vehicle_file(path: str | Path) -> VehicleSettings:
    """One airframe to reuse across scenarios (the CLI's --vehicle): a TOML file whose [vehicle]
    table has a scenario's keys (docs/energy.md); `name` and `description` may say which it is."""
    path = Path(path)
    root = _Table(path, "", _read_toml(path, "vehicle file"))
    root.string("name", "")
    root.string("description", "")
    if not root.has("vehicle"):
        raise InputError(path, "vehicle", "missing required table")
    vehicle = _load_vehicle(root)
    root.done()
    return vehicle


def scenario_from_data(data: Any, path: Path, *, dem: str | Path | None = None,
                       no_fly: tuple[str | Path, ...] = ()) -> Scenario:
    """Validate a scenario's parsed tables (what the TOML file holds, or `Scenario.from_dict`'s
    dict) into a `Scenario`; `path` is named in errors, its folder resolves relative file names."""
    root = _Table(path, "", data)
    name = root.string("name", path.stem)
    root.string("description", "")

    area_t = root.table("area", required=False)
    clip = _wgs84_box(area_t)
    terrain_t = root.table("terrain")
    terrain = _load_terrain(path, terrain_t, dem, clip)
    sampling = terrain_t.choice("sampling", CostSettings.terrain_sampling, TerrainSampling)
    accuracy = terrain_t.number("vertical_accuracy_m", 0.0, non_negative=True, maximum=MAX_HEIGHT_M)
    terrain_t.done()

    georef = _load_georef(path, root, terrain, terrain_t)
    area = _load_area(area_t, terrain, georef)

    limits_t = root.table("limits")
    limits = Limits(
        h_min_m=limits_t.number("h_min_m", non_negative=True, maximum=MAX_HEIGHT_M),
        h_max_m=limits_t.number("h_max_m", positive=True, maximum=MAX_HEIGHT_M),
        turn_max_deg=limits_t.number("turn_max_deg", Limits.turn_max_deg, positive=True, maximum=90.0),
        climb_max_deg=limits_t.number("climb_max_deg", Limits.climb_max_deg, positive=True, maximum=90.0),
        terrain_clearance_m=limits_t.number("terrain_clearance_m", Limits.terrain_clearance_m, non_negative=True, maximum=MAX_HEIGHT_M),
        drone_size_m=limits_t.number("drone_size_m", Limits.drone_size_m, non_negative=True, maximum=MAX_DISTANCE_M),
        danger_distance_m=limits_t.number("danger_distance_m", Limits.danger_distance_m, non_negative=True, maximum=MAX_DISTANCE_M),
    )
    limits_t.done()
    if accuracy > 0:  # the DEM may read this much too high: the clearance is kept above the real ground
        limits = limits.with_dem_accuracy(accuracy)
    if limits.h_min_m >= limits.h_max_m:
        raise InputError(path, "limits.h_max_m", f"must exceed h_min_m ({limits.h_min_m}), got {limits.h_max_m}")

    zone_files = [path.parent / f for f in _string_list(root, "no_fly")] + [Path(f) for f in no_fly]
    circles, keep_outs, inclusions = _load_zones(path, zone_files, terrain, georef)
    threats = _load_threats(root, georef, circles)
    if inclusions:
        area = _clip_area(path, area, inclusions)

    route_t = root.table("route")
    start = _point(route_t, "start", georef, terrain)
    goal = _point(route_t, "goal", georef, terrain)
    waypoints_auto = route_t.raw("interior_waypoints", Scenario.n_waypoints) == "auto"  # the planner chooses (planning.waypoints)
    n_waypoints = AUTO_MAX_WAYPOINTS if waypoints_auto else route_t.integer(
        "interior_waypoints", Scenario.n_waypoints, minimum=1, maximum=MAX_INTERIOR_WAYPOINTS)
    route_t.done()
    if np.array_equal(start[:2], goal[:2]):
        raise InputError(path, "route.goal", f"is directly above or at route.start {start[:2].tolist()}: "
                         "a path needs two distinct end points")
    for key, point in (("start", start), ("goal", goal)):
        _check_endpoint(path, f"route.{key}", point, area, limits, threats)
        _check_endpoint_zones(path, f"route.{key}", point, limits, keep_outs, inclusions)
    threats, keep_outs = _reachable_zones(threats, keep_outs, area, limits, start, goal)

    cost_t = root.table("cost", required=False)
    weights = cost_t.vector("weights", 4, list(CostSettings.weights))
    if (weights < 0).any() or (weights > MAX_WEIGHT).any():
        raise InputError(path, "cost.weights", f"must be within [0, {MAX_WEIGHT:g}], got {weights.tolist()}")
    cost = CostSettings(
        weights=tuple(float(w) for w in weights),  # type: ignore[arg-type]
        turn_weight=cost_t.number("turn_weight", CostSettings.turn_weight, non_negative=True, maximum=MAX_WEIGHT),
        climb_weight=cost_t.number("climb_weight", CostSettings.climb_weight, non_negative=True, maximum=MAX_WEIGHT),
        smoothness=cost_t.choice("smoothness", CostSettings.smoothness, Smoothness),
        terrain_sampling=sampling,
        leg_terrain_check=cost_t.boolean("leg_terrain_check", CostSettings.leg_terrain_check),
        limits_in_objective=cost_t.boolean("limits_in_objective", CostSettings.limits_in_objective),
        objective=cost_t.choice("objective", CostSettings.objective, Objective),
    )
    cost_t.done()

    opt_t = root.table("optimizer", required=False)
    optimizer = OptimizerSettings(
        algorithm=opt_t.choice("algorithm", OptimizerSettings.algorithm, Algorithm),
        population=opt_t.integer("population", OptimizerSettings.population, minimum=2, maximum=MAX_POPULATION),
        iterations=opt_t.integer("iterations", OptimizerSettings.iterations, minimum=1, maximum=MAX_ITERATIONS),
        seed=opt_t.integer("seed", OptimizerSettings.seed, minimum=0, maximum=MAX_SEED),
        encoding=opt_t.choice("encoding", OptimizerSettings.encoding, Encoding),
        params=dict(opt_t.table("params", required=False).data),
    )
    opt_t.done()
    vehicle = _load_vehicle(root)
    weather = _load_weather(root)
    root.done()
    terrain.check_finite(area[:2], area[2:])
    return Scenario(
        name=name,
        source=path,
        terrain=terrain,
        georef=georef,
        area=area,
        start=start,
        goal=goal,
        n_waypoints=n_waypoints,
        limits=limits,
        threats=threats,
        cost=cost,
        optimizer=optimizer,
        keep_outs=tuple(keep_outs),
        inclusions=tuple(inclusions),
        vehicle=vehicle,
        weather=weather,
        waypoints_auto=waypoints_auto,
    )


MAX_WIND_M_S = 100.0  # beyond any wind a drone flies in (docs/scenario.md, "Ranges")
MAX_POWER_W = 1e6  # a power, or watts per m/s of climb
MAX_ENERGY_WH = 1e6  # a battery
MAX_LAND_ALT_LOW_M = 100.0  # ArduCopter's LAND_ALT_LOW range (0-10000 cm)


def _load_vehicle(root: _Table) -> VehicleSettings:
    """[vehicle]: cruise_m_s, climb_m_s, optional speeds, each a DO_CHANGE_SPEED in the mission;
    the energy model's performance and battery (docs/energy.md), each with its default."""
    t = root.table("vehicle", required=False)
    speeds = {key: t.number(key, positive=True, maximum=MAX_SPEED_M_S) if t.has(key) else None
              for key in ("cruise_m_s", "climb_m_s")}
    d = VehicleSettings
    vehicle = VehicleSettings(
        **speeds,
        descent_m_s=t.number("descent_m_s", d.descent_m_s, positive=True, maximum=MAX_SPEED_M_S),
        land_speed_m_s=t.number("land_speed_m_s", d.land_speed_m_s, positive=True, maximum=MAX_SPEED_M_S),
        land_alt_low_m=t.number("land_alt_low_m", d.land_alt_low_m, non_negative=True, maximum=MAX_LAND_ALT_LOW_M),
        max_airspeed_m_s=t.number("max_airspeed_m_s", positive=True, maximum=MAX_SPEED_M_S) if t.has("max_airspeed_m_s") else None,
        cruise_w=t.number("cruise_w", d.cruise_w, positive=True, maximum=MAX_POWER_W),
        hover_w=t.number("hover_w", d.hover_w, positive=True, maximum=MAX_POWER_W),
        climb_w_per_m_s=t.number("climb_w_per_m_s", d.climb_w_per_m_s, non_negative=True, maximum=MAX_POWER_W),
        battery_wh=t.number("battery_wh", positive=True, maximum=MAX_ENERGY_WH) if t.has("battery_wh") else None,
        reserve_pct=t.number("reserve_pct", d.reserve_pct, non_negative=True, maximum=99.0),
    )
    t.done()
    return vehicle


def _load_weather(root: _Table) -> Weather:
    """[weather] wind_m_s, wind_from_deg: one steady wind, where it blows from (docs/energy.md)."""
    t = root.table("weather", required=False)
    weather = Weather(wind_m_s=t.number("wind_m_s", Weather.wind_m_s, non_negative=True, maximum=MAX_WIND_M_S),
                      wind_from_deg=t.number("wind_from_deg", Weather.wind_from_deg, non_negative=True, maximum=360.0))
    t.done()
    return weather


def _string_list(t: _Table, key: str) -> list[str]:
    value = t.raw(key, [])
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise InputError(t.file, t._field(key), f"must be a file name or a list of file names, got {value!r}")
    return value


def _load_terrain(path: Path, t: _Table, dem: str | Path | None, clip) -> Terrain:
    names = _string_list(t, "file")
    if not names:
        raise InputError(path, "terrain.file", "missing required key")
    files = [path.parent / n for n in names]
    fmt = t.string("format", "", choices=("", *FORMATS)) or None
    field_name = "terrain.file"
    if dem is not None:  # --dem: another file, recognised by its own suffix
        files, fmt, field_name = [Path(dem)], None, "dem"
    for f in files:
        if not f.exists():
            raise InputError(path, field_name, f"no such DEM file {f}")
    frame = t.choice("frame", TerrainFrame.METRIC, TerrainFrame)
    cell = t.number("cell_size_m", positive=True, maximum=MAX_DISTANCE_M) if t.has("cell_size_m") else None
    if cell is not None and cell < CELL_RANGE_M[0]:
        raise InputError(path, "terrain.cell_size_m", f"must be at least {CELL_RANGE_M[0]:g} m, got {cell}")
    nodata = t.number("nodata") if t.has("nodata") else None
    crs = t.string("crs") if t.has("crs") else None
    local = t.string("local_frame", "auto", choices=LOCAL_FRAMES)
    datum = t.choice("vertical_datum", None, VerticalDatum) if t.has("vertical_datum") else None
    if crs is not None:
        _check_crs(path, crs)
    return load_terrain(files if len(files) > 1 else files[0], frame=frame, fmt=fmt, cell_size_m=cell,
                        nodata=nodata, crs=crs, clip_wgs84=clip if frame == TerrainFrame.METRIC else None, local_frame=local,
                        vertical_datum=datum)


def terrain_around(scenario: Scenario, margin_m: float = TERRAIN_REACH_M) -> tuple[Terrain, GeoReference] | None:
    """The scenario's DEM read again at least `margin_m` beyond its WGS84 [area] each way, with its
    own georeference: the ground a vehicle's terrain database asks for round the area (the
    planning grid is clipped to the area plus a few cells; planning never reads this one). Same
    file, frame and resampling about the same centre (its cells need not line up with the planning
    grid's: where both cover a point, the planning grid's height is the one served). None when nothing was clipped (no lat/lon [area], a [geo] origin, the pixel
    frame), or when the wider window cannot be read (more cells than a grid may hold)."""
    path = Path(scenario.source)
    try:
        root = _Table(path, "", _read_toml(path, "scenario file"))
        clip = _wgs84_box(root.table("area", required=False))
        terrain_t = root.table("terrain")
        if clip is None or root.has("geo") or scenario.terrain.frame != TerrainFrame.METRIC:
            return None
        names = _string_list(terrain_t, "file")
        own = str(path.parent / names[0]) if len(names) == 1 else None
        dem = scenario.terrain.source if len(names) == 1 and scenario.terrain.source != own else None  # --dem
        wide = _load_terrain(path, terrain_t, dem, _widened(clip, margin_m))
    except InputError:
        return None
    georef = GeoReference.from_terrain(wide)
    return None if georef is None else (wide, georef)


def _widened(box: tuple[float, float, float, float], margin_m: float) -> tuple[float, float, float, float]:
    """A WGS84 (lon_min, lat_min, lon_max, lat_max) box grown by at least `margin_m` each way,
    symmetrically (its centre, the local frame's, stays the area's), within the globe."""
    lon0, lat0, lon1, lat1 = box
    dlat = margin_m / 110_000.0  # a degree of latitude is 110.6 km at least
    widest = min(89.0, max(abs(lat0), abs(lat1)) + dlat)
    dlon = margin_m / (110_000.0 * math.cos(math.radians(widest)))
    dlat, dlon = min(dlat, lat0 + 90.0, 90.0 - lat1), min(dlon, lon0 + 180.0, 180.0 - lon1)
    return (lon0 - dlon, lat0 - dlat, lon1 + dlon, lat1 + dlat)


def _check_crs(path: Path, crs: str) -> None:
    """A CRS string pyproj understands, refused here rather than as a CRSError deep in a lookup."""
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        CRS.from_user_input(crs)
    except CRSError:
        raise InputError(path, "terrain.crs", f"{crs!r} is not a coordinate reference system pyproj knows "
                         "(use e.g. \"EPSG:32617\")") from None


def _load_georef(path: Path, root: _Table, terrain: Terrain, terrain_t: _Table) -> GeoReference | None:
    if not root.has("geo"):
        ref = GeoReference.from_terrain(terrain)
        if ref is None and terrain_t.data.get("format") != "npy" and not str(terrain.source).lower().endswith(".npy"):
            raise InputError(terrain.source, "terrain.file", "the raster has no CRS and the scenario no [geo] origin: "
                             "give terrain.crs or [geo] origin_lat/origin_lon")
        return ref
    if terrain.frame == TerrainFrame.PIXEL:
        raise InputError(path, "geo", "an origin needs the metric frame (pixel-frame y counts rows southward); "
                         "the pixel frame is georeferenced through the DEM's CRS")
    geo_t = root.table("geo")
    lat = geo_t.number("origin_lat")
    lon = geo_t.number("origin_lon")
    geo_t.done()
    if not -90 <= lat <= 90:
        raise InputError(path, "geo.origin_lat", f"must be within [-90, 90], got {lat}")
    if not -180 <= lon <= 180:
        raise InputError(path, "geo.origin_lon", f"must be within [-180, 180], got {lon}")
    return GeoReference.from_origin(lat, lon)


def _needs_georef(t: _Table, key: str, georef: GeoReference | None, terrain: Terrain) -> GeoReference:
    if terrain.frame == TerrainFrame.PIXEL:
        raise InputError(t.file, t._field(key), "latitude/longitude needs the metric frame (the pixel frame is the paper's)")
    if georef is None:
        raise InputError(t.file, t._field(key), "latitude/longitude needs a DEM with a CRS or a [geo] origin")
    return georef


def _lat_lon(t: _Table) -> tuple[float, float]:
    lat, lon = t.number("lat"), t.number("lon")
    if not -90 <= lat <= 90:
        raise InputError(t.file, t._field("lat"), f"must be within [-90, 90], got {lat}")
    if not -180 <= lon <= 180:
        raise InputError(t.file, t._field("lon"), f"must be within [-180, 180], got {lon}")
    return lat, lon


def _point(route_t: _Table, key: str, georef: GeoReference | None, terrain: Terrain) -> np.ndarray:
    """A route end: [x, y, h] in the planning frame, or { lat, lon, agl } in WGS84."""
    if not isinstance(route_t.data.get(key), dict):
        return route_t.vector(key, 3)
    t = route_t.table(key)
    ref = _needs_georef(route_t, key, georef, terrain)
    lat, lon = _lat_lon(t)
    agl = t.number("agl")
    t.done()
    x, y = ref.from_wgs84(np.array(lat), np.array(lon))
    return np.array([float(x), float(y), agl])


def _wgs84_box(t: _Table) -> tuple[float, float, float, float] | None:
    """(lon_min, lat_min, lon_max, lat_max) of an [area] given as lat/lon ranges, else None."""
    if not (t.has("lat") or t.has("lon")):
        return None
    lats, lons = t.vector("lat", 2), t.vector("lon", 2)
    for key, (lo, hi), bound in (("lat", lats, 90), ("lon", lons, 180)):
        if not -bound <= lo < hi <= bound:
            raise InputError(t.file, f"area.{key}", f"must be [min, max] with min < max within ±{bound}, got {[lo, hi]}")
    return float(lons[0]), float(lats[0]), float(lons[1]), float(lats[1])


def _load_area(t: _Table, terrain: Terrain, georef: GeoReference | None) -> tuple[float, float, float, float]:
    x_min, x_max, y_min, y_max = terrain.extent()
    box = _wgs84_box(t)
    if box is not None:
        if t.has("x") or t.has("y"):
            raise InputError(t.file, "area", "give either x/y or lat/lon, not both")
        ref = _needs_georef(t, "lat", georef, terrain)
        # the box in the planning frame: inside its four edges (they curve slightly off the meridians)
        s = np.linspace(0.0, 1.0, 17)
        lo_lon, lo_lat, hi_lon, hi_lat = box
        west, _ = ref.from_wgs84(lo_lat + s * (hi_lat - lo_lat), np.full(17, lo_lon))
        east, _ = ref.from_wgs84(lo_lat + s * (hi_lat - lo_lat), np.full(17, hi_lon))
        _, south = ref.from_wgs84(np.full(17, lo_lat), lo_lon + s * (hi_lon - lo_lon))
        _, north = ref.from_wgs84(np.full(17, hi_lat), lo_lon + s * (hi_lon - lo_lon))
        xs, ys = np.array([west.max(), east.min()]), np.array([south.max(), north.min()])
        t.raw("lat"), t.raw("lon")
    elif t.data:
        xs = t.vector("x", 2, [x_min, x_max])
        ys = t.vector("y", 2, [y_min, y_max])
    else:
        return x_min, x_max, y_min, y_max
    t.done()
    for key, (lo, hi), (e_lo, e_hi) in (("x", xs, (x_min, x_max)), ("y", ys, (y_min, y_max))):
        if not lo < hi:
            raise InputError(t.file, f"area.{key}", f"must be [min, max] with min < max, got {[lo, hi]}")
        if lo < e_lo or hi > e_hi:
            raise InputError(t.file, f"area.{key}", f"{[lo, hi]} reaches outside the DEM's extent [{e_lo}, {e_hi}]")
    return float(xs[0]), float(xs[1]), float(ys[0]), float(ys[1])


def _load_threats(root: _Table, georef: GeoReference | None, circles: list[tuple[float, float, float]]) -> Threats:
    """[[threats]] cylinders ([x, y, z] or lat/lon), then the no-fly files' exclusion circles."""
    items = root.raw("threats", [])
    if not isinstance(items, list):
        raise InputError(root.file, "threats", "must be [[threats]] tables")
    centers, radii = [], []
    for i, item in enumerate(items):
        t = _Table(root.file, f"threats[{i}]", item)
        if t.has("lat") or t.has("lon"):
            if georef is None:
                raise InputError(root.file, f"threats[{i}].lat", "latitude/longitude needs a DEM with a CRS or a [geo] origin")
            lat, lon = _lat_lon(t)
            x, y = georef.from_wgs84(np.array(lat), np.array(lon))
            alt = t.number("alt_m", 0.0)
            if abs(alt) > MAX_COORDINATE_M:
                raise InputError(root.file, f"threats[{i}].alt_m", f"must be within ±{MAX_COORDINATE_M:g}, got {alt}")
            centers.append(np.array([float(x), float(y), alt]))
        else:
            centers.append(t.vector("center", 3))
        radii.append(t.number("radius_m", positive=True, maximum=MAX_DISTANCE_M))
        t.done()
    for x, y, r in circles:
        centers.append(np.array([x, y, 0.0]))
        radii.append(r)
    c = np.array(centers).reshape(-1, 3)
    return Threats(centers=c[:, :2].copy(), z=c[:, 2].copy(), radii=np.array(radii))


def _reachable_zones(threats: Threats, keep_outs: list[np.ndarray], area, limits: Limits, start: np.ndarray,
                     goal: np.ndarray) -> tuple[Threats, list[np.ndarray]]:
    """Only the zones a leg inside the area can meet, identical cylinders once, polygons simplified
    without ever shrinking (`world.zones`): far zones cost nothing after this."""
    from .zones import keep_outs_kept, threats_kept

    keep, _, _ = threats_kept(threats.centers, threats.radii, area, limits.drone_size_m + limits.danger_distance_m)
    if len(keep) < len(threats):
        threats = Threats(centers=threats.centers[keep], z=threats.z[keep], radii=threats.radii[keep])
    return threats, keep_outs_kept(keep_outs, area, limits.drone_size_m, start, goal)


INCLUSION_CIRCLE_VERTICES = 72  # an inclusion circle as a polygon: 5 deg steps, inscribed (never wider)


def _load_zones(path: Path, files: list[Path], terrain: Terrain, georef: GeoReference | None):
    """(exclusion circles (x, y, radius), exclusion polygons, inclusion polygons) in the planning frame."""
    from shapely.geometry import Polygon

    from .nofly import read_zones

    circles, keep_outs, inclusions = [], [], []
    for f in files:
        zones = read_zones(f)
        if terrain.frame == TerrainFrame.PIXEL:
            raise InputError(f, "no_fly", "no-fly zones need the metric frame (the pixel frame is the paper's)")
        if georef is None:
            raise InputError(f, "no_fly", "no-fly zones need a DEM with a CRS or a [geo] origin")
        for z in zones:
            x, y = georef.from_wgs84(z.lat, z.lon)
            if z.kind == "circle" and not z.inclusion:
                circles.append((float(x[0]), float(y[0]), z.radius_m))
                continue
            if z.kind == "circle":
                a = np.linspace(0.0, 2 * np.pi, INCLUSION_CIRCLE_VERTICES, endpoint=False)
                ring = np.column_stack([x[0] + z.radius_m * np.cos(a), y[0] + z.radius_m * np.sin(a)])
            else:
                ring = np.column_stack([x, y])
            if not Polygon(ring).is_valid:
                raise InputError(f, z.where, "the polygon crosses itself in the planning frame")
            ring.setflags(write=False)
            (inclusions if z.inclusion else keep_outs).append(ring)
    return circles, keep_outs, inclusions


def load_zone_files(scenario: Scenario, files: list[Path]) -> tuple[Threats, tuple[np.ndarray, ...]]:
    """Zones added to a scenario in flight (`fly --watch`): the exclusion circles and polygons of
    zone files, read as `no_fly` reads them, in the scenario's planning frame. An inclusion fence
    is refused (it would move the search area under a flying vehicle)."""
    circles, keep_outs, inclusions = _load_zones(scenario.source, files, scenario.terrain, scenario.georef)
    if inclusions:
        raise InputError(files[0] if len(files) == 1 else ", ".join(map(str, files)), "no_fly",
                         "an inclusion fence cannot be added in flight, only no-fly zones")
    c = np.array(circles, dtype=float).reshape(-1, 3)
    return Threats(centers=c[:, :2].copy(), z=np.zeros(len(c)), radii=c[:, 2].copy()), tuple(keep_outs)


def _clip_area(path: Path, area, inclusions: list[np.ndarray]) -> tuple[float, float, float, float]:
    """Inclusion fences bound the search: the area shrinks to their common bounding box."""
    x0 = max([area[0]] + [float(r[:, 0].min()) for r in inclusions])
    x1 = min([area[1]] + [float(r[:, 0].max()) for r in inclusions])
    y0 = max([area[2]] + [float(r[:, 1].min()) for r in inclusions])
    y1 = min([area[3]] + [float(r[:, 1].max()) for r in inclusions])
    if not (x0 < x1 and y0 < y1):
        raise InputError(path, "no_fly", "the inclusion fences do not overlap the flight area")
    return x0, x1, y0, y1


def _check_endpoint_zones(path: Path, name: str, point: np.ndarray, limits: Limits, keep_outs, inclusions) -> None:
    from shapely.geometry import Point, Polygon

    p = Point(float(point[0]), float(point[1]))
    for k, ring in enumerate(keep_outs):
        d = Polygon(ring).distance(p)
        if d <= limits.drone_size_m:
            raise InputError(path, name, f"is inside no-fly polygon {k} (distance {d:.1f} <= drone size {limits.drone_size_m:g})")
    for k, ring in enumerate(inclusions):
        if not Polygon(ring).contains(p):
            raise InputError(path, name, f"is outside inclusion fence {k}")


def _check_endpoint(path: Path, name: str, point: np.ndarray, area, limits: Limits, threats: Threats) -> None:
    x, y, h = point
    if not (area[0] <= x <= area[1] and area[2] <= y <= area[3]):
        raise InputError(path, name, f"({x}, {y}) is outside the DEM/flight area x {area[:2]}, y {area[2:]}")
    if not limits.h_min_m <= h <= limits.h_max_m:
        raise InputError(path, name, f"height {h} m is outside the altitude band [{limits.h_min_m}, {limits.h_max_m}]")
    dist = np.hypot(*(threats.centers - point[:2]).T)
    keep_out = threats.radii + limits.drone_size_m
    inside = np.flatnonzero(dist <= keep_out)
    if inside.size:
        k = int(inside[0])
        raise InputError(
            path, name, f"is inside threat {k} (distance {dist[k]:.1f} <= radius + drone size {keep_out[k]:.1f})"
        )
