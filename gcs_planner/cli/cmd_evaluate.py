"""`gcs-planner evaluate` and `gcs-planner check`: score a path file and test its hard limits."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..api.checking import PathCheck, check_mission, check_path
from ..api.scenarios import load_scenario
from ..checks.mission import DEFAULT_RTL_ALT_M
from ..checks.path import Violation
from . import options
from .environment import kernel_from_environment
from .cmd_plan import NO_FLY_HELP, add_airframe_options


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    for verb, func, text in (
        ("evaluate", run_evaluate, "print the cost breakdown (F1-F4, total) and the hard-limit violations of a path"),
        ("check", run_check, "exit 1 when a path breaks a hard limit (start -> goal, turn, climb, altitude band, threat, terrain)"),
    ):
        p = sub.add_parser(verb, help=text, description=text)
        p.add_argument("scenario", help="scenario TOML file")
        p.add_argument("path", help='path JSON file: {"waypoints": [[x, y, h], ...]}, start and goal included'
                       + ("; or a mission (.waypoints, .plan, plan folder) for the mission gate" if verb == "check" else ""))
        if verb == "check":
            p.add_argument("--rtl-alt", type=options.rtl_alt_m, default=DEFAULT_RTL_ALT_M, metavar="M",
                           help=f"the vehicle's RTL altitude above home, for a mission's return leg (default {DEFAULT_RTL_ALT_M:g})")
            add_airframe_options(p)
        p.add_argument("--dem", help="replace the scenario's terrain file")
        p.add_argument("--no-fly", action="append", default=[], metavar="FILE", help=NO_FLY_HELP)
        p.add_argument("--json", action="store_true", help="print one JSON object")
        p.set_defaults(func=func)


def _checked(args: argparse.Namespace) -> PathCheck:
    scenario = load_scenario(args.scenario, dem=args.dem, no_fly=tuple(args.no_fly),
                             dem_accuracy_m=getattr(args, "dem_accuracy", None))  # check's flag; evaluate has none
    return check_path(scenario, Path(args.path), kernel=kernel_from_environment())


def _print_text(body: dict) -> None:
    for key in ("F1", "F2", "F3", "F4", "total"):
        value = body[key]
        print(f"{key:6s} {'inf' if value is None else f'{value:.4f}'}")
    print(f"feasible {'yes' if body['feasible'] else 'no'}")
    if body["violations"]:
        print(f"{len(body['violations'])} hard-limit violation(s):")
        for v in body["violations"]:
            print(f"  {v['kind']}: {v['message']}")
    else:
        print("hard limits: all pass")


def _not_start_to_goal(endpoints: list[Violation]) -> str:
    """`evaluate`'s one line for a path whose ends are not the scenario's start and goal."""
    ends = ", ".join(f"{v.where} is {v.value:.1f} m from the {v.end}" for v in endpoints)
    return (f"start -> goal: no: {ends} (tolerance {endpoints[0].limit:g} m); "
            "scored as given, `check` refuses it")


def run_evaluate(args: argparse.Namespace) -> int:
    """Research scoring: any path is scored; one line says when it does not run start -> goal."""
    result = _checked(args)
    if args.json:
        print(json.dumps(result.scored_dict()))
        return 0
    _print_text(result.scored_dict())
    if result.endpoints:
        print(_not_start_to_goal(result.endpoints))
    return 0


def _is_mission(path: str) -> bool:
    return Path(path).is_dir() or Path(path).suffix.lower() in (".waypoints", ".plan")


def _check_mission_file(args: argparse.Namespace) -> int:
    """The mission gate on a mission file, as `upload` runs it before sending (exit 1 or 2)."""
    scenario = load_scenario(args.scenario, dem=args.dem, no_fly=tuple(args.no_fly), vehicle=args.vehicle, wind=args.wind,
                             dem_accuracy_m=args.dem_accuracy)
    result = check_mission(args.path, scenario=scenario, rtl_alt_m=args.rtl_alt)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        for leg in result.legs:
            angle = "vertical" if leg.angle_deg is None else f"{leg.angle_deg:+.1f} deg"
            print(f"{leg.kind:8s} {leg.where}: {leg.horizontal_m:.1f} m, {leg.climb_m:+.1f} m ({angle})")
        for note in result.assumptions:
            print(f"assumption: {note}")
        if result.flight is not None:  # a battery or a wind declared (docs/energy.md)
            print(f"time and energy: {result.flight.summary}")
        print(f"{len(result.violations)} hard-limit violation(s):" if result.violations else "hard limits: all pass")
        for v in result.violations:
            print(f"  {v.kind}: {v.message}")
    return 1 if result.violations else 0


def run_check(args: argparse.Namespace) -> int:
    if _is_mission(args.path):
        return _check_mission_file(args)
    result = _checked(args)
    print(json.dumps(result.to_dict())) if args.json else _print_text(result.to_dict())
    return 0 if result.passed else 1
