"""`gcs-planner scenarios`: what ships inside the package, by name, path and description."""

from __future__ import annotations

import argparse
import json


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = "list the scenarios shipped with gcs-planner (plan one by name: `gcs-planner plan NAME`)"
    p = sub.add_parser("scenarios", help=text, description=text)
    p.add_argument("--json", action="store_true", help="print a JSON list")
    p.set_defaults(func=run_scenarios)


def run_scenarios(args: argparse.Namespace) -> int:
    from ..data import DEFAULT, shipped_scenarios

    rows = shipped_scenarios()
    if args.json:
        print(json.dumps([{"name": n, "path": str(p), "description": d, "default": n == DEFAULT} for n, p, d in rows]))
        return 0
    for name, path, description in rows:
        mark = " (default)" if name == DEFAULT else ""
        print(f"{name}{mark}: {description}\n    {path}")
    return 0
