"""`bench maps`: Table 5 layout, scoring with the paper cost, and identical results on every executor."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gcs_planner.experiments.campaign import make_jobs, run_campaign
from gcs_planner.experiments.maps import build_problems, map_specs, score_runs, table5_rows


def _jobs(dem):
    return make_jobs(["woa", "rwoa"], map_specs([1], str(dem)), runs=2, pop_size=16, iters=4, base_seed=5, stack=1)


def test_process_pool_and_dask_agree_with_serial(paper_dem):
    distributed = pytest.importorskip("dask.distributed")
    serial = run_campaign(_jobs(paper_dem))
    pooled = run_campaign(_jobs(paper_dem), workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            dasked = run_campaign(_jobs(paper_dem), scheduler=client)
    for other in (pooled, dasked):
        assert [(r.algorithm, r.seed) for r in other] == [(r.algorithm, r.seed) for r in serial]
        for a, b in zip(serial, other):
            assert a.best_cost == b.best_cost
            np.testing.assert_array_equal(a.best_x, b.best_x)


def test_scores_are_paper_costs_and_table_has_feasible_rates(paper_dem):
    specs = map_specs([1], str(paper_dem))
    runs = score_runs(run_campaign(_jobs(paper_dem)), build_problems(specs))
    problem = specs[0].build(())
    for m in runs:
        assert m.record.best_cost == float(problem.breakdown(m.record.best_x).total)
    rows = table5_rows(runs, ["woa", "rwoa"])
    stats = [r[1] for r in rows[1:]]
    assert rows[0] == ["Map", "Stat", "WOA", "R*WOA"]
    assert stats[:4] == ["B", "W", "M", "Std"] and "feasible %" in stats and "paper M" in stats
    paper_m = rows[1 + stats.index("paper M")]
    assert paper_m[2:] == ["7.24E+03", "5.61E+03"]


def test_cli_writes_table5(paper_dem, tmp_path):
    out = tmp_path / "maps"
    r = subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "bench", "maps", "--runs", "2", "--pop", "16",
                        "--iters", "3", "--maps", "2", "--algos", "ga,rwoa", "--dem", str(paper_dem), "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    text = (out / "table5.md").read_text()
    assert "| Map2 | B |" in text and "R*WOA" in text
    assert {"table5.csv", "convergence_Map2.png", "topview_Map2.png", "view3d_Map2.png"} <= {p.name for p in out.iterdir()}


def test_cli_rejects_bad_maps(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gcs_planner", "bench", "maps", "--maps", "7"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--maps" in r.stderr and "Traceback" not in r.stderr


def test_threaded_dask_workers_agree_with_serial(paper_dem):
    """Threads share numba's pool and OMPL's global seed: both must stay safe and reproducible."""
    distributed = pytest.importorskip("dask.distributed")
    from gcs_planner.cost.kernels import THREADED_BATCH

    pop = THREADED_BATCH // 2  # a stack of 2 runs reaches the threaded kernel's batch size

    def jobs():
        return make_jobs(["woa", "rwoa"], map_specs([1, 4], str(paper_dem)), runs=4, pop_size=pop, iters=2,
                         base_seed=11, stack=2)

    serial = run_campaign(jobs())
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            threaded = run_campaign(jobs(), scheduler=client)
    assert [a.best_cost for a in serial] == [b.best_cost for b in threaded]
