"""Verbs that talk MAVLink: upload, download, clear, mock-vehicle, and `bench link`.

Thin wiring of `gcs_planner.mavlink`: file errors exit 2, link and vehicle failures exit 3,
both as one line (see `gcs_planner.cli.main`).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from typing import Any

from .. import mission as m
from ..errors import InputError, LinkError, VerificationFailed
from ..checks.mission import DEFAULT_RTL_ALT_M
from ..progress import progress
from . import options
from .cmd_fly import add_sim_options, sim_from_args

MOCK_CAPACITY = 700  # the mocked vehicle's default list capacity (MockVehicle.capacity)

_TYPES = {"mission": m.MISSION_TYPE_MISSION, "fence": m.MISSION_TYPE_FENCE,
          "rally": m.MISSION_TYPE_RALLY, "all": m.MISSION_TYPE_ALL}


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
    _link_options(p)
    p.set_defaults(func=cmd_upload)

    p = subparsers.add_parser("download", help="download the vehicle's mission to a file")
    p.add_argument("--out", required=True, metavar="FILE", help=".waypoints (mission only), .plan or .geojson (with fence, rally)")
    _link_options(p)
    p.set_defaults(func=cmd_download)

    p = subparsers.add_parser("clear", help="clear the vehicle's mission, fence, rally points or all")
    p.add_argument("--type", choices=list(_TYPES), default="mission")
    _link_options(p)
    p.set_defaults(func=cmd_clear)

    p = subparsers.add_parser("mock-vehicle", help="run the mocked MAVLink vehicle (for QGC, MAVProxy, tests)")
    p.add_argument("--listen", default="udpin:127.0.0.1:14551", metavar="URL",
                   help="udpin:HOST:PORT, tcpin:HOST:PORT, or udpout:HOST:PORT to reach a listening GCS")
    p.add_argument("--autopilot", choices=["ardupilot", "px4"],
                   help="store and read back items as this firmware does (default: every field verbatim)")
    _fault_options(p)
    p.add_argument("--signing-key", metavar="FILE", help="require MAVLink 2 signing with this key (32 raw bytes or 64 hex)")
    p.add_argument("--duration", type=options.duration_s, metavar="S", help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--json", action="store_true", help="print the URL as JSON")
    add_sim_options(p)
    p.set_defaults(func=cmd_mock_vehicle)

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


def _fault_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--loss", type=options.rate, default=0.0, help="packet loss rate in [0, 1], each direction")
    p.add_argument("--dup", type=options.rate, default=0.0, help="packet duplication rate in [0, 1], each direction")
    p.add_argument("--delay", type=options.delay_s, default=0.0, metavar="S", help="delay of every outgoing packet, [0, 60]")
    p.add_argument("--seed", type=options.seed, default=0, help="seed of the fault RNG")


def _open(args: argparse.Namespace) -> Any:
    from ..mavlink.link import MissionLink
    from ..mavlink.signing import load_signing_key

    key = load_signing_key(args.signing_key) if args.signing_key else None
    return MissionLink(args.connect, signing_key=key, item_timeout=args.item_timeout, retries=args.retries,
                       connect_timeout=args.timeout if args.timeout is not None else 10.0, baud=args.baud,
                       source_system=args.source_system, source_component=args.source_component)


def _report(args: argparse.Namespace, text: str, data: dict[str, Any]) -> None:
    print(json.dumps(data) if args.json else text)


def _scenario_of(args: argparse.Namespace) -> Any:
    """The scenario the mission is checked against (and the fence built from): --scenario, else --fence."""
    path = args.scenario or args.fence
    if not path:
        return None
    from ..world.loader import load_scenario

    from ..data import scenario_path

    return load_scenario(scenario_path(path), dem=args.dem, no_fly=tuple(args.no_fly))


def _gate(args: argparse.Namespace, mission: m.Mission, scenario: Any) -> None:
    """The mission gate before a byte goes on the wire: malformed is exit 2 always, a broken
    hard limit exit 1 unless --force (then a warning on stderr)."""
    from ..checks.mission import check_mission
    from ..errors import CheckFailed

    result = check_mission(mission, scenario=scenario, rtl_alt_m=args.rtl_alt, source=args.mission)
    if result.violations:
        listing = "; ".join(v.message for v in result.violations)
        if not args.force:
            raise CheckFailed(f"{args.mission}: mission breaks {len(result.violations)} hard limit(s), nothing sent "
                              f"(--force sends it anyway): {listing}")
        print(f"gcs-planner: warning: uploading a mission that breaks {len(result.violations)} hard limit(s) (--force): "
              f"{listing}", file=sys.stderr)
    for note in result.assumptions:  # what the gate could not know, said once it let the mission through
        print(f"gcs-planner: note: the mission check assumed {note}", file=sys.stderr)


def _upload_with_progress(link: Any, items: tuple[m.MissionItem, ...], mission_type: int,
                          timeout: float | None, quiet: bool) -> None:
    with progress(total=len(items), desc=f"upload {m.MISSION_TYPE_NAMES[mission_type]}", quiet=quiet) as bar:
        link.upload(items, mission_type, timeout=timeout, on_item=lambda seq: bar.update(seq + 1 - bar.n))


def _restore(link: Any, previous: dict[int, tuple[m.MissionItem, ...]], done: list[int], failed: int,
             timeout: float | None) -> str:
    """After list `failed` could not be sent: put back the lists already replaced, so the vehicle
    holds its previous mission and fence as a pair again; a sentence saying what it now holds."""
    name = m.MISSION_TYPE_NAMES
    replaced = ", ".join(name[t] for t in done)
    try:
        for mission_type in done:
            link.upload(previous[mission_type], mission_type, timeout=timeout)
    except (LinkError, KeyboardInterrupt) as exc:
        why = str(exc) or "interrupted"
        return (f"the vehicle holds the new {replaced} with its previous {name[failed]}: restoring the previous "
                f"{replaced} failed too ({why})")
    return f"restored the vehicle's previous {replaced}, so it holds its previous {replaced} and {name[failed]} as before"


def upload_lists_of(args: argparse.Namespace) -> dict[int, tuple[m.MissionItem, ...]]:
    """The lists `upload` (and `fly`) send, through the mission gate: the mission (without home
    with --skip-home), the fence (the scenario's with --fence, else the file's), rally points."""
    mission = m.read_mission(args.mission)
    scenario = _scenario_of(args)
    fence = mission.fence
    if args.fence:
        from ..mission.build import fence_items_from_scenario

        fence = tuple(fence_items_from_scenario(scenario))
    _gate(args, m.Mission(mission.items, fence, mission.rally), scenario)
    route = mission.items[1:] if args.skip_home else mission.items
    lists = {m.MISSION_TYPE_MISSION: route, m.MISSION_TYPE_FENCE: fence, m.MISSION_TYPE_RALLY: mission.rally}
    return {t: items for t, items in lists.items() if items or t == m.MISSION_TYPE_MISSION}


def upload_to(link: Any, lists: dict[int, tuple[m.MissionItem, ...]],
              args: argparse.Namespace) -> tuple[dict[int, tuple[m.MissionItem, ...]], bool]:
    """Upload every list on an open link and, with `args.verify`, read each back (VerificationFailed);
    a failure between lists puts the vehicle's previous lists back. Mission seq 0 (home) goes up
    only to an autopilot that keeps home there (ArduPilot; the HEARTBEAT says), unless
    `args.skip_home` says either way. Returns the lists sent and whether home was among them."""
    home_sent = not args.skip_home
    if args.skip_home is None and not link.wants_home_item:  # PX4 would fly seq 0 as a waypoint
        lists, home_sent = {**lists, m.MISSION_TYPE_MISSION: lists[m.MISSION_TYPE_MISSION][1:]}, False
    differences = {}
    # several lists are a pair the vehicle flies together, but each upload is atomic on its
    # own: read what it holds first (a link that cannot do that fails here, before anything
    # is sent), so an interruption half-way can put the old pair back
    previous = {t: tuple(link.download(t, timeout=args.timeout)) for t in lists} if len(lists) > 1 else {}
    done: list[int] = []
    for mission_type, items in lists.items():
        try:
            _upload_with_progress(link, items, mission_type, args.timeout, args.quiet)
        except (LinkError, KeyboardInterrupt):  # Ctrl-C between the lists leaves a mixed pair too
            if done:
                print(f"gcs-planner: warning: the {m.MISSION_TYPE_NAMES[mission_type]} upload failed after the "
                      f"{', '.join(m.MISSION_TYPE_NAMES[t] for t in done)}; "
                      f"{_restore(link, previous, done, mission_type, args.timeout)}", file=sys.stderr)
            raise
        done.append(mission_type)
        if args.verify:  # read back right after our own ACK: see docs/mavlink.md, "Verification"
            diffs = link.verify(items, mission_type, timeout=args.timeout, skip_home=home_sent)
            if diffs:
                differences[m.MISSION_TYPE_NAMES[mission_type]] = diffs
    if differences:
        first_type, diffs = next(iter(differences.items()))
        total = sum(len(d) for d in differences.values())
        raise VerificationFailed(f"verification failed: the vehicle's {first_type} differs in {total} places, first: {diffs[0]}")
    return lists, home_sent


def cmd_upload(args: argparse.Namespace) -> int:
    lists = upload_lists_of(args)
    with _open(args) as link:
        lists, home_sent = upload_to(link, lists, args)
        target = (link.target_system, link.target_component)
    counts = {m.MISSION_TYPE_NAMES[t]: len(items) for t, items in lists.items()}
    summary = ", ".join(f"{n} {name} items" for name, n in counts.items())
    _report(args, f"uploaded {summary} to system {target[0]} component {target[1]}" + (" (verified)" if args.verify else ""),
            {"uploaded": counts, "target_system": target[0], "target_component": target[1], "verified": args.verify,
             "home_sent": home_sent})
    return 0


def cmd_download(args: argparse.Namespace) -> int:
    suffix = args.out.rsplit(".", 1)[-1].lower()
    if f".{suffix}" not in (".waypoints", ".plan", ".geojson"):
        raise InputError(args.out, None, "unknown mission format (use .waypoints, .plan or .geojson)")
    wanted = [m.MISSION_TYPE_MISSION] if suffix == "waypoints" else [m.MISSION_TYPE_MISSION, m.MISSION_TYPE_FENCE, m.MISSION_TYPE_RALLY]
    with _open(args) as link:
        lists = {}
        for mission_type in wanted:
            with progress(desc=f"download {m.MISSION_TYPE_NAMES[mission_type]}", quiet=args.quiet) as bar:
                def step(seq: int, count: int, bar: Any = bar) -> None:
                    bar.total = count
                    bar.update(1)
                lists[mission_type] = tuple(link.download(mission_type, timeout=args.timeout, on_item=step))
        route = lists[m.MISSION_TYPE_MISSION]
        if not link.wants_home_item:  # PX4: every item is flown; home comes from HOME_POSITION
            home = link.home_position(timeout=args.timeout)
            if home is None:
                print("gcs-planner: note: the vehicle sent no HOME_POSITION; home written as 0, 0, 0 m",
                      file=sys.stderr)
                home = m.home_item(0.0, 0.0, 0.0)
            route = (home, *(replace(it, seq=it.seq + 1) for it in route))
    mission = m.Mission(route, lists.get(m.MISSION_TYPE_FENCE, ()), lists.get(m.MISSION_TYPE_RALLY, ()))
    m.write_mission(args.out, mission)
    counts = {m.MISSION_TYPE_NAMES[t]: len(items) for t, items in lists.items()}
    _report(args, f"wrote {args.out}: " + ", ".join(f"{n} {name} items" for name, n in counts.items()),
            {"out": args.out, "downloaded": counts})
    return 0


def cmd_clear(args: argparse.Namespace) -> int:
    with _open(args) as link:
        link.clear(_TYPES[args.type], timeout=args.timeout)
    _report(args, f"cleared {args.type}", {"cleared": args.type})
    return 0


def cmd_mock_vehicle(args: argparse.Namespace) -> int:
    from ..mavlink.signing import load_signing_key
    from ..sim.vehicle import Faults, MockVehicle, VehicleConfig

    key = load_signing_key(args.signing_key) if args.signing_key else None
    faults = Faults(loss_in=args.loss, loss_out=args.loss, dup_in=args.dup, dup_out=args.dup,
                    delay_s=args.delay, seed=args.seed)
    config = VehicleConfig(autopilot=args.autopilot, signing_key=key, duration=args.duration)
    with MockVehicle(args.listen, config, faults=faults, sim=sim_from_args(args)) as vehicle:
        _report(args, f"mock vehicle listening; connect with --connect {vehicle.url}", {"url": vehicle.url})
        sys.stdout.flush()  # a script reading the URL from a pipe must get it now
        vehicle.wait()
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
