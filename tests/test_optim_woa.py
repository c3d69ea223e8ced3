"""WOA and R*WOA: convergence on a sphere, seeding, stacking, bounds, switches, schedules."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.optim import ABLATION, make_algorithm, optimize, optimize_runs
from gcs_planner.optim.rwoa import arctan_weight, cosine_factor


class Sphere:
    """Sum of squares in [-10, 10]^d; optionally with its optimum at `centre`."""

    def __init__(self, dim: int = 5, centre: float = 0.0):
        self.lower = np.full(dim, -10.0)
        self.upper = np.full(dim, 10.0)
        self.centre = centre

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        return ((X - self.centre) ** 2).sum(axis=-1)


class Recorder(Sphere):
    """Remembers every point it was asked to evaluate."""

    def __init__(self):
        super().__init__()
        self.seen: list[np.ndarray] = []

    def evaluate(self, X):
        self.seen.append(X.copy())
        return super().evaluate(X)


@pytest.mark.parametrize("name", list(ABLATION))
def test_reaches_near_zero_on_sphere(name):
    res = optimize(name, Sphere(), pop_size=20, iters=100, seed=3)
    assert res.best_cost < 1e-6
    assert res.history.shape == (101,)
    assert np.all(np.diff(res.history) <= 0)
    assert res.history[-1] == res.best_cost
    assert res.evaluations == 20 * 101
    assert res.best_cost == pytest.approx(Sphere().evaluate(res.best_x))


def test_same_seed_same_result_other_seed_differs():
    a, b, c = (optimize("rwoa", Sphere(), 10, 20, seed=s) for s in (5, 5, 6))
    np.testing.assert_array_equal(a.history, b.history)
    np.testing.assert_array_equal(a.best_x, b.best_x)
    assert not np.array_equal(a.history, c.history)


@pytest.mark.parametrize("name", ["woa", "rwoa"])
def test_stacked_runs_equal_single_runs(name):
    stacked = optimize_runs(name, Sphere(), 10, 30, seeds=[11, 12, 13])
    for seed, res in zip([11, 12, 13], stacked):
        alone = optimize(name, Sphere(), 10, 30, seed=seed)
        np.testing.assert_array_equal(alone.history, res.history)
        np.testing.assert_array_equal(alone.best_x, res.best_x)


def test_every_evaluated_point_within_bounds():
    problem = Recorder()
    optimize("rwoa", problem, 10, 30, seed=0, inertia="falling")
    seen = np.concatenate([x.reshape(-1, 5) for x in problem.seen])
    assert seen.min() >= -10.0 and seen.max() <= 10.0
    assert seen.min() == -10.0 or seen.max() == 10.0  # clipping happened, so the test has teeth


def test_all_switches_off_is_plain_woa():
    off = make_algorithm("rwoa", init="uniform", cosine=False, inertia="none")
    assert off.label == "woa"
    np.testing.assert_array_equal(
        optimize(off, Sphere(), 10, 30, seed=2).history, optimize("woa", Sphere(), 10, 30, seed=2).history
    )


def test_problem_rrt_population_is_used():
    class Seeded(Sphere):
        def rrt_population(self, size, rng):
            return np.full((size, 5), 7.0)

    res = optimize("woa+rrt", Seeded(), 6, 0, seed=0)
    np.testing.assert_array_equal(res.best_x, np.full(5, 7.0))


def test_callback_sees_every_iteration():
    calls = []
    optimize("woa", Sphere(), 10, 5, seed=0, callback=lambda t, best: calls.append((t, best)))
    assert [t for t, _ in calls] == list(range(6))
    assert all(isinstance(b, float) for _, b in calls)


def test_schedules_match_paper_endpoints():
    assert cosine_factor(1, 500, 0.5) == pytest.approx(2.0)
    assert cosine_factor(500, 500, 0.5) == pytest.approx(0.0)
    a = [cosine_factor(t, 500, 0.5) for t in range(1, 501)]
    assert np.all(np.diff(a) <= 1e-12)
    assert arctan_weight(0, 500) == pytest.approx(0.01)
    assert arctan_weight(500, 500) == pytest.approx(0.01 + 0.81 * np.arctan(np.pi / 2))
    falling = make_algorithm("rwoa", inertia="falling")
    assert falling.inertia_weight(1, 500) > falling.inertia_weight(500, 500)


def test_bad_parameters_rejected():
    with pytest.raises(ValueError):
        make_algorithm("rwoa", inertia="sideways")
    with pytest.raises(ValueError):
        make_algorithm("rwoa", epsilon=0.0)
    with pytest.raises(ValueError):
        make_algorithm("nope")
