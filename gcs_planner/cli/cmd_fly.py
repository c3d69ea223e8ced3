"""`gcs-planner fly` and `monitor`: rehearse or watch a flight, then report flown against planned.

`fly` uploads with verify (the `upload` verb's own path), and only with `--arm` commands the
vehicle: GUIDED, arm, AUTO, MISSION_START. Without it, it waits for the operator to start the
mission from their own ground station. Either way it follows the flight to the end; Ctrl-C or
`--timeout` leaves the vehicle as it is and says so. `monitor` is the same watch on a
read-only link: it sends no command, only a GCS heartbeat (and, without `--plan`, reads the
mission back). Both alert on stderr when a limit of the plan is broken, and write the track,
the .tlog and the report into the output folder.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from .. import mission as m
from ..checks.mission import DEFAULT_RTL_ALT_M
from ..data import scenario_path
from ..errors import InputError
from ..mavlink.flight import FailSafe
from ..progress import progress
from . import options
from .cmd_link import connect_to, gate, load_checked_scenario, send
from .cmd_mock import SPEEDUP
from .cmd_terrain import add_terrain_timeout, terrain_for

NO_SCENARIO = "no scenario (give --scenario, or a plan folder with path.json): no threat or terrain clearance in the report"
DEFAULT_LINK_TIMEOUT_S = 3.0  # silence after which the link counts as lost (QGC says "communication lost" at ~3-5 s)


def register(sub: Any, bench_sub: Any) -> None:
    text = "upload a mission, start it only with --arm, follow the flight and report flown against planned"
    p = sub.add_parser("fly", help=text, description=text)
    p.add_argument("mission", metavar="MISSION", help=".waypoints, .plan, or a plan output folder")
    p.add_argument("--connect", required=True, metavar="URL", help="udpin:/udpout:/tcp:/tcpin:HOST:PORT or a serial device")
    p.add_argument("--arm", action="store_true",
                   help="arm and start the mission (GUIDED, arm, AUTO, MISSION_START); without it fly waits for the operator")
    p.add_argument("--sim-speedup", type=SPEEDUP, metavar="N",
                   help="set the simulator's SIM_SPEEDUP (ArduPilot SITL or mock-vehicle --sim) before the flight")
    p.add_argument("--timeout", type=options.timeout_s, metavar="S",
                   help="stop following after S seconds of wall time (the vehicle is left as it is)")
    p.add_argument("--fence", metavar="SCENARIO", help="also upload the scenario's threat cylinders as exclusion fences")
    p.add_argument("--skip-home", action="store_true", help="do not send item 0 (home), for PX4")
    p.add_argument("--rtl-alt", type=options.rtl_alt_m, default=DEFAULT_RTL_ALT_M, metavar="M",
                   help=f"the vehicle's RTL altitude above home, for the mission check (default {DEFAULT_RTL_ALT_M:g})")
    p.add_argument("--force", action="store_true", help="upload and fly even if the mission breaks a hard limit")
    p.add_argument("--watch", action="append", default=[], metavar="ZONES",
                   help="replan in flight when this zone file (as --no-fly reads) appears or changes (repeatable)")
    p.add_argument("--replan-budget", type=options.timeout_s, metavar="S",  # default: planning.replan's, loaded when used
                   help="with --watch: the planner's wall time for a new route (default 1)")
    p.add_argument("--on-no-route", choices=[f.value for f in FailSafe], default=FailSafe.HOLD.value,
                   help="with --watch: what the vehicle is told when no route avoids a new zone or the switch "
                        "fails (default hold: BRAKE, LOITER or PX4 Hold)")
    add_terrain_timeout(p)
    _watch_options(p)
    p.set_defaults(func=cmd_fly)

    text = "watch a vehicle without commanding it: progress, alerts on the plan's limits, a flight record"
    p = sub.add_parser("monitor", help=text, description=text)
    p.add_argument("--connect", required=True, metavar="URL", help="udpin:/udpout:/tcp:/tcpin:HOST:PORT or a serial device")
    p.add_argument("--plan", metavar="DIR", help="the plan folder (mission and scenario); without it the mission is read back")
    p.add_argument("--timeout", type=options.timeout_s, metavar="S", help="stop watching after S seconds of wall time")
    p.add_argument("--serve-terrain", action="store_true", help="answer the vehicle's terrain requests from the scenario's DEM "
                   "(the one thing monitor then sends besides heartbeats; see serve-terrain)")
    _watch_options(p)
    p.set_defaults(func=cmd_monitor)


def _watch_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", metavar="FILE",
                   help="scenario for clearance, a file or a shipped name (default: the one in the plan folder's path.json)")
    p.add_argument("--dem", help="replace the scenario's terrain file")
    p.add_argument("--no-fly", action="append", default=[], metavar="FILE",
                   help="add no-fly zones to the scenario (.plan geofence, GeoJSON, KML; repeatable)")
    p.add_argument("--out", metavar="DIR", help="flight record folder (default: <plan folder>/flight, or <mission>-flight)")
    p.add_argument("--link-timeout", type=options.timeout_s, default=DEFAULT_LINK_TIMEOUT_S, metavar="S",
                   help=f"silence that counts as a lost link, then reconnect (default {DEFAULT_LINK_TIMEOUT_S:g})")
    p.add_argument("--signing-key", metavar="FILE", help="MAVLink 2 signing key file")
    p.add_argument("--item-timeout", type=options.item_timeout_s, default=1.5, metavar="S",
                   help="mission protocol retransmit after S (default 1.5)")
    p.add_argument("--retries", type=options.retries, default=5, help="retransmissions before giving up (default 5)")
    p.add_argument("--json", action="store_true", help="print flight.json on stdout")


# ---------------------------------------------------------------------------- shared


def _say(text: str) -> None:
    from tqdm import tqdm

    tqdm.write(f"gcs-planner: {text}", file=sys.stderr)


def _scenario_file(args: argparse.Namespace, folder: Path | None) -> Path | None:
    """--scenario (a file or a shipped name), else the scenario named in the plan folder's path.json."""
    from ..api.flight import scenario_of_plan

    if args.scenario:
        return scenario_path(args.scenario)
    return scenario_of_plan(folder) if folder is not None else None


def _scenario_of(args: argparse.Namespace, path: Path | None) -> Any:
    """The scenario flown against, or None (no clearance in the report, said once)."""
    if path is None:
        _say(NO_SCENARIO)
        return None
    return load_checked_scenario(args, path)


def _out_dir(args: argparse.Namespace, mission_path: Path | None) -> Path:
    if args.out:
        out = Path(args.out)
    elif mission_path is None:
        out = Path(f"monitor-{time.strftime('%Y%m%d-%H%M%S')}")
    elif mission_path.is_dir():
        out = mission_path / "flight"
    else:
        out = mission_path.with_name(f"{mission_path.stem}-flight")
    if out.exists() and not out.is_dir():
        raise InputError(out, None, "exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _open_link(args: argparse.Namespace, tlog: Path, heartbeat_timeout: float | None = None) -> Any:
    tlog.unlink(missing_ok=True)
    return connect_to(args, tlog=tlog, heartbeat_timeout=heartbeat_timeout)


def _follow(vehicle: Any, record: Any, scenario: Any, args: argparse.Namespace, deadline: float | None,
            flight: Any = None) -> None:
    """Follow to the end with a progress bar of waypoints reached and distance to the next; with
    `flight` (`fly --watch`) its replanning events too."""
    from ..api.inflight import InflightEvent
    from ..mavlink.flight import first_interrupt_stops, next_target

    alerts = None
    if scenario is not None:
        from ..outputs.flight_alerts import FlightAlerts

        alerts = FlightAlerts(scenario, record)
    nav = record.nav_seqs
    # Ctrl-C ends the watch (outcome "interrupted") wherever it lands; a second one interrupts at once
    with progress(total=len(nav), desc="waypoints", quiet=args.quiet) as bar, first_interrupt_stops() as stop:
        follow = dict(link_timeout_s=args.link_timeout, deadline=deadline, stop=stop)
        for event in vehicle.follow(record, **follow) if flight is None else flight.follow(**follow):
            if isinstance(event, InflightEvent):
                bar.total = len(record.nav_seqs)  # a new plan version has its own items
                _say(f"{'t=%.1f s' % record.t_s if record.t_s is not None else 'at start'}: {event.text}")
            elif event.kind == "sample":
                if alerts is not None:
                    for line in alerts.check(event.sample):
                        _say(line)
                seq, dist = next_target(record)
                bar.set_postfix_str(f"to item {seq}" + (f", {dist:.0f} m" if dist is not None else ""), refresh=False)
            elif event.kind == "reached":
                bar.update(len(record.reached_in_order()) - bar.n)
            elif event.kind in ("mode", "armed", "disarmed", "link-lost", "link-restored"):
                _say(f"{'t=%.1f s' % record.t_s if record.t_s is not None else 'at start'}: {event.text}")
            elif event.kind == "text":
                _say(f"vehicle: {event.text}")


def _finish(record: Any, scenario: Any, out: Path, args: argparse.Namespace, plan: Path | None = None) -> dict:
    """Report, track, picture, the plan's view.html with the flown track; prints the summary; returns the report."""
    from ..api.flight import write_flight
    from .environment import kernel_from_environment

    written = write_flight(record, scenario, out, plan_dir=plan, scenario_file=scenario_path(args.scenario) if args.scenario
                           else None, dem=args.dem, no_fly=tuple(args.no_fly), kernel=kernel_from_environment())
    if written.view_skipped:
        _say(written.view_skipped)
    report, names, page = written.report, written.files, written.view
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        print(f"{report['outcome']}: waypoints reached {report['waypoints_reached']}, flight time "
              f"{report['time']['flown_s']} s (plan {report['time']['planned_s']} s), distance "
              f"{report['distance']['flown_m']} m (plan {report['distance']['planned_m']} m), "
              f"{len(report['link_gaps'])} link gap(s)")
        threat = report["clearance"].get("threat")
        if threat:
            print(f"least margin to a threat's keep-out {threat['least_margin_m']} m (threat {threat['threat']}); "
                  f"least height above terrain {report['clearance']['terrain']['least_m']} m "
                  f"(limit {report['clearance']['terrain']['limit_m']:g} m)")
        for v in report["violations"]:
            print(f"LIMIT BROKEN: {v}")
        print(f"wrote {out}/ ({', '.join(names)})")
        if page is not None:
            print(f"wrote {page} (the flown track over the plan)")
    return report


# ---------------------------------------------------------------------------- verbs


def cmd_fly(args: argparse.Namespace) -> int:
    from ..api.vehicle import flight_record

    mission_path = Path(args.mission)
    path = _scenario_file(args, mission_path if mission_path.is_dir() else mission_path.parent)
    mission = m.read_mission(args.mission)
    scenario = load_checked_scenario(args, path) if path is not None else None
    # the gate checks against the scenario flown over (else --fence's); bad input and a mission
    # breaking a limit end here, before any link
    upload = gate(args, mission, scenario if path is not None else load_checked_scenario(args, args.fence))
    if scenario is None:
        _say(NO_SCENARIO)
    if args.watch and scenario is None:
        raise InputError(None, "--watch", "needs a scenario to replan on (give --scenario, or a plan folder with path.json)")
    out = _out_dir(args, mission_path)
    interrupted = False
    flight = None
    with _open_link(args, out / "flight.tlog") as vehicle, \
            terrain_for(vehicle, scenario, mission.items, timeout_s=args.terrain_timeout, serve=True) as terrain:
        vehicle.require_disarmed()
        if args.sim_speedup:
            if vehicle.set_sim_speedup(args.sim_speedup):
                _say(f"SIM_SPEEDUP set to {args.sim_speedup:g}")
            else:
                _say("the vehicle has no SIM_SPEEDUP parameter (not a simulator?): flying in its own time")
        record = flight_record(send(vehicle, upload, verify=True, quiet=args.quiet))
        route = record.items
        _say(f"uploaded and verified {len(route)} mission items to system {vehicle.target_system}")
        terrain.wait()  # terrain-frame items: until the vehicle holds the mission's terrain (it refuses to arm before)
        deadline = time.monotonic() + args.timeout if args.timeout else None
        if args.watch:  # before the start: its planner warms up on the ground
            from ..api.inflight import InflightFlight, ReplanOptions

            replan = ReplanOptions(on_no_route=FailSafe(args.on_no_route), speedup=args.sim_speedup or 1.0,
                                   rtl_alt_m=args.rtl_alt)
            if args.replan_budget is not None:
                replan = replace(replan, budget_s=args.replan_budget)
            flight = InflightFlight(vehicle, record, scenario, watch=args.watch, options=replan)
            _say(f"watching {', '.join(args.watch)}: a new zone on the remaining route is avoided in flight "
                 f"(replan budget {replan.budget_s:g} s, no route: {args.on_no_route})")
        if args.arm:
            terrain.start_mission()  # vehicle.start_mission(), retried while it waits for terrain data
            _say("GUIDED, armed, AUTO, mission started")
        else:
            _say("waiting for the operator to arm and start the mission from their ground station "
                 "(fly commands nothing without --arm)")
        try:
            _follow(vehicle, record, scenario, args, deadline, flight)
        except KeyboardInterrupt:  # a second Ctrl-C, or one before following began
            record.outcome = "interrupted"
        interrupted = record.outcome == "interrupted"
        state = record.state(time.monotonic())  # as last heard, with its age after a link loss
    flown_against = flight.zoned_scenario() if flight is not None else scenario  # the zones that appeared count too
    report = _finish(record, flown_against, out, args, mission_path if mission_path.is_dir() else mission_path.parent)
    failure = flight.failure if flight is not None else None
    if interrupted or record.outcome == "timeout":
        why = "interrupted" if interrupted else f"--timeout {args.timeout:g} s passed"
        told = (f"the {args.on_no_route} fail-safe was its last command" if failure
                else f"its last command was the switch to plan version {len(record.versions)}" if len(record.versions) > 1
                else "no command was sent to it")
        _say(f"{why}: the vehicle was left as it is ({state}); {told}")
        if interrupted or not failure:
            return 130 if interrupted else 3
    if failure:
        _say(f"FAIL-SAFE: {failure}")
        return 1
    return 1 if report["violations"] else 0


def cmd_monitor(args: argparse.Namespace) -> int:
    from ..api.vehicle import FlightRecord

    folder = Path(args.plan) if args.plan else None
    if folder is not None and not folder.is_dir():
        raise InputError(folder, None, "no such plan folder")
    scenario = _scenario_of(args, _scenario_file(args, folder))
    out = _out_dir(args, None) if folder is None or args.out else _out_dir(args, folder)
    # --timeout bounds the whole watch, the wait for a first HEARTBEAT included (it waited its own 10 s)
    with _open_link(args, out / "flight.tlog", None if args.timeout is None else min(10.0, args.timeout)) as vehicle, \
            terrain_for(vehicle, scenario, (), serve=args.serve_terrain, flag="--serve-terrain"):
        if folder is not None:
            items = m.read_mission(folder).items
        else:
            items = vehicle.read_list()  # a read: the mission protocol's download commands nothing
        record = FlightRecord(m.renumber(items, m.MISSION_TYPE_MISSION))
        _say(f"watching system {vehicle.target_system} ({'armed' if vehicle.is_armed() else 'disarmed'}, "
             f"mode {vehicle.mode()}); read-only: no command is sent")
        try:
            _follow(vehicle, record, scenario, args, time.monotonic() + args.timeout if args.timeout else None)
        except KeyboardInterrupt:  # a second Ctrl-C
            record.outcome = "interrupted"
        if record.outcome == "interrupted":
            _say("stopped watching; the vehicle was not commanded")
    _finish(record, scenario, out, args, folder)
    return 0
