"""The energy objective, `[cost] objective = "energy"` (cost.energy_term; docs/energy.md, "Planning for it").

The hand-derived case: flat ground at 0 m, a climb of 100 m from A (50, 300) at 100 m to B
(550, 300) at 200 m, with the default airframe (airspeed 10 m/s, climb 2.5 m/s, cruise 180 W,
hover 200 W, 30 J per metre climbed). Two paths through one interior waypoint at 150 m:

* straight, through (300, 300): two legs of 250 m climbing 50 m each;
* detour, through (300, 450): two legs of sqrt(250² + 150²) = sqrt(85000) m climbing 50 m each.

By length the detour is longer: 2 sqrt(250² + 50²) = 509.90 m against 2 sqrt(85000 + 50²) = 591.61 m.
In a 10 m/s wind from the west (a tailwind along x) the straight legs make 20 m/s over the ground,
12.5 s each, but climbing 50 m at 2.5 m/s takes 20 s: the copter hovers the other 7.5 s at
200 W. The detour's legs have the wind at cos θ = 250 / sqrt(85000) along and sin θ across, so
g = 10 cos θ + sqrt(10² - 10² sin² θ) = 20 cos θ and t = sqrt(85000) / (20 cos θ) = 85000 / 5000 = 17 s,
closer to the 20 s climb, with less of it hovering. Per leg:

    straight: 180 W x 12.5 s + 200 W x 7.5 s + 30 x 50 = 2250 + 1500 + 1500 = 5250 J
    detour:   180 W x 17 s   + 200 W x 3 s   + 30 x 50 = 3060 +  600 + 1500 = 5160 J

so the detour takes 10320 J against 10500 J: in metres of level still-air cruise (x 10 m / 180 J)
573.33 against 583.33. In still air both are cruise-bound (25 s and sqrt(85000) / 10 = 29.15 s,
more than the 20 s climb): 2 (180 x 25 + 1500) = 12000 J (666.67 m) straight against
2 (180 x 29.155 + 1500) = 13495.9 J (749.77 m) for the detour, and the straight path wins again.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gcs_planner.cost import kernels
from gcs_planner.cost.model import CostModel
from gcs_planner.errors import InputError
from gcs_planner.world.loader import load_scenario

STRAIGHT = np.array([[50.0, 300.0, 100.0], [300.0, 300.0, 150.0], [550.0, 300.0, 200.0]])
DETOUR = np.array([[50.0, 300.0, 100.0], [300.0, 450.0, 150.0], [550.0, 300.0, 200.0]])
PATHS = np.stack([STRAIGHT, DETOUR])
METRES_PER_JOULE = 10.0 / 180.0


def climb_scenario(make_scenario, *, objective: str | None, wind: float, extra=None):
    def edit(d):
        d["terrain"]["cell_size_m"] = 2.0  # 301 cells: 602 m
        d["route"].update(start=[50.0, 300.0, 100.0], goal=[550.0, 300.0, 200.0])
        d["limits"].update(turn_max_deg=90.0)  # the detour turns 61.9 deg at its waypoint
        d["threats"] = [{"center": [500.0, 50.0, 0.0], "radius_m": 10.0}]  # far from both paths
        d["cost"]["weights"] = [1.0, 1.0, 10.0, 0.0]
        if objective is not None:
            d["cost"]["objective"] = objective
        d["weather"] = {"wind_m_s": wind, "wind_from_deg": 270.0}
        if extra is not None:
            extra(d)

    return load_scenario(make_scenario(edit=edit))


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_in_a_tailwind_the_energy_objective_ranks_the_detour_below_the_straight_path(make_scenario, kernel):
    if kernel == "numba" and not kernels.numba_available():
        pytest.skip("numba is not importable")
    energy = CostModel.from_scenario(climb_scenario(make_scenario, objective="energy", wind=10.0), kernel).evaluate(PATHS)
    length = CostModel.from_scenario(climb_scenario(make_scenario, objective=None, wind=10.0), kernel).evaluate(PATHS)
    assert energy.F1 == pytest.approx([10500.0 * METRES_PER_JOULE, 10320.0 * METRES_PER_JOULE], rel=1e-12)
    assert length.F1 == pytest.approx([2 * math.hypot(250, 50), 2 * math.hypot(math.sqrt(85000), 50)], rel=1e-12)
    # the whole cost: both feasible, the same altitude cost, no smoothness weight: F1 decides
    assert energy.feasible.all() and (energy.limit_excess == 0).all()
    assert energy.total[1] < energy.total[0] and energy.penalised[1] < energy.penalised[0]
    assert length.total[1] > length.total[0] and length.penalised[1] > length.penalised[0]


def test_in_still_air_the_energy_objective_keeps_the_straight_path(make_scenario):
    still = CostModel.from_scenario(climb_scenario(make_scenario, objective="energy", wind=0.0), "numpy").evaluate(PATHS)
    detour_j = 2 * (180.0 * math.sqrt(85000) / 10.0 + 30.0 * 50)
    assert still.F1 == pytest.approx([12000.0 * METRES_PER_JOULE, detour_j * METRES_PER_JOULE], rel=1e-12)
    assert still.total[0] < still.total[1]


def test_a_level_path_in_still_air_costs_its_length(make_scenario):
    """The unit: metres of level still-air cruise, so b1 keeps its scale."""
    level = np.array([[[50.0, 300.0, 150.0], [300.0, 400.0, 150.0], [550.0, 300.0, 150.0]]])
    model = CostModel.from_scenario(climb_scenario(make_scenario, objective="energy", wind=0.0), "numpy")
    assert model.evaluate(level).F1 == pytest.approx([2 * math.hypot(250, 100)], rel=1e-12)


def test_a_leg_the_wind_forbids_counts_as_over_a_limit(make_scenario):
    """12 m/s from the west on a 10 m/s airspeed: the straight path back west (x decreasing) makes
    no headway; the whole wind is more than the airspeed by 2 m/s, so each of its two legs
    counts 1 + 2 = 3 and the path is penalised like one over a limit (the gate's `wind` kind)."""
    model = CostModel.from_scenario(climb_scenario(make_scenario, objective="energy", wind=12.0), "numpy")
    west = STRAIGHT[::-1].copy()
    c = model.evaluate(np.stack([STRAIGHT, west]))
    assert c.limit_excess == pytest.approx([0.0, 6.0])
    assert c.feasible.all()  # the paper's feasibility is the threats' and the band's
    assert c.penalised[1] > 1e7 > c.penalised[0]
    # priced at 1 % of the airspeed over its 250 m (and descending 50 m at 1.5 m/s in the 2500 s):
    # 180 W x 2500 s per leg, finite
    assert c.F1[1] == pytest.approx(2 * 180.0 * 2500.0 * METRES_PER_JOULE, rel=1e-12)


def random_paths(rng: np.random.Generator, count: int, n_points: int) -> np.ndarray:
    """Paths over the 602 m grid: climbs, descents, zero-length (vertical) legs."""
    W = np.empty((count, n_points, 3))
    W[..., :2] = rng.uniform(5.0, 595.0, size=(count, n_points, 2))
    W[..., 2] = rng.uniform(90.0, 210.0, size=(count, n_points))
    dup = rng.random(count) < 0.3
    j = rng.integers(1, n_points, size=count)
    W[dup, j[dup], :2] = W[dup, j[dup] - 1, :2]
    return W


@pytest.mark.skipif(not kernels.numba_available(), reason="numba is not importable")
@pytest.mark.parametrize("wind, wind_from, max_airspeed", [(0.0, 0.0, None), (6.0, 300.0, None), (12.0, 45.0, None),
                                                           (6.0, 300.0, 11.0), (12.0, 45.0, 11.0)])
def test_numba_matches_numpy_with_the_energy_objective(make_scenario, wind, wind_from, max_airspeed):
    def extra(d):
        d["weather"]["wind_from_deg"] = wind_from
        d["vehicle"] = {"cruise_m_s": 9.0, "climb_m_s": 3.0, "descent_m_s": 2.0, "cruise_w": 150.0, "hover_w": 210.0,
                        "climb_w_per_m_s": 25.0}
        if max_airspeed is not None:  # a copter: 9 m/s over the ground while it can, up to 11 m/s of airspeed
            d["vehicle"]["max_airspeed_m_s"] = max_airspeed

    model = CostModel.from_scenario(climb_scenario(make_scenario, objective="energy", wind=wind, extra=extra))
    W = random_paths(np.random.default_rng(4), 60, 7)
    W[:10, :, :2] = np.linspace(550.0, 50.0, 7)[:, None]  # south-west along the diagonal: downwind of 45 deg
    ref = dataclasses.replace(model, kernel="numpy").evaluate(W)
    fast = dataclasses.replace(model, kernel="numba").evaluate(W)
    if wind > 11.0:  # stronger than the airspeed: some paths have unflyable legs, some do not
        _, unflyable = model.energy.path_terms(np.diff(W[..., :2], axis=1), np.diff(W[..., 2], axis=1))  # flat ground at 0
        assert (unflyable > 0).any() and (unflyable == 0).any()
    for key in ("F1", "F2", "F3", "F4", "total", "limit_excess", "margin_excess", "penalised"):
        np.testing.assert_allclose(getattr(fast, key), getattr(ref, key), rtol=1e-12, atol=1e-9, err_msg=key)


def test_the_default_objective_is_the_papers_length(make_scenario):
    """No key, or "length": no energy term at all, and the same numbers as the 3-D length."""
    default = CostModel.from_scenario(climb_scenario(make_scenario, objective=None, wind=10.0), "numpy")
    named = CostModel.from_scenario(climb_scenario(make_scenario, objective="length", wind=10.0), "numpy")
    assert default.energy is None and named.energy is None
    a, b = default.evaluate(PATHS), named.evaluate(PATHS)
    for key in ("F1", "total", "penalised", "limit_excess"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    np.testing.assert_array_equal(a.F1, np.hypot(np.hypot(*np.diff(PATHS[..., :2], axis=1).transpose(2, 0, 1)),
                                                 np.diff(PATHS[..., 2], axis=1)).sum(axis=1))


def test_an_unknown_objective_names_the_field(make_scenario):
    with pytest.raises(InputError) as exc:
        climb_scenario(make_scenario, objective="fuel", wind=0.0)
    assert "cost.objective" in str(exc.value) and "energy" in str(exc.value) and "length" in str(exc.value)


def test_the_planner_flies_the_longer_detour_when_it_takes_less_energy(make_scenario):
    """The same climb planned end to end (hybrid, seeded). By hand, the least energy of any path:
    each leg costs 180 W x t_h + 200 W x max(0, t_v - t_h) + 30 J x its climb, falling 20 W per
    second of t_h until t_h = t_v and rising 180 W after, so no path takes less than
    30 x 100 + 180 x (100 m / 2.5 m/s) = 10200 J (566.67 energy-metres), reached when every leg's
    horizontal time equals its climb time: with the waypoint at 150 m, legs of 20 s at 20 cos θ m/s,
    |y - 300| = sqrt(5000 x 20 - 250²) = 193.6 m off the straight line. The length objective's
    best is the straight line itself."""
    from gcs_planner.api.planner import PlanOptions, plan

    def geo(d):
        d["geo"] = {"origin_lat": 36.5, "origin_lon": -84.2}  # the mission (and its energy estimate) needs one

    options = PlanOptions(algorithm="hybrid", population=40, iterations=40, seed=1, force=True)
    by_length = plan(climb_scenario(make_scenario, objective="length", wind=10.0, extra=geo), options)
    by_energy = plan(climb_scenario(make_scenario, objective="energy", wind=10.0, extra=geo), options)
    horizontal = [float(np.hypot(*np.diff(r.path[:, :2], axis=0).T).sum()) for r in (by_length, by_energy)]
    assert horizontal[0] == pytest.approx(500.0, abs=1.0)  # straight
    assert horizontal[1] > 1.15 * horizontal[0]  # the detour
    assert 10200.0 * METRES_PER_JOULE <= float(by_energy.cost.F1) <= 1.01 * 10200.0 * METRES_PER_JOULE
    assert abs(by_energy.path[1, 1] - 300.0) == pytest.approx(193.6, abs=25.0)
    # and the mission's own estimate (mission.energy: take-off, legs, landing) agrees that it takes less
    assert by_energy.mission_check.flight.energy_wh < by_length.mission_check.flight.energy_wh
    # the plan report says which F1 it is, and says nothing new under the paper's objective
    from gcs_planner.outputs.report import plan_report_dict, plan_report_markdown

    reports = [plan_report_dict(r.outcome, alt_frame="relative", finish="land") for r in (by_length, by_energy)]
    assert "objective" not in reports[0]["cost"] and reports[1]["cost"]["objective"] == "energy"
    assert "| F1 length |" in plan_report_markdown(reports[0])
    assert "| F1 energy (m of still-air cruise) |" in plan_report_markdown(reports[1])
    from gcs_planner.view.panels import cost_table
    from gcs_planner.view.plan_page import view_of_path

    assert "F1 energy (m of still-air cruise)" in cost_table(view_of_path(by_energy.scenario, by_energy.path, {}))
    assert "F1 length" in cost_table(view_of_path(by_length.scenario, by_length.path, {}))
