"""The R*WOA cost model (paper §2, with SPSO's conventions; docs/cost-model.md), batched.

`CostModel.evaluate(W)` takes paths of shape (..., N, 3) — (x, y, h) per waypoint, start and
goal included — and returns every term for every path at once:

* F1 path length, F2 threat cost, F3 altitude cost, F4 smoothness, and the weighted total,
  which is +inf where the paper calls the path infeasible (a leg within D + R of a threat
  centre, an interior waypoint outside the altitude band);
* `penalised`: the finite ordering an optimiser needs. Feasible paths keep their total;
  infeasible ones get the finite continuation of every term plus PENALTY_OFFSET plus
  PENALTY_PER_UNIT times how far they violate, so the search is led back to feasibility and
  no inf or NaN ever reaches a mean. With `limits_in_objective`, turns and climbs over their
  limits and legs below the terrain clearance count as violations here too (never in `total`,
  which stays the paper's number), and so does a path within the encoding's margin of any hard
  limit (`margin.GateMargin`), so that what the optimiser returns still passes the gate once
  the mission has stored it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from . import kernels
from .choices import Kernel, Smoothness, TerrainSampling, parse
from .energy_term import LENGTH_OBJECTIVE, EnergyTerm
from .geometry import leg_terrain_margin, path_geometry, segment_distances
from .keepout import polygon_edges, polygon_intrusion
from .margin import GATE_MARGIN, GateMargin
from ..world.scenario import CostSettings, Limits, Scenario, Threats
from ..world.terrain import Terrain

PENALTY_OFFSET = 1e7  # above any feasible total on any DEM we ship or test (paths of ~2000 km)
PENALTY_PER_UNIT = 1e3  # per metre of intrusion / per degree over a limit


@dataclass(frozen=True)
class CostBreakdown:
    F1: np.ndarray  # path length (m)
    F2: np.ndarray  # threat cost, inf where a leg enters D + R
    F3: np.ndarray  # altitude cost, inf where an interior waypoint leaves the band
    F4: np.ndarray  # smoothness (degrees)
    total: np.ndarray  # b . (F1..F4), inf where infeasible
    feasible: np.ndarray  # finite total
    violation: np.ndarray  # metres inside D + R plus metres outside the band (0 when feasible)
    limit_excess: np.ndarray  # degrees over turn/climb limits plus metres below terrain clearance
    margin_excess: np.ndarray  # how far the path lies inside the gate margin of some hard limit (0: clear)
    penalised: np.ndarray  # finite ordering for optimisers


@dataclass(frozen=True)
class PathTerms:
    """Per-path terms before weighting: what a kernel computes and `CostModel.assemble` combines.

    Field order is the column order of `kernels_numba.cost_terms`.
    """

    F1: np.ndarray  # path length
    F2_finite: np.ndarray  # threat cost with its finite continuation inside D + R
    intrusion: np.ndarray  # metres inside D + R, summed over legs and threats
    threat_hit: np.ndarray  # bool: some leg within D + R of a centre
    F3_finite: np.ndarray  # altitude cost, finite outside the band too
    band_out: np.ndarray  # metres outside the band, summed over interior waypoints
    band_hit: np.ndarray  # bool: some interior waypoint outside the band
    F4: np.ndarray  # smoothness
    excess: np.ndarray  # `CostModel.limit_excess`
    margin: np.ndarray  # `CostModel.margin_excess`

    @classmethod
    def from_columns(cls, columns: np.ndarray, lead: tuple[int, ...]) -> "PathTerms":
        """Terms from a (B, 10) kernel result, reshaped to the batch's leading shape."""
        values = [columns[:, i].reshape(lead) for i in range(columns.shape[1])]
        values[3] = values[3] != 0  # threat_hit
        values[6] = values[6] != 0  # band_hit
        return cls(*values)


@dataclass(frozen=True)
class CostModel:
    terrain: Terrain
    threats: Threats
    limits: Limits
    settings: CostSettings
    kernel: Kernel | str = Kernel.AUTO  # the caller's choice, never read from the environment
    keep_outs: tuple[np.ndarray, ...] = ()  # no-fly polygons (M, 2): hard zones like a threat's D + R
    area: tuple[float, float, float, float] | None = None  # x_min, x_max, y_min, y_max: waypoints keep inside
    margin: GateMargin = GATE_MARGIN  # how far inside each hard limit the ordering keeps a path
    energy: EnergyTerm | None = None  # [cost] objective = "energy": F1 is the legs' energy in the wind
    smoothness: Smoothness = field(init=False, repr=False, compare=False)  # settings.smoothness, parsed

    def __post_init__(self) -> None:
        # parsed once, here: an unknown name fails now, not at the first evaluation
        object.__setattr__(self, "kernel", parse(Kernel, self.kernel, "cost kernel"))
        object.__setattr__(self, "smoothness", parse(Smoothness, self.settings.smoothness, "smoothness"))
        parse(TerrainSampling, self.settings.terrain_sampling, "terrain sampling")
        kernels.resolve(self.kernel)

    @classmethod
    def from_scenario(cls, scenario: Scenario, kernel: Kernel | str = Kernel.AUTO) -> "CostModel":
        return cls(scenario.terrain, scenario.threats, scenario.limits, scenario.cost, kernel, scenario.keep_outs,
                   tuple(float(v) for v in scenario.area), energy=EnergyTerm.of(scenario))

    @functools.cached_property
    def _numba_inputs(self) -> tuple:
        """The compiled kernel's fixed arguments, built on first use (a frozen model never changes)."""
        return kernels.numba_inputs(self.terrain, self.threats, self.limits, self.settings, self.keep_out_edges(),
                                    self.area, self.margin,
                                    LENGTH_OBJECTIVE if self.energy is None else self.energy.kernel_args())

    def __getstate__(self) -> dict:
        """Pickled (to campaign workers) without the kernel's arguments: the receiver rebuilds them."""
        return {k: v for k, v in self.__dict__.items() if k != "_numba_inputs"}

    def keep_out_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """The polygons' edges (E, 4) and first-edge offsets (P + 1,), for both kernels."""
        return polygon_edges(self.keep_outs)

    def evaluate(self, W: np.ndarray) -> CostBreakdown:
        """Every term of every path in W (..., N, 3), by the kernel `self.kernel` resolves to."""
        return self.assemble(self.path_terms(W))

    def path_terms(self, W: np.ndarray) -> "PathTerms":
        """The per-path terms of every path in W (..., N, 3), before weighting (`assemble`)."""
        W = np.asarray(W, dtype=float)
        if kernels.resolve(self.kernel) is Kernel.NUMBA:
            lead, N = W.shape[:-2], W.shape[-2]
            columns = kernels.numba_cost_terms(W.reshape(-1, N, 3), self._numba_inputs)
            return PathTerms.from_columns(columns, lead)
        return self.numpy_terms(W)

    def numpy_terms(self, W: np.ndarray) -> "PathTerms":
        """The numpy reference for every per-path term; the compiled kernel is tested against it."""
        W = np.asarray(W, dtype=float)
        s, lim = self.settings, self.limits
        geo = path_geometry(W, self.terrain, s.terrain_sampling)

        F1, excess = geo.leg_len3.sum(axis=-1), self.limit_excess(W, geo)
        if self.energy is not None:  # the legs' energy in the wind, and the legs it forbids as over a limit
            F1, unflyable = self.energy.path_terms(geo.leg_xy, geo.leg_dz)
            excess = excess + unflyable

        d = segment_distances(W, self.threats.centers)  # (..., L, K)
        inner = self.threats.radii + lim.drone_size_m
        outer = inner + lim.danger_distance_m
        threat_cost = np.where(d > outer, 0.0, outer - d)  # finite continuation inside too
        intrusion = np.maximum(inner - d, 0.0).sum(axis=(-2, -1))
        threat_hit = (d <= inner).any(axis=(-2, -1))
        guard = inner + self.margin.distance
        margin = _inside(d, guard, inner).sum(axis=(-2, -1))
        if self.keep_outs:  # polygons count as hard zones: into the same intrusion and hit terms
            extra, entered = polygon_intrusion(W, *self.keep_out_edges(), lim.drone_size_m)
            intrusion, threat_hit = intrusion + extra, threat_hit | entered
            margin = margin + polygon_intrusion(W, *self.keep_out_edges(), lim.drone_size_m + self.margin.distance)[0] - extra

        h = W[..., 1:-1, 2]
        band_out = np.maximum(lim.h_min_m - h, 0.0) + np.maximum(h - lim.h_max_m, 0.0)

        turn = geo.turn_deg
        climb_change = np.abs(geo.climb_out_deg - geo.climb_in_deg)
        if self.smoothness is Smoothness.SPSO:  # SPSO counts an angle only when it exceeds the limit
            turn = np.where(turn > lim.turn_max_deg, turn, 0.0)
            climb_change = np.where(climb_change > lim.climb_max_deg, climb_change, 0.0)
        return PathTerms(
            F1=F1,
            F2_finite=threat_cost.sum(axis=(-2, -1)),
            intrusion=intrusion,
            threat_hit=threat_hit,
            F3_finite=np.abs(h - lim.h_mid_m).sum(axis=-1),
            band_out=band_out.sum(axis=-1),
            band_hit=(band_out > 0).any(axis=-1),
            F4=s.turn_weight * turn.sum(axis=-1) + s.climb_weight * climb_change.sum(axis=-1),
            excess=excess,
            margin=margin + self.margin_excess(W, geo),
        )

    def assemble(self, t: "PathTerms") -> CostBreakdown:
        """The breakdown from per-path terms: weighted total, feasibility and the penalised ordering."""
        s = self.settings
        b1, b2, b3, b4 = s.weights
        finite_total = b1 * t.F1 + b2 * t.F2_finite + b3 * t.F3_finite + b4 * t.F4
        feasible = ~(t.threat_hit | t.band_hit)
        violation = t.intrusion + t.band_out
        over = t.excess + t.margin
        blocked = ~feasible | (s.limits_in_objective & (over > 0))
        penalised = finite_total + np.where(
            blocked, PENALTY_OFFSET + PENALTY_PER_UNIT * (violation + (over if s.limits_in_objective else 0.0)), 0.0
        )
        return CostBreakdown(
            F1=t.F1,
            F2=np.where(t.threat_hit, np.inf, t.F2_finite),
            F3=np.where(t.band_hit, np.inf, t.F3_finite),
            F4=t.F4,
            total=np.where(feasible, finite_total, np.inf),
            feasible=feasible,
            violation=violation,
            limit_excess=t.excess,
            margin_excess=t.margin,
            penalised=penalised,
        )

    def limit_excess(self, W: np.ndarray, geo) -> np.ndarray:
        """How far each path exceeds the turn/climb limits (deg) and terrain clearance (m)."""
        lim = self.limits
        excess = np.maximum(geo.turn_deg - lim.turn_max_deg, 0.0).sum(axis=-1)
        excess = excess + np.maximum(np.abs(geo.leg_climb_deg) - lim.climb_max_deg, 0.0).sum(axis=-1)
        if self.settings.leg_terrain_check:
            margin = leg_terrain_margin(W, geo.z_abs, self.terrain, self.settings.terrain_sampling)
            excess = excess + np.maximum(lim.terrain_clearance_m - margin, 0.0).sum(axis=-1)
        return excess

    def margin_excess(self, W: np.ndarray, geo) -> np.ndarray:
        """How far each path lies within the gate margin of the band, the area, the turn and climb
        limits and the terrain clearance (the threats' and polygons' part is in `numpy_terms`).

        Each term is the excess over the limit moved inward by its margin less the excess over the
        limit itself, so it is at most the margin and a path over the limit adds only the margin."""
        lim, m = self.limits, self.margin
        h = W[..., 1:-1, 2]
        out = (_inside(h, lim.h_min_m + m.height_m, lim.h_min_m) + _inside(-h, m.height_m - lim.h_max_m, -lim.h_max_m)).sum(axis=-1)
        if self.area is not None:
            x_min, x_max, y_min, y_max = self.area
            for v, low, high in ((W[..., 1:-1, 0], x_min, x_max), (W[..., 1:-1, 1], y_min, y_max)):
                out = out + (_inside(v, low + m.distance, low) + _inside(-v, m.distance - high, -high)).sum(axis=-1)
        turn_limit, climb_limit = -lim.turn_max_deg, -lim.climb_max_deg
        out = out + _inside(-geo.turn_deg, turn_limit + m.angle_deg, turn_limit).sum(axis=-1)
        out = out + _inside(-np.abs(geo.leg_climb_deg), climb_limit + m.angle_deg, climb_limit).sum(axis=-1)
        if self.settings.leg_terrain_check:
            clearance = leg_terrain_margin(W, geo.z_abs, self.terrain, self.settings.terrain_sampling)
            out = out + _inside(clearance, lim.terrain_clearance_m + m.clearance_m, lim.terrain_clearance_m).sum(axis=-1)
        return out


def _inside(value: np.ndarray, guarded: float | np.ndarray, limit: float | np.ndarray) -> np.ndarray:
    """max(guarded - value, 0) - max(limit - value, 0): how far `value` (which must stay above
    `limit`) lies inside the margin band [limit, guarded]; the margin itself once it is below."""
    return np.maximum(guarded - value, 0.0) - np.maximum(limit - value, 0.0)
