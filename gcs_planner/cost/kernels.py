"""Which implementation evaluates the cost model: the numpy reference or the compiled kernel.

The caller chooses (`CostModel(kernel=...)`, `PathProblem(kernel=...)`; the CLI reads the
``GCS_PLANNER_KERNEL`` environment variable once and passes it down):

* ``numpy``: `cost.CostModel.numpy_terms`, the plain reference every fast path is tested against;
* ``numba``: `kernels_numba.cost_terms`, one fused pass per path, threaded over the batch
  (numba compiles it on first use and caches the machine code beside the module); batches of
  THREADED_BATCH paths or more are split over numba's threads (NUMBA_NUM_THREADS);
* ``auto`` (the default, also when unset or empty): numba when it is importable, else numpy.

Asking for ``numba`` where numba cannot be imported falls back to numpy with one warning, so a
missing optional dependency slows the planner down but never stops it.
"""

from __future__ import annotations

import functools
import math
import os
import sys
import threading
import warnings
from pathlib import Path

import numpy as np

from ..world.scenario import CostSettings, Limits, Threats
from .choices import Kernel, Smoothness, TerrainSampling, parse
from .energy_term import LENGTH_OBJECTIVE
from .margin import GATE_MARGIN, GateMargin
from ..world.terrain import Terrain

CHOICES = tuple(Kernel)  # the names, for callers that list them
# Batches at least this large are split over numba's threads. Below it one thread is faster on
# the shared 2-core machine (a plan's 500-path population), and the threaded kernel, whose
# cache takes ~0.4 s to load, is never loaded by a plain `plan`.
THREADED_BATCH = 2000


@functools.cache
def numba_available() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


@functools.cache
def _warn_missing_numba() -> None:
    warnings.warn("the numba cost kernel was asked for but numba is not importable; using the numpy cost model",
                  RuntimeWarning, stacklevel=3)


def resolve(choice: Kernel | str) -> Kernel:
    """The kernel a `Kernel` (or its name) evaluates with: `Kernel.NUMPY` or `Kernel.NUMBA`."""
    choice = parse(Kernel, choice, "cost kernel")
    if choice is Kernel.NUMPY:
        return Kernel.NUMPY
    if numba_available():
        return Kernel.NUMBA
    if choice is Kernel.NUMBA:
        _warn_missing_numba()
    return Kernel.NUMPY


def numba_inputs(terrain: Terrain, threats: Threats, limits: Limits, settings: CostSettings,
                 keep_outs: tuple[np.ndarray, np.ndarray] = (np.empty((0, 4)), np.zeros(1, dtype=np.int64)),
                 area: tuple[float, float, float, float] | None = None, margin: GateMargin = GATE_MARGIN,
                 energy: np.ndarray = LENGTH_OBJECTIVE) -> tuple:
    """Everything the numba kernel reads besides the paths, in its argument order; `keep_outs` =
    polygon edges (E, 4) and first-edge offsets (P + 1,) (`keepout.polygon_edges`); `area` the
    box interior waypoints keep inside (None: unbounded), `margin` the gate margin and `energy`
    the energy objective's numbers (`EnergyTerm.kernel_args`; empty: F1 is the path's length).

    Built once per cost model (`CostModel`): rebuilding it per call cost ~15 us of a ~550 us
    500-path evaluation."""
    heights = np.ascontiguousarray(terrain.heights, dtype=float)
    pyramid, offsets, widths = max_pyramid(heights)
    grid = (heights, pyramid, offsets, widths, terrain.frame == "pixel", float(terrain.cell_size_m[0]),
            float(terrain.cell_size_m[1]), TerrainSampling(settings.terrain_sampling) is TerrainSampling.NEAREST,
            float(terrain.sample_step()))
    inner = np.ascontiguousarray(threats.radii + limits.drone_size_m, dtype=float)
    outer = inner + limits.danger_distance_m
    reach = np.maximum(outer, inner + margin.distance)  # beyond it a leg adds no term at all
    threat_data = (np.ascontiguousarray(threats.centers, dtype=float).reshape(-1, 2), inner, outer, reach * reach * (1.0 + 1e-9),
                   np.ascontiguousarray(keep_outs[0], dtype=float).reshape(-1, 4),
                   np.ascontiguousarray(keep_outs[1], dtype=np.int64), float(limits.drone_size_m), reach,
                   *threat_grid(np.asarray(threats.centers, dtype=float).reshape(-1, 2), reach))
    bounds = (-np.inf, np.inf, -np.inf, np.inf) if area is None else area
    return (
        grid,
        threat_data,
        np.array([limits.h_min_m, limits.h_max_m, limits.h_mid_m]),
        np.array([limits.turn_max_deg, limits.climb_max_deg, settings.turn_weight, settings.climb_weight,
                  _under_tan(limits.turn_max_deg - margin.angle_deg), _under_tan(limits.climb_max_deg - margin.angle_deg),
                  _under_tan(limits.climb_max_deg / 2.0)], dtype=float),
        Smoothness(settings.smoothness) is Smoothness.SPSO,
        bool(settings.leg_terrain_check),
        float(limits.terrain_clearance_m),
        np.array([*bounds, margin.distance, margin.angle_deg, margin.height_m, margin.clearance_m], dtype=float),
        np.ascontiguousarray(energy, dtype=float),
    )


GRID_MIN_THREATS = 32  # from this many threats on, each leg visits only the threats of its grid cells


def threat_grid(centers: np.ndarray, reach: np.ndarray) -> tuple:
    """Threats binned by the grid cells their reach box (centre +- reach, padded for rounding)
    covers, for the kernel's per-leg look-up (`kernel_numba._grid_candidates`): (x0, y0, 1/cell
    width, 1/cell height, columns, rows, first item of each cell (cells + 1,), threat indices in
    increasing order within each cell). About one cell per threat over the threats' extent.
    Columns = 0 (the kernel loops over every threat) below GRID_MIN_THREATS.

    Why: a leg can only be touched by threats within reach of it; on a 100-km route with 300
    threats a leg is near a dozen, and testing the other 290 was most of the kernel's time.
    """
    k = len(reach)
    if k < GRID_MIN_THREATS:
        return (0.0, 0.0, 1.0, 1.0, 0, 0, np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64))
    pad = reach * (1.0 + 1e-9) + 1e-9 * (np.abs(centers).max(axis=1) + 1.0)
    lo, hi = centers - pad[:, None], centers + pad[:, None]
    x0, y0 = lo.min(axis=0)
    width, height = np.maximum(hi.max(axis=0) - (x0, y0), 1e-9)
    side = int(math.ceil(math.sqrt(k)))
    cols = max(1, int(round(side * math.sqrt(width / height))))
    rows = max(1, int(math.ceil(k / cols)))
    inv_x, inv_y = cols / width, rows / height

    def cell(v, origin, inverse, count):  # kernel_numba._cell, vectorised
        return np.clip(np.floor((v - origin) * inverse), 0.0, count - 1.0).astype(np.int64)

    c0, c1 = cell(lo[:, 0], x0, inv_x, cols), cell(hi[:, 0], x0, inv_x, cols)
    r0, r1 = cell(lo[:, 1], y0, inv_y, rows), cell(hi[:, 1], y0, inv_y, rows)
    members: list[list[int]] = [[] for _ in range(cols * rows)]
    for i in range(k):  # in increasing threat order, so every cell's list is sorted
        for r in range(r0[i], r1[i] + 1):
            for c in range(c0[i], c1[i] + 1):
                members[r * cols + c].append(i)
    starts = np.concatenate([[0], np.cumsum([len(m) for m in members])]).astype(np.int64)
    items = np.array([i for m in members for i in m], dtype=np.int64)
    return (float(x0), float(y0), float(inv_x), float(inv_y), cols, rows, starts, items)


def numba_cost_terms(W: np.ndarray, inputs: tuple) -> np.ndarray:
    """Per-path terms of W (B, N, 3) from the numba kernel, shape (B, kernels_numba.TERMS);
    `inputs` from `numba_inputs`."""
    kernels_numba = _numba_module()
    args = (np.ascontiguousarray(W, dtype=float), *inputs)
    # numba's work-queue pool must not be entered from two Python threads at once (a threaded
    # Dask worker would abort): only the main thread uses it; other threads run serially.
    if W.shape[0] >= THREADED_BATCH and threading.current_thread() is threading.main_thread():
        workers = threads()
        if workers > 1:
            return kernels_numba.cost_terms_threaded(*args, workers)
    return kernels_numba.cost_terms(*args)


@functools.cache
def warm_up(choice: Kernel | str = Kernel.AUTO) -> None:
    """Load numba and its compiled kernel once per process, where `choice` resolves to numba: one
    path over a flat 4 x 4 grid with one threat. A fresh process spends ~0.5 s here on an idle
    machine, 1-2 s on a loaded one (numba's runtime, the kernel's machine code from its cache):
    the process's start-up, like its imports, which `planning.pipeline.plan_path` makes before a
    wall-time budget's clock starts."""
    if resolve(choice) is not Kernel.NUMBA:
        return
    from .model import CostModel

    heights = np.zeros((4, 4))
    heights.flags.writeable = False  # as a loaded DEM's are: the same compiled specialisation
    terrain = Terrain(heights, "metric", (1.0, 1.0), None, None, "warm-up")
    threats = Threats(np.array([[1.5, 1.5]]), np.zeros(1), np.ones(1))
    model = CostModel(terrain, threats, Limits(0.0, 10.0), CostSettings(), Kernel.NUMBA, area=(0.0, 3.0, 0.0, 3.0))
    model.evaluate(np.array([[[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [3.0, 3.0, 5.0]]]))


def _under_tan(limit_deg: float) -> float:
    """tan(limit) shrunk by 1e-9, so |opposite| < it * adjacent proves atan2(|opposite|, adjacent)
    under the limit despite rounding; -1 (never true) where the limit is outside (0, 90) deg."""
    if not 0.0 < limit_deg < 90.0:
        return -1.0
    return math.tan(math.radians(limit_deg)) * (1.0 - 1e-9)


@functools.cache
def _numba_module():
    """Import the kernel module, choosing numba's work-queue thread pool unless the user chose one.

    Measured on the shared 2-core machine: with numba's default OpenMP layer, idle workers spin
    between calls, and when other processes hold the cores every call waits for a descheduled
    spinner (12 ms per 500-path call instead of 0.8 ms). The work-queue layer sleeps instead. It
    does not support calls from several Python threads at once; the planner calls from one.
    """
    import numba

    if "NUMBA_THREADING_LAYER" not in os.environ:
        numba.config.THREADING_LAYER = "workqueue"
    if not os.environ.get("NUMBA_CACHE_DIR"):  # never beside the installed package: pip would not remove it
        numba.config.CACHE_DIR = str(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
                                     / "gcs-planner" / "numba")
    _import_numba_arraymath_without_blas_probe()
    from . import kernel_numba as kernels_numba

    return kernels_numba


def _import_numba_arraymath_without_blas_probe() -> None:
    """Import numba's array functions with their BLAS probe answered "no".

    Why: `numba.np.arraymath` asks at import whether BLAS is there (`numba.np.linalg.ensure_blas`,
    which imports scipy.linalg): 0.2-0.3 s of the ~0.6 s numba's first call took in a fresh
    `gcs-planner plan`, and scipy is otherwise never imported by a plan. The kernel calls no BLAS
    routine (no np.dot, no linalg), so while that module imports, numba's probe raises
    ImportError, as it does where scipy is absent; then the real probe is put back in both
    modules, so anything compiled later that needs BLAS still finds it. Nothing outside numba
    is touched: another thread importing scipy meanwhile imports it as usual.
    """
    if "numba.np.arraymath" in sys.modules or "scipy.linalg" in sys.modules:
        return
    import numba.np.linalg as numba_linalg

    real = numba_linalg.ensure_blas

    def absent() -> None:
        raise ImportError("BLAS probe skipped by gcs_planner.cost.kernels: the kernel uses no BLAS")

    numba_linalg.ensure_blas = absent
    try:
        import numba.np.arraymath as numba_arraymath
    finally:
        numba_linalg.ensure_blas = real
    numba_arraymath.ensure_blas = real


_PYRAMIDS: dict[int, tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}


def max_pyramid(heights: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block maxima of a DEM for the leg terrain bound: (flat levels, level offsets, level widths).

    Level l holds the maximum (NaN if any cell is NaN) of every 2^l x 2^l block of cells, row
    major, level 0 being the grid itself; levels halve until one block covers the grid. Built
    once per grid (~1/3 more memory than the grid) and kept while the grid lives.
    """
    key = id(heights)
    hit = _PYRAMIDS.get(key)
    if hit is not None and hit[0] is heights:
        return hit[1]
    levels = [heights]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        g = levels[-1]
        r, c = -(-g.shape[0] // 2) * 2, -(-g.shape[1] // 2) * 2
        padded = np.full((r, c), -np.inf)
        padded[: g.shape[0], : g.shape[1]] = g
        levels.append(padded.reshape(r // 2, 2, c // 2, 2).max(axis=(1, 3)))
    sizes = np.array([g.size for g in levels])
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    widths = np.array([g.shape[1] for g in levels], dtype=np.int64)
    result = (np.concatenate([g.ravel() for g in levels]), offsets, widths)
    if len(_PYRAMIDS) >= 4:  # a handful of DEMs per process at most; forget the oldest
        _PYRAMIDS.pop(next(iter(_PYRAMIDS)))
    _PYRAMIDS[key] = (heights, result)
    return result


def threads() -> int:
    """Blocks a batch is split into: numba's thread count (NUMBA_NUM_THREADS, numba.set_num_threads)."""
    import numba

    return int(numba.get_num_threads())
