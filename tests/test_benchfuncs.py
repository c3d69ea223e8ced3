"""Table 1 functions: stated optima (plain and shifted), vectorisation, reproducible noise."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.experiments.functions import FUNCTIONS, benchmark, optimum, shift_vector

# Table 1's "Optimum" column is 0 for all; F10's value at its minimiser is n * 1.27e-5.
STATED = {name: 0.0 for name in FUNCTIONS} | {"F10": 30 * (418.9829 - 420.968746 * np.sin(np.sqrt(420.968746)))}


@pytest.mark.parametrize("name", list(FUNCTIONS))
@pytest.mark.parametrize("shifted", [False, True])
def test_optimum_value_at_optimum_point(name, shifted):
    problem = benchmark(name, 30, shifted)
    x, value = optimum(name, 30, shifted)
    assert value == pytest.approx(STATED[name], abs=1e-12)
    assert np.all(x >= problem.lower) and np.all(x <= problem.upper)
    got = problem.evaluate(x[None])[0]
    if FUNCTIONS[name].noisy:
        assert value <= got < value + 1.0
    else:
        assert got == pytest.approx(value, abs=1e-9)
        # A local minimum at least: nudging any coordinate makes it worse.
        nudged = x + 1e-3 * np.eye(30) * (problem.upper - problem.lower)
        assert np.all(problem.evaluate(nudged) > got)


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_shift_is_15_percent_and_moves_the_optimum_off_the_origin(name):
    s = shift_vector(name, 30)
    spec = FUNCTIONS[name]
    np.testing.assert_allclose(np.abs(s), 0.15 * (spec.high - spec.low))
    plain, shifted = optimum(name, 30), optimum(name, 30, shifted=True)
    np.testing.assert_allclose(shifted[0] - plain[0], s)
    if name != "F10":
        assert np.all(s[::2] > 0) and np.all(s[1::2] < 0)


def test_f10_shift_stays_in_the_box():
    x, _ = optimum("F10", 30, shifted=True)
    np.testing.assert_allclose(x, 420.968746 - 150.0)


def test_known_values_away_from_optimum():
    ones = np.ones(30)
    assert benchmark("F1").evaluate(ones) == 30.0
    assert benchmark("F3").evaluate(ones) == 465.0
    assert benchmark("F5").evaluate(np.zeros(30)) == 7.5
    assert benchmark("F7").evaluate(ones) == pytest.approx(30.0)
    s = 0.5 * 465.0
    assert benchmark("F6").evaluate(ones) == pytest.approx(30 + s**2 + s**4)
    assert benchmark("F2").evaluate(np.zeros(30)) == 29.0


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_vectorised_over_leading_axes(name):
    problem = benchmark(name, 6, seeds=[1, 2])
    X = np.random.default_rng(0).uniform(problem.lower, problem.upper, (2, 4, 6))
    out = problem.evaluate(X)
    assert out.shape == (2, 4)
    if not FUNCTIONS[name].noisy:
        np.testing.assert_allclose(out[1, 2], problem.evaluate(X[1, 2]))


def test_f4_noise_reproducible_per_run_and_stack_invariant():
    X = np.zeros((3, 5, 30))
    stacked = benchmark("F4", seeds=[7, 8, 9]).evaluate(X)
    alone = benchmark("F4", seeds=[8]).evaluate(X[1])
    np.testing.assert_array_equal(stacked[1], alone)
    assert np.all((stacked >= 0) & (stacked < 1)) and len(np.unique(stacked)) == stacked.size
    with pytest.raises(ValueError):
        benchmark("F4", seeds=[1, 2]).evaluate(np.zeros((5, 30)))


def test_unknown_function_rejected():
    with pytest.raises(ValueError):
        benchmark("F11")
