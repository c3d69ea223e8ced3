"""The hybrid planner (issue 14): pattern search, seeds, budget, determinism; R*WOA pinned."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.checks.path import check_path
from gcs_planner.errors import InputError
from gcs_planner.optim import CandidateSampling, Seeding, UniformSampling, make_algorithm, optimize
from gcs_planner.optim.pattern import Budget, block_moves, pattern_search
from gcs_planner.optim.rrt_init import densify
from gcs_planner.planning.hybrid import PLAN_SEEDING, exact_tests, seed_candidates, with_mid_band
from gcs_planner.planning.pipeline import plan_path
from gcs_planner.planning.problem import PathProblem
from gcs_planner.world.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]


class Counted:
    """A separable quadratic in blocks of 3, counting what it evaluates."""

    def __init__(self, dim: int = 9):
        self.lower = np.full(dim, -5.0)
        self.upper = np.full(dim, 5.0)
        self.target = np.linspace(-2.0, 3.0, dim)
        self.calls = 0

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        self.calls += len(X)
        return ((X - self.target) ** 2).sum(axis=-1)


def test_block_moves_are_every_nonzero_corner_and_edge():
    moves = block_moves(3)
    assert moves.shape == (26, 3) and not np.any(np.all(moves == 0, axis=1))
    assert len({tuple(m) for m in moves}) == 26


def test_pattern_search_improves_and_keeps_to_its_budget():
    p = Counted()
    x0 = np.zeros(9)
    f0 = float(p.evaluate(x0)[0])
    budget = Budget(evaluations=2000)
    x, f = pattern_search(p.evaluate, x0, f0, p.lower, p.upper, block=3, step=1.0, min_step=1e-3, budget=budget)
    assert f < 1e-4 and f == pytest.approx(float(p.evaluate(x)[0]))
    assert p.calls - 1 <= 2000 and budget.evaluations >= 0
    # a start that is already optimal is returned unchanged: never worse than the start
    x2, f2 = pattern_search(p.evaluate, p.target, 0.0, p.lower, p.upper, block=3, step=1.0, min_step=0.1,
                            budget=Budget(evaluations=10_000))
    assert f2 == 0.0 and np.array_equal(x2, p.target)


class NearTarget(UniformSampling, CandidateSampling):
    """Hands the hybrid candidates near the optimum of `Counted`."""

    def candidates(self, problem, max_count, rng, deadline=math.inf):
        return problem.target + rng.normal(size=(max_count, problem.target.size))


SEEDING = Seeding(rrt=NearTarget())


def test_hybrid_is_seeded_deterministic_within_budget_and_never_worse_than_its_seeds():
    p = Counted()
    seeds = NearTarget().candidates(p, 8, np.random.default_rng(7))
    a = optimize("hybrid", p, 20, 30, seed=7, seeding=SEEDING)
    b = optimize("hybrid", Counted(), 20, 30, seed=7, seeding=SEEDING)
    c = optimize("hybrid", Counted(), 20, 30, seed=8, seeding=SEEDING)
    assert np.array_equal(a.best_x, b.best_x) and np.array_equal(a.history, b.history)
    assert not np.array_equal(a.best_x, c.best_x)
    assert a.evaluations <= 20 * 31
    assert a.best_cost <= p.evaluate(seeds).min()
    assert np.all(np.diff(a.history) <= 0) and a.history[-1] == a.best_cost


def test_hybrid_refuses_bad_parameters():
    with pytest.raises(ValueError):
        make_algorithm("hybrid", time_budget_s=0.0)
    with pytest.raises(ValueError):
        make_algorithm("hybrid", seed_share=1.0)


def test_exact_tests_agree_with_the_sampled_validity(make_scenario):
    s = load_scenario(make_scenario())
    problem = PathProblem(s)
    tests = exact_tests(problem)
    assert tests is not None
    point, motion = tests
    rng = np.random.default_rng(0)
    x_min, x_max, y_min, y_max = s.area
    lo = np.array([x_min - 5, y_min - 5, 90.0])
    hi = np.array([x_max + 5, y_max + 5, 210.0])
    P = lo + rng.random((400, 3)) * (hi - lo)
    assert [point(*p) for p in P] == list(problem.is_valid(P))
    for a, b in lo + rng.random((200, 2, 3)) * (hi - lo):
        if motion(*a, *b):  # exact valid => every sample valid
            assert problem.is_valid(densify(np.stack([a, b]), 0.5)).all()


def test_mid_band_sets_every_interior_height(make_scenario):
    problem = PathProblem(load_scenario(make_scenario()))
    X = problem.lower + np.random.default_rng(1).random((3, problem.lower.size)) * (problem.upper - problem.lower)
    W = problem.encoding.decode(with_mid_band(problem, X))
    assert np.all(W[:, 1:-1, 2] == problem.scenario.limits.h_mid_m)
    np.testing.assert_allclose(W[:, 1:-1, :2], problem.encoding.decode(X)[:, 1:-1, :2])


def test_time_budget_needs_the_hybrid(make_scenario):
    s = load_scenario(make_scenario())
    with pytest.raises(InputError, match="time_budget_s"):
        plan_path(s, algorithm="rwoa", pop_size=10, iters=2, time_budget_s=0.5)
    out = plan_path(s, algorithm="hybrid", time_budget_s=0.2)
    assert out.algorithm == "hybrid" and out.cost.feasible


def test_hybrid_plan_on_a_paper_map_beats_its_seeds_and_passes_every_limit(paper_dem):
    s = load_scenario(REPO / "missions/paper/map1.toml", dem=paper_dem)
    problem = PathProblem(s)
    seeds = seed_candidates(problem, 8, np.random.default_rng(3))
    res = optimize("hybrid", problem, 50, 40, seed=3, seeding=PLAN_SEEDING)  # a small budget: 2,050 evaluations
    assert res.best_cost <= problem.evaluate(seeds).min()
    W = problem.encoding.decode(res.best_x)
    assert check_path(s, W) == [] and math.isfinite(float(problem.breakdown(res.best_x).total))


def test_plan_seeding_leaves_rwoa_populations_unchanged(make_scenario):
    """R*WOA draws the same population from PLAN_SEEDING as from the pipeline's PATH_SEEDING."""
    from gcs_planner.planning.problem import PATH_SEEDING

    problem = PathProblem(load_scenario(make_scenario()))
    a = PLAN_SEEDING.for_init("rrt").sample(problem, 12, np.random.default_rng(5))
    b = PATH_SEEDING.for_init("rrt").sample(problem, 12, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)


def test_cli_time_budget_errors_name_the_flag(tmp_path):
    import subprocess
    import sys

    for extra in (["--algo", "rwoa", "--time-budget", "1"], ["--time-budget", "0"]):
        r = subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "plan", "--out", str(tmp_path / "o"), *extra],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and "--time-budget" in r.stderr, r.stderr
        assert not (tmp_path / "o").exists()


def test_seeding_out_of_time_starts_from_the_straight_line(make_scenario):
    """With its deadline past, seeding plans no RRT* path and offers the straight line, at the
    band's middle and at its top, instead of random points."""
    import time

    from gcs_planner.planning.hybrid import straight_candidates

    problem = PathProblem(load_scenario(make_scenario()))
    X = seed_candidates(problem, 8, np.random.default_rng(0), deadline=time.perf_counter() - 1.0)
    np.testing.assert_array_equal(X, straight_candidates(problem))
    W = problem.encoding.decode(X)
    s = problem.scenario
    line = s.start[:2] + np.linspace(0, 1, s.n_waypoints + 2)[:, None] * (s.goal[:2] - s.start[:2])
    np.testing.assert_allclose(W[:, :, :2], np.stack([line, line]))
    assert W[0, 1:-1, 2].tolist() == [s.limits.h_mid_m] * s.n_waypoints
    # the top of the band less the gate's height margin, so the mission's float32 altitude and
    # the terrain under its stored position keep it inside the band (jb_nofly_narrow at 0.5 s)
    assert W[1, 1:-1, 2].tolist() == [s.limits.h_max_m - 0.01] * s.n_waypoints
    assert problem.rrt_stats.plans == 0


def terrain_wall_scenario(make_scenario):
    """A terrain wall across the route, 500 m high, where the band allows at most 200 m above the
    ground on either side: no route can pass it, at any budget."""
    terrain = np.zeros((301, 301))
    terrain[:, 150] = 500.0

    def edit(d):
        d["route"] = {"start": [10.0, 150.0, 150.0], "goal": [290.0, 150.0, 150.0], "interior_waypoints": 4}
        d["limits"]["terrain_clearance_m"] = 10.0
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}

    return make_scenario(terrain=terrain, edit=edit)


def test_no_flyable_route_is_a_typed_reason(make_scenario):
    """A terrain wall higher than the band allows: no route can pass, at any budget; the outcome
    says why in the sentence `plan` prints, with the worst limits of the best route found."""
    out = plan_path(load_scenario(terrain_wall_scenario(make_scenario)), time_budget_s=0.3)
    assert out.violations and out.no_route is not None
    assert out.no_route.violations == tuple(out.violations) and out.no_route.found_way_round
    message = out.no_route.message
    # the wall's doing: a leg through it, or (a waypoint set on its top, where the band lets it fly) a climb
    # or descent over the limit; which comes first, and what else, depends on how far the search got in 0.3 s
    assert {"terrain", "climb"} & {str(v.kind) for v in out.violations}
    assert message.startswith(f"no flyable route found in 0.3 s: {out.violations[0].message}")
    assert message.endswith(f"(and {len(out.violations) - 1} more)") or len(out.violations) == 1
    t = out.timings_s
    assert set(t) == {"setup", "rrt_init", "optimise", "check", "total"}
    assert t["setup"] + t["rrt_init"] + t["optimise"] + t["check"] == pytest.approx(t["total"], abs=1e-9)
    fine = plan_path(load_scenario(make_scenario()), time_budget_s=0.3)
    assert fine.violations == [] and fine.no_route is None


def test_plan_with_a_time_budget_and_no_flyable_route_says_so_and_writes_nothing(make_scenario, tmp_path):
    """`plan --time-budget` on a route no budget can make flyable (a terrain wall above the band):
    exit 1 with the planner's reason and the override, nothing written; with --force the files
    are written and the exit is still 1."""
    import subprocess
    import sys

    scenario = terrain_wall_scenario(make_scenario)
    out = tmp_path / "o"

    def plan(*extra):
        return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "plan", str(scenario), "--out", str(out),
                               "--time-budget", "0.3", *extra], capture_output=True, text=True, timeout=300)

    r = plan()
    assert r.returncode == 1, r.stderr
    line = r.stderr.strip()
    assert "Traceback" not in r.stderr and line.startswith("gcs-planner: error: no flyable route found in 0.3 s: "), line
    assert line.endswith("; no files written (--force writes them anyway)"), line
    assert not out.exists()
    forced = plan("--force")
    assert forced.returncode == 1 and (out / "mission.waypoints").is_file(), forced.stderr


def test_the_grid_seed_finds_the_one_gap_in_a_wall(make_scenario):
    """A wall of threats across the whole area with one gap far from the straight line: the grid
    route goes through the gap (every vertex and chord clear of the keep-outs), where the straight
    line crosses the wall."""
    from gcs_planner.cost.geometry import segment_distances
    from gcs_planner.planning.grid_seed import grid_candidates, grid_route, spread

    def edit(d):
        d["route"] = {"start": [150.0, 20.0, 150.0], "goal": [150.0, 280.0, 150.0], "interior_waypoints": 6}
        # discs of R = 10 every 20 m along y = 150, except around x = 250: the gap
        d["threats"] = [{"center": [float(x), 150.0, 0.0], "radius_m": 10.0} for x in range(0, 301, 20) if abs(x - 250) > 15]

    problem = PathProblem(load_scenario(make_scenario(edit=edit)))
    route = grid_route(problem)
    assert route is not None and np.array_equal(route[0], problem.scenario.start[:2])
    crossing = route[np.argmin(np.abs(route[:, 1] - 150.0))]
    assert abs(crossing[0] - 250.0) < 20.0  # through the gap, 100 m off the line
    W = np.column_stack([route, np.full(len(route), 150.0)])
    keep_out = problem.scenario.threats.radii + problem.scenario.limits.drone_size_m
    assert (segment_distances(W, problem.scenario.threats.centers) > keep_out).all()
    X = grid_candidates(problem)
    assert X.shape == (2, 18) and problem.breakdown(X).feasible.all()
    # spread: corners kept, the other waypoints shared out over the legs by length
    pts = spread(np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 10.0]]), 4)
    np.testing.assert_allclose(pts, [[0, 0], [10, 0], [20, 0], [30, 0], [30, 5], [30, 10]])


def test_grid_corners_are_rounded_under_the_turn_limit():
    """A right angle becomes three equal chords of a circular arc tangent to both legs, cut 5 m
    inside the corner: turns of 15, 30, 30, 15 degrees (worked by hand: r = 5 / (sqrt 2 - 1))."""
    from gcs_planner.planning.grid_seed import round_corners

    R = round_corners(np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]]), 5.0)
    r = 5.0 / (np.sqrt(2.0) - 1.0)
    assert len(R) == 6
    np.testing.assert_allclose(R[1], [100.0 - r, 0.0])
    np.testing.assert_allclose(R[-2], [100.0, r])
    heading = np.degrees(np.arctan2(*np.diff(R, axis=0).T[::-1]))
    np.testing.assert_allclose(np.diff(heading), [15.0, 30.0, 30.0, 15.0])
    # the middle chord crosses the bisector 5 m inside the corner plus its sagitta r (1 - cos 15 deg)
    assert np.hypot(*(R[2:4].mean(axis=0) - [100.0, 0.0])) == pytest.approx(5.0 + r * (1 - np.cos(np.radians(15.0))))
    straight = np.array([[0.0, 0.0], [50.0, 10.0], [100.0, 0.0]])  # 22.6 deg: left alone
    np.testing.assert_array_equal(round_corners(straight, 5.0), straight)
