"""Every registered optimiser: convergence on a sphere, seeding, stacking, bounds, budget."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.optim import ALGORITHMS, optimize, optimize_runs


class Sphere:
    """Sum of squares in [-10, 10]^d, optimum 0 at `centre`; remembers what it evaluated."""

    def __init__(self, dim: int = 5, centre: float = 0.0):
        self.lower = np.full(dim, -10.0)
        self.upper = np.full(dim, 10.0)
        self.centre = centre
        self.seen: list[np.ndarray] = []

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        self.seen.append(X.copy())
        return ((X - self.centre) ** 2).sum(axis=-1)


# GA converges linearly rather than geometrically; it gets a longer run and a looser bar. The
# hybrid's pattern search resolves to min_step x span (1e-2 here) until restarts stall.
BUDGET = {"ga": (30, 300, 1e-3), "hybrid": (20, 100, 1e-4)}


@pytest.mark.parametrize("name", list(ALGORITHMS))
def test_reaches_near_zero_on_sphere(name):
    pop, iters, tol = BUDGET.get(name, (20, 100, 1e-6))
    res = optimize(name, Sphere(), pop_size=pop, iters=iters, seed=3)
    assert res.best_cost < tol
    assert res.best_cost == pytest.approx(Sphere().evaluate(res.best_x))
    assert res.history.shape == (iters + 1,)
    assert np.all(np.diff(res.history) <= 0)
    assert res.history[-1] == res.best_cost
    assert res.settings["pop_size"] == pop and res.settings["algorithm"] == ALGORITHMS[name].label


@pytest.mark.parametrize("name", list(ALGORITHMS))
def test_makes_progress_on_shifted_sphere(name):
    """Off-centre optima are much harder for WOA-type updates (centre bias): only demand progress."""
    res = optimize(name, Sphere(centre=3.0), pop_size=20, iters=100, seed=3)
    assert res.best_cost < res.history[0] / 5


@pytest.mark.parametrize("name", ["woa", "rwoa", "hho", "ga"])
def test_same_seed_same_result_other_seed_differs(name):
    a, b, c = (optimize(name, Sphere(), 10, 20, seed=s) for s in (5, 5, 6))
    np.testing.assert_array_equal(a.history, b.history)
    np.testing.assert_array_equal(a.best_x, b.best_x)
    assert not np.array_equal(a.history, c.history)


@pytest.mark.parametrize("name", ["woa", "rwoa", "hho", "ga"])
def test_stacked_runs_equal_single_runs(name):
    seeds = [11, 12, 13]
    stacked = optimize_runs(name, Sphere(), 10, 30, seeds=seeds)
    for seed, res in zip(seeds, stacked):
        alone = optimize(name, Sphere(), 10, 30, seed=seed)
        np.testing.assert_array_equal(alone.history, res.history)
        np.testing.assert_array_equal(alone.best_x, res.best_x)
        assert alone.evaluations == res.evaluations


@pytest.mark.parametrize("name", ["woa", "rwoa_falling", "hho", "ga"])
def test_every_evaluated_point_within_bounds(name):
    problem = Sphere(centre=9.5)  # optimum near the upper bound, so moves overshoot it
    optimize(name, problem, 10, 30, seed=0)
    seen = np.concatenate([x.reshape(-1, 5) for x in problem.seen])
    assert seen.min() >= -10.0 and seen.max() <= 10.0
    assert np.any(seen == 10.0)  # clipping happened, so the bound was tested


@pytest.mark.parametrize("name", ["woa", "rwoa", "ga"])
def test_fixed_budget_is_population_per_iteration(name):
    assert optimize(name, Sphere(), 12, 40, seed=1).evaluations == 12 * 41


def test_hho_dives_counted_and_within_budget():
    res = optimize_runs("hho", Sphere(), 12, 40, seeds=range(5))
    budget = 12 * 41
    for r in res:
        assert budget - 2 * 12 < r.evaluations <= budget
    # With dives counted, HHO performs fewer iterations than the fixed-budget algorithms.
    problem = Sphere()
    optimize("hho", problem, 12, 40, seed=0)
    assert len(problem.seen) < 2 * 41


def test_nan_cost_never_becomes_best():
    class Holey(Sphere):
        def evaluate(self, X):
            f = super().evaluate(X)
            return np.where(X[..., 0] > 0, np.nan, f)

    res = optimize("woa", Holey(), 10, 20, seed=0)
    assert np.isfinite(res.best_cost) and res.best_x[0] <= 0


def test_history_starts_at_the_shared_initial_population():
    """Same seed, same uniform initial population: every algorithm's history[0] agrees."""
    starts = {name: optimize(name, Sphere(), 12, 10, seed=8).history[0] for name in ("woa", "hho", "ga")}
    assert len(set(starts.values())) == 1
    assert optimize("woa+rrt", Sphere(), 12, 10, seed=8).history[0] != starts["woa"]


def test_choices_are_enums_that_still_take_their_names():
    """Issue 19 item 4: strings are parsed once into the enums; unknown names list the known ones."""
    from gcs_planner.optim import ALGORITHMS, Algorithm, Inertia, Init, make_algorithm
    from gcs_planner.optim.rwoa import RWOA

    assert make_algorithm("rwoa") is ALGORITHMS[Algorithm.RWOA] and "hybrid" in ALGORITHMS
    algo = make_algorithm("woa+rrt", inertia="falling")
    assert algo.inertia is Inertia.FALLING and algo.init is Init.RRT and algo.label == "woa+rrt+w_falling"
    assert RWOA(init="uniform").settings()["init"] == "uniform"
    for bad, field in ((lambda: RWOA(inertia="sideways"), "inertia"), (lambda: RWOA(init="grid"), "init"),
                       (lambda: make_algorithm("pso"), "unknown algorithm")):
        with pytest.raises(ValueError, match=field):
            bad()
