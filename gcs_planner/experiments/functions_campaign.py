"""The paper's Table 2 as a campaign: benchmark functions × algorithms × seeded runs, optionally
shifted and with the R*WOA ablation, written as one suite of tables and curves each."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..fsutil import atomic_directory
from ..optim import ABLATION
from .campaign import DISPLAY, ProblemSpec, make_jobs, mean_convergence, run_campaign, write_settings, write_suite
from .functions import benchmark


def run_functions_campaign(algorithms: Sequence[str], functions: Sequence[str], out: str | Path, *, dim: int,
                           runs: int, pop_size: int, iters: int, base_seed: int, stack: int, shifted: bool = False,
                           ablation: bool = False, workers: int = 1, scheduler: str | None = None,
                           settings: Mapping[str, Any] | None = None, quiet: bool = False) -> tuple[int, float]:
    """Every suite into `out` (atomically); returns (runs done, campaign wall time in s).

    Suites: table2, plus table2_shifted with `shifted`, ablation (and ablation_shifted) with
    `ablation`. A function is run once per algorithm even when two suites list it.
    """
    suites = [("table2", False, list(algorithms))]
    if shifted:
        suites.append(("table2_shifted", True, list(algorithms)))
    if ablation:
        suites += [("ablation", False, list(ABLATION))] + ([("ablation_shifted", True, list(ABLATION))] if shifted else [])

    jobs = []
    labels: dict[bool, set[str]] = {}
    for is_shifted in dict.fromkeys(s for _, s, _ in suites):
        members = list(dict.fromkeys(a for _, s, names in suites if s == is_shifted for a in names))
        specs = [
            ProblemSpec(f"{f}s" if is_shifted else f, benchmark, {"name": f, "dim": dim, "shifted": is_shifted}, True)
            for f in functions
        ]
        labels[is_shifted] = {spec.name for spec in specs}
        jobs += make_jobs(members, specs, runs, pop_size, iters, base_seed, stack)
    start = time.perf_counter()
    records = run_campaign(jobs, workers=workers, scheduler=scheduler, desc="bench functions", quiet=quiet)
    elapsed = time.perf_counter() - start

    from ..view.campaign import functions_index

    with atomic_directory(out) as staging:
        pages = []
        for name, is_shifted, names in suites:
            mine = [r for r in records if r.problem in labels[is_shifted]]
            write_suite(staging, name, mine, names)
            pages.append((name, (staging / f"{name}.md").read_text(), suite_curves(mine, names)))
        write_settings(staging, settings or {}, elapsed, len(records))
        functions_index(pages, settings or {}).write(staging / "index.html")
    return len(records), elapsed


def suite_curves(records: Sequence, algorithms: Sequence[str]) -> dict:
    """{function: {algorithm label: mean best-so-far curve}} of one suite's runs, for its index page."""
    curves = mean_convergence([r for r in records if r.algorithm in algorithms])
    return {problem: {DISPLAY.get(a, a): curves[(problem, a)] for a in algorithms if (problem, a) in curves}
            for problem in dict.fromkeys(p for p, _ in curves)}
