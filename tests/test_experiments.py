"""Campaign runner: executors agree, statistics are right, tables and files are written."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.experiments.functions import benchmark
from gcs_planner.cli import main
from gcs_planner.experiments.campaign import (ProblemSpec, RunRecord, make_jobs, mean_convergence,
                                              run_campaign, summarize, table_csv, table_markdown,
                                              write_suite)

SPECS = [
    ProblemSpec("F4", benchmark, {"name": "F4", "dim": 4}, seeded=True),
    ProblemSpec("F9s", benchmark, {"name": "F9", "dim": 4, "shifted": True}, seeded=True),
]


def _jobs(stack: int):
    return make_jobs(["woa", "hho"], SPECS, runs=4, pop_size=6, iters=8, base_seed=100, stack=stack)


def _key(records):
    return [(r.algorithm, r.problem, r.seed, r.best_cost, r.evaluations, tuple(r.history)) for r in records]


@pytest.fixture(scope="module")
def serial():
    return run_campaign(_jobs(stack=4))


def test_jobs_cover_every_pair_and_seed():
    jobs = _jobs(stack=3)
    assert len(jobs) == 2 * 2 * 2
    assert sorted({s for j in jobs for s in j.seeds}) == [100, 101, 102, 103]


def test_stacking_and_process_pool_do_not_change_results(serial):
    assert _key(run_campaign(_jobs(stack=1), workers=2)) == _key(serial)
    assert [r.seed for r in serial[:4]] == [100, 101, 102, 103]


def test_dask_executor_agrees_with_serial(serial):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert _key(run_campaign(_jobs(stack=2), scheduler=client)) == _key(serial)


def _record(algo, cost, history=(3.0, 2.0)):
    return RunRecord(algo, "P", 0, cost, np.zeros(2), np.array(history), 10, 0.5)


def test_statistics_ignore_infeasible_runs():
    records = [_record("rwoa", c) for c in (1.0, 2.0, 3.0, math.inf)] + [_record("woa", c) for c in (4.0, 5.0, 6.0)]
    by_algo = {s.algorithm: s for s in summarize(records)}
    r = by_algo["rwoa"]
    assert (r.best, r.mean, r.n_runs, r.n_infeasible) == (1.0, 2.0, 4, 1)
    assert r.worst == math.inf
    assert r.std == pytest.approx(1.0)  # sample std of 1, 2, 3
    assert math.isnan(r.p_value)
    from scipy.stats import ranksums

    assert by_algo["woa"].p_value == pytest.approx(ranksums([1, 2, 3, math.inf], [4, 5, 6]).pvalue)
    assert by_algo["woa"].std == pytest.approx(1.0) and by_algo["woa"].worst == 6.0


def test_mean_convergence_skips_non_finite():
    curves = mean_convergence([_record("woa", 1.0, (math.inf, 4.0)), _record("woa", 1.0, (2.0, 2.0))])
    np.testing.assert_allclose(curves[("P", "woa")], [2.0, 3.0])


def test_table_layout(serial):
    summaries = summarize(serial, reference="hho")
    md = table_markdown(summaries, ["woa", "hho"]).splitlines()
    assert md[0] == "| Function | Stat | WOA | HHO |"
    assert len(md) == 2 + 2 * 6
    assert md[2].startswith("| F4 | B |") and md[8].startswith("| F9s | B |")
    assert md[6].endswith("| — |")  # the reference has no p-value against itself
    csv = table_csv(summaries, ["woa", "hho"]).splitlines()
    assert csv[0] == "function,stat,woa,hho" and len(csv) == 1 + 2 * 6
    best = min(r.best_cost for r in serial if r.problem == "F4" and r.algorithm == "woa")
    assert float(csv[1].split(",")[2]) == best


def test_write_suite_files(serial, tmp_path):
    files = write_suite(tmp_path, "t", serial, ["woa", "hho"], reference="hho")
    names = {f.name for f in files}
    assert {"t.md", "t.csv", "t_wilcoxon.csv", "t_runs.csv", "t_convergence_F4.png", "t_convergence_F9s.png"} <= names
    assert (tmp_path / "t_convergence_F4.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len((tmp_path / "t_runs.csv").read_text().splitlines()) == 1 + len(serial)


def test_cli_bench_functions(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(
        ["--quiet", "bench", "functions", "--runs", "2", "--iters", "5", "--pop", "6", "--dim", "4",
         "--functions", "F1,F4", "--shifted", "--ablation", "--out", str(out)]
    )
    assert code == 0
    for name in ("table2", "table2_shifted", "ablation", "ablation_shifted"):
        assert (out / f"{name}.md").is_file() and (out / f"{name}.csv").is_file()
    assert "| F1s | B |" in (out / "table2_shifted.md").read_text()
    assert "woa+w_falling" in (out / "ablation.csv").read_text().splitlines()[0]
    assert main(["bench", "functions", "--algos", "pso", "--out", str(out)]) == 2
    assert "--algos" in capsys.readouterr().err


def test_log_scale_only_when_positive_values_span_decades():
    from gcs_planner.plots.convergence import wants_log_scale

    assert wants_log_scale({"a": np.array([1e3, 1e-5, 0.0])})
    assert not wants_log_scale({"a": np.array([5.0, 4.0, 3.0])})
    assert not wants_log_scale({"a": np.array([0.0, 0.0])})
