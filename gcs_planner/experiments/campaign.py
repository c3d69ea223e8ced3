"""Campaigns: algorithms × problems × seeded runs, run anywhere, summarised as the paper's tables.

Used by ``bench functions`` and ``bench maps``. A campaign is a list of `Job`s; each job is
one algorithm on one problem for a block of seeds, executed as a stack of independent runs
(`optim.optimize_runs`), so run i with seed base + i gives the same numbers whether it ran
alone, in a stack, serially, in a process pool or on Dask. Jobs and their results are plain
picklable data: a problem travels as a `ProblemSpec` (a module-level factory plus keyword
arguments) and is built inside the worker.

Statistics per (problem, algorithm): best B, worst W, mean M and **sample** standard deviation
Std (ddof = 1, as MATLAB's `std`) over runs with a finite cost; runs whose cost is ±inf or
NaN (infeasible paths) are counted in ``n_infeasible`` and never enter M or Std (W is then
reported as inf). The Wilcoxon rank-sum p-value (`scipy.stats.ranksums`, two-sided) compares
the reference algorithm's final costs with each other algorithm's, infeasible runs
included (inf ranks last).
"""

from __future__ import annotations

import csv
import json
import io
import math
import os
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from ..errors import SchedulerUnreachable
from ..fsutil import atomic_write_text
from ..optim import Problem, Seeding, optimize_runs
from ..progress import progress

DISPLAY = {"ga": "GA", "woa": "WOA", "hho": "HHO", "rwoa": "R*WOA"}
STATS = ("B", "W", "M", "Std", "p", "t/run (s)")


@dataclass(frozen=True)
class ProblemSpec:
    """How a worker builds a problem: ``factory(**kwargs)``, plus ``seeds=`` when ``seeded``.

    ``seeded`` is for problems with per-run random state (F4's noise): the factory receives
    the job's seeds so that state is drawn per run. ``factory`` must be importable by name
    (a module-level function or class) to travel to other processes. ``seeding`` draws the
    first populations (None: the optimisers' defaults, uniform or RRT* in the box).
    """

    name: str
    factory: Callable[..., Problem]
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    seeded: bool = False
    seeding: Seeding | None = None

    def build(self, seeds: Sequence[int]) -> Problem:
        if self.seeded:
            return self.factory(**self.kwargs, seeds=list(seeds))
        return self.factory(**self.kwargs)


@dataclass(frozen=True)
class Job:
    """One algorithm (registry name + parameter overrides) on one problem for a block of seeds."""

    algorithm: str
    problem: ProblemSpec
    seeds: tuple[int, ...]
    pop_size: int
    iters: int
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass
class RunRecord:
    """One run's outcome, small enough to ship back from a worker."""

    algorithm: str
    problem: str
    seed: int
    best_cost: float
    best_x: np.ndarray
    history: np.ndarray
    evaluations: int
    wall_time_s: float


def run_job(job: Job) -> list[RunRecord]:
    """Execute one job in this process (what a worker runs)."""
    problem = job.problem.build(job.seeds)
    results = optimize_runs(job.algorithm, problem, job.pop_size, job.iters, job.seeds, seeding=job.problem.seeding,
                            **job.params)
    return [
        RunRecord(job.algorithm, job.problem.name, s, r.best_cost, r.best_x, r.history, r.evaluations, r.wall_time_s)
        for s, r in zip(job.seeds, results)
    ]


def make_jobs(
    algorithms: Sequence[str],
    problems: Sequence[ProblemSpec],
    runs: int,
    pop_size: int,
    iters: int,
    base_seed: int = 0,
    stack: int = 50,
    params: Mapping[str, Mapping[str, Any]] | None = None,
) -> list[Job]:
    """Every (problem, algorithm) pair for seeds base_seed … base_seed + runs − 1.

    Seeds are split into stacks of at most ``stack`` runs: larger stacks amortise numpy's
    per-call overhead, smaller ones balance load across workers. ``params[algorithm]``
    overrides that algorithm's parameters.
    """
    seeds = list(range(base_seed, base_seed + runs))
    blocks = [tuple(seeds[i : i + stack]) for i in range(0, runs, stack)]
    params = params or {}
    return [
        Job(algo, spec, block, pop_size, iters, params.get(algo, {}))
        for spec in problems
        for algo in algorithms
        for block in blocks
    ]


def _executor(workers: int, scheduler: str | Any | None) -> tuple[Executor | None, Callable[[], None]]:
    """(executor or None for in-process, cleanup). Dask is imported only when asked for."""
    if scheduler is not None:
        from dask.distributed import Client  # optional extra: gcs-planner[dask]

        try:
            client = scheduler if isinstance(scheduler, Client) else Client(scheduler, timeout=20)
        except (OSError, TimeoutError) as exc:
            raise SchedulerUnreachable(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
        close = (lambda: None) if client is scheduler else client.close
        return client.get_executor(), close
    if workers > 1:
        pool = ProcessPoolExecutor(max_workers=workers)
        return pool, lambda: pool.shutdown(cancel_futures=True)
    return None, lambda: None


def run_campaign(
    jobs: Sequence[Job],
    workers: int = 1,
    scheduler: str | Any | None = None,
    desc: str = "runs",
    quiet: bool = False,
) -> list[RunRecord]:
    """Run `jobs` and return their records in job order (so output never depends on timing).

    ``workers`` > 1: a local process pool. ``scheduler``: a Dask scheduler address
    ("tcp://host:8786") or a `dask.distributed.Client`, used through its concurrent.futures
    executor. A progress bar counts finished runs (none when `quiet`).
    """
    executor, close = _executor(workers, scheduler)
    out: list[list[RunRecord] | None] = [None] * len(jobs)
    bar = progress(total=sum(len(j.seeds) for j in jobs), desc=desc, quiet=quiet)
    try:
        if executor is None:
            for i, job in enumerate(jobs):
                out[i] = run_job(job)
                bar.update(len(job.seeds))
        else:
            futures: dict[Future, int] = {executor.submit(run_job, job): i for i, job in enumerate(jobs)}
            for future in as_completed(futures):
                out[futures[future]] = future.result()
                bar.update(len(jobs[futures[future]].seeds))
    finally:
        bar.close()
        close()
    return [record for block in out for record in block]  # type: ignore[union-attr]


@dataclass
class Summary:
    """Table 2's statistics for one (problem, algorithm) cell, plus what the paper omits."""

    problem: str
    algorithm: str
    best: float
    worst: float
    mean: float
    std: float
    n_runs: int
    n_infeasible: int
    median_wall_s: float
    p_value: float = math.nan  # rank-sum vs the reference algorithm; NaN for the reference


def _group(records: Iterable[RunRecord]) -> dict[tuple[str, str], list[RunRecord]]:
    groups: dict[tuple[str, str], list[RunRecord]] = {}
    for r in records:
        groups.setdefault((r.problem, r.algorithm), []).append(r)
    return groups


def summarize(records: Sequence[RunRecord], reference: str = "rwoa") -> list[Summary]:
    """One Summary per (problem, algorithm), in first-seen order."""
    groups = _group(records)
    out = []
    for (problem, algorithm), runs in groups.items():
        costs = np.array([r.best_cost for r in runs])
        finite = costs[np.isfinite(costs)]
        ref = groups.get((problem, reference))
        p = math.nan
        if ref is not None and algorithm != reference:
            from scipy.stats import ranksums  # 1.5 s to import: only when summarising

            p = float(ranksums([r.best_cost for r in ref], costs).pvalue)
        out.append(
            Summary(
                problem,
                algorithm,
                best=float(finite.min()) if finite.size else math.inf,
                worst=float(finite.max()) if finite.size == costs.size else math.inf,
                mean=float(finite.mean()) if finite.size else math.nan,
                std=float(finite.std(ddof=1)) if finite.size > 1 else math.nan,
                n_runs=costs.size,
                n_infeasible=int(costs.size - finite.size),
                median_wall_s=float(np.median([r.wall_time_s for r in runs])),
                p_value=p,
            )
        )
    return out


def mean_convergence(records: Sequence[RunRecord]) -> dict[tuple[str, str], np.ndarray]:
    """Mean best-so-far curve per (problem, algorithm), averaging only finite values per iteration."""
    curves = {}
    for key, runs in _group(records).items():
        h = np.stack([r.history for r in runs])
        finite = np.isfinite(h)
        with np.errstate(invalid="ignore"):
            curves[key] = np.where(finite, h, 0.0).sum(axis=0) / finite.sum(axis=0)
    return curves


def _cells(summary: Summary) -> list[float]:
    return [summary.best, summary.worst, summary.mean, summary.std, summary.p_value, summary.median_wall_s]


def table_rows(summaries: Sequence[Summary], algorithms: Sequence[str]) -> list[list[str]]:
    """Table 2 layout: a row per (problem, stat), a column per algorithm; numbers as %.2E.

    Stats: B, W, M, Std (sample), p (rank-sum p-value vs the reference; '—' for the
    reference itself) and the median wall time per run in seconds.
    """
    index = {(s.problem, s.algorithm): s for s in summaries}
    problems = list(dict.fromkeys(s.problem for s in summaries))
    rows = [["Function", "Stat", *[DISPLAY.get(a, a) for a in algorithms]]]
    for problem in problems:
        for k, stat in enumerate(STATS):
            row = [problem if k == 0 else "", stat]
            for algo in algorithms:
                s = index.get((problem, algo))
                value = _cells(s)[k] if s is not None else math.nan
                row.append("—" if math.isnan(value) else f"{value:.2E}")
            rows.append(row)
    return rows


def rows_markdown(rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table whose first row is the header."""
    lines = ["| " + " | ".join(r) + " |" for r in rows]
    lines.insert(1, "|" + "---|" * len(rows[0]))
    return "\n".join(lines) + "\n"


def table_markdown(summaries: Sequence[Summary], algorithms: Sequence[str]) -> str:
    return rows_markdown(table_rows(summaries, algorithms))


def table_csv(summaries: Sequence[Summary], algorithms: Sequence[str]) -> str:
    """The same table as CSV, with the problem repeated on every row and full precision."""
    index = {(s.problem, s.algorithm): s for s in summaries}
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["function", "stat", *algorithms])
    for problem in dict.fromkeys(s.problem for s in summaries):
        for k, stat in enumerate(STATS):
            cells = [index.get((problem, a)) for a in algorithms]
            writer.writerow([problem, stat, *[repr(_cells(c)[k]) if c else "nan" for c in cells]])
    return buf.getvalue()


def runs_csv(records: Sequence[RunRecord]) -> str:
    """One line per run (algorithm, problem, seed, final cost, evaluations, wall time)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["algorithm", "problem", "seed", "best_cost", "evaluations", "wall_time_s"])
    for r in records:
        writer.writerow([r.algorithm, r.problem, r.seed, repr(r.best_cost), r.evaluations, f"{r.wall_time_s:.6f}"])
    return buf.getvalue()


def write_suite(
    out_dir: str | os.PathLike,
    name: str,
    records: Sequence[RunRecord],
    algorithms: Sequence[str],
    reference: str = "rwoa",
) -> list[Path]:
    """Write one suite's files into `out_dir` and return their paths.

    ``{name}.md`` and ``{name}.csv`` (Table 2 layout), ``{name}_wilcoxon.csv`` (p-values of
    `reference` vs each other algorithm), ``{name}_runs.csv`` (every run) and
    ``{name}_convergence_{problem}.png`` (mean best-so-far curves, paper Fig. 9 / 12).
    """
    out = Path(out_dir)
    records = [r for r in records if r.algorithm in algorithms]
    summaries = summarize(records, reference)
    files = {
        f"{name}.md": table_markdown(summaries, algorithms),
        f"{name}.csv": table_csv(summaries, algorithms),
        f"{name}_wilcoxon.csv": "problem,algorithm,reference,p_value\n"
        + "".join(
            f"{s.problem},{s.algorithm},{reference},{s.p_value!r}\n" for s in summaries if s.algorithm != reference
        ),
        f"{name}_runs.csv": runs_csv(records),
    }
    for filename, text in files.items():
        atomic_write_text(out / filename, text)
    written = [out / f for f in files]
    curves = mean_convergence(records)
    for problem in dict.fromkeys(s.problem for s in summaries):
        lines = {DISPLAY.get(a, a): curves[(problem, a)] for a in algorithms if (problem, a) in curves}
        png = out / f"{name}_convergence_{problem}.png"
        from ..plots.convergence import plot_convergence  # matplotlib only when plotting

        plot_convergence(lines, png, title=f"{problem}: mean best cost over runs")
        written.append(png)
    return written


def write_settings(out_dir: str | os.PathLike, settings: Mapping[str, Any], wall_s: float, runs_total: int) -> None:
    """`settings.json` beside a campaign's tables: what was asked for, how long it took, with which numpy."""
    body = {**settings, "campaign_wall_s": round(wall_s, 2), "numpy": np.__version__, "runs_total": runs_total}
    atomic_write_text(Path(out_dir) / "settings.json", json.dumps(body, indent=2) + "\n")
