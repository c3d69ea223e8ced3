"""The numba cost kernel against the numpy reference, and the switch that chooses between them.

Random batches over rough synthetic terrain cover feasible and infeasible paths (threat hits,
waypoints outside the band), zero-length legs, both smoothness modes, both samplings, both
frames, and leg terrain checks on and off. No timings here: speed lives in benchmarks/.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from gcs_planner.cost import kernels
from gcs_planner.cost.model import CostModel
from gcs_planner.cost.geometry import leg_terrain_margin, path_geometry
from gcs_planner.world.loader import load_scenario

pytestmark = pytest.mark.skipif(not kernels.numba_available(), reason="numba is not importable")

FIELDS = ("F1", "F2", "F3", "F4", "total", "violation", "limit_excess", "margin_excess", "penalised")


def rough_terrain(rng: np.random.Generator) -> np.ndarray:
    """Ridges plus noise, so that some legs dip below a 30 m clearance and others do not."""
    y, x = np.mgrid[0:301, 0:301]
    return 60.0 * np.sin(x / 23.0) * np.cos(y / 31.0) + rng.uniform(0.0, 25.0, size=(301, 301))


def make_model(make_scenario, *, smoothness: str, sampling: str, leg_check: bool, frame: str) -> CostModel:
    rng = np.random.default_rng(3)

    def edit(d):
        d["terrain"]["sampling"] = sampling
        d["terrain"]["frame"] = frame
        d["route"]["interior_waypoints"] = 8
        d["limits"]["terrain_clearance_m"] = 30.0
        d["threats"] = [
            {"center": [100.0, 60.0, 0.0], "radius_m": 10.0},
            {"center": [50.0, 150.0, 0.0], "radius_m": 15.0},
            {"center": [220.0, 220.0, 0.0], "radius_m": 20.0},
        ]
        d["cost"].update(smoothness=smoothness, leg_terrain_check=leg_check, limits_in_objective=True)

    return CostModel.from_scenario(load_scenario(make_scenario(terrain=rough_terrain(rng), edit=edit)))


def random_paths(rng: np.random.Generator, shape: tuple[int, ...], n_points: int) -> np.ndarray:
    """Zigzags across the grid and jittered straight lines; heights straddle the band for some
    paths and stay inside it for others; some legs have zero length."""
    W = np.empty((*shape, n_points, 3))
    W[..., :2] = rng.uniform(2.0, 299.0, size=(*shape, n_points, 2))
    W[..., 2] = rng.uniform(90.0, 210.0, size=(*shape, n_points))
    flat = W.reshape(-1, n_points, 3)
    calm = rng.random(flat.shape[0]) < 0.5
    frac = np.linspace(0.0, 1.0, n_points)[:, None]
    ends = rng.uniform(2.0, 299.0, size=(int(calm.sum()), 2, 2))
    line = ends[:, :1] + frac * (ends[:, 1:] - ends[:, :1])
    flat[calm, :, :2] = np.clip(line + rng.normal(0.0, 3.0, size=line.shape), 1.0, 300.0)
    flat[calm, :, 2] = rng.uniform(100.0, 200.0, size=(int(calm.sum()), n_points))
    dup = rng.random(flat.shape[0]) < 0.2  # a vertical leg: same xy as the previous waypoint
    j = rng.integers(1, n_points, size=flat.shape[0])
    flat[dup, j[dup], :2] = flat[dup, j[dup] - 1, :2]
    flat[:3, 2:5, :2] = flat[:3, 1:2, :2]  # several zero legs in a row
    return W


def evaluate_with(model: CostModel, W: np.ndarray, kernel: str):
    return dataclasses.replace(model, kernel=kernel).evaluate(W)


@pytest.mark.parametrize("leg_check", [False, True])
@pytest.mark.parametrize("sampling", ["nearest", "bilinear"])
@pytest.mark.parametrize("smoothness", ["spso", "paper"])
@pytest.mark.parametrize("frame", ["metric", "pixel"])
def test_numba_matches_numpy(make_scenario, smoothness, sampling, leg_check, frame):
    model = make_model(make_scenario, smoothness=smoothness, sampling=sampling, leg_check=leg_check, frame=frame)
    W = random_paths(np.random.default_rng(11), (3, 40), 10)
    ref = evaluate_with(model, W, "numpy")
    fast = evaluate_with(model, W, "numba")
    assert ref.feasible.any() and (~ref.feasible).any()
    if leg_check:
        assert (ref.limit_excess > 0).any()
    np.testing.assert_array_equal(fast.feasible, ref.feasible)
    for key in FIELDS:
        got, want = getattr(fast, key), getattr(ref, key)
        assert got.shape == want.shape == (3, 40), key
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9, err_msg=key)


def test_single_path_gives_scalars_like_numpy(make_scenario):
    model = make_model(make_scenario, smoothness="spso", sampling="bilinear", leg_check=True, frame="metric")
    W = random_paths(np.random.default_rng(5), (), 10)
    ref = evaluate_with(model, W, "numpy")
    fast = evaluate_with(model, W, "numba")
    for key in FIELDS + ("feasible",):
        assert np.shape(getattr(fast, key)) == () and float(getattr(fast, key)) == pytest.approx(float(getattr(ref, key)), rel=1e-12)


@pytest.mark.parametrize("sampling", ["nearest", "bilinear"])
def test_bounded_leg_margin_is_exact(make_scenario, sampling):
    """With no floor the pyramid bound may skip runs but must return the numpy minimum exactly."""
    kn = kernels._numba_module()

    model = make_model(make_scenario, smoothness="spso", sampling=sampling, leg_check=True, frame="metric")
    terrain = model.terrain
    W = random_paths(np.random.default_rng(8), (20,), 6)
    z = path_geometry(W, terrain, sampling).z_abs
    want = leg_terrain_margin(W, z, terrain, sampling)
    pyramid, offsets, widths = kernels.max_pyramid(terrain.heights)
    stack = np.empty((64, 2), dtype=np.int64)
    for p in range(W.shape[0]):
        for i in range(W.shape[1] - 1):
            a, b = W[p, i], W[p, i + 1]
            got = kn._leg_margin(terrain.heights, pyramid, offsets, widths, a[0], a[1], z[p, i], b[0], b[1], z[p, i + 1],
                                 float(np.hypot(*(b[:2] - a[:2]))), terrain.sample_step(), False, *terrain.cell_size_m,
                                 sampling == "nearest", np.inf, stack)
            assert got == want[p, i]


def test_max_pyramid_levels_are_block_maxima():
    H = np.random.default_rng(2).normal(size=(37, 21))
    flat, offsets, widths = kernels.max_pyramid(H)
    for level, (start, width) in enumerate(zip(offsets, widths)):
        size = 2**level
        rows = -(-H.shape[0] // size)
        grid = flat[start : start + rows * width].reshape(rows, width)
        assert grid[-1, -1] == H[(rows - 1) * size :, (width - 1) * size :].max()
        assert grid[0, 0] == H[:size, :size].max()
    assert widths[-1] == 1 and flat[-1] == H.max()


def test_the_choice_is_a_parameter_and_the_cli_reads_the_environment_once(make_scenario, monkeypatch):
    assert (kernels.resolve("numpy"), kernels.resolve("numba"), kernels.resolve("auto")) == ("numpy", "numba", "numba")
    model = make_model(make_scenario, smoothness="spso", sampling="nearest", leg_check=False, frame="pixel")
    with pytest.raises(ValueError, match="unknown cost kernel 'fortran'"):
        dataclasses.replace(model, kernel="fortran")
    monkeypatch.setenv("GCS_PLANNER_KERNEL", "numpy")  # the core ignores the environment ...
    assert kernels.resolve(model.kernel) == "numba"
    from gcs_planner.cli.environment import KERNEL_ENV, kernel_from_environment
    from gcs_planner.errors import InputError

    assert kernel_from_environment() == "numpy"  # ... the CLI reads it
    monkeypatch.delenv(KERNEL_ENV)
    assert kernel_from_environment() == "auto"
    monkeypatch.setenv(KERNEL_ENV, "fortran")
    with pytest.raises(InputError, match=f"{KERNEL_ENV}: unknown value 'fortran'"):
        kernel_from_environment()


def test_falls_back_to_numpy_without_numba(monkeypatch):
    monkeypatch.setattr(kernels, "numba_available", lambda: False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "auto" falls back silently
        assert kernels.resolve("auto") == "numpy"
    kernels._warn_missing_numba.cache_clear()
    with pytest.warns(RuntimeWarning, match="numba is not importable"):
        assert kernels.resolve("numba") == "numpy"


def test_threaded_kernel_matches_numpy(make_scenario, monkeypatch):
    """Batches of THREADED_BATCH or more go to the threaded kernel: same numbers, block by block."""
    monkeypatch.setattr(kernels, "THREADED_BATCH", 2)
    monkeypatch.setattr(kernels, "threads", lambda: 3)  # blocks of uneven size
    model = make_model(make_scenario, smoothness="spso", sampling="nearest", leg_check=True, frame="pixel")
    W = random_paths(np.random.default_rng(13), (7, 11), 10)
    ref = evaluate_with(model, W, "numpy")
    fast = evaluate_with(model, W, "numba")
    np.testing.assert_array_equal(fast.feasible, ref.feasible)
    for key in FIELDS:
        np.testing.assert_allclose(getattr(fast, key), getattr(ref, key), rtol=1e-12, atol=1e-9, err_msg=key)


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
@pytest.mark.parametrize(("first", "second", "counted", "excess"), [
    (45.5, 0.0, 45.5, 0.5),    # a climb over the limit: its excess and its change count
    (44.5, 0.0, 0.0, 0.0),     # under it: neither
    (22.6, -22.6, 45.2, 0.0),  # two climbs over half the limit: their change counts
    (22.4, -22.4, 0.0, 0.0),   # under half: it does not
    (30.0, -16.0, 46.0, 0.0),  # one climb under half the limit is not enough to skip the change
])
def test_spso_climbs_and_changes_at_the_limits(make_scenario, kernel, first, second, counted, excess):
    """By hand on flat terrain: climbs of `first` then `second` deg over two 50 m legs, SPSO's
    mode. The compiled kernel skips a climb's atan2 where |dz| < tan(45 deg) * hor and a
    change's where both climbs are under 22.5 deg; neither skip may drop an angle that counts."""
    def edit(d):
        d["cost"]["smoothness"] = "spso"

    m = CostModel.from_scenario(load_scenario(make_scenario(edit=edit)), kernel)
    h1 = 120.0 + 50.0 * np.tan(np.radians(first))
    W = np.array([[10.0, 10.0, 120.0], [60.0, 10.0, h1], [110.0, 10.0, h1 + 50.0 * np.tan(np.radians(second))]])
    c = m.evaluate(W)
    assert float(c.F4) == pytest.approx(counted, abs=1e-9)
    assert float(c.limit_excess) == pytest.approx(excess, abs=1e-9)


def test_numba_start_leaves_scipy_linalg_unimported_and_importable(tmp_path):
    """A fresh process's first kernel call skips numba's scipy.linalg BLAS probe (0.2-0.3 s of a
    fresh `plan`), also with another thread running (tqdm's monitor in a plan), and scipy.linalg
    still imports afterwards, as any later user needs."""
    import subprocess
    import sys

    code = (
        "import sys, threading, time, numpy as np\n"
        "threading.Thread(target=time.sleep, args=(30,), daemon=True).start()  # as a progress bar's monitor\n"
        "from gcs_planner.world.loader import load_scenario\n"
        "from gcs_planner.cost.model import CostModel\n"
        "from gcs_planner.data import scenario_path\n"
        "s = load_scenario(scenario_path('default'))\n"
        "m = CostModel.from_scenario(s, 'numba')\n"
        "W = np.stack([s.start, s.goal])[None]\n"
        "print(float(m.evaluate(W).F1[0]) > 0, 'scipy.linalg' in sys.modules)\n"
        "import scipy.linalg\n"
        "print(scipy.linalg.cython_blas.__name__)\n"
        "import numba.np.arraymath, numba.np.linalg\n"  # the real probe is back: later BLAS users find it
        "numba.np.linalg.ensure_blas(); numba.np.arraymath.ensure_blas()\n"
        "print(numba.np.arraymath.ensure_blas is numba.np.linalg.ensure_blas)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "False", "scipy.linalg.cython_blas", "True"]


def test_the_threat_grid_changes_no_bit(make_scenario):
    """With many threats each leg visits only its grid cells' threats (`kernels.threat_grid`):
    the same terms, bit for bit, as the loop over every threat, and the numpy reference's."""
    rng = np.random.default_rng(11)

    def edit(d):
        d["route"]["interior_waypoints"] = 8
        d["threats"] = [{"center": [float(x), float(y), 0.0], "radius_m": float(r)}
                        for x, y, r in zip(rng.uniform(0, 300, 80), rng.uniform(40, 300, 80), rng.uniform(2, 12, 80))]

    model = CostModel.from_scenario(load_scenario(make_scenario(edit=edit)), "numba")
    W = random_paths(rng, (400,), 10)
    inputs = model._numba_inputs
    assert inputs[1][12] > 1  # the grid is in use: several columns
    plain = list(inputs[1])
    plain[8:] = kernels.threat_grid(np.zeros((0, 2)), np.zeros(0))
    with_grid = kernels.numba_cost_terms(W, inputs)
    np.testing.assert_array_equal(with_grid, kernels.numba_cost_terms(W, (inputs[0], tuple(plain), *inputs[2:])))
    ref = dataclasses.replace(model, kernel="numpy").evaluate(W)
    np.testing.assert_allclose(model.evaluate(W).penalised, ref.penalised, rtol=1e-9)
    assert 0 < ref.feasible.mean() < 1


def test_kernel_and_cost_choices_parse_once(make_scenario):
    from gcs_planner.cost.choices import Kernel, Smoothness

    assert kernels.resolve("numpy") is Kernel.NUMPY and kernels.resolve(Kernel.NUMBA) is Kernel.NUMBA
    with pytest.raises(ValueError, match="expected one of auto, numpy, numba"):
        kernels.resolve("fortran")
    model = CostModel.from_scenario(load_scenario(make_scenario()), "numpy")
    assert model.kernel is Kernel.NUMPY and model.smoothness is Smoothness.PAPER
    bad = dataclasses.replace(model.settings, smoothness="wavy")
    with pytest.raises(ValueError, match="smoothness 'wavy'; expected one of spso, paper"):
        dataclasses.replace(model, settings=bad)
