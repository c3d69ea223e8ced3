"""The grid route fitted to the limits (`planning.route_fit`) and the budget that sees a batch's
time coming (`optim.pattern.Budget`), issue 25: a flyable seed before any search."""

from __future__ import annotations

import time

import numpy as np
import pytest

from gcs_planner.checks.path import check_path
from gcs_planner.optim.pattern import Budget
from gcs_planner.planning.problem import PathProblem
from gcs_planner.planning.route_fit import fit_route
from gcs_planner.world.loader import load_scenario


def _route_scenario(make_scenario, terrain=None, interior=4):
    """A 2.8 km flight along y = 1500 m on 10 m cells, band 100-200 m, clearance 30 m, no threat near it."""

    def edit(d):
        d["terrain"]["cell_size_m"] = 10.0
        d["route"] = {"start": [100.0, 1500.0, 150.0], "goal": [2900.0, 1500.0, 150.0], "interior_waypoints": interior}
        d["limits"]["terrain_clearance_m"] = 30.0
        d["threats"] = [{"center": [1500.0, 2800.0, 0.0], "radius_m": 50.0}]

    return load_scenario(make_scenario(terrain=terrain, edit=edit))


def test_on_flat_ground_the_waypoints_share_the_route_evenly_at_mid_band(make_scenario):
    """Nothing to clear: 4 waypoints split the 2,800 m leg into five of 560 m, all at the band's
    middle (150 m, where F3 costs nothing), and the path passes every limit."""
    s = _route_scenario(make_scenario)
    W = fit_route(PathProblem(s), np.array([[100.0, 1500.0], [2900.0, 1500.0]]))
    np.testing.assert_allclose(W[:, 0], [100, 660, 1220, 1780, 2340, 2900])
    np.testing.assert_allclose(W[:, 1], 1500.0)
    np.testing.assert_array_equal(W[:, 2], [150.0] * 6)
    assert check_path(s, W) == []


def hill(height_m: float) -> np.ndarray:
    """A ridge across the route: height·exp(-((x - 1500 m) / 400 m)²), the same at every y."""
    x = np.arange(301) * 10.0
    return np.repeat((height_m * np.exp(-(((x - 1500.0) / 400.0) ** 2)))[None], 301, axis=0)


def test_a_waypoint_goes_on_the_hill_the_legs_cannot_clear(make_scenario):
    """A 350 m ridge midway: two waypoints spread evenly (x = 1,033 and 1,967 m) at the band's top
    (200 m over ground of 90 m: 290 m AMSL) leave the leg between them below the 350 m crest.
    The fit puts a waypoint on the crest (x = 1,500 m, the leg's lowest pass over the ground), the
    other on the longer half, and heights that clear the terrain by the 30 m: every limit holds."""
    s = _route_scenario(make_scenario, terrain=hill(350.0), interior=2)
    even = np.array([[100.0, 1500.0, 150.0], [1033.3, 1500.0, 200.0], [1966.7, 1500.0, 200.0], [2900.0, 1500.0, 150.0]])
    assert any(v.kind == "terrain" for v in check_path(s, even))
    W = fit_route(PathProblem(s), np.array([[100.0, 1500.0], [2900.0, 1500.0]]))
    assert len(W) == 4 and np.abs(W[1:-1, 0] - 1500.0).min() <= 5.0  # on the crest, to a terrain sample step
    assert check_path(s, W) == []


def test_where_no_heights_fit_every_waypoint_is_at_the_top(make_scenario):
    """A wall 2,000 m high and 40 m thick midway: a path over it climbs 2,000 m in at most 1,400 m,
    55 degrees against the limit's 45, so no heights fit and the seed is the one with the most
    clearance, every interior waypoint at the band's top less the gate's height margin."""
    wall = np.where(np.abs(np.arange(301) * 10.0 - 1500.0) < 20.0, 2000.0, 0.0)
    s = _route_scenario(make_scenario, terrain=np.repeat(wall[None], 301, axis=0), interior=3)
    W = fit_route(PathProblem(s), np.array([[100.0, 1500.0], [2900.0, 1500.0]]))
    np.testing.assert_array_equal(W[1:-1, 2], [200.0 - 0.01] * 3)


def test_a_budget_does_not_start_a_batch_that_would_end_after_its_deadline():
    """After 100 evaluations took 1 s, a budget 10 s from its deadline has room for ~1,000 more:
    a batch of 2,000 is refused, one of 10 is not; with no deadline the rate is never read."""
    budget = Budget(deadline=time.perf_counter() + 10.0)
    budget.charge(100, 1.0)
    assert budget.seconds_per_evaluation == pytest.approx(0.01)
    assert budget.spent(2000) and not budget.spent(10)
    budget.charge(100, 3.0)  # the machine got busier: half the old rate, half the new
    assert budget.seconds_per_evaluation == pytest.approx(0.02)
    unlimited = Budget(evaluations=50)
    unlimited.charge(10, 100.0)
    assert not unlimited.spent(40) and unlimited.spent(41)


def test_one_waypoint_moves_are_scored_as_whole_paths_are(make_scenario):
    """`PathProblem.evaluate_block_moves` (each move scored as the 5-point piece round it) gives
    `evaluate`'s costs, to rounding, for every move of a poll on a path with terrain, threats and a
    no-fly polygon, moves that enter a keep-out included; from a path that already hits one, the
    whole paths are scored (the same numbers exactly)."""
    from gcs_planner.optim.pattern import block_moves

    terrain = hill(150.0)

    def edit(d):
        d["terrain"]["cell_size_m"] = 10.0
        d["route"] = {"start": [100.0, 1500.0, 150.0], "goal": [2900.0, 1500.0, 150.0], "interior_waypoints": 9}
        d["limits"]["terrain_clearance_m"] = 30.0
        d["threats"] = [{"center": [1200.0, 1560.0, 0.0], "radius_m": 40.0}, {"center": [2200.0, 1440.0, 0.0], "radius_m": 40.0}]

    s = load_scenario(make_scenario(terrain=terrain, edit=edit))
    problem = PathProblem(s)
    n, moves = 9, block_moves(3)
    W = np.column_stack([np.linspace(100.0, 2900.0, n + 2), np.full(n + 2, 1500.0), np.full(n + 2, 150.0)])
    x = problem.encoding.encode(W)
    span = problem.upper - problem.lower
    for step, expect_blocked in ((0.004, False), (0.03, True)):  # 0.03 of the span: 84 m, into a threat
        X = np.repeat(x[None], n * len(moves), axis=0).reshape(n, len(moves), -1)
        for i in range(n):
            X[i, :, 3 * i: 3 * i + 3] += step * moves * span[3 * i: 3 * i + 3]
        X = np.clip(X.reshape(n * len(moves), -1), problem.lower, problem.upper)
        blocks = np.repeat(np.arange(n), len(moves))
        whole = problem.evaluate(X)
        np.testing.assert_allclose(problem.evaluate_block_moves(x, blocks, X), whole, rtol=1e-12)
        assert (whole >= 1e7).any() == expect_blocked
    hit = X[np.argmax(whole)]  # a path inside a keep-out: its moves are scored whole
    assert not problem.breakdown(hit).feasible  # (in the bounds, so in the band: a keep-out hit)
    np.testing.assert_array_equal(problem.evaluate_block_moves(hit, blocks, X), problem.evaluate(X))


def test_astar_and_dijkstra_find_paths_of_one_length():
    """The grid seed's A* (numba) and its scipy Dijkstra fallback on seeded random grids (a
    quarter of the cells blocked): paths of the same length in cells (ties may differ), every
    step one of the moves and between free cells; no path for both where the goal is walled off."""
    from gcs_planner.planning.grid_astar import shortest_cells
    from gcs_planner.planning.grid_seed import MOVES, _dijkstra_cells

    def length(cells):
        steps = np.diff(cells, axis=0)
        allowed = {tuple(m) for m in MOVES} | {(-a, -b) for a, b in MOVES}
        assert all(tuple(d) in allowed for d in steps)
        return float(np.hypot(*steps.T).sum())

    rng = np.random.default_rng(7)
    for _ in range(5):
        free = rng.random((40, 60)) > 0.25
        free[0, 0] = free[-1, -1] = True
        a, b = shortest_cells(free, (0, 0), (39, 59), np.array(MOVES)), _dijkstra_cells(free, (0, 0), (39, 59), 1.0)
        assert (a is None) == (b is None)
        if a is not None:
            assert free[a[:, 0], a[:, 1]].all()
            assert length(a) == pytest.approx(length(b), abs=1e-9)
    walled = np.ones((20, 20), dtype=bool)
    walled[:, 10] = False
    assert shortest_cells(walled, (0, 0), (19, 19), np.array(MOVES)) is None
    assert _dijkstra_cells(walled, (0, 0), (19, 19), 1.0) is None
