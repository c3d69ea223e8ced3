"""The mutation score of the mission chain: how many deliberate one-line bugs the tests catch.

    python -m benchmarks.mutation            # resume (mutmut keeps results in mutants/)
    python -m benchmarks.mutation --fresh    # from scratch
    python -m benchmarks.mutation --report   # only print the score of the last run
    python -m benchmarks.mutation --fresh 'gcs_planner.checks.path.*'   # only these mutants (fnmatch)

mutmut 3 (`pip install -e '.[test,mutation]'`) mutates the modules named in pyproject.toml's
`[tool.mutmut] only_mutate` (checks/path.py, mission/build.py, mission/files.py,
mavlink/protocol.py) and runs, per mutant, the tests of `pytest_add_cli_args_test_selection`
that reach the mutated function, each in a fork. Mutants judged equivalent (no behaviour can
tell them apart) are listed with their reason in benchmarks/mutation_equivalent.txt and left
out of the denominator; docs/testing.md explains every survivor. Not part of CI: a full run
takes tens of minutes on 2 shared cores.
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EQUIVALENT = Path(__file__).with_name("mutation_equivalent.txt")
_FULL = re.compile(r"^\s*(?P<full>[\w.ǁ]+__mutmut_\d+): (?P<status>.+)$")


def equivalent_mutants() -> set[str]:
    """Mutant names from the first column of mutation_equivalent.txt (`name  reason`)."""
    if not EQUIVALENT.is_file():
        return set()
    return {line.split()[0] for line in EQUIVALENT.read_text().splitlines() if line.strip() and not line.startswith("#")}


def module_of(mutant: str) -> str:
    """gcs_planner.mission.files.x_plan_dict__mutmut_3 -> gcs_planner/mission/files.py"""
    head = mutant.split(".x")[0] if ".x" in mutant else mutant.rsplit(".", 1)[0]
    return head.replace(".", "/") + ".py"


def results() -> list[tuple[str, str]]:
    out = subprocess.run(["mutmut", "results", "--all", "true"], cwd=ROOT, capture_output=True, text=True, check=True)
    return [(m["full"], m["status"].strip()) for m in map(_FULL.match, out.stdout.splitlines()) if m]


def report() -> float:
    """Print the score per module and overall; return the overall score in percent."""
    equivalent = equivalent_mutants()
    table: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for name, status in results():
        table[module_of(name)]["equivalent" if name in equivalent and status == "survived" else status] += 1
    total = collections.Counter()
    print(f"{'module':34} {'mutants':>7} {'killed':>7} {'survived':>8} {'equiv.':>6} {'timeout':>7} {'other':>6} {'score':>7}")
    for module, c in sorted(table.items()):
        total.update(c)
        print(_row(module, c))
    print(_row("all", total))
    return _score(total)


def _score(c: collections.Counter) -> float:
    caught = c["killed"] + c["timeout"]  # a mutant that hangs the tests is caught by the timeout
    judged = caught + c["survived"] + c["suspicious"] + c["no tests"]
    return 100.0 * caught / judged if judged else float("nan")


def _row(label: str, c: collections.Counter) -> str:
    other = sum(c.values()) - sum(c[k] for k in ("killed", "survived", "equivalent", "timeout"))
    return (f"{label:34} {sum(c.values()):7d} {c['killed']:7d} {c['survived']:8d} {c['equivalent']:6d} "
            f"{c['timeout']:7d} {other:6d} {_score(c):6.1f}%")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fresh", action="store_true", help="delete mutants/ and start over")
    parser.add_argument("--report", action="store_true", help="only print the last run's score")
    parser.add_argument("--max-children", type=int, default=2, help="parallel mutants (default 2)")
    parser.add_argument("mutants", nargs="*", help="only these mutant names (fnmatch patterns, as `mutmut run`)")
    args = parser.parse_args()
    if shutil.which("mutmut") is None:
        print("mutmut is not installed: pip install -e '.[test,mutation]'", file=sys.stderr)
        return 2
    if not args.report:
        if args.fresh:
            shutil.rmtree(ROOT / "mutants", ignore_errors=True)
        start, load = time.monotonic(), os.getloadavg()[0]
        subprocess.run(["mutmut", "run", "--max-children", str(args.max_children), *args.mutants], cwd=ROOT, check=False)
        print(f"\nmutmut run: {time.monotonic() - start:.0f} s, load average {load:.2f} at start, "
              f"{os.getloadavg()[0]:.2f} at the end, {os.cpu_count()} CPUs")
    score = report()
    return 0 if score >= 90.0 else 1


if __name__ == "__main__":
    sys.exit(main())
