"""`gcs-planner plan`: scenario -> checked path -> mission files, report and pictures, atomically."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..fsutil import check_output_folder
from ..mission.build import ALT_FRAMES, FINISHES, Finish
from ..mission.items import AltFrame
from ..optim import PAPER_ALGORITHMS
from ..optim.choices import Algorithm
from .environment import kernel_from_environment
from ..progress import progress
from ..checks.mission import DEFAULT_RTL_ALT_M
from ..world.loader import MAX_ITERATIONS, MAX_POPULATION
from . import options

if TYPE_CHECKING:
    from ..api.planner import PlanOptions


NO_FLY_HELP = "no-fly zones: a QGroundControl .plan geofence, GeoJSON or KML (repeatable)"


def add_airframe_options(p: argparse.ArgumentParser) -> None:
    """--vehicle, --wind, --dem-accuracy (plan, check, upload): the scenario's [vehicle], [weather] and DEM accuracy replaced."""
    p.add_argument("--vehicle", metavar="FILE",
                   help="replace the scenario's [vehicle] with this TOML file's (one airframe across scenarios; docs/energy.md)")
    p.add_argument("--wind", type=options.wind, metavar="SPEED@FROM_DEG",
                   help="replace the scenario's [weather]: m/s, and where it blows from, degrees clockwise from north")
    p.add_argument("--dem-accuracy", type=options.dem_accuracy_m, metavar="M",
                   help="replace the scenario's [terrain] vertical_accuracy_m: metres the DEM may read too high, "
                        "added to the terrain clearance (docs/scenario.md)")


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = ("plan a path with the hybrid planner (or R*WOA, the paper's, or a baseline), check it and write "
            "mission files, report and pictures")
    p = sub.add_parser("plan", help=text, description=text)
    p.add_argument("scenario", nargs="?",
                   help="scenario TOML, or the name of a shipped one (`gcs-planner scenarios`; default: the shipped default)")
    p.add_argument("--algo", choices=[a.value for a in (Algorithm.HYBRID, *PAPER_ALGORITHMS)],
                   help="optimiser (default: the scenario's, normally hybrid; rwoa is the paper's R*WOA)")
    p.add_argument("--time-budget", type=float, metavar="SECONDS",
                   help="hybrid only: plan for this wall time instead of the evaluation budget (anytime)")
    p.add_argument("--seed", type=options.seed, help="random seed (default: the scenario's)")
    p.add_argument("--pop", type=options.bounded_int(2, MAX_POPULATION),
                   help="population size (default: the scenario's; refused if it would not fit in memory)")
    p.add_argument("--iters", type=options.bounded_int(1, MAX_ITERATIONS), help="iterations (default: the scenario's)")
    p.add_argument("--dem", help="replace the scenario's terrain file")
    p.add_argument("--no-fly", action="append", default=[], metavar="FILE", help=NO_FLY_HELP)
    add_airframe_options(p)
    p.add_argument("--out", help="output folder (default: out/<scenario name>)")
    p.add_argument("--alt-frame", choices=[f.value for f in ALT_FRAMES], default=AltFrame.RELATIVE.value,
                   help="mission altitudes: AMSL, relative to home (default), or above terrain")
    p.add_argument("--finish", choices=[f.value for f in FINISHES], default=Finish.LAND.value, help="land at the goal (default) or return to launch")
    p.add_argument("--rtl-alt", type=options.rtl_alt_m, default=DEFAULT_RTL_ALT_M, metavar="M",
                   help=f"with --finish rtl: the vehicle's RTL altitude above home for checking the return leg "
                        f"(default {DEFAULT_RTL_ALT_M:g}, ArduPilot's RTL_ALT)")
    p.add_argument("--force", action="store_true", help="write the mission even if the path breaks a hard limit")
    p.add_argument("--json", action="store_true", help="print report.json to stdout")
    p.set_defaults(func=run_plan)


def plan_options(args: argparse.Namespace) -> "PlanOptions":
    """The verb's flags as the API's options (the cost kernel from the environment)."""
    from ..api.planner import PlanOptions

    return PlanOptions(algorithm=Algorithm(args.algo) if args.algo else None, population=args.pop, iterations=args.iters, seed=args.seed,
                       time_budget_s=args.time_budget, alt_frame=AltFrame(args.alt_frame), finish=Finish(args.finish),
                       rtl_alt_m=args.rtl_alt, force=args.force, kernel=kernel_from_environment())


def run_plan(args: argparse.Namespace) -> int:
    from ..api.planner import check_plan_options, plan, write_plan
    from ..api.scenarios import load_scenario

    scenario = load_scenario(args.scenario, dem=args.dem, no_fly=tuple(args.no_fly), vehicle=args.vehicle, wind=args.wind,
                             dem_accuracy_m=args.dem_accuracy)
    options = plan_options(args)
    check_plan_options(scenario, options)  # before any allocation: refused with the figure
    out = check_output_folder(args.out or Path("out") / scenario.source.stem)  # fail before planning, not after
    iters = args.iters or scenario.optimizer.iterations
    from ..outputs.picture_workers import PictureWorkers

    # draw the pictures in forked processes while planning; forked before the imports `plan`
    # makes, which the picture processes do not need
    workers = PictureWorkers(scenario).start()
    try:
        with progress(total=iters, desc=f"plan {scenario.name}", quiet=args.quiet) as bar:
            result = plan(scenario, options, callback=lambda t, best: bar.update(1) if t else None)
        report = write_plan(result, out, pictures=workers)
    finally:
        workers.close()
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        c = result.cost
        broken = len(result.all_violations)
        state = "passes every hard limit" if not broken else f"BREAKS {broken} hard limit(s) (--force)"
        print(f"{scenario.name}: {result.outcome.algorithm} seed {result.outcome.seed}: total {float(c.total):.2f} "
              f"(F1 {float(c.F1):.1f}, F2 {float(c.F2):.1f}, F3 {float(c.F3):.1f}, F4 {float(c.F4):.1f}); "
              f"path {state}; {result.outcome.timings_s['total']:.2f} s", file=sys.stdout)
        print(f"wrote {out}/ (mission.waypoints, mission.plan, mission.geojson, path.json, report.md, report.json, "
              f"view3d.png, profile.png, topview.png, convergence.png, view.html)")
    return 0 if result.passed else 1
