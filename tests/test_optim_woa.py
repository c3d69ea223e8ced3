"""WOA and R*WOA specifics: the switches, the schedules, the problem's own RRT* population."""

from __future__ import annotations

import numpy as np
import pytest
from test_optim_common import Sphere

from gcs_planner.optim import ABLATION, GivenSampling, Seeding, make_algorithm, optimize
from gcs_planner.optim.rwoa import arctan_weight, cosine_factor


def test_all_switches_off_is_plain_woa():
    off = make_algorithm("rwoa", init="uniform", cosine=False, inertia="none")
    assert off.label == "woa"
    np.testing.assert_array_equal(
        optimize(off, Sphere(), 10, 30, seed=2).history, optimize("woa", Sphere(), 10, 30, seed=2).history
    )


def test_ablation_variants_are_distinct_and_labelled():
    assert [a.label for a in ABLATION.values()] == list(ABLATION)
    histories = {name: optimize(name, Sphere(), 10, 30, seed=4).history for name in ABLATION}
    names = list(histories)
    for i, a in enumerate(names):
        for b in names[:i]:
            assert not np.array_equal(histories[a], histories[b]), (a, b)


def test_the_seeding_handed_in_draws_the_rrt_start_and_only_that():
    given = Seeding(rrt=GivenSampling(np.full((6, 5), 7.0)))
    res = optimize("woa+rrt", Sphere(), 6, 0, seed=0, seeding=given)
    np.testing.assert_array_equal(res.best_x, np.full(5, 7.0))
    assert res.history.shape == (1,)
    uniform = optimize("woa", Sphere(), 6, 0, seed=0, seeding=given)  # init="uniform" ignores the rrt sampler
    assert not np.array_equal(uniform.best_x, np.full(5, 7.0))
    with pytest.raises(ValueError, match="has 6 members, the run asks for 4"):
        optimize("woa+rrt", Sphere(), 4, 0, seed=0, seeding=given)


def test_callback_sees_every_iteration():
    calls = []
    optimize("woa", Sphere(), 10, 5, seed=0, callback=lambda t, best: calls.append((t, best)))
    assert [t for t, _ in calls] == list(range(6))
    assert all(isinstance(b, float) for _, b in calls)
    assert all(b2 <= b1 for (_, b1), (_, b2) in zip(calls, calls[1:]))


def test_schedules_match_paper_endpoints():
    assert cosine_factor(1, 500, 0.5) == pytest.approx(2.0)
    assert cosine_factor(500, 500, 0.5) == pytest.approx(0.0)
    assert cosine_factor(250, 500, 0.5) == pytest.approx(1.0, abs=0.1)
    a = [cosine_factor(t, 500, 0.5) for t in range(1, 501)]
    assert np.all(np.diff(a) <= 1e-12)
    assert arctan_weight(0, 500) == pytest.approx(0.01)
    assert arctan_weight(500, 500) == pytest.approx(0.01 + 0.81 * np.arctan(np.pi / 2))
    rising, falling = make_algorithm("rwoa"), make_algorithm("rwoa", inertia="falling")
    assert rising.inertia_weight(1, 500) < rising.inertia_weight(500, 500)
    assert falling.inertia_weight(1, 500) > falling.inertia_weight(500, 500)
    assert make_algorithm("woa").convergence_factor(500, 500) == 0.0


def test_bad_parameters_rejected():
    with pytest.raises(ValueError):
        make_algorithm("rwoa", inertia="sideways")
    with pytest.raises(ValueError):
        make_algorithm("rwoa", epsilon=0.0)
    with pytest.raises(ValueError):
        make_algorithm("woa", init="grid")
    with pytest.raises(ValueError):
        make_algorithm("nope")
