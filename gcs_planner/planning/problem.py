"""A scenario as an optimisation problem: bounds, a batched objective, an RRT*-seeded population.

This is the seam between the planning world (terrain, threats, limits) and the optimisers,
which see only `lower`, `upper` and `evaluate` (see `optim.base`), and are handed
`PATH_SEEDING` so that R*WOA's RRT* start grows in the workspace, around the threats.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..cost.choices import Kernel
from ..cost.model import CostBreakdown, CostModel, PathTerms
from ..cost.encoding import WaypointEncoding
from ..optim import RRTStats, Seeding, resample_by_arc_length, rrt_star_paths
from ..world.scenario import Scenario

RRT_PATHS = 8  # distinct RRT* paths that seed a population
RRT_ITERATIONS = 300  # RRT* iterations per path (extended only until an exact solution exists)
RRT_JITTER = 0.03  # std of the perturbation around a seed path, as a fraction of each bound's span
LOCAL_MIN_WAYPOINTS = 8  # below this many interior waypoints a whole path costs little more than its pieces
WINDOW = 5  # points of the piece of path a one-waypoint move changes: two either side of it


@dataclass
class PathProblem:
    scenario: Scenario
    kernel: Kernel | str = Kernel.AUTO  # the cost kernel
    model: CostModel = field(init=False)
    encoding: WaypointEncoding = field(init=False)
    lower: np.ndarray = field(init=False)
    upper: np.ndarray = field(init=False)
    rrt_time_s: float = field(init=False, default=0.0)  # wall time spent seeding populations
    rrt_stats: RRTStats = field(init=False, default_factory=RRTStats)  # RRT* plans run, capped, failed
    found_way_round: bool = field(init=False, default=False)  # the hybrid's seeding found a route round the keep-outs
    _keep_out_sq: np.ndarray = field(init=False, repr=False)
    _zones: tuple | None = field(init=False, repr=False, default=None)  # prepared shapely polygons

    def __post_init__(self) -> None:
        self.model = CostModel.from_scenario(self.scenario, self.kernel)
        self.encoding = WaypointEncoding.from_scenario(self.scenario, self.scenario.optimizer.encoding)
        self.lower = self.encoding.lower
        self.upper = self.encoding.upper
        self._keep_out_sq = self.keep_out() ** 2  # is_valid runs thousands of times per RRT* tree
        if self.scenario.keep_outs or self.scenario.inclusions:
            import shapely

            polys = [[shapely.Polygon(r) for r in rings] for rings in (self.scenario.keep_outs, self.scenario.inclusions)]
            for p in polys[0] + polys[1]:
                shapely.prepare(p)
            self._zones = (polys[0], polys[1])

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Penalised cost of decision vectors (..., d): finite, infeasible paths ordered by violation."""
        return self.model.evaluate(self.encoding.decode(X)).penalised

    def evaluate_block_moves(self, x: np.ndarray, blocks: np.ndarray, X: np.ndarray) -> np.ndarray:
        """`evaluate(X)` for candidates X (M, d) that each differ from x (d,) in one waypoint only,
        blocks[k] (its dx, dy, dh): the pattern search's polls. Why: moving one waypoint changes only
        its two legs and the turns at it and its neighbours, so each candidate is scored as the
        5-point piece of path round it, new less old, added to x's own terms: on a 40-waypoint,
        115-km route ~8 times less work per poll than whole paths (the long legs' terrain and
        threat look-ups are the cost). Every term is a sum over legs and waypoints except
        "some leg hits a keep-out", which is the piece's own when x hits none; where x does, and
        on short paths, whole paths are scored. Equal to `evaluate` up to rounding (the sums run
        in another order), except where a leg has zero length (SPSO's turn then borrows a
        neighbour's leg, which may lie outside the piece); the route returned is scored whole."""
        n = self.lower.size // 3
        if n < LOCAL_MIN_WAYPOINTS or self.lower.size != 3 * n:
            return self.evaluate(X)
        W0 = self.encoding.decode(np.asarray(x, dtype=float))
        full = self.model.path_terms(W0[None])
        if full.threat_hit[0]:
            return self.evaluate(X)
        N = W0.shape[0]
        moved = (N - 1 - n) + np.asarray(blocks, dtype=np.intp)  # the waypoint index each candidate moves
        first = np.clip(moved - 2, 0, N - WINDOW)
        index = first[:, None] + np.arange(WINDOW)
        W = self.encoding.decode(np.asarray(X, dtype=float))
        new = self.model.path_terms(W[np.arange(len(W))[:, None], index])
        starts, which = np.unique(first, return_inverse=True)
        old = self.model.path_terms(W0[starts[:, None] + np.arange(WINDOW)])

        def changed(name: str) -> np.ndarray:
            return getattr(full, name)[0] + getattr(new, name) - getattr(old, name)[which]

        band_out = changed("band_out")
        terms = PathTerms(F1=changed("F1"), F2_finite=changed("F2_finite"), intrusion=changed("intrusion"),
                          threat_hit=new.threat_hit, F3_finite=changed("F3_finite"), band_out=band_out,
                          band_hit=band_out > 0, F4=changed("F4"), excess=changed("excess"), margin=changed("margin"))
        return self.model.assemble(terms).penalised

    def breakdown(self, X: np.ndarray) -> CostBreakdown:
        return self.model.evaluate(self.encoding.decode(X))

    # ----- RRT* seeding (paper §3.2.1, in the workspace) --------------------------------
    def keep_out(self) -> np.ndarray:
        """Radius RRT* keeps from each threat centre: D + R + S (no threat cost at all) where the
        start and goal allow it, else D + R (the hard limit)."""
        lim, threats = self.scenario.limits, self.scenario.threats
        inner = threats.radii + lim.drone_size_m
        wide = inner + lim.danger_distance_m
        ends = np.stack([self.scenario.start[:2], self.scenario.goal[:2]])
        dist = np.hypot(*(ends[:, None, :] - threats.centers[None]).transpose(2, 0, 1))
        return wide if (dist > wide).all() else inner

    def is_valid(self, points: np.ndarray) -> np.ndarray:
        """Workspace validity for RRT*: inside the area and the band, outside every keep-out."""
        p = np.asarray(points, dtype=float)
        x_min, x_max, y_min, y_max = self.scenario.area
        lim = self.scenario.limits
        inside = (p[:, 0] >= x_min) & (p[:, 0] <= x_max) & (p[:, 1] >= y_min) & (p[:, 1] <= y_max)
        inside &= (p[:, 2] >= lim.h_min_m) & (p[:, 2] <= lim.h_max_m)
        d2 = ((p[:, None, :2] - self.scenario.threats.centers[None]) ** 2).sum(axis=-1)
        return inside & (d2 > self._keep_out_sq).all(axis=1) & self.outside_zones(p)

    def outside_zones(self, p: np.ndarray) -> np.ndarray:
        """Points farther than D from every no-fly polygon and inside every inclusion fence."""
        ok = np.ones(len(p), dtype=bool)
        if self._zones is None:
            return ok
        import shapely

        keep_outs, inclusions = self._zones
        for zone in keep_outs:
            ok &= shapely.distance(zone, shapely.points(p[:, :2])) > self.scenario.limits.drone_size_m
        for fence in inclusions:
            ok &= shapely.contains_xy(fence, p[:, 0], p[:, 1])
        return ok

    def rrt_paths(self, rng: np.random.Generator, n_paths: int = RRT_PATHS) -> list[np.ndarray]:
        """Distinct RRT* start->goal paths, each resampled to the scenario's waypoint count."""
        s = self.scenario
        x_min, x_max, y_min, y_max = s.area
        lower = np.array([x_min, y_min, s.limits.h_min_m])
        upper = np.array([x_max, y_max, s.limits.h_max_m])
        span = float(np.hypot(x_max - x_min, y_max - y_min))
        raw = rrt_star_paths(
            self.is_valid, lower, upper, s.start, s.goal, n_paths, rng,
            time_per_path_s=2.0, resolution=span / 200.0, iterations=RRT_ITERATIONS, stats=self.rrt_stats,
        )
        return [resample_by_arc_length(p, s.n_waypoints) for p in raw]

    def rrt_population(self, size: int, rng: np.random.Generator) -> np.ndarray:
        """`size` decision vectors: the RRT* paths themselves, then jittered copies of them in turn.

        A population of hundreds from a handful of trees keeps the RRT* part to a fraction of a
        second; the jitter spreads the copies so the whales do not start stacked on each other.
        Falls back to uniform sampling (with a warning) if RRT* finds no path at all.
        """
        started = time.perf_counter()
        seeds = [self.encoding.encode(p) for p in self.rrt_paths(rng, min(size, RRT_PATHS))]
        self.rrt_time_s += time.perf_counter() - started
        if not seeds:
            warnings.warn("RRT* found no start->goal path; initialising uniformly", stacklevel=2)
            return self.lower + rng.random((size, self.lower.size)) * (self.upper - self.lower)
        base = np.stack(seeds)[np.arange(size) % len(seeds)]
        noise = rng.normal(size=base.shape) * (RRT_JITTER * (self.upper - self.lower))
        noise[: len(seeds)] = 0.0
        return np.clip(base + noise, self.lower, self.upper)


@dataclass(frozen=True)
class WorkspaceRRTSampling:
    """R*WOA's RRT* start on a path problem: RRT* paths in the workspace and jittered copies."""

    def sample(self, problem: PathProblem, size: int, rng: np.random.Generator) -> np.ndarray:
        return problem.rrt_population(size, rng)


# How optimisers seed populations on a path problem (plain data, so it travels to workers).
PATH_SEEDING = Seeding(rrt=WorkspaceRRTSampling())
