"""The scenario as plain data: what the planner, the checks and the mission builder read.

These frozen types are the vocabulary every layer shares; they hold no parsing, so cost,
checks and plots depend on *what* a scenario is, not on how a TOML file becomes one (that is
`world.loader`). Their defaults are the scenario file's defaults (docs/scenario.md): the
loader takes every omitted key's value from here, so a `Limits(h_min_m=60, h_max_m=200)` and a
file with only those two keys in `[limits]` are the same limits. `Scenario.from_dict` builds a
validated scenario from the tables a TOML file would hold, for code and notebooks.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..choices import Algorithm
from .choices import Encoding, Objective, Smoothness, TerrainSampling
from .georef import GeoReference
from .terrain import Terrain

# interior_waypoints = "auto": the planner chooses at most this many (planning.waypoints); until
# it does, the scenario holds this count (an upper bound, e.g. for the memory check)
AUTO_MAX_WAYPOINTS = 40


@dataclass(frozen=True)
class Threats:
    """Vertical threat cylinders, infinitely tall; `z` is kept for display only."""

    centers: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (K, 2) x, y
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (K,)
    radii: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (K,)

    def __len__(self) -> int:
        return int(self.radii.shape[0])


@dataclass(frozen=True)
class Limits:
    h_min_m: float
    h_max_m: float
    turn_max_deg: float = 45.0
    climb_max_deg: float = 45.0
    terrain_clearance_m: float = 0.0  # minimum height above the DEM along every leg, dem_accuracy_m included
    drone_size_m: float = 1.0  # D
    danger_distance_m: float = 10.0  # S
    dem_accuracy_m: float = 0.0  # the DEM's vertical accuracy, the part of terrain_clearance_m that is not the stated clearance

    @property
    def h_mid_m(self) -> float:
        return 0.5 * (self.h_min_m + self.h_max_m)

    @property
    def stated_clearance_m(self) -> float:
        """The clearance the scenario asks for above the real ground ([limits] terrain_clearance_m)."""
        return self.terrain_clearance_m - self.dem_accuracy_m

    def with_dem_accuracy(self, accuracy_m: float) -> Limits:
        """These limits over a DEM whose heights may be `accuracy_m` too high: the accuracy joins the
        terrain clearance here, once, so planning and every check (which all read
        `terrain_clearance_m`) keep the stated clearance above the real ground (docs/scenario.md).
        Replaces any accuracy these limits already hold."""
        return replace(self, terrain_clearance_m=self.stated_clearance_m + accuracy_m, dem_accuracy_m=accuracy_m)


@dataclass(frozen=True)
class CostSettings:
    weights: tuple[float, float, float, float] = (5.0, 1.0, 10.0, 1.0)  # b1..b4
    turn_weight: float = 1.0  # a1
    climb_weight: float = 1.0  # a2
    smoothness: Smoothness = Smoothness.SPSO  # only angles over the limit count, or "paper" (eq. 8 as written)
    terrain_sampling: TerrainSampling = TerrainSampling.BILINEAR  # or "nearest" (SPSO)
    leg_terrain_check: bool = True  # penalise legs that dip below the terrain clearance
    limits_in_objective: bool = True  # the optimiser treats over-limit turns/climbs as infeasible
    objective: Objective = Objective.LENGTH  # F1 as the paper's length, or "energy" with the wind (cost.energy_term)


@dataclass(frozen=True)
class OptimizerSettings:
    algorithm: Algorithm = Algorithm.HYBRID  # refused at load when unknown (one home: gcs_planner.choices)
    population: int = 500
    iterations: int = 200
    seed: int = 1
    encoding: Encoding = Encoding.LINE_OFFSET  # or "absolute" (see encoding.py)
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class VehicleSettings:
    """The airframe ([vehicle] in the scenario): the speeds the mission asks for, and the
    performance and battery the energy model reads (`mission.energy`, docs/energy.md).

    The speeds None leave the vehicle's own setting (ArduPilot WPNAV_SPEED / WPNAV_SPEED_UP,
    PX4 MPC_XY_CRUISE / MPC_Z_V_AUTO_UP). The powers' defaults are a 1.5 kg quadcopter's;
    without `battery_wh` there is no energy check.
    """

    cruise_m_s: float | None = None
    climb_m_s: float | None = None
    descent_m_s: float = 1.5  # ArduPilot WPNAV_SPEED_DN (150 cm/s)
    land_speed_m_s: float = 0.5  # the last land_alt_low_m of a landing: ArduCopter LAND_SPEED (50 cm/s)
    land_alt_low_m: float = 10.0  # where a landing slows to land_speed_m_s: ArduCopter LAND_ALT_LOW (1000 cm)
    max_airspeed_m_s: float | None = None  # set: a copter holding cruise speed over the ground, leaning up to this airspeed
    cruise_w: float = 180.0  # electrical power in level flight at the cruise airspeed
    hover_w: float = 200.0  # electrical power hovering (take-off, landing, holds)
    climb_w_per_m_s: float = 30.0  # extra power per m/s of climb: m g / efficiency, joules per metre climbed
    battery_wh: float | None = None  # usable energy of a full battery
    reserve_pct: float = 20.0  # the share of battery_wh to land with


@dataclass(frozen=True)
class Weather:
    """[weather]: one steady wind over the whole route, meteorological: where it blows from,
    degrees clockwise from north."""

    wind_m_s: float = 0.0
    wind_from_deg: float = 0.0


@dataclass(frozen=True)
class Scenario:
    name: str
    source: Path
    terrain: Terrain
    georef: GeoReference | None
    area: tuple[float, float, float, float]  # x_min, x_max, y_min, y_max of the search
    start: np.ndarray  # (3,) x, y, h (height above terrain)
    goal: np.ndarray  # (3,)
    limits: Limits
    n_waypoints: int = 10  # interior waypoints (AUTO_MAX_WAYPOINTS while `waypoints_auto`)
    threats: Threats = field(default_factory=Threats)
    cost: CostSettings = field(default_factory=CostSettings)
    optimizer: OptimizerSettings = field(default_factory=OptimizerSettings)
    # polygon zones in the planning frame, (M, 2) vertex rings (not repeated): exclusions are hard
    # keep-outs (no leg within D of one); a leg must stay inside every inclusion
    keep_outs: tuple[np.ndarray, ...] = ()
    inclusions: tuple[np.ndarray, ...] = ()
    vehicle: VehicleSettings = field(default_factory=VehicleSettings)
    weather: Weather = field(default_factory=Weather)
    waypoints_auto: bool = False  # interior_waypoints = "auto": the planner chooses the count (planning.waypoints)
    # (3,) x, y, h of the point a vehicle already in the air flies from into `start` (replanning in
    # flight, `planning.replan`): the path becomes approach -> start -> ... -> goal, so the turn at
    # `start` and the junction leg are held to the limits like any interior turn and leg. None: the
    # path begins at `start`, as before take-off.
    approach: np.ndarray | None = None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, base_dir: str | Path = ".", dem: str | Path | None = None,
                  no_fly: tuple[str | Path, ...] = ()) -> Scenario:
        """A scenario from the tables a scenario file holds, validated as the file would be.

        `data` has the TOML's shape (docs/scenario.md): `terrain`, `route` and `limits` are
        required, everything else has the file's defaults; tuples stand for lists, and numpy's
        real scalars (np.float32(5.0), np.int64(3)) for the Python numbers they hold. Relative
        file names (the DEM, no-fly files) resolve against `base_dir`; errors name the field
        as `<dict>: limits.h_max_m: ...`. `dem` and `no_fly` are `load_scenario`'s.

        >>> from gcs_planner.data import shipped_dem
        >>> s = Scenario.from_dict({
        ...     "terrain": {"file": str(shipped_dem())},
        ...     "route": {"start": {"lat": 36.5183, "lon": -84.1903, "agl": 100.0},
        ...               "goal": {"lat": 36.5904, "lon": -84.3244, "agl": 100.0}},
        ...     "limits": {"h_min_m": 60.0, "h_max_m": 200.0}})
        >>> s.limits == Limits(h_min_m=60.0, h_max_m=200.0), s.n_waypoints, str(s.optimizer.algorithm)
        (True, 10, 'hybrid')
        """
        from .loader import scenario_from_data  # the loader imports these types: import it when called

        return scenario_from_data(_as_toml_tables(data), Path(base_dir) / "<dict>", dem=dem, no_fly=no_fly)


# numpy's real scalars and the Python type each stands for (float(), not .item(): a longdouble's
# .item() is a longdouble again)
_NUMPY_SCALARS = ((np.bool_, bool), (np.integer, int), (np.floating, float))


def _as_toml_tables(value: Any) -> Any:
    """`data` as tomllib would have returned it: tuples as lists, paths as strings, mappings as dicts,
    numpy's integer, floating and bool scalars as Python's int, float and bool.

    Only the type changes, so the file's rules still hold on the value: np.float32(nan) is a NaN
    and np.bool_(True) a bool, refused where a number goes, as in the file; a complex or a
    string is passed on as it is, and refused there too.
    """
    for numpy_kind, python_kind in _NUMPY_SCALARS:
        if isinstance(value, numpy_kind):
            return python_kind(value)
    if isinstance(value, Mapping):
        return {str(k): _as_toml_tables(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_as_toml_tables(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value
