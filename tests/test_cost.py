"""Each cost term against values derived by hand on flat synthetic terrain (docs/cost-model.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.cost.model import PENALTY_OFFSET, CostModel
from gcs_planner.world.loader import load_scenario


def model(make_scenario, edit=None, terrain=None) -> CostModel:
    return CostModel.from_scenario(load_scenario(make_scenario(terrain=terrain, edit=edit)))


def path(*points) -> np.ndarray:
    return np.array(points, dtype=float)


def test_straight_path_length_and_total(make_scenario):
    # legs (30, 40, 0) twice: 50 m each; no turn, no climb, at mid-band, threat far away
    c = model(make_scenario).evaluate(path([10, 10, 150], [40, 50, 150], [70, 90, 150]))
    assert c.F1 == pytest.approx(100.0)
    assert (c.F2, c.F3, c.F4) == (0.0, 0.0, 0.0)
    assert c.total == pytest.approx(500.0)
    assert c.feasible and c.penalised == pytest.approx(500.0)


def test_length_uses_absolute_altitude_over_terrain(make_scenario):
    # terrain rises 1 m per column: z_abs = h + x - 0.5 in the metric frame (cell centres at 0.5 m)
    ramp = np.tile(np.arange(301, dtype=float), (301, 1))
    c = model(make_scenario, terrain=ramp).evaluate(path([10, 10, 150], [110, 10, 150], [210, 10, 150]))
    assert c.F1 == pytest.approx(2 * math.hypot(100, 100))


def test_altitude_cost_and_band(make_scenario):
    m = model(make_scenario)
    c = m.evaluate(path([10, 10, 150], [110, 10, 170], [210, 10, 150]))
    assert c.F3 == pytest.approx(20.0)
    out = m.evaluate(path([10, 10, 150], [110, 10, 90], [210, 10, 150]))
    assert out.F3 == math.inf and out.total == math.inf and not out.feasible
    assert out.violation == pytest.approx(10.0)
    assert PENALTY_OFFSET < out.penalised < math.inf


@pytest.mark.parametrize(
    "centre, expected",
    [
        ((60.0, 40.0), 0.0),  # d = 30 > S + D + R = 21
        ((60.0, 30.0), 1.0),  # d = 20 in the danger band: 21 - 20
        ((60.0, 22.0), 9.0),  # d = 12, just outside D + R = 11: 21 - 12
        ((60.0, 21.0), math.inf),  # d = 11 = D + R: infeasible (paper eq. 2: d <= D + R)
        ((60.0, 15.0), math.inf),  # d = 5 < D + R = 11
        ((230.0, 10.0), 1.0),  # beyond the goal end of the last segment: distance to the end point, 20
    ],
)
def test_threat_cost_bands(make_scenario, centre, expected):
    def edit(d):
        d["threats"] = [{"center": [*centre, 150.0], "radius_m": 10.0}]
        d["route"]["goal"] = [210.0, 10.0, 150.0]
        if centre[0] > 210:
            d["terrain"]["file"] = "flat.npy"

    m = model(make_scenario, edit=edit, terrain=np.zeros((301, 301)))
    c = m.evaluate(path([10, 10, 150], [110, 10, 150], [210, 10, 150]))
    if math.isinf(expected):
        assert c.F2 == math.inf and not c.feasible
    else:
        assert c.F2 == pytest.approx(expected)


def test_threat_distance_is_to_segment_not_line(make_scenario):
    # centre on the extension of the first leg, 40 m past its end but 50 m from the second leg
    def edit(d):
        d["threats"] = [{"center": [150.0, 100.0, 150.0], "radius_m": 10.0}]

    c = model(make_scenario, edit=edit).evaluate(path([10, 10, 150], [110, 10, 150], [110, 60, 150]))
    assert c.F2 == 0.0  # the infinite line through leg 0 would pass at 0 m


def test_turn_angle_right_angle_and_threshold(make_scenario):
    W = path([10, 10, 150], [110, 10, 150], [110, 110, 150])
    paper = model(make_scenario).evaluate(W)
    assert paper.F4 == pytest.approx(90.0)
    # a 30 degree turn counts in the paper's eq. 8 but not in SPSO's thresholded mode
    W30 = path([10, 10, 150], [110, 10, 150], [110 + 100 * math.cos(math.radians(30)), 10 + 50, 150])
    assert model(make_scenario).evaluate(W30).F4 == pytest.approx(30.0)

    def spso(d):
        d["cost"]["smoothness"] = "spso"

    assert model(make_scenario, edit=spso).evaluate(W30).F4 == 0.0
    assert model(make_scenario, edit=spso).evaluate(W).F4 == pytest.approx(90.0)


def test_climb_angle_change(make_scenario):
    # up 50 m over 100 m then down: climb angles +-26.565 deg, change 53.130 deg
    W = path([10, 10, 150], [110, 10, 200], [210, 10, 150])
    c = model(make_scenario).evaluate(W)
    change = 2 * math.degrees(math.atan(0.5))
    assert c.F4 == pytest.approx(change)
    assert c.F1 == pytest.approx(2 * math.hypot(100, 50))
    assert c.total == pytest.approx(5 * c.F1 + 10 * 50 + change)
    small = path([10, 10, 150], [110, 10, 170], [210, 10, 150])  # change 22.6 deg < 45

    def spso(d):
        d["cost"]["smoothness"] = "spso"

    assert model(make_scenario).evaluate(small).F4 == pytest.approx(2 * math.degrees(math.atan(0.2)))
    assert model(make_scenario, edit=spso).evaluate(small).F4 == 0.0
    assert model(make_scenario, edit=spso).evaluate(W).F4 == pytest.approx(change)


def test_zero_length_leg_borrows_neighbour_as_spso(make_scenario):
    def edit(d):
        d["route"]["interior_waypoints"] = 2

    # B and C share xy: leg B->C is vertical (+30 m)
    W = path([10, 10, 150], [110, 10, 150], [110, 10, 180], [210, 10, 150])
    c = model(make_scenario, edit=edit).evaluate(W)
    a = math.degrees(math.atan(0.3))
    # at B: in 0, out atan2(30, 100) borrowing C->D's horizontal length; at C: in a, out -a
    assert c.F4 == pytest.approx(a + 2 * a)


def test_weights_scale_terms(make_scenario):
    def edit(d):
        d["cost"]["weights"] = [1.0, 0.0, 0.0, 0.0]

    c = model(make_scenario, edit=edit).evaluate(path([10, 10, 150], [110, 10, 200], [210, 10, 150]))
    assert c.total == pytest.approx(c.F1)


def test_batched_equals_one_at_a_time(make_scenario):
    rng = np.random.default_rng(7)
    terrain = rng.uniform(0, 40, size=(301, 301))

    def edit(d):
        d["route"]["interior_waypoints"] = 6
        d["threats"] = [{"center": [100.0, 60.0, 0.0], "radius_m": 15.0}, {"center": [50.0, 150.0, 0.0], "radius_m": 25.0}]
        d["cost"]["smoothness"] = "spso"

    m = model(make_scenario, edit=edit, terrain=terrain)
    W = np.empty((4, 50, 8, 3))
    W[..., 0] = rng.uniform(1, 300, size=(4, 50, 8))
    W[..., 1] = rng.uniform(1, 300, size=(4, 50, 8))
    W[..., 2] = rng.uniform(90, 210, size=(4, 50, 8))
    batch = m.evaluate(W)
    assert batch.total.shape == (4, 50)
    assert (~batch.feasible).any() and batch.feasible.any()
    for i in range(4):
        for j in range(50):
            one = m.evaluate(W[i, j])
            for key in ("F1", "F2", "F3", "F4", "total", "penalised", "limit_excess"):
                assert getattr(batch, key)[i, j] == pytest.approx(float(getattr(one, key)), rel=1e-12), key


def test_penalised_orders_by_violation(make_scenario):
    def edit(d):
        d["threats"] = [{"center": [110.0, 12.0, 150.0], "radius_m": 10.0}]

    m = model(make_scenario, edit=edit)
    deep = m.evaluate(path([10, 10, 150], [110, 10, 150], [210, 10, 150]))  # 2 m from the centre
    shallow = m.evaluate(path([10, 10, 150], [110, 3, 150], [210, 10, 150]))  # about 9 m
    assert not deep.feasible and not shallow.feasible
    assert shallow.penalised < deep.penalised
    assert np.isfinite([deep.penalised, shallow.penalised]).all()


def test_limits_in_objective_penalises_over_limit_turns_only_in_the_ordering(make_scenario):
    W = path([10, 10, 150], [110, 10, 150], [110, 110, 150])  # 90 deg turn
    on = model(make_scenario).evaluate(W)
    assert on.feasible and on.total == pytest.approx(5 * 200 + 90)
    assert on.limit_excess == pytest.approx(45.0)
    assert on.penalised > PENALTY_OFFSET

    def off(d):
        d["cost"]["limits_in_objective"] = False

    assert model(make_scenario, edit=off).evaluate(W).penalised == pytest.approx(on.total)


def test_the_gate_margin_blocks_a_path_only_in_the_ordering(make_scenario):
    """Two legs meeting 0.02 m outside a threat's R + D are feasible (the paper's total) but each
    lies 0.03 m inside the 0.05 m gate margin, so the optimiser ranks the path with the blocked
    ones; 0.06 m out it is clear."""
    from gcs_planner.cost.margin import GATE_MARGIN

    def edit(d):
        d["threats"] = [{"center": [110.0, 10.0 + 11.02, 150.0], "radius_m": 10.0}]  # R + D = 11

    m = model(make_scenario, edit=edit)
    near = m.evaluate(path([10, 10, 150], [110, 10, 150], [210, 10, 150]))
    assert near.feasible and near.margin_excess == pytest.approx(2 * (GATE_MARGIN.distance - 0.02), abs=1e-9)
    assert near.penalised == pytest.approx(near.total + PENALTY_OFFSET + 1e3 * near.margin_excess)
    far = m.evaluate(path([10, 10, 150], [110, 9.96, 150], [210, 10, 150]))  # 11.06 m from the centre
    assert far.margin_excess == 0.0 and far.penalised == pytest.approx(far.total)
    # a turn 0.004 deg under the 45 deg limit: 0.006 deg inside the 0.01 deg margin
    t = np.radians(45.0 - 0.004)
    turn = model(make_scenario).evaluate(path([10, 10, 150], [110, 10, 150], [110 + 50 * np.cos(t), 10 + 50 * np.sin(t), 150]))
    assert turn.limit_excess == 0.0 and turn.margin_excess == pytest.approx(0.006, abs=1e-6)
