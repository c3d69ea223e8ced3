"""The approach point (Scenario.approach): the junction of a new route with the leg being flown is
an interior turn and leg for the encoding, both cost kernels and check_path; without it nothing
changes. Flat scenario of tests/replan_case.py: start (100, 500, 150), goal (1900, 500, 150), four
interior waypoints on the line at mid-band (150 m)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gcs_planner.checks.path import check_path
from gcs_planner.cost.encoding import WaypointEncoding
from gcs_planner.cost.model import CostModel
from replan_case import flat  # noqa: F401 (the fixture)

SOUTH = np.array([100.0, 400.0, 150.0])  # 100 m south of the start: arriving northbound, leaving east is a 90 deg turn
WEST = np.array([0.0, 500.0, 150.0])  # 100 m west: straight on


def _line(n=4):
    return np.array([[100.0 + 1800.0 * k / (n + 1), 500.0, 150.0] for k in range(1, n + 1)])


def test_without_an_approach_the_path_is_start_waypoints_goal(flat):
    enc = WaypointEncoding.from_scenario(flat)
    X = np.arange(enc.dim, dtype=float) / 10.0
    by_hand = np.vstack([[100.0, 500.0, 150.0], _line() + X.reshape(4, 3), [1900.0, 500.0, 150.0]])
    assert np.array_equal(enc.decode(X), by_hand)
    assert enc.approach is None
    np.testing.assert_allclose(enc.encode(by_hand), X, atol=1e-12)


def test_with_an_approach_it_comes_first_and_the_decision_vector_is_the_same(flat):
    enc = WaypointEncoding.from_scenario(dataclasses.replace(flat, approach=SOUTH))
    plain = WaypointEncoding.from_scenario(flat)
    X = np.random.default_rng(1).normal(size=(3, enc.dim))
    W = enc.decode(X)
    assert W.shape == (3, 7, 3)
    assert np.array_equal(W[:, 0], np.broadcast_to(SOUTH, (3, 3)))
    assert np.array_equal(W[:, 1:], plain.decode(X))
    np.testing.assert_allclose(enc.encode(W), X, atol=1e-12)  # a decoded path, approach included
    assert np.array_equal(enc.encode(W[:, 1:]), enc.encode(W))  # a seeder's start->goal path


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_the_turn_at_start_is_costed_as_an_interior_turn(flat, kernel):
    """The straight line arrived at from the south turns 90 deg at the start: 45 deg over the
    limit (limit_excess), and with no other excess (level, flat ground, band middle). Arrived at
    from the west it is straight on: no excess. The approach leg adds its 100 m to F1."""
    line = np.vstack([[100.0, 500.0, 150.0], _line(), [1900.0, 500.0, 150.0]])
    plain = CostModel.from_scenario(flat, kernel).evaluate(line)
    turned = CostModel.from_scenario(dataclasses.replace(flat, approach=SOUTH), kernel).evaluate(np.vstack([SOUTH, line]))
    straight = CostModel.from_scenario(dataclasses.replace(flat, approach=WEST), kernel).evaluate(np.vstack([WEST, line]))
    assert float(plain.limit_excess) == 0.0 and float(straight.limit_excess) == 0.0
    assert float(turned.limit_excess) == pytest.approx(45.0)
    assert float(turned.F1) == pytest.approx(float(plain.F1) + 100.0)
    assert float(straight.F1) == pytest.approx(float(plain.F1) + 100.0)


def test_the_kernels_agree_with_an_approach(flat):
    s = dataclasses.replace(flat, approach=SOUTH)
    W = WaypointEncoding.from_scenario(s).decode(np.random.default_rng(4).normal(scale=40.0, size=(16, 12)))
    a, b = (CostModel.from_scenario(s, k).evaluate(W) for k in ("numpy", "numba"))
    np.testing.assert_allclose(a.penalised, b.penalised, rtol=1e-9)
    np.testing.assert_allclose(a.limit_excess, b.limit_excess, rtol=1e-9, atol=1e-9)


def test_check_path_refuses_a_sharp_junction(flat):
    s = dataclasses.replace(flat, approach=SOUTH)
    W = WaypointEncoding.from_scenario(s).decode(np.zeros(12))
    turns = [v for v in check_path(s, W) if v.kind == "turn"]
    assert [(v.at.waypoint, round(v.value, 6)) for v in turns] == [(1, 90.0)]  # waypoint 1 is the start


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_without_an_approach_the_problem_costs_exactly_the_path_it_always_did(flat, kernel):
    """The optimiser's objective on decision vectors, through the encoding, is bit for bit the cost
    of the start -> waypoints -> goal path built by hand: approach None changes no number."""
    from gcs_planner.planning.problem import PathProblem

    problem = PathProblem(flat, kernel)
    X = np.random.default_rng(7).normal(scale=30.0, size=(8, 12))
    by_hand = np.concatenate([np.broadcast_to([100.0, 500.0, 150.0], (8, 1, 3)), _line() + X.reshape(8, 4, 3),
                              np.broadcast_to([1900.0, 500.0, 150.0], (8, 1, 3))], axis=1)
    assert np.array_equal(problem.evaluate(X), CostModel.from_scenario(flat, kernel).evaluate(by_hand).penalised)
