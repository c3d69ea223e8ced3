"""The paper's Table 5: the four DEM maps × GA, WOA, HHO, R*WOA × seeded runs.

Runs go through `experiments` (stacked, process pool or Dask; run i uses seed base + i). The
optimisers minimise the penalised ordering; the table reports what the paper reports, the
**paper cost F of each run's best path** (+inf when that path is infeasible), and adds what
the paper leaves out: the share of runs whose best path is feasible in the paper's sense and
the share that also passes every hard limit of `checks`, and the median wall time per run.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..checks.path import check_path
from ..fsutil import atomic_directory
from ..planning.hybrid import PLAN_SEEDING
from ..planning.problem import PathProblem
from ..world.loader import load_scenario
from .campaign import (DISPLAY, ProblemSpec, RunRecord, Summary, make_jobs, mean_convergence, rows_markdown,
                       run_campaign, runs_csv, summarize, write_settings)

PAPER_MAPS = Path(__file__).resolve().parents[2] / "missions" / "paper"

# Table 5 of the paper (B, W, M, Std per map and algorithm), for side-by-side reporting.
PAPER_TABLE5: dict[str, dict[str, tuple[float, float, float, float]]] = {
    "Map1": {"ga": (5.44e3, 6.79e3, 6.18e3, 5.15e2), "woa": (6.03e3, 8.74e3, 7.24e3, 8.31e2),
             "hho": (5.64e3, 8.51e3, 6.60e3, 8.81e2), "rwoa": (4.96e3, 6.27e3, 5.61e3, 3.65e2)},
    "Map2": {"ga": (6.45e3, 7.08e3, 6.79e3, 2.08e2), "woa": (6.46e3, 8.78e3, 7.36e3, 7.39e2),
             "hho": (5.60e3, 8.79e3, 6.52e3, 9.74e2), "rwoa": (4.96e3, 1.15e4, 6.70e3, 1.80e3)},
    "Map3": {"ga": (7.32e3, 1.36e4, 9.59e3, 2.55e3), "woa": (5.93e3, 8.41e3, 7.25e3, 8.18e2),
             "hho": (5.19e3, 9.93e3, 7.05e3, 1.25e3), "rwoa": (5.27e3, 1.02e4, 6.59e3, 1.47e3)},
    "Map4": {"ga": (6.98e3, 1.40e4, 9.07e3, 2.56e3), "woa": (5.65e3, 8.25e3, 7.11e3, 8.92e2),
             "hho": (6.70e3, 8.79e3, 7.53e3, 7.12e2), "rwoa": (4.98e3, 6.46e3, 5.81e3, 5.03e2)},
}


def map_problem(scenario: str, dem: str | None = None, encoding: str | None = None,
                paper_objective: bool = False, kernel: str = "auto") -> PathProblem:
    """Module-level factory, so a `ProblemSpec` can travel to worker processes by name.

    `encoding` replaces the scenario's decision-vector encoding; `paper_objective` makes the
    optimisers minimise the paper's cost alone (no hard-limit penalties in the ordering).
    """
    s = load_scenario(scenario, dem=dem)
    if encoding is not None:
        s = replace(s, optimizer=replace(s.optimizer, encoding=encoding))
    if paper_objective:
        s = replace(s, cost=replace(s.cost, limits_in_objective=False))
    return PathProblem(s, kernel)


def map_specs(maps: Sequence[int], dem: str | None, encoding: str | None = None,
              paper_objective: bool = False, kernel: str = "auto") -> list[ProblemSpec]:
    return [ProblemSpec(f"Map{k}", map_problem, {"scenario": str(PAPER_MAPS / f"map{k}.toml"), "dem": dem,
                                                 "encoding": encoding, "paper_objective": paper_objective,
                                                 "kernel": kernel}, seeding=PLAN_SEEDING)  # also seeds the hybrid
            for k in maps]


@dataclass(frozen=True)
class MapRun:
    record: RunRecord  # best_cost replaced by the paper cost of the best path
    feasible: bool  # finite paper cost
    passes_limits: bool  # and no hard-limit violation


def build_problems(specs: Sequence[ProblemSpec]) -> dict[str, PathProblem]:
    """Each map's problem, built once in this process (a DEM load each) for scoring and pictures."""
    return {spec.name: spec.build(()) for spec in specs}  # type: ignore[misc]


def score_runs(records: Sequence[RunRecord], problems: dict[str, PathProblem]) -> list[MapRun]:
    """Re-score every run's best path with the paper's cost and the hard-limit checks."""
    out = []
    for r in records:
        problem = problems[r.problem]
        total = float(problem.breakdown(r.best_x).total)
        ok = math.isfinite(total) and not check_path(problem.scenario, problem.encoding.decode(r.best_x))
        out.append(MapRun(replace(r, best_cost=total), math.isfinite(total), ok))
    return out


def _fmt(value: float) -> str:
    return "—" if math.isnan(value) else ("inf" if math.isinf(value) else f"{value:.2E}")


def table5_rows(runs: Sequence[MapRun], algorithms: Sequence[str]) -> list[list[str]]:
    """Rows: map × (B, W, M, Std, paper B/W/M/Std, p, feasible %, limits %, t/run); columns: algorithms."""
    summaries: dict[tuple[str, str], Summary] = {(s.problem, s.algorithm): s for s in summarize([m.record for m in runs])}
    maps = list(dict.fromkeys(m.record.problem for m in runs))
    rows = [["Map", "Stat", *[DISPLAY.get(a, a) for a in algorithms]]]
    for problem in maps:
        def cell(algo: str, stat: str) -> str:
            s = summaries.get((problem, algo))
            mine = [m for m in runs if m.record.problem == problem and m.record.algorithm == algo]
            if s is None:
                return "—"
            paper = PAPER_TABLE5.get(problem, {}).get(algo)
            values = {
                "B": s.best, "W": s.worst, "M": s.mean, "Std": s.std, "p (vs R*WOA)": s.p_value,
                "paper B": paper[0] if paper else math.nan, "paper W": paper[1] if paper else math.nan,
                "paper M": paper[2] if paper else math.nan, "paper Std": paper[3] if paper else math.nan,
                "t/run (s)": s.median_wall_s,
            }
            if stat == "feasible %":
                return f"{100.0 * np.mean([m.feasible for m in mine]):.0f}"
            if stat == "limits %":
                return f"{100.0 * np.mean([m.passes_limits for m in mine]):.0f}"
            return _fmt(values[stat])

        for k, stat in enumerate(("B", "W", "M", "Std", "paper B", "paper W", "paper M", "paper Std",
                                  "p (vs R*WOA)", "feasible %", "limits %", "t/run (s)")):
            rows.append([problem if k == 0 else "", stat, *[cell(a, stat) for a in algorithms]])
    return rows


def rows_csv(rows: list[list[str]]) -> str:
    import csv
    import io

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    filled, current = [], ""
    for r in rows:
        current = r[0] or current
        filled.append([current, *r[1:]])
    writer.writerows(filled)
    return buf.getvalue()


def best_paths(runs: Sequence[MapRun], problems: dict[str, PathProblem]) -> dict[str, dict[str, np.ndarray]]:
    """Per map, the best (lowest paper cost) path of each algorithm, decoded to waypoints."""
    out: dict[str, dict[str, np.ndarray]] = {}
    for m in sorted(runs, key=lambda m: m.record.best_cost):
        per_map = out.setdefault(m.record.problem, {})
        label = DISPLAY.get(m.record.algorithm, m.record.algorithm)
        if label not in per_map and m.feasible:
            per_map[label] = problems[m.record.problem].encoding.decode(m.record.best_x)
    return out


@dataclass(frozen=True)
class MapsCampaign:
    """What `run_maps_campaign` measured: Table 5's rows and how long the runs took."""

    rows: list[list[str]]
    runs_total: int
    wall_s: float


def run_maps_campaign(algorithms: Sequence[str], maps: Sequence[int], out: str | Path, *, dem: str | None,
                      runs: int, pop_size: int, iters: int, base_seed: int, stack: int, workers: int = 1,
                      scheduler: str | None = None, encoding: str | None = None, paper_objective: bool = False,
                      kernel: str = "auto", settings: Mapping[str, Any] | None = None,
                      quiet: bool = False) -> MapsCampaign:
    """Table 5 into `out` (atomically): tables, every run, convergence curves and best-path pictures."""
    from ..plots.convergence import plot_convergence  # matplotlib only when a campaign runs
    from ..plots.scene import plot_3d, plot_top
    from ..view.campaign import write_maps_pages

    specs = map_specs(maps, dem, encoding, paper_objective, kernel)
    problems = build_problems(specs)  # fails fast, in this process, on a missing DEM or a bad scenario
    jobs = make_jobs(list(algorithms), specs, runs, pop_size, iters, base_seed, stack)
    start = time.perf_counter()
    records = run_campaign(jobs, workers=workers, scheduler=scheduler, desc="bench maps", quiet=quiet)
    elapsed = time.perf_counter() - start
    scored = score_runs(records, problems)
    rows = table5_rows(scored, algorithms)
    curves = mean_convergence(records)
    paths = best_paths(scored, problems)
    with atomic_directory(out) as stage:
        (stage / "table5.md").write_text(rows_markdown(rows))
        (stage / "table5.csv").write_text(rows_csv(rows))
        (stage / "table5_runs.csv").write_text(runs_csv([m.record for m in scored]))
        for spec in specs:
            name = spec.name
            lines = {DISPLAY.get(a, a): curves[(name, a)] for a in algorithms if (name, a) in curves}
            plot_convergence(lines, stage / f"convergence_{name}.png", title=f"{name}: mean best cost over runs",
                             ylabel="mean best cost (penalised while infeasible)")
            scenario = problems[name].scenario
            plot_3d(scenario, paths.get(name, {}), stage / f"view3d_{name}.png", title=f"{name}: best path per algorithm")
            plot_top(scenario, paths.get(name, {}), stage / f"topview_{name}.png", title=f"{name}: best path per algorithm")
        write_settings(stage, settings or {}, elapsed, len(records))
        write_maps_pages(stage, rows_markdown(rows), {s.name: problems[s.name].scenario for s in specs}, paths,
                         {s.name: {DISPLAY.get(a, a): curves[(s.name, a)] for a in algorithms if (s.name, a) in curves}
                          for s in specs}, settings or {})
    return MapsCampaign(rows, len(records), elapsed)
