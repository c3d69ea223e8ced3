"""Behaviour pinned across refactors: map 4, seed 1, the paper's budget, for both cost kernels.

The expected cost and waypoints were recorded from main before the package layout changed, and
re-pinned once when the ordering took the gate margin (tests/data/pin_map4_seed1.json says why).
A restructuring that changes one bit of the search fails here. The plan is also the one the gate
once refused (issue 19 item 6): its mission must now pass.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.checks.mission import check_mission
from gcs_planner.mission.build import path_to_mission
from gcs_planner.planning.pipeline import plan_path
from gcs_planner.world.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]
PIN = json.loads((Path(__file__).parent / "data" / "pin_map4_seed1.json").read_text())


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_map4_seed1_is_bit_identical_to_the_recorded_plan(kernel, paper_dem):
    scenario = load_scenario(REPO / "missions" / "paper" / "map4.toml", dem=paper_dem)
    outcome = plan_path(scenario, algorithm="rwoa", seed=1, kernel=kernel)  # the paper's method, not the default
    assert (outcome.result.settings.get("pop_size", 500), len(outcome.result.history)) == (500, 201)
    assert float(outcome.cost.total) == PIN["total"]
    assert [float(outcome.cost.F1), float(outcome.cost.F2), float(outcome.cost.F3), float(outcome.cost.F4)] == PIN["F"]
    np.testing.assert_array_equal(outcome.waypoints, np.array(PIN["waypoints"]))
    assert outcome.violations == []
    assert check_mission(path_to_mission(scenario, outcome.waypoints), scenario=scenario).violations == []
