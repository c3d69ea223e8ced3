"""`gcs-planner view`: (re)build the interactive HTML view of a plan folder or of any path file."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError
from .environment import kernel_from_environment


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = ("write view.html, a self-contained interactive 3-D view and altitude profile of a plan "
            "(open it in any browser, offline)")
    p = sub.add_parser("view", help=text, description=text + ". PLAN_DIR: a folder `plan` wrote; or SCENARIO PATH.json.")
    p.add_argument("target", nargs="+", metavar="PLAN_DIR | SCENARIO PATH.json",
                   help="a plan folder, or a scenario (TOML file or shipped name) and a path JSON")
    p.add_argument("--scenario", help="with PLAN_DIR: the scenario, if path.json's is no longer where it was")
    p.add_argument("--dem", help="replace the scenario's terrain file")
    p.add_argument("--no-fly", action="append", default=[], metavar="FILE",
                   help="no-fly zones to add, as given to `plan --no-fly` (repeatable)")
    p.add_argument("--flight", action="append", default=[], metavar="FLIGHT_DIR",
                   help="draw a flight record folder (`fly`/`monitor` --out) over the plan (repeatable; "
                   "default with PLAN_DIR: PLAN_DIR/flight if it holds a track)")
    p.add_argument("--out", help="HTML file to write (default: view.html in the plan folder / beside PATH.json)")
    p.set_defaults(func=run_view)


def run_view(args: argparse.Namespace) -> int:
    from ..data import scenario_path
    from ..mission.pathfile import load_path
    from ..view.flight_trace import read_flight
    from ..world.loader import load_scenario
    from ..view.plan_dir import view_of_plan_dir
    from ..view.plan_page import view_of_path, write_plan_view

    if len(args.target) == 1:
        folder = Path(args.target[0])
        view = view_of_plan_dir(folder, args.scenario and scenario_path(args.scenario), args.dem,
                                kernel_from_environment(), no_fly=tuple(args.no_fly))
        out = Path(args.out) if args.out else folder / "view.html"
        own = folder / "flight"  # where `fly PLAN_DIR` writes its record
        flights = args.flight or ([own] if (own / "track.csv").is_file() else [])
    elif len(args.target) == 2:
        if args.scenario:
            raise InputError(None, "--scenario", "only with PLAN_DIR; with SCENARIO PATH.json the scenario is given")
        scenario_arg, path_file = args.target[0], Path(args.target[1])
        scenario = load_scenario(scenario_path(scenario_arg), dem=args.dem, no_fly=tuple(args.no_fly))
        view = view_of_path(scenario, load_path(path_file),
                            kernel=kernel_from_environment())
        out = Path(args.out) if args.out else path_file.parent / "view.html"
        flights = args.flight
    else:
        raise InputError(None, "view", f"expected PLAN_DIR or SCENARIO PATH.json, got {len(args.target)} arguments")
    if out.is_dir():
        raise InputError(out, None, "output is a folder; give a file name")
    view.flights = [read_flight(f, view.scenario, None if len(flights) == 1 else f"flown track: {f}") for f in flights]
    size = write_plan_view(out, view)
    state = "passes every hard limit" if not view.violations else f"BREAKS {len(view.violations)} hard limit(s), shown in red"
    flown = f"; {len(flights)} flown track(s) drawn over it" if flights else ""
    print(f"wrote {out} ({size / 1e6:.1f} MB); path {state}{flown}")
    return 0
