"""How the default planner scales (issue 25, item 6): time and peak memory against route length,
threat count and waypoint count, one fresh process per point.

    python -m benchmarks.bench_scaling                      # every axis, ~5-10 min on 2 loaded cores
    python -m benchmarks.bench_scaling --axes threats --repeats 3

Every point is a WGS84 scenario on the suite's synthetic DEM (130 km × 50 km, 100 m cells,
`benchmarks/scenarios`), written to a temporary folder and planned by a fresh
`python -m benchmarks.bench_scaling --point FILE` process: scenario loaded (timed), one
untimed evaluation (numba's start-up), then `plan_path` at the scenario's default budget
(500 × 201 evaluations), seed 1. Reported: the plan's wall time and its phases (RRT* seeding,
optimisation, check), its CPU time (all threads; on a loaded machine the wall time measures the
load, the CPU time much less so), whether the route passes the gate (`bench_quality.gate`), and the
process's peak resident memory (`ru_maxrss`) before planning and after, so the planning's own
growth shows beside the interpreter's, numba's and the DEM's.

Axes (all 45° turn and climb, band 60-200 m, 30 m clearance):

* length: 5, 20, 50, 100 km west to east, 6 threats per 10 km near the line, 20 waypoints;
* threats: 50 km, 4, 30, 300 or 3,000 threats (R 150-300 m, 150 m apart) over the whole area, 20 waypoints;
* waypoints: 50 km, 30 threats near the line, 5, 10, 20, 40 and 80 interior waypoints;
* suite: `syn_long115_t300` (115 km, 300 threats, 40 waypoints; the issue's 10 s target).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
AXES = ("length", "threats", "waypoints", "suite")


def _spec(name: str, length_km: float, threats: str, count: int, waypoints: int):
    from .scenarios import ensure_dem
    from .scenarios.generate import SYN_CELL, SYN_COLS, SYN_FRAME, SYN_ROWS, Spec, threats_near_line, threats_uniform

    x0, y = 12_000.0, 25_000.0
    start, goal = (x0, y), (x0 + length_km * 1000.0, y)
    box = (2000.0, SYN_COLS * SYN_CELL - 2000.0, 2000.0, SYN_ROWS * SYN_CELL - 2000.0)
    rng = np.random.default_rng(count * 1000 + int(length_km))
    if threats == "line":
        placed = threats_near_line(rng, start, goal, count, (300.0, 700.0), 2500.0, 300.0, box)
    else:
        placed = threats_uniform(rng, count, (150.0, 300.0), 150.0, box, [start, goal])
    return Spec(name, f"bench_scaling: {length_km:g} km, {count} threats, {waypoints} waypoints",
                str(ensure_dem()), SYN_FRAME, start, goal, waypoints, None, placed)


def points(axes: list[str]) -> list[tuple[str, str, object]]:
    """(axis, label, Spec or suite name) for every point of the chosen axes."""
    out: list[tuple[str, str, object]] = []
    if "length" in axes:
        out += [("length", f"{km} km", _spec(f"len{km}", km, "line", max(3, round(0.6 * km)), 20)) for km in (5, 20, 50, 100)]
    if "threats" in axes:
        out += [("threats", f"{k} threats", _spec(f"thr{k}", 50, "uniform", k, 20)) for k in (4, 30, 300, 3000)]
    if "waypoints" in axes:
        out += [("waypoints", f"{n} waypoints", _spec(f"wp{n}", 50, "line", 30, n)) for n in (5, 10, 20, 40, 80)]
    if "suite" in axes:
        out.append(("suite", "syn_long115_t300", "syn_long115_t300"))
    return out


def measure_point(scenario_file: str) -> dict:
    """Runs in the fresh process: load, warm up, plan, judge; the figures as a dict."""
    from benchmarks.bench_quality import gate
    from gcs_planner.planning.pipeline import plan_path
    from gcs_planner.planning.problem import PathProblem
    from gcs_planner.world.loader import load_scenario

    def rss_mb() -> float:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0

    start = time.perf_counter()
    scenario = load_scenario(scenario_file)
    load_s = time.perf_counter() - start
    problem = PathProblem(scenario)
    problem.evaluate(problem.lower[None])  # numba's start-up: no planner's time
    before = rss_mb()
    start, cpu = time.perf_counter(), time.process_time()
    outcome = plan_path(scenario)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    W = outcome.waypoints
    return {"load_s": load_s, "plan_s": wall, "cpu_s": cpu, "rrt_s": outcome.timings_s.get("rrt_init", float("nan")),
            "optimise_s": outcome.timings_s.get("optimise", float("nan")), "passes": not gate(scenario, W),
            "cost": float(outcome.cost.total), "rss_before_mb": before, "rss_peak_mb": rss_mb(),
            "threats": int(len(scenario.threats.radii)), "waypoints": int(scenario.n_waypoints),
            "straight_km": float(np.hypot(*(scenario.goal[:2] - scenario.start[:2])) / 1000.0)}


def run_point(scenario_file: Path) -> dict:
    proc = subprocess.run([sys.executable, "-m", "benchmarks.bench_scaling", "--point", str(scenario_file)],
                          cwd=REPO, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(REPO)})
    if proc.returncode != 0:
        raise RuntimeError(f"{scenario_file.name}: {proc.stderr.strip().splitlines()[-1]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--axes", default=",".join(AXES), help=f"comma-separated, from {', '.join(AXES)}")
    parser.add_argument("--repeats", type=int, default=1, help="fresh processes per point (the median is shown)")
    parser.add_argument("--point", help=argparse.SUPPRESS)  # the fresh process's own entry
    args = parser.parse_args(argv)
    if args.point:
        print(json.dumps(measure_point(args.point)))
        return
    from .machine import describe
    from .scenarios import SUITE, ensure_dem
    from .scenarios.generate import toml_text

    ensure_dem()
    print(describe())
    print(f"default planner, default budget (500 × 201 evaluations), seed 1; median of {args.repeats} fresh process(es)\n")
    print("| axis | point | straight km | threats | waypoints | load (s) | plan (s) | plan CPU (s) | RRT* (s) | "
          "optimise (s) | passes | cost | RSS before plan (MB) | RSS peak (MB) | load avg |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for axis, label, what in points([a.strip() for a in args.axes.split(",") if a.strip()]):
            if isinstance(what, str):
                path = SUITE[what]
            else:
                path = Path(tmp) / f"{what.name}.toml"
                path.write_text(toml_text(what), encoding="utf-8")
            load_avg = os.getloadavg()[0]
            runs = [run_point(path) for _ in range(args.repeats)]
            med = {k: statistics.median(r[k] for r in runs) for k in ("load_s", "plan_s", "cpu_s", "rrt_s", "optimise_s",
                                                                      "rss_before_mb", "rss_peak_mb", "cost")}
            r0 = runs[0]
            passed = sum(r["passes"] for r in runs)
            print(f"| {axis} | {label} | {r0['straight_km']:.0f} | {r0['threats']} | {r0['waypoints']} | "
                  f"{med['load_s']:.2f} | **{med['plan_s']:.2f}** | {med['cpu_s']:.2f} | {med['rrt_s']:.2f} | {med['optimise_s']:.2f} | "
                  f"{passed}/{len(runs)} | {med['cost']:,.0f} | {med['rss_before_mb']:.0f} | {med['rss_peak_mb']:.0f} | "
                  f"{load_avg:.1f} |", flush=True)
    print(f"\nload average after: {', '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
