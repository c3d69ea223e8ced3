"""The paper's campaigns as a user runs them (issue 6, item d): `bench maps` and `bench functions`
on 1 and 2 workers, wall time of the whole command.

    python -m benchmarks.bench_campaigns                       # paper settings; ~30 min on 2 cores
    python -m benchmarks.bench_campaigns --maps-runs 6 --functions-runs 50   # a quick look

Paper settings: maps 4 maps x 4 algorithms x 30 runs (pop 500, 200 iterations); functions
10 functions x 4 algorithms x 500 runs (pop 30, 500 iterations). Each figure is one run of the
command (a campaign is long enough that its own spread is small next to the machine's load,
which `machine.describe` prints before and after).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .machine import describe

REPO = Path(__file__).resolve().parents[1]


def campaign_seconds(verb: str, runs: int, workers: int) -> float:
    """Wall time of `gcs-planner bench VERB --runs RUNS --workers WORKERS` writing to a scratch folder."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "gcs_planner", "--quiet", "bench", verb, "--runs", str(runs),
               "--workers", str(workers), "--out", str(Path(out) / verb)]
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=REPO)
        return time.perf_counter() - start


def report(maps_runs: int, functions_runs: int, workers: list[int], verbs: tuple[str, ...] = ("maps", "functions")) -> None:
    print(describe())
    print(f"\n(d) campaigns, wall time of the whole command (s); maps: 4 x 4 x {maps_runs} runs, "
          f"functions: 10 x 4 x {functions_runs} runs")
    for verb, runs in (("maps", maps_runs), ("functions", functions_runs)):
        if verb not in verbs:
            continue
        for w in workers:
            print(f"  bench {verb:9s} --runs {runs:4d} --workers {w}: {campaign_seconds(verb, runs, w):8.1f}", flush=True)
    print(describe())


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps-runs", type=int, default=30, help="runs per map and algorithm (paper: 30)")
    parser.add_argument("--functions-runs", type=int, default=500, help="runs per function and algorithm (paper: 500)")
    parser.add_argument("--workers", default="2,1", help="worker counts, comma-separated")
    parser.add_argument("--verbs", default="maps,functions", help="which campaigns, comma-separated")
    args = parser.parse_args(argv)
    report(args.maps_runs, args.functions_runs, [int(w) for w in args.workers.split(",")], tuple(args.verbs.split(",")))


if __name__ == "__main__":
    main()
