"""RRT* through OMPL: box populations and workspace paths (toy validity, no terrain)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gcs_planner.optim.rrt_init import box_rrt_population, densify, resample_by_arc_length, rrt_star_paths

LOWER = np.array([0.0, 0.0, 100.0])
UPPER = np.array([1000.0, 1000.0, 200.0])
START = np.array([100.0, 100.0, 150.0])
GOAL = np.array([900.0, 900.0, 150.0])


def cylinder_free(points: np.ndarray) -> np.ndarray:
    """Valid outside a vertical cylinder of radius 200 at (500, 500): it blocks the diagonal."""
    return np.hypot(points[:, 0] - 500.0, points[:, 1] - 500.0) > 200.0


def nearest_neighbour_distances(points: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    return d.min(axis=1)


def test_box_population_in_box_and_tree_shaped():
    lower, upper = np.full(30, -100.0), np.full(30, 100.0)
    pop = box_rrt_population(lower, upper, 30, np.random.default_rng(0), step_fraction=0.1)
    assert pop.shape == (30, 30)
    assert np.all(pop >= lower) and np.all(pop <= upper)
    step = 0.1 * np.linalg.norm(upper - lower)
    uniform = lower + np.random.default_rng(0).random((30, 30)) * (upper - lower)
    # A tree vertex is at most one step from its parent; uniform points in 30-D are far apart.
    assert nearest_neighbour_distances(pop).max() <= step * (1 + 1e-9)
    assert nearest_neighbour_distances(uniform).min() > 2 * step


def test_box_population_reproducible_after_other_planning():
    lower, upper = np.full(5, -1.0), np.full(5, 1.0)
    first = box_rrt_population(lower, upper, 20, np.random.default_rng(42))
    box_rrt_population(lower, upper, 50, np.random.default_rng(7))  # disturb OMPL's RNG state
    again = box_rrt_population(lower, upper, 20, np.random.default_rng(42))
    other = box_rrt_population(lower, upper, 20, np.random.default_rng(43))
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first, other)


def test_box_population_same_in_fresh_process():
    code = (
        "import numpy as np; from gcs_planner.optim.rrt_init import box_rrt_population;"
        "print(float(box_rrt_population(np.full(4,-1.0), np.full(4,1.0), 10, np.random.default_rng(42)).sum()))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    here = box_rrt_population(np.full(4, -1.0), np.full(4, 1.0), 10, np.random.default_rng(42)).sum()
    assert float(out) == here


@pytest.fixture(scope="module")
def paths() -> list[np.ndarray]:
    return rrt_star_paths(cylinder_free, LOWER, UPPER, START, GOAL, 4, np.random.default_rng(1), iterations=300)


def test_paths_are_valid_start_to_goal(paths):
    assert len(paths) == 4
    for path in paths:
        np.testing.assert_allclose(path[0], START)
        np.testing.assert_allclose(path[-1], GOAL)
        assert np.all(cylinder_free(densify(path, 1.0)))
        assert np.all((path >= LOWER) & (path <= UPPER))
        assert np.all(cylinder_free(resample_by_arc_length(path, 10)))


def test_paths_distinct_and_reproducible(paths):
    for i in range(len(paths)):
        for j in range(i):
            a, b = resample_by_arc_length(paths[i], 32), resample_by_arc_length(paths[j], 32)
            assert np.abs(a - b).max() > 5.0
    again = rrt_star_paths(cylinder_free, LOWER, UPPER, START, GOAL, 4, np.random.default_rng(1), iterations=300)
    assert all(np.array_equal(a, b) for a, b in zip(paths, again))


def test_invalid_start_rejected():
    with pytest.raises(ValueError):
        rrt_star_paths(cylinder_free, LOWER, UPPER, np.array([500.0, 500.0, 150.0]), GOAL, 1, np.random.default_rng(0))


def test_resample_by_arc_length_spacing():
    path = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [3.0, 4.0, 0.0]])
    out = resample_by_arc_length(path, 6)
    assert out.shape == (8, 3)
    np.testing.assert_allclose(out[[0, -1]], path[[0, -1]])
    np.testing.assert_allclose(out[1], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(out[4], [3.0, 1.0, 0.0])


def test_densify_spacing():
    pts = densify(np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]]), 3.0)
    assert np.diff(pts[:, 0]).max() <= 3.0 and pts[-1, 0] == 10.0


@pytest.mark.parametrize("planner", ["irrt", "sorrt"])
def test_ompl_anchor_path_is_exact_valid_and_near_the_shortest(planner):
    """The benchmark anchor (same OMPL wiring as RRT*): start to goal, every leg clear of a
    column of radius 10 around (50, 50), no longer than going round it by hand allows."""
    from gcs_planner.optim.ompl_plan import ompl_path

    valid = lambda p: ((p[:, 0] - 50.0) ** 2 + (p[:, 1] - 50.0) ** 2) > 100.0
    start, goal = np.array([1.0, 1.0, 1.0]), np.array([90.0, 90.0, 90.0])
    path = ompl_path(valid, np.zeros(3), np.full(3, 100.0), start, goal, np.random.default_rng(1),
                     planner=planner, time_s=0.3, resolution=0.5)
    assert path is not None
    np.testing.assert_allclose(path[0], start)
    np.testing.assert_allclose(path[-1], goal)
    assert valid(densify(path, 0.5)).all()
    straight = float(np.linalg.norm(goal - start))  # 154.2, through the column
    assert straight < float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) < 1.1 * straight


def wall_between(points: np.ndarray) -> np.ndarray:
    """A wall across the whole box at x = 500: start and goal valid, no path between them."""
    return np.abs(points[:, 0] - 500.0) > 50.0


def test_a_capped_plan_is_counted_as_data_not_warned():
    """RRT* can never connect across the wall, so its wall-time cap fires: counted, no warning."""
    import time
    import warnings

    from gcs_planner.optim.rrt_init import RRTStats

    stats = RRTStats()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        found = rrt_star_paths(wall_between, LOWER, UPPER, START, GOAL, 2, np.random.default_rng(1),
                               time_per_path_s=0.05, iterations=50, max_attempts=2, stats=stats)
    assert found == [] and (stats.plans, stats.capped, stats.failed) == (2, 2, 2) and stats.seconds > 0
    # a deadline already past starts no plan at all
    late = RRTStats()
    assert rrt_star_paths(cylinder_free, LOWER, UPPER, START, GOAL, 2, np.random.default_rng(1),
                          deadline=time.perf_counter() - 1.0, stats=late) == []
    assert late.plans == 0
