"""The scenario as plain data: what the planner, the checks and the mission builder read.

These frozen types are the vocabulary every layer shares; they hold no parsing, so cost,
checks and plots depend on *what* a scenario is, not on how a TOML file becomes one (that is
`world.loader`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .georef import GeoReference
from .terrain import Terrain

SMOOTHNESS_MODES = ("spso", "paper")
ENCODINGS = ("line-offset", "absolute")  # decision-vector bases, see encoding.py
# interior_waypoints = "auto": the planner chooses at most this many (planning.waypoints); until
# it does, the scenario holds this count (an upper bound, e.g. for the memory check)
AUTO_MAX_WAYPOINTS = 40


@dataclass(frozen=True)
class Threats:
    """Vertical threat cylinders, infinitely tall; `z` is kept for display only."""

    centers: np.ndarray  # (K, 2) x, y
    z: np.ndarray  # (K,)
    radii: np.ndarray  # (K,)

    def __len__(self) -> int:
        return int(self.radii.shape[0])


@dataclass(frozen=True)
class Limits:
    h_min_m: float
    h_max_m: float
    turn_max_deg: float
    climb_max_deg: float
    terrain_clearance_m: float  # minimum height above terrain along every leg
    drone_size_m: float  # D
    danger_distance_m: float  # S

    @property
    def h_mid_m(self) -> float:
        return 0.5 * (self.h_min_m + self.h_max_m)


@dataclass(frozen=True)
class CostSettings:
    weights: tuple[float, float, float, float]  # b1..b4
    turn_weight: float  # a1
    climb_weight: float  # a2
    smoothness: str  # "spso" (only angles over the limit count) or "paper" (eq. 8 as written)
    terrain_sampling: str  # "nearest" (SPSO) or "bilinear"
    leg_terrain_check: bool  # penalise legs that dip below the terrain clearance
    limits_in_objective: bool  # the optimiser treats over-limit turns/climbs as infeasible


@dataclass(frozen=True)
class OptimizerSettings:
    algorithm: str
    population: int
    iterations: int
    seed: int
    encoding: str  # "line-offset" or "absolute" (see encoding.py)
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class VehicleSettings:
    """Speeds the mission asks for ([vehicle] in the scenario); None leaves the vehicle's own
    setting (ArduPilot WPNAV_SPEED / WPNAV_SPEED_UP, PX4 MPC_XY_CRUISE / MPC_Z_V_AUTO_UP)."""

    cruise_m_s: float | None = None
    climb_m_s: float | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    source: Path
    terrain: Terrain
    georef: GeoReference | None
    area: tuple[float, float, float, float]  # x_min, x_max, y_min, y_max of the search
    start: np.ndarray  # (3,) x, y, h (height above terrain)
    goal: np.ndarray  # (3,)
    n_waypoints: int  # interior waypoints (AUTO_MAX_WAYPOINTS while `waypoints_auto`)
    limits: Limits
    threats: Threats
    cost: CostSettings
    optimizer: OptimizerSettings
    # polygon zones in the planning frame, (M, 2) vertex rings (not repeated): exclusions are hard
    # keep-outs (no leg within D of one); a leg must stay inside every inclusion
    keep_outs: tuple[np.ndarray, ...] = ()
    inclusions: tuple[np.ndarray, ...] = ()
    vehicle: VehicleSettings = field(default_factory=VehicleSettings)
    waypoints_auto: bool = False  # interior_waypoints = "auto": the planner chooses the count (planning.waypoints)
