"""Flyable at any budget? The default planner and the flyable OMPL anchor on the suite (issue 25).

    python -m benchmarks.bench_quality                       # the full run, writes docs/results-quality.md
    python -m benchmarks.bench_quality --scenarios jb_wall_gap --seeds 2 --budgets 0.5,default --no-anchor --out -
    python -m benchmarks.bench_quality --section "main" a.json b.json --section "after" c.json \\
        --notes benchmarks/results_quality_notes.md                  # render earlier runs only

For every scenario of `benchmarks/scenarios/` and every seed, in one process per scenario:

* ``hybrid@S``: the default planner with `plan_path(..., time_budget_s=S)` (`plan --time-budget S`);
* ``hybrid@default``: the default planner at its default (evaluation) budget;
* ``<planner>@S``: the flyable OMPL anchor (`planning.ompl_anchor`), RRT*, InformedRRT*, SORRT*
  and BIT* at the same wall times (AIT* is compiled into OMPL 2.0.1 but has no Python binding;
  AORRTC has one, and crashed), one anytime run per seed answering every budget.

A route *passes* when `gcs-planner check` would accept it both ways: `check_path` finds no
violation and the mission gate `check_mission` on `path_to_mission` (what `plan` writes,
relative altitudes, a landing) finds none. Cost is the scenario's cost F of passing routes.
Wall time is what the user waits from the scenario loaded to the route returned (RRT* seeding
included; for the anchor, OMPL's set-up, planning and post-processing), measured in the worker
after one untimed evaluation (numba's start-up is no planner's time).

Budgets are wall times, so the figures depend on the machine's load: the table heads give the
1-minute load average before and after. With ``--workers 2`` two scenarios plan at once, which
on two shared cores halves what each budget buys; the default is one worker.
Every run is also written as JSON (``--json``) so that runs on different commits can be
rendered side by side (``--section``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from multiprocessing import get_context
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
BUDGETS = ("0.5", "1", "2", "5", "default")
ANCHOR_PLANNERS = ("rrtstar", "irrt", "sorrt", "bitstar")
DEFAULT_OUT = REPO / "docs" / "results-quality.md"


@dataclass(frozen=True)
class Run:
    """One planned route, judged."""

    scenario: str
    planner: str  # "hybrid" or an anchor planner's name
    budget: str  # seconds as written ("0.5") or "default"
    seed: int
    found: bool  # a route came back (the anchor, or a planner that says "no flyable route", may return none)
    passes: bool  # check_path and the mission gate both accept it
    cost: float  # cost F of the route (inf when none)
    wall_s: float
    waypoints: int  # interior waypoints of the route (0 when none)
    broken: tuple[str, ...]  # violation kinds, path and mission together, when it does not pass
    load_1min: float  # the load average when the run started


def gate(scenario, W: np.ndarray) -> list[str]:
    """The kinds of every hard-limit violation `gcs-planner check` reports for route W, as a path
    and as the mission `plan` would write for it; empty when both accept it."""
    from gcs_planner.checks.mission import check_mission
    from gcs_planner.checks.path import check_path
    from gcs_planner.mission.build import path_to_mission

    kinds = [str(v.kind) for v in check_path(scenario, W)]
    kinds += [str(v.kind) for v in check_mission(path_to_mission(scenario, W), scenario=scenario).violations]
    return kinds


def judged(scenario, name: str, planner: str, budget: str, seed: int, W: np.ndarray | None, wall_s: float,
           load: float) -> Run:
    from gcs_planner.cost.model import CostModel

    if W is None:
        return Run(name, planner, budget, seed, False, False, math.inf, wall_s, 0, (), load)
    broken = gate(scenario, W)
    cost = float(CostModel.from_scenario(scenario).evaluate(W).total)
    return Run(name, planner, budget, seed, True, not broken, cost, wall_s, len(W) - 2, tuple(sorted(set(broken))), load)


def hybrid_route(scenario, budget: str, seed: int) -> np.ndarray | None:
    """The default planner's route as `plan` would get it; None where the planner says it found no
    flyable route (`PlanOutcome.no_route`, where the planner has it: `plan` then exits 1 with the reason)."""
    from gcs_planner.planning.pipeline import plan_path

    outcome = plan_path(scenario, seed=seed, time_budget_s=None if budget == "default" else float(budget))
    return None if getattr(outcome, "no_route", None) is not None else outcome.waypoints


def run_scenario(name: str, seeds: list[int], budgets: list[str], anchors: list[str],
                 anchor_budgets: list[float]) -> list[Run]:
    """Every planner at every budget and seed on one scenario, interleaved seed by seed so that a
    change in the machine's load falls on all of them alike."""
    from benchmarks.scenarios import load
    from gcs_planner.planning.problem import PathProblem

    scenario = load(name)
    problem = PathProblem(scenario)
    problem.evaluate(problem.lower[None])  # numba's first call: not any planner's time
    runs: list[Run] = []
    for seed in seeds:
        for budget in budgets:
            load_now = os.getloadavg()[0]
            start = time.perf_counter()
            W = hybrid_route(scenario, budget, seed)
            runs.append(judged(scenario, name, "hybrid", budget, seed, W, time.perf_counter() - start, load_now))
        for planner in anchors:
            from gcs_planner.planning.ompl_anchor import anytime_routes

            load_now = os.getloadavg()[0]
            for route in anytime_routes(scenario, planner, seed, anchor_budgets):
                runs.append(judged(scenario, name, planner, f"{route.budget_s:g}", seed, route.waypoints, route.wall_s,
                                   load_now))
    return runs


# ----- the report -------------------------------------------------------------------------

def _fmt_cost(values: list[float]) -> str:
    return f"{statistics.mean(values):,.0f}" if values else "—"


def _spread(values: list[float]) -> str:
    if not values:
        return "—"
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"±{sd:,.0f} ({min(values):,.0f}–{max(values):,.0f})"


def _budget_key(budget: str) -> float:
    return math.inf if budget == "default" else float(budget)


def table_rows(runs: list[Run]) -> list[str]:
    """One row per scenario, planner and budget."""
    groups: dict[tuple[str, str, str], list[Run]] = {}
    for r in runs:
        groups.setdefault((r.scenario, r.planner, r.budget), []).append(r)
    order = {p: i for i, p in enumerate(("hybrid",) + ANCHOR_PLANNERS)}
    rows = []
    for (scen, planner, budget), group in sorted(groups.items(), key=lambda kv: (kv[0][0], _budget_key(kv[0][2]),
                                                                                 order.get(kv[0][1], 99))):
        passing = [r.cost for r in group if r.passes]
        walls = [r.wall_s for r in group]
        broken = Counter(k for r in group if r.found and not r.passes for k in r.broken)
        none = sum(not r.found for r in group)
        why = ", ".join(f"{k} {n}" for k, n in broken.most_common())
        if none:
            why = (why + ", " if why else "") + f"no route {none}"
        wps = statistics.mean(r.waypoints for r in group if r.found) if any(r.found for r in group) else 0
        rows.append(f"| {scen} | {planner} | {budget} | **{len(passing)}/{len(group)}** | {_fmt_cost(passing)} | "
                    f"{_spread(passing)} | {statistics.median(walls):.2f} | {max(walls):.2f} | {wps:.0f} | {why or '—'} |")
    return rows


def summary_rows(runs: list[Run]) -> list[str]:
    """Pass rate per planner and budget over the whole suite."""
    groups: dict[tuple[str, str], list[Run]] = {}
    for r in runs:
        groups.setdefault((r.planner, r.budget), []).append(r)
    rows = []
    for (planner, budget), group in sorted(groups.items(), key=lambda kv: (kv[0][0] != "hybrid", kv[0][0],
                                                                            _budget_key(kv[0][1]))):
        passed = sum(r.passes for r in group)
        over = [r.wall_s / float(budget) for r in group if budget != "default"]
        rows.append(f"| {planner} | {budget} | {passed}/{len(group)} ({100 * passed / len(group):.0f} %) | "
                    f"{statistics.median(r.wall_s for r in group):.2f} | {max(r.wall_s for r in group):.2f} | "
                    f"{f'{max(over):.2f}×' if over else '—'} | {statistics.median(r.load_1min for r in group):.1f} |")
    return rows


def comparison_rows(runs: list[Run]) -> list[str]:
    """Item 3's three questions per scenario and timed budget: does the hybrid pass at least as
    often as the best anchor planner, cost no more, and come within 1 % of its default budget?"""
    groups: dict[tuple[str, str, str], list[Run]] = {}
    for r in runs:
        groups.setdefault((r.scenario, r.planner, r.budget), []).append(r)

    def stats(group: list[Run]) -> tuple[float, float]:
        passing = [r.cost for r in group if r.passes]
        return len(passing) / len(group), statistics.mean(passing) if passing else math.inf

    rows = []
    for scen in sorted({r.scenario for r in runs}):
        default = groups.get((scen, "hybrid", "default"))
        ref = stats(default)[1] if default else math.inf
        budgets = sorted({r.budget for r in runs if r.scenario == scen and r.budget != "default"}, key=float)
        for budget in budgets:
            hybrid = groups.get((scen, "hybrid", budget))
            anchors = [(stats(g), p) for (s, p, b), g in groups.items() if s == scen and b == budget and p != "hybrid"]
            if not hybrid:
                continue
            (rate, mean) = stats(hybrid)
            gap = f"{100 * (mean / ref - 1):+.2f} %" if math.isfinite(mean) and math.isfinite(ref) else "—"
            if anchors:
                (a_rate, a_mean), a_name = max(anchors, key=lambda a: (a[0][0], -a[0][1]))
                best = f"{a_name} {100 * a_rate:.0f} %, {_fmt_cost([a_mean] if math.isfinite(a_mean) else [])}"
                verdict = "yes" if rate >= a_rate and mean <= a_mean else "no"
            else:
                best, verdict = "—", "—"
            rows.append(f"| {scen} | {budget} | {100 * rate:.0f} % | {_fmt_cost([mean] if math.isfinite(mean) else [])} | "
                        f"{gap} | {best} | {verdict} |")
    return rows


def commit_label() -> str:
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True).stdout.strip()

    dirty = " (with uncommitted changes)" if git("status", "--porcelain", "--untracked-files=no") else ""
    return f"`{git('rev-parse', '--short', 'HEAD')}` ({git('log', '-1', '--format=%s')[:90]}){dirty}"


HEADER = ["# Flyable at any budget: the suite's results (issue 25)", "",
          "Written by `python -m benchmarks.bench_quality` (the method is in its docstring; the scenarios in "
          "`benchmarks/scenarios/README.md`; the anchor in `gcs_planner/planning/ompl_anchor.py`). *Pass* = "
          "`gcs-planner check` accepts the route as a path and as the mission `plan` writes; cost = the scenario's "
          "cost F, of passing routes only (mean, then ± standard deviation and range); wall = seconds from the "
          "scenario loaded to the route returned, RRT\\* or OMPL set-up included; *broken* counts the violation "
          "kinds of the routes that failed the gate (a route may break several).", ""]


def render_section(title: str, meta: list[dict], runs: list[Run]) -> list[str]:
    lines = [f"## {title}", ""]
    for m in meta:
        lines += [f"- **Measured** {m['started']} on commit {m['commit']}: {m['machine']}; load average before "
                  f"{m['load_before']}, after {m['load_after']}; {m['elapsed_s']:.0f} s on {m['workers']} worker(s); "
                  f"seeds {m['seeds']}; command `{m['command']}`"]
    lines += ["", "### Over the suite", "",
              "| planner | budget (s) | pass | median wall (s) | max wall (s) | worst wall / budget | median load (1 min) |",
              "|---|---|---|---|---|---|---|", *summary_rows(runs), "",
              "### The hybrid against its default budget and the best anchor planner, per budget", "",
              "Gap = the hybrid's mean passing cost at this budget against its own at the default budget (item 3 asks "
              "≤ +1 % at 2 s); best anchor = the anchor planner with the highest pass rate (then the lowest mean) at "
              "this budget; *at or better* = the hybrid's pass rate ≥ and its mean ≤ that anchor's.", "",
              "| scenario | budget (s) | hybrid pass | hybrid mean | gap to default | best anchor (pass, mean) | at or better |",
              "|---|---|---|---|---|---|---|", *comparison_rows(runs), "",
              "### By scenario", "",
              "| scenario | planner | budget (s) | pass | mean cost | spread | median wall (s) | max wall (s) | waypoints | broken |",
              "|---|---|---|---|---|---|---|---|---|---|", *table_rows(runs), ""]
    return lines


def render(sections: list[tuple[str, list[dict], list[Run]]], notes: str = "") -> str:
    """The report: the header, the reader's notes (Markdown, written by hand), then each section."""
    return "\n".join(HEADER + ([notes.rstrip(), ""] if notes else []) + [line for s in sections for line in render_section(*s)])


def runs_json(meta: dict, runs: list[Run]) -> str:
    """The runs as JSON, one run a line (small enough to keep beside the report it renders into)."""
    body = ",\n".join(json.dumps(asdict(r)) for r in runs)
    return f'{{"meta": {json.dumps(meta)},\n"runs": [\n{body}\n]}}\n'


def load_json(paths: list[str]) -> tuple[list[dict], list[Run]]:
    meta, runs = [], []
    for p in paths:
        data = json.loads(Path(p).read_text(encoding="utf-8"))
        meta.append(data["meta"])
        runs += [Run(**{**r, "broken": tuple(r["broken"]), "cost": float(r["cost"])}) for r in data["runs"]]
    return meta, runs


def _write(path: str, text: str) -> None:
    if path == "-":
        print(text)
        return
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(target)


def main(argv: list[str] | None = None) -> None:
    from benchmarks.scenarios import SUITE

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default=",".join(SUITE), help=f"comma-separated, from {', '.join(SUITE)}")
    parser.add_argument("--seeds", type=int, default=5, help="seeds 1 … N")
    parser.add_argument("--budgets", default=",".join(BUDGETS), help="seconds and/or 'default' (the evaluation budget)")
    parser.add_argument("--anchors", default=",".join(ANCHOR_PLANNERS), help=f"OMPL planners, from {', '.join(ANCHOR_PLANNERS)}")
    parser.add_argument("--anchor-seeds", type=int, default=3, help="seeds 1 … N for the anchor (each run gives every budget)")
    parser.add_argument("--no-anchor", action="store_true", help="the default planner only")
    parser.add_argument("--no-hybrid", action="store_true", help="the anchor only")
    parser.add_argument("--workers", type=int, default=1, help="scenarios planned at once, one process each")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="the Markdown report ('-': print it)")
    parser.add_argument("--json", help="also write every run here (default out/bench_quality/<commit>-<time>.json)")
    parser.add_argument("--section", nargs="+", action="append", metavar="TITLE JSON",
                        help="only render earlier runs into --out: a section TITLE from JSON files (repeatable)")
    parser.add_argument("--notes", help="with --section: a Markdown file of remarks, placed before the sections")
    args = parser.parse_args(argv)
    if args.section:
        notes = Path(args.notes).read_text(encoding="utf-8") if args.notes else ""
        _write(args.out, render([(title, *load_json(files)) for title, *files in args.section], notes))
        return
    from .machine import describe

    names = [n.strip() for n in args.scenarios.split(",") if n.strip()]
    unknown = [n for n in names if n not in SUITE]
    if unknown:
        parser.error(f"unknown scenario(s) {', '.join(unknown)}; expected from {', '.join(SUITE)}")
    budgets = sorted({b.strip() for b in args.budgets.split(",") if b.strip()}, key=_budget_key)
    anchors = [] if args.no_anchor else [a.strip() for a in args.anchors.split(",") if a.strip()]
    hybrid_budgets = [] if args.no_hybrid else budgets
    started = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    commit = commit_label()  # before planning: the tree may move on while a long run goes
    load_before = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    clock = time.perf_counter()
    jobs = []
    timed = [float(b) for b in budgets if b != "default"]
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=get_context("spawn")) as pool:
        for n in names:
            if hybrid_budgets:
                jobs.append(pool.submit(run_scenario, n, list(range(1, args.seeds + 1)), hybrid_budgets, [], []))
            if anchors and timed:
                jobs.append(pool.submit(run_scenario, n, list(range(1, args.anchor_seeds + 1)), [], anchors, timed))
        runs = [r for job in jobs for r in job.result()]
    meta = {"started": started, "commit": commit, "machine": describe(), "load_before": load_before,
            "load_after": ", ".join(f"{v:.2f}" for v in os.getloadavg()), "elapsed_s": time.perf_counter() - clock,
            "workers": args.workers,
            "seeds": f"1–{args.seeds}" + (f" (anchor 1–{args.anchor_seeds})" if anchors else ""),
            "command": " ".join(["python -m benchmarks.bench_quality", *(argv if argv is not None else sys.argv[1:])])}
    json_path = args.json or str(REPO / "out" / "bench_quality" / f"{datetime.now():%Y%m%d-%H%M%S}.json")
    _write(json_path, runs_json(meta, runs))
    _write(args.out, render([(f"Measured {started}", [meta], runs)]))
    print(f"{len(runs)} runs in {meta['elapsed_s']:.0f} s; report {args.out}, runs {json_path}")


if __name__ == "__main__":
    main()
