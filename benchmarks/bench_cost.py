"""Cost-model speed on the paper's map 4 (issue 6, items a and e) and the kernel's compile time.

    python -m benchmarks.bench_cost            # from the repo root

(a) path evaluations per second, with and without leg terrain checks, for both kernels, on two
populations: the RRT*-seeded one the optimiser starts from (paths ~1 km long, 12 points) and
uniform samples of the decision box (zigzags, the worst case for leg sampling); batches of 500
(one plan iteration) and 5,000 (a stack of 10 runs, as `bench maps` evaluates).
(e) the same R*WOA run at the paper's budget with the objective called on one path at a time,
as libraries such as mealpy do, against the batched objective: wall time ratio and results.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gcs_planner.optim import Result, optimize
from gcs_planner.planning.problem import PATH_SEEDING, PathProblem
from gcs_planner.world.scenario import Scenario
from gcs_planner.world.loader import load_scenario

from .machine import describe, median_seconds, repeats_and_seed_main

REPO = Path(__file__).resolve().parents[1]
MAP4 = REPO / "missions" / "paper" / "map4.toml"


def with_leg_check(scenario: Scenario, on: bool) -> Scenario:
    return dataclasses.replace(scenario, cost=dataclasses.replace(scenario.cost, leg_terrain_check=on))


def populations(problem: PathProblem, size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Decision vectors: RRT*-seeded (what R*WOA evaluates first) and uniform in the box."""
    rrt = problem.rrt_population(500, rng)
    rrt = rrt[np.arange(size) % len(rrt)]
    uniform = problem.lower + rng.random((size, problem.lower.size)) * (problem.upper - problem.lower)
    return {"rrt": rrt, "uniform": uniform}


def throughput(scenario: Scenario, repeats: int) -> list[tuple[str, str, int, bool, float]]:
    """(kernel, population, batch, leg check, paths/s) for every combination."""
    rows = []
    rng = np.random.default_rng(0)
    base = PathProblem(scenario)
    pops = populations(base, 5000, rng)
    for leg in (False, True):
        for kernel in ("numpy", "numba"):
            model = PathProblem(with_leg_check(scenario, leg), kernel).model
            for name, X in pops.items():
                for batch in (500, 5000):
                    W = base.encoding.decode(X[:batch])
                    reps = repeats if kernel == "numba" or not leg else 1
                    rows.append((kernel, name, batch, leg, batch / median_seconds(lambda: model.evaluate(W), reps)))
    return rows


def population_500(scenario: Scenario, repeats: int) -> list[tuple[str, float]]:
    """Paths/s of `CostModel.evaluate` (kernel, arguments, assembly) and of the kernel call alone."""
    from gcs_planner.cost import kernels

    problem = PathProblem(scenario, "numba")
    W = problem.encoding.decode(problem.rrt_population(500, np.random.default_rng(0)))
    model = problem.model
    calls = {"CostModel.evaluate (what the optimisers call)": lambda: model.evaluate(W),
             "kernels.numba_cost_terms (the compiled kernel's call)": lambda: kernels.numba_cost_terms(W, model._numba_inputs)}
    best: dict[str, list[float]] = {k: [] for k in calls}
    for call in calls.values():
        call()
    for _ in range(repeats):
        for label, call in calls.items():  # interleaved, so a burst of load hits both alike
            block = []
            for _ in range(50):
                start = time.perf_counter()
                call()
                block.append(time.perf_counter() - start)
            best[label].append(min(block))
    return [(label, W.shape[0] / statistics.median(t)) for label, t in best.items()]


class OneAtATime(PathProblem):
    """The same problem, its objective called on one decision vector at a time (mealpy style)."""

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X)
        flat = X.reshape(-1, X.shape[-1])
        out = np.array([float(self.model.evaluate(self.encoding.decode(x)).penalised) for x in flat])
        return out.reshape(X.shape[:-1])


def per_individual(scenario: Scenario, pop: int, iters: int, seed: int) -> dict[str, tuple[float, Result]]:
    """Optimisation wall time (RRT* excluded) and result: batched vs one path at a time."""
    out = {}
    for label, cls, kernel in (("batched, numba kernel", PathProblem, "numba"),
                               ("batched, numpy kernel", PathProblem, "numpy"),
                               ("one at a time, numpy", OneAtATime, "numpy")):
        problem = cls(scenario, kernel)
        start = time.perf_counter()
        result = optimize("rwoa", problem, pop, iters, seed=seed, seeding=PATH_SEEDING)
        out[label] = (time.perf_counter() - start - problem.rrt_time_s, result)
    return out


COMPILE_SNIPPET = """
import time
t0 = time.perf_counter()
import numpy as np
from gcs_planner.planning.problem import PathProblem
from gcs_planner.world.loader import load_scenario
p = PathProblem(load_scenario({path!r}), "numba")
X = np.zeros((2, p.lower.size))
t1 = time.perf_counter()
p.evaluate(X)
print(time.perf_counter() - t1)
"""


def compile_seconds() -> tuple[float, float]:
    """First evaluation in a fresh process: with an empty numba cache (compile), then warm (load)."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        code = COMPILE_SNIPPET.format(path=str(MAP4))
        runs = [float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                     check=True, cwd=REPO).stdout.split()[-1]) for _ in range(2)]
    return runs[0], runs[1]


def main(argv: list[str] | None = None) -> None:
    repeats_and_seed_main(__doc__, report, 7, argv)


def report(repeats: int, seed: int) -> None:
    print(describe())
    scenario = load_scenario(MAP4)
    cold, warm = compile_seconds()
    print(f"\nnumba kernel, first evaluation in a fresh process: {cold:.2f} s with an empty cache (compile), "
          f"{warm:.2f} s with the cache (load)")
    print(f"\n(a) cost model on map 4 ({scenario.n_waypoints + 2} points per path, {len(scenario.threats)} threats), "
          f"median of {repeats}")
    print(f"{'kernel':7s} {'population':10s} {'batch':>6s} {'leg check':>9s} {'paths/s':>12s}")
    for kernel, name, batch, leg, rate in throughput(scenario, repeats):
        print(f"{kernel:7s} {name:10s} {batch:6d} {'on' if leg else 'off':>9s} {rate:12,.0f}")
    print(f"\none 500-path RRT* population (a plan's iteration), numba, no leg check, median of {repeats} "
          f"blocks of 50 calls, each block's fastest (the machine's noise lengthens calls, never shortens them):")
    for label, rate in population_500(scenario, repeats):
        print(f"  {label:58s} {rate:12,.0f} paths/s")
    print("\n(e) R*WOA on map 4, pop 500, 200 iterations, seed {}: optimisation wall time (RRT* excluded)".format(seed))
    timings = per_individual(scenario, 500, 200, seed)
    loop, ref = timings["one at a time, numpy"]
    for label, (wall, result) in timings.items():
        dx = float(np.abs(result.best_x - ref.best_x).max())
        dh = float(np.abs(result.history - ref.history).max())
        print(f"  {label:24s} {wall:8.2f} s  loop / this = {loop / wall:6.1f}x  best {result.best_cost:.6f}  "
              f"vs loop: max |dx| {dx:.1e}, max |d history| {dh:.1e}")


if __name__ == "__main__":
    main()
