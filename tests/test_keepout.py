"""No-fly polygons in the cost model: hand-derived intrusions, and the numba kernel equal to numpy."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.cost import kernels
from gcs_planner.cost.keepout import polygon_edges, polygon_intrusion
from gcs_planner.cost.model import CostModel
from gcs_planner.world.loader import load_scenario

SQUARE = np.array([[100.0, -50.0], [150.0, -50.0], [150.0, 50.0], [100.0, 50.0]])


def _path(*xy):
    return np.array([[x, y, 150.0] for x, y in xy])


@pytest.mark.parametrize("path, drone, intrusion, hit", [
    (_path((0, 0), (300, 0)), 2.0, 2.0 + 50.0, True),  # crosses: D + 50 m inside
    (_path((0, 0), (125, 0)), 2.0, 2.0 + 25.0, True),  # ends inside
    (_path((110, 0), (140, 0)), 2.0, 2.0 + 30.0, True),  # wholly inside
    (_path((0, 60), (300, 60)), 15.0, 5.0, True),  # 10 m off, within D = 15
    (_path((0, 60), (300, 60)), 5.0, 0.0, False),  # 10 m off, D = 5: clear
    (_path((0, 0), (300, 0), (300, 200)), 2.0, 52.0, True),  # only the first leg counts
])
def test_intrusion_by_hand(path, drone, intrusion, hit):
    got, entered = polygon_intrusion(path, *polygon_edges((SQUARE,)), drone)
    assert float(got) == pytest.approx(intrusion) and bool(entered) is hit


def test_concave_polygon_counts_only_the_parts_inside():
    # a U open to the north: a leg along y = 80 crosses both arms (10 m each) and the gap between
    u = np.array([[0, 0], [100, 0], [100, 100], [90, 100], [90, 10], [10, 10], [10, 100], [0, 100]], float)
    got, entered = polygon_intrusion(_path((-50, 80), (150, 80)), *polygon_edges((u,)), 1.0)
    assert float(got) == pytest.approx(1.0 + 20.0) and bool(entered)


@pytest.mark.skipif(not kernels.numba_available(), reason="numba is not importable")
def test_numba_kernel_equals_numpy_with_polygons(make_scenario):
    def edit(d):
        d["threats"] = [{"center": [150.0, 250.0, 150.0], "radius_m": 10.0}]

    scenario = load_scenario(make_scenario(terrain=np.zeros((301, 301)), edit=edit))
    tri = np.array([[60.0, 0.0], [160.0, 40.0], [90.0, 120.0]])
    zones = (SQUARE + [0, 100], tri)
    model = CostModel(scenario.terrain, scenario.threats, scenario.limits, scenario.cost, "numpy", zones)
    rng = np.random.default_rng(3)
    W = np.concatenate([rng.uniform(0, 300, (400, 6, 2)), rng.uniform(90, 210, (400, 6, 1))], axis=-1)
    ref = model.numpy_terms(W)
    fast = CostModel(scenario.terrain, scenario.threats, scenario.limits, scenario.cost, "numba", zones).evaluate(W)
    assert ref.threat_hit.any() and not ref.threat_hit.all()
    np.testing.assert_allclose(fast.violation, ref.intrusion + ref.band_out, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(fast.feasible, ~(ref.threat_hit | ref.band_hit))
