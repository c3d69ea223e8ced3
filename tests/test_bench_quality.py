"""The benchmark suite (issue 25): every scenario loads and has a known flyable route.

The routes in benchmarks/scenarios/routes/ were planned once by the default planner at its
default budget (`python -m benchmarks.scenarios.verify`); here they are only re-checked, so a
scenario edited into infeasibility (a wall closed, a start inside a threat) fails without
any planning.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.scenarios import SUITE, load
from benchmarks.scenarios.verify import route_file
from gcs_planner.checks.mission import check_mission
from gcs_planner.checks.path import check_path
from gcs_planner.mission.build import path_to_mission
from gcs_planner.mission.pathfile import load_path

# what the issue asks the suite to hold, by name: (least straight-line km, least threats, least zones)
EXPECTED = {
    "jb_diag35_t30": (35.0, 30, 0), "jb_wall_gap": (20.0, 18, 0), "jb_ridge_nofly_t10": (19.0, 11, 1),
    "jb_dense_t300": (30.0, 300, 0), "jb_nofly_narrow": (25.0, 0, 4), "jb_valley_low": (20.0, 6, 0),
    "syn_long50_t30": (50.0, 30, 0), "syn_walls60": (59.0, 150, 0), "syn_long115_t300": (100.0, 300, 0),
}


def test_the_suite_is_what_the_issue_asks_for():
    assert set(SUITE) == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_scenario_loads_and_its_route_is_flyable(name):
    scenario = load(name)
    km, threats, zones = EXPECTED[name]
    assert np.hypot(*(scenario.goal[:2] - scenario.start[:2])) >= km * 1000.0
    assert len(scenario.threats.radii) >= threats and len(scenario.keep_outs) >= zones
    W = load_path(route_file(name))
    assert np.allclose(W[0], scenario.start, atol=1e-3) and np.allclose(W[-1], scenario.goal, atol=1e-3)
    assert len(W) == scenario.n_waypoints + 2
    assert check_path(scenario, W) == []
    assert check_mission(path_to_mission(scenario, W), scenario=scenario).violations == []
