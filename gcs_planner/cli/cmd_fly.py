"""`gcs-planner fly` and `monitor`: rehearse or watch a flight, then report flown against planned.

`fly` uploads with verify (the `upload` verb's own path), and only with `--arm` commands the
vehicle: GUIDED, arm, AUTO, MISSION_START. Without it, it waits for the operator to start the
mission from their own ground station. Either way it follows the flight to the end; Ctrl-C or
`--timeout` leaves the vehicle as it is and says so. `monitor` is the same watch on a
read-only link: it sends no command, only a GCS heartbeat (and, without `--plan`, reads the
mission back). Both alert on stderr when a limit of the plan is broken, and write the track,
the .tlog and the report into the output folder.

Also here: the `--sim` options of `mock-vehicle` (a flight model in the mocked vehicle).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from .. import mission as m
from ..checks.mission import DEFAULT_RTL_ALT_M
from ..data import scenario_path
from ..errors import InputError, LinkError
from ..progress import progress
from . import options

SPEEDUP = options.bounded_float(0.0, 1000.0, low_open=True)  # SITL's SIM_SPEEDUP range is similar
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
    _watch_options(p)
    p.set_defaults(func=cmd_fly)

    text = "watch a vehicle without commanding it: progress, alerts on the plan's limits, a flight record"
    p = sub.add_parser("monitor", help=text, description=text)
    p.add_argument("--connect", required=True, metavar="URL", help="udpin:/udpout:/tcp:/tcpin:HOST:PORT or a serial device")
    p.add_argument("--plan", metavar="DIR", help="the plan folder (mission and scenario); without it the mission is read back")
    p.add_argument("--timeout", type=options.timeout_s, metavar="S", help="stop watching after S seconds of wall time")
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


def add_sim_options(p: argparse.ArgumentParser) -> None:
    """`mock-vehicle --sim`: the mocked vehicle flies its mission."""
    p.add_argument("--sim", action="store_true", help="fly the mission (arm, modes, AUTO) as a simulated ArduCopter")
    p.add_argument("--speedup", type=SPEEDUP, default=1.0, metavar="N", help="with --sim: simulated time runs N x wall time")
    p.add_argument("--home", metavar="LAT,LON,ALT", help="with --sim: start here (default: the first uploaded mission's home)")
    p.add_argument("--scenario", metavar="FILE", help="with --sim: the ground under the vehicle is this scenario's DEM "
                   "(a file, or a shipped scenario by name: default)")


def sim_from_args(args: argparse.Namespace) -> Any:
    """The flight model `mock-vehicle --sim` asks for, or None."""
    if not getattr(args, "sim", False):
        return None
    from ..sim.flight_sim import FlightModel

    home = None
    if args.home:
        try:
            home = tuple(float(v) for v in args.home.split(","))
        except ValueError:
            home = ()
        if len(home) != 3:
            raise InputError(None, "--home", f"expected LAT,LON,ALT, got {args.home!r}")
    ground = None
    if args.scenario:
        from ..outputs.flight_report import ground_amsl
        from ..world.loader import load_scenario

        ground = ground_amsl(load_scenario(scenario_path(args.scenario)))
    return FlightModel(speedup=args.speedup, home=home, ground=ground)


# ---------------------------------------------------------------------------- shared


def _say(text: str) -> None:
    from tqdm import tqdm

    tqdm.write(f"gcs-planner: {text}", file=sys.stderr)


def _scenario_file(args: argparse.Namespace, folder: Path | None) -> Path | None:
    """--scenario (a file or a shipped name), else the scenario named in the plan folder's path.json."""
    if args.scenario:
        return scenario_path(args.scenario)
    if folder is not None and (folder / "path.json").is_file():
        try:
            named = json.loads((folder / "path.json").read_text()).get("scenario")
        except (json.JSONDecodeError, AttributeError):
            named = None
        for candidate in (Path(named), folder / named) if isinstance(named, str) else ():
            if candidate.is_file():
                return candidate
    return None


def _scenario_of(args: argparse.Namespace, path: Path | None) -> Any:
    """The scenario flown against, or None (no clearance in the report, said once)."""
    if path is None:
        _say("no scenario (give --scenario, or a plan folder with path.json): no threat or terrain clearance in the report")
        return None
    from ..world.loader import load_scenario

    return load_scenario(path, dem=args.dem, no_fly=tuple(args.no_fly))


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


def _open_link(args: argparse.Namespace, tlog: Path) -> Any:
    from ..mavlink.flight import FlightLink
    from ..mavlink.signing import load_signing_key

    key = load_signing_key(args.signing_key) if args.signing_key else None
    tlog.unlink(missing_ok=True)
    return FlightLink(args.connect, tlog=tlog, signing_key=key, item_timeout=args.item_timeout, retries=args.retries)


def _follow(link: Any, record: Any, scenario: Any, args: argparse.Namespace, deadline: float | None) -> None:
    """Follow to the end with a progress bar of waypoints reached and distance to the next."""
    from ..mavlink.flight import next_target

    alerts = None
    if scenario is not None:
        from ..outputs.flight_alerts import FlightAlerts

        alerts = FlightAlerts(scenario, record)
    nav = record.nav_seqs
    with progress(total=len(nav), desc="waypoints", quiet=args.quiet) as bar:
        for event in link.follow(record, link_timeout=args.link_timeout, deadline=deadline):
            if event.kind == "sample":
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


def _update_plan_view(folder: Path | None, out: Path, args: argparse.Namespace) -> Path | None:
    """Rewrite the plan folder's view.html (rebuilt from path.json) with this flight drawn over the
    plan; the page, or None when the folder is no plan folder or the page cannot be rebuilt (said why:
    the flight record is what matters, so this never fails the flight)."""
    if folder is None or not (folder / "path.json").is_file():
        return None
    from ..view.flight_trace import read_flight
    from ..view.plan_dir import view_of_plan_dir
    from ..view.plan_page import write_plan_view
    from .environment import kernel_from_environment

    try:
        named = _scenario_file(args, folder)
        view = view_of_plan_dir(folder, str(named) if named else None, args.dem, kernel_from_environment(),
                                tuple(args.no_fly))
        view.flights = [read_flight(out, view.scenario)]
    except InputError as exc:
        _say(f"{folder / 'view.html'} not updated with the flight: {exc}")
        return None
    write_plan_view(folder / "view.html", view)
    return folder / "view.html"


def _finish(record: Any, scenario: Any, out: Path, args: argparse.Namespace, plan: Path | None = None) -> dict:
    """Report, track, picture, the plan's view.html with the flown track; prints the summary; returns the report."""
    import numpy as np

    from ..outputs.flight_report import flight_frame, planned_points, flight_report, write_flight_files
    from ..plots.flight import plot_flight

    report = flight_report(record, scenario)
    names = write_flight_files(out, record, scenario, report)
    frame = flight_frame(record, scenario)
    planned = np.array(list(planned_points(record, frame).values())) if record.nav_seqs else np.zeros((0, 3))
    S = record.samples
    if S:
        x, y = frame.xy(np.array([s.lat for s in S]), np.array([s.lon for s in S]))
        flown = np.column_stack([x, y, [s.alt_m for s in S]])
    else:
        flown = np.zeros((0, 3))
    if len(planned):
        plot_flight(scenario, planned, flown, out / "flight.png")
        names.append("flight.png")
    names.append("flight.tlog")
    page = _update_plan_view(plan, out, args)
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
    from ..mavlink.flight import FlightRecord
    from .cmd_link import upload_lists_of, upload_to

    mission_path = Path(args.mission)
    path = _scenario_file(args, mission_path if mission_path.is_dir() else mission_path.parent)
    args.scenario = str(path) if path is not None else None  # upload's mission gate checks against it too
    lists = upload_lists_of(args)  # bad input and a mission breaking a limit end here, before any link
    scenario = _scenario_of(args, path)
    out = _out_dir(args, mission_path)
    route = m.renumber(lists[m.MISSION_TYPE_MISSION], m.MISSION_TYPE_MISSION)
    record = FlightRecord(route, home_at_seq0=not args.skip_home)
    interrupted = False
    with _open_link(args, out / "flight.tlog") as link:
        if link.is_armed():
            raise LinkError(f"the vehicle is armed ({link.mode()}): fly uploads only to a disarmed vehicle; "
                            "watch it with `gcs-planner monitor`")
        if args.sim_speedup:
            if link.set_sim_speedup(args.sim_speedup):
                _say(f"SIM_SPEEDUP set to {args.sim_speedup:g}")
            else:
                _say("the vehicle has no SIM_SPEEDUP parameter (not a simulator?): flying in its own time")
        upload_to(link, lists, argparse.Namespace(**{**vars(args), "timeout": None, "verify": True}))
        _say(f"uploaded and verified {len(route)} mission items to system {link.target_system}")
        deadline = time.monotonic() + args.timeout if args.timeout else None
        if args.arm:
            link.start_mission()
            _say("GUIDED, armed, AUTO, mission started")
        else:
            _say("waiting for the operator to arm and start the mission from their ground station "
                 "(fly commands nothing without --arm)")
        try:
            _follow(link, record, scenario, args, deadline)
        except KeyboardInterrupt:
            interrupted = True
            record.outcome = "interrupted"
        state = (f"{'armed' if link.is_armed() else 'disarmed'}, mode {link.mode()}, "
                 f"mission item {record.seq} of {len(route) - 1}")
    report = _finish(record, scenario, out, args, mission_path if mission_path.is_dir() else mission_path.parent)
    if interrupted or record.outcome == "timeout":
        why = "interrupted" if interrupted else f"--timeout {args.timeout:g} s passed"
        _say(f"{why}: the vehicle was left as it is ({state}); no command was sent to it")
        return 130 if interrupted else 3
    return 1 if report["violations"] else 0


def cmd_monitor(args: argparse.Namespace) -> int:
    from ..mavlink.flight import FlightRecord

    folder = Path(args.plan) if args.plan else None
    if folder is not None and not folder.is_dir():
        raise InputError(folder, None, "no such plan folder")
    scenario = _scenario_of(args, _scenario_file(args, folder))
    out = _out_dir(args, None) if folder is None or args.out else _out_dir(args, folder)
    with _open_link(args, out / "flight.tlog") as link:
        if folder is not None:
            items = m.read_mission(folder).items
        else:
            items = tuple(link.download())  # a read: the mission protocol's download commands nothing
        record = FlightRecord(m.renumber(items, m.MISSION_TYPE_MISSION))
        _say(f"watching system {link.target_system} ({'armed' if link.is_armed() else 'disarmed'}, "
             f"mode {link.mode()}); read-only: no command is sent")
        try:
            _follow(link, record, scenario, args, time.monotonic() + args.timeout if args.timeout else None)
        except KeyboardInterrupt:
            record.outcome = "interrupted"
            _say("stopped watching; the vehicle was not commanded")
    _finish(record, scenario, out, args, folder)
    return 0
