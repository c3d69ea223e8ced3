"""Every figure of issue 6 in one command, from the repo root:

    python -m benchmarks.run_all              # paper settings everywhere; ~40 min on 2 cores
    python -m benchmarks.run_all --quick      # campaigns at 1/10 of the paper's runs; ~8 min

(a, e) `bench_cost`, (b) `bench_plan`, (c) `bench_optimizers` (per-run figures), (d)
`bench_campaigns`. Each prints the machine it ran on and medians over repeated runs;
docs/performance.md records a run beside the targets.
"""

from __future__ import annotations

import argparse

from . import bench_campaigns, bench_cost, bench_optimizers, bench_plan


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="campaigns at 1/10 of the paper's runs")
    parser.add_argument("--repeats", type=int, default=5, help="repetitions behind each median")
    args = parser.parse_args(argv)
    bench_cost.report(args.repeats, seed=1)
    print()
    bench_plan.report(args.repeats, seed=1)
    print("\n(c) optimisers on a 30-D benchmark function at the Table 2 budget")
    bench_optimizers.per_run("F1", args.repeats, 50)
    print()
    scale = 10 if args.quick else 1
    bench_campaigns.report(max(30 // scale, 1), max(500 // scale, 1), [2, 1])


if __name__ == "__main__":
    main()
