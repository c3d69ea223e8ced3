"""Verbs that talk MAVLink: upload, download, clear, and `bench link`.

Flags to `gcs_planner.connect` and `Vehicle` calls, results to text: file errors exit 2, link and
vehicle failures exit 3, both as one line (see `gcs_planner.cli.main`). `connect_to`, `gate` and
`send` are shared with `fly`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from .. import mission as m
from ..checks.mission import DEFAULT_RTL_ALT_M
from ..errors import InputError, LinkError
from ..mavlink.upload import MissionType
from ..progress import progress
from . import options
from .cmd_plan import add_airframe_options
from .cmd_terrain import add_terrain_timeout, terrain_for

MOCK_CAPACITY = 700  # the mocked vehicle's default list capacity (MockVehicle.capacity)



def register(subparsers: Any, bench_subparsers: Any) -> None:
    p = subparsers.add_parser("upload", help="upload a mission (and fence) to a vehicle over MAVLink")
    p.add_argument("mission", metavar="MISSION", help=".waypoints, .plan, or a plan output folder")
    p.add_argument("--fence", metavar="SCENARIO", help="also upload the scenario's threat cylinders as exclusion fences")
    p.add_argument("--dem", help="with --fence or --scenario: replace the scenario's terrain file")
    p.add_argument("--no-fly", action="append", default=[], metavar="FILE",
                   help="with --fence or --scenario: add no-fly zones (.plan geofence, GeoJSON, KML; repeatable)")
    p.add_argument("--verify", action="store_true", help="read the mission back and compare item by item")
    p.add_argument("--skip-home", action=argparse.BooleanOptionalAction, default=None,
                   help="do not send item 0 (home); default: from the HEARTBEAT, skipped for PX4 (which "
                        "flies seq 0), sent to ArduPilot (which overwrites it with its real home)")
    p.add_argument("--scenario", metavar="SCENARIO",
                   help="check the mission against this scenario's threats and terrain (--fence does too)")
    p.add_argument("--rtl-alt", type=options.rtl_alt_m, default=DEFAULT_RTL_ALT_M, metavar="M",
                   help=f"the vehicle's RTL altitude above home, for checking the return leg (default {DEFAULT_RTL_ALT_M:g}, "
                        "ArduPilot's RTL_ALT)")
    p.add_argument("--force", action="store_true", help="upload even if the mission breaks a hard limit (never a malformed one)")
    add_airframe_options(p)
    add_terrain_timeout(p)
    _link_options(p)
    p.set_defaults(func=cmd_upload)

    p = subparsers.add_parser("download", help="download the vehicle's mission to a file")
    p.add_argument("--out", required=True, metavar="FILE", help=".waypoints (mission only), .plan or .geojson (with fence, rally)")
    _link_options(p)
    p.set_defaults(func=cmd_download)

    p = subparsers.add_parser("clear", help="clear the vehicle's mission, fence, rally points or all")
    p.add_argument("--type", choices=[t.label for t in MissionType], default=MissionType.MISSION.label)
    _link_options(p)
    p.set_defaults(func=cmd_clear)

    p = bench_subparsers.add_parser("link", help="upload reliability against the mocked vehicle under packet loss")
    p.add_argument("--runs", type=options.bounded_int(1, 10_000), default=10, help="uploads per loss rate, 1-10000 (default 10)")
    p.add_argument("--items", type=options.bounded_int(1, MOCK_CAPACITY), default=100,
                   help=f"mission size, 1-{MOCK_CAPACITY} (the mock's capacity; default 100)")
    p.add_argument("--loss", type=options.rate, nargs="+", default=[0.0, 0.1, 0.3], help="loss rates in [0, 1], each direction")
    p.add_argument("--dup", type=options.rate, default=0.05, help="duplication rate in [0, 1], each direction (default 0.05)")
    p.add_argument("--item-timeout", type=options.item_timeout_s, default=0.05, help="retransmit after S on loopback (default 0.05)")
    p.add_argument("--retries", type=options.retries, default=10, help="retransmissions before giving up, 0-100 (default 10)")
    p.add_argument("--tcp", action="store_true", help="over TCP instead of UDP")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_bench_link)


def _link_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--connect", required=True, metavar="URL",
                   help="udpin:/udpout:/tcp:/tcpin:HOST:PORT, or /dev/ttyUSB0,57600 (see docs/mavlink.md)")
    p.add_argument("--signing-key", metavar="FILE", help="MAVLink 2 signing key file (32 raw bytes or 64 hex)")
    p.add_argument("--timeout", type=options.timeout_s, metavar="S",
                   help="deadline for the first HEARTBEAT and for each operation, (0, 86400] (default 10 s / scales with size)")
    p.add_argument("--item-timeout", type=options.item_timeout_s, default=1.5, metavar="S", help="retransmit after S, (0, 60] (default 1.5)")
    p.add_argument("--retries", type=options.retries, default=5, help="retransmissions before giving up, 0-100 (default 5)")
    p.add_argument("--baud", type=int, metavar="N", help="serial baud rate (default 115200, or the one in --connect)")
    p.add_argument("--source-system", type=int, default=255, metavar="ID",
                   help="our MAVLink system id (default 255, as QGC and MAVProxy; 1-255)")
    p.add_argument("--source-component", type=int, default=190, metavar="ID",
                   help="our MAVLink component id (default 190, MAV_COMP_ID_MISSIONPLANNER)")
    p.add_argument("--json", action="store_true", help="machine-readable result (and errors) on stdout")


def connect_to(args: argparse.Namespace, *, timeout: float | None = None, tlog: Path | None = None,
               heartbeat_timeout: float | None = None) -> Any:
    """`gcs_planner.connect` with the verb's link flags (`fly` and `monitor` have no --timeout,
    --baud or source ids: the API's defaults); `heartbeat_timeout` bounds the wait for the first
    HEARTBEAT apart (`monitor --timeout`)."""
    from ..api.vehicle import connect

    ids = {key: getattr(args, key) for key in ("baud", "source_system", "source_component") if hasattr(args, key)}
    return connect(args.connect, signing_key=args.signing_key, timeout_s=timeout, item_timeout_s=args.item_timeout,
                   retries=args.retries, tlog=tlog, heartbeat_timeout_s=heartbeat_timeout, **ids)


def _report(args: argparse.Namespace, text: str, data: dict[str, Any]) -> None:
    print(json.dumps(data) if args.json else text)


def load_checked_scenario(args: argparse.Namespace, path: str | Path | None) -> Any:
    """The scenario a mission is checked against (and the fence built from), or None."""
    airframe = {key: getattr(args, key, None) for key in ("vehicle", "wind", "dem_accuracy")}  # upload's; fly has none
    if not path:
        given = [f"--{key.replace('_', '-')}" for key, value in airframe.items() if value is not None]
        if given:
            reason = ("the DEM accuracy is a margin over the scenario's terrain" if given[0] == "--dem-accuracy"
                      else "the energy check reads the scenario's route")
            raise InputError(None, given[0], f"needs --scenario or --fence: {reason}")
        return None
    from ..api.scenarios import load_scenario

    return load_scenario(path, dem=args.dem, no_fly=tuple(args.no_fly), vehicle=airframe["vehicle"], wind=airframe["wind"],
                         dem_accuracy_m=airframe["dem_accuracy"])


def gate(args: argparse.Namespace, mission: m.Mission, scenario: Any) -> Any:
    """`upload`'s and `fly`'s mission gate (`gcs_planner.gate_upload`) with their flags, before any
    link: what it let through despite broken limits (--force) is warned about, what it assumed noted."""
    from ..api.gate import listing
    from ..api.vehicle import fence_of, gate_upload

    upload = gate_upload(mission, scenario=scenario, fence=fence_of(scenario) if args.fence else None,
                         skip_home=args.skip_home, rtl_alt_m=args.rtl_alt, force=args.force, source=args.mission)
    violations = upload.check.violations
    if violations:
        print(f"gcs-planner: warning: uploading a mission that breaks {len(violations)} hard limit(s) (--force): "
              f"{listing(violations)}", file=sys.stderr)
    for note in upload.check.assumptions:  # what the gate could not know, said once it let the mission through
        print(f"gcs-planner: note: the mission check assumed {note}", file=sys.stderr)
    return upload


def send(vehicle: Any, upload: Any, *, verify: bool, quiet: bool) -> Any:
    """`Vehicle.upload`, with what a failure left on the vehicle (the restore) said as a warning."""
    try:
        return vehicle.upload(upload, verify=verify, quiet=quiet)
    except (LinkError, KeyboardInterrupt) as exc:
        for note in getattr(exc, "__notes__", ()):
            print(f"gcs-planner: warning: {note}", file=sys.stderr)
        raise


def cmd_upload(args: argparse.Namespace) -> int:
    mission = m.read_mission(args.mission)  # before the scenario: a bad mission file is the first thing said
    scenario = load_checked_scenario(args, args.scenario or args.fence)
    upload = gate(args, mission, scenario)
    with connect_to(args, timeout=args.timeout) as vehicle, \
            terrain_for(vehicle, scenario, mission.items, timeout_s=args.terrain_timeout) as terrain:
        sent = send(vehicle, upload, verify=args.verify, quiet=args.quiet)
        terrain.wait()  # terrain-frame items: until the vehicle holds the mission's terrain
    summary = ", ".join(f"{n} {name} items" for name, n in sent.counts.items())
    _report(args, f"uploaded {summary} to system {sent.target_system} component {sent.target_component}"
            + (" (verified)" if args.verify else ""),
            {"uploaded": sent.counts, "target_system": sent.target_system, "target_component": sent.target_component,
             "verified": args.verify, "home_sent": sent.home_sent})
    return 0


def cmd_download(args: argparse.Namespace) -> int:
    suffix = args.out.rsplit(".", 1)[-1].lower()
    if f".{suffix}" not in (".waypoints", ".plan", ".geojson"):
        raise InputError(args.out, None, "unknown mission format (use .waypoints, .plan or .geojson)")
    wanted = [MissionType.MISSION] if suffix == "waypoints" else [MissionType.MISSION, MissionType.FENCE, MissionType.RALLY]
    with connect_to(args, timeout=args.timeout) as vehicle:
        got = vehicle.download(wanted, quiet=args.quiet)
    if not got.home_known:
        print("gcs-planner: note: the vehicle sent no HOME_POSITION; home written as 0, 0, 0 m", file=sys.stderr)
    m.write_mission(args.out, got.mission)
    _report(args, f"wrote {args.out}: " + ", ".join(f"{n} {name} items" for name, n in got.counts.items()),
            {"out": args.out, "downloaded": got.counts})
    return 0


def cmd_clear(args: argparse.Namespace) -> int:
    with connect_to(args, timeout=args.timeout) as vehicle:
        vehicle.clear(MissionType.parse(args.type))
    _report(args, f"cleared {args.type}", {"cleared": args.type})
    return 0


def cmd_bench_link(args: argparse.Namespace) -> int:
    from ..sim.linkbench import bench_upload_reliability

    rows = [bench_upload_reliability(loss, runs=args.runs, items=args.items, dup=args.dup,
                                     item_timeout=args.item_timeout, retries=args.retries, tcp=args.tcp,
                                     runs_iter=lambda r, loss=loss: progress(r, desc=f"loss {loss:.0%}", quiet=args.quiet))
            for loss in args.loss]
    if args.json:
        print(json.dumps({"items": args.items, "item_timeout_s": args.item_timeout, "results": rows}))
    else:
        print(f"{args.items}-item uploads (timed) + read-back, dup {args.dup:.0%}, retransmit after {args.item_timeout:g} s, "
              f"{args.retries} retries, {'TCP' if args.tcp else 'UDP'} loopback")
        print(f"{'loss':>6} {'success':>9} {'median s':>9} {'worst s':>8} {'mismatches':>10}")
        for r in rows:
            med = f"{r['median_s']:.2f}" if r["median_s"] is not None else "-"
            worst = f"{r['worst_s']:.2f}" if r["worst_s"] is not None else "-"
            print(f"{r['loss']:>6.0%} {r['ok']:>4}/{r['runs']:<4} {med:>9} {worst:>8} {r['mismatches']:>10}")
            if r["first_failure"]:
                print(f"       first failure: {r['first_failure']}")
    return 0 if all(r["mismatches"] == 0 for r in rows) else 3
