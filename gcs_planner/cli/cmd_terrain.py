"""`gcs-planner serve-terrain`: answer the vehicle's terrain requests from the scenario's DEM (what
MAVProxy's terrain module does from SRTM), and the same server inside `upload`, `fly` and
`monitor --serve-terrain` (`terrain_for`, the hook those verbs call).

Flags to `gcs_planner.api.terrain`, progress to stderr, the outcome on stdout: 0 once loaded (or
stopped with Ctrl-C while serving), 3 when `--until-loaded` ran out of `--timeout` (a link
failure: the vehicle still lacks terrain), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from contextlib import contextmanager
from typing import Any, Iterator, Sequence

from ..data import scenario_path
from ..errors import InputError, LinkError
from ..mavlink.terrain import DEFAULT_RATE_HZ
from . import options

RATE = options.bounded_float(0.0, 10_000.0, low_open=True)
DEFAULT_TERRAIN_TIMEOUT_S = 120.0  # ArduPilot SITL loads its neighbourhood in ~10 s (docs/mavlink.md)
NOTE_EVERY_S = 5.0  # progress lines at most this often


def register(sub: Any, bench_sub: Any) -> None:
    text = "serve the vehicle's terrain requests (MAVLink terrain protocol) from the scenario's DEM"
    p = sub.add_parser("serve-terrain", help=text, description=text)
    p.add_argument("--connect", required=True, metavar="URL", help="udpin:/udpout:/tcp:/tcpin:HOST:PORT or a serial device")
    p.add_argument("--scenario", required=True, metavar="FILE", help="the scenario whose DEM is served (a file or a shipped name)")
    p.add_argument("--dem", help="replace the scenario's terrain file")
    p.add_argument("--mission", metavar="MISSION", help="also make sure the vehicle holds terrain under this mission's route")
    p.add_argument("--until-loaded", action="store_true",
                   help="stop once the vehicle reports nothing pending (default: serve until Ctrl-C or --timeout)")
    p.add_argument("--timeout", type=options.timeout_s, metavar="S",
                   help=f"stop after S seconds (with --until-loaded: give up, exit 3; default {DEFAULT_TERRAIN_TIMEOUT_S:g})")
    p.add_argument("--rate", type=RATE, default=DEFAULT_RATE_HZ, metavar="N",
                   help=f"TERRAIN_DATA messages a second, at most (default {DEFAULT_RATE_HZ:g}: 2.7 kB/s, for a 57600-baud radio)")
    p.add_argument("--signing-key", metavar="FILE", help="MAVLink 2 signing key file")
    p.add_argument("--item-timeout", type=options.item_timeout_s, default=1.5, metavar="S", help=argparse.SUPPRESS)
    p.add_argument("--retries", type=options.retries, default=5, help=argparse.SUPPRESS)
    p.add_argument("--json", action="store_true", help="the outcome as JSON on stdout")
    p.set_defaults(func=cmd_serve_terrain)


def add_terrain_timeout(p: argparse.ArgumentParser) -> None:
    """`upload`'s and `fly`'s bound on the wait for the vehicle's terrain (terrain-frame missions)."""
    p.add_argument("--terrain-timeout", type=options.timeout_s, default=DEFAULT_TERRAIN_TIMEOUT_S, metavar="S",
                   help="with terrain-frame items and a scenario: serve the DEM until the vehicle holds the mission's "
                        f"terrain, at most S seconds (default {DEFAULT_TERRAIN_TIMEOUT_S:g})")


def _say(text: str) -> None:
    from tqdm import tqdm

    tqdm.write(f"gcs-planner: terrain: {text}", file=sys.stderr)


class _Notes:
    """The vehicle's progress, said when it changes, at most every NOTE_EVERY_S (a moving vehicle
    asks for a block at a time: pending goes 0, 56, 0 ...)."""

    def __init__(self) -> None:
        self._last = -float("inf")
        self._said: int | None = None

    def report(self, report: Any) -> None:
        now = time.monotonic()
        if report.pending != self._said and now - self._last >= NOTE_EVERY_S:
            _say(report.text())
            self._last, self._said = now, report.pending


class _Terrain:
    """What `terrain_for` yields: the server (None when not serving) and the wait for a mission."""

    def __init__(self, vehicle: Any, server: Any, items: Sequence[Any], timeout_s: float) -> None:
        self.vehicle, self.server, self.items, self.timeout_s = vehicle, server, items, timeout_s

    def wait(self) -> None:
        """With terrain-frame items: serve until the vehicle holds the mission's terrain; LinkError
        (exit 3) when `timeout_s` passes first."""
        from ..api.terrain import has_terrain_frame, wait_for_terrain

        if self.server is None or not has_terrain_frame(self.items):
            return
        _say(f"the mission flies above terrain: serving the DEM until the vehicle holds its area (at most {self.timeout_s:g} s)")
        status = wait_for_terrain(self.vehicle, self.server, items=self.items, timeout_s=self.timeout_s)
        if not status.loaded:
            raise LinkError(f"the vehicle does not hold the mission's terrain after {self.timeout_s:g} s: {status.text()}; "
                            "ArduPilot refuses to arm it (PreArm: waiting for terrain data)")
        _say(f"loaded: {status.text()}")

    def start_mission(self) -> None:
        """`vehicle.start_mission()`; while serving, tried again as long as the vehicle still
        refuses for want of terrain (at most `timeout_s`)."""
        from ..api.terrain import start_when_terrain_ready

        if self.server is None:
            return self.vehicle.start_mission()
        start_when_terrain_ready(self.vehicle, self.server, timeout_s=self.timeout_s)


@contextmanager
def terrain_for(vehicle: Any, scenario: Any, items: Sequence[Any], *, timeout_s: float = DEFAULT_TERRAIN_TIMEOUT_S,
                serve: bool | None = None, flag: str | None = None) -> Iterator[_Terrain]:
    """The hook of `upload`, `fly` and `monitor`: serve `scenario`'s DEM to `vehicle` while the block
    runs when `serve` (None: when the mission has terrain-frame items); without a scenario nothing
    is served, and a terrain-frame mission is warned about (an InputError when `flag` asked for it)."""
    from ..api.terrain import has_terrain_frame, serving_terrain

    serve = has_terrain_frame(items) if serve is None else serve
    if serve and scenario is None and flag is not None:
        raise InputError(None, flag, "needs a scenario whose DEM is served (--scenario, or --plan with path.json)")
    if not serve:
        yield _Terrain(vehicle, None, items, timeout_s)
        return
    if scenario is None:
        if has_terrain_frame(items):
            _say("the mission flies above terrain but no scenario names the DEM: no terrain served; ArduPilot "
                 "refuses to arm it until its terrain database holds the mission's area")
        yield _Terrain(vehicle, None, items, timeout_s)
        return
    with serving_terrain(vehicle, scenario, on_unserved=lambda u: _say(u.text()), on_report=_Notes().report) as server:
        yield _Terrain(vehicle, server, items, timeout_s)


def cmd_serve_terrain(args: argparse.Namespace) -> int:
    from .. import mission as m
    from ..api.scenarios import load_scenario
    from ..api.terrain import serving_terrain, wait_for_terrain
    from ..api.vehicle import connect
    from ..mavlink.flight import first_interrupt_stops

    scenario = load_scenario(scenario_path(args.scenario), dem=args.dem)
    items = m.read_mission(args.mission).items if args.mission else ()
    timeout = args.timeout if args.timeout is not None else (DEFAULT_TERRAIN_TIMEOUT_S if args.until_loaded else None)
    notes = _Notes()
    with connect(args.connect, signing_key=args.signing_key, item_timeout_s=args.item_timeout, retries=args.retries) as vehicle, \
            first_interrupt_stops() as stop:
        with serving_terrain(vehicle, scenario, rate_hz=args.rate, on_unserved=lambda u: _say(u.text()),
                             on_report=notes.report) as server:
            _say(f"serving {scenario.terrain.source} to system {vehicle.target_system}"
                 + (" until it reports nothing pending" if args.until_loaded else " until Ctrl-C"))
            status = wait_for_terrain(vehicle, server, items=items, timeout_s=timeout, until_loaded=args.until_loaded,
                                      stop=stop)
        interrupted = stop()
    if args.until_loaded and not status.loaded and not interrupted:
        raise LinkError(f"the vehicle does not hold its terrain after {timeout:g} s: {status.text()}")
    _print_outcome(args, status)
    return 0


def _print_outcome(args: argparse.Namespace, status: Any) -> None:
    r = status.report
    data = {"loaded": status.loaded, "requests": status.requests, "pieces_sent": status.pieces_sent,
            "unserved": [u.text() for u in status.unserved], "points_missing": status.points_missing,
            "report": None if r is None else {"lat": r.lat, "lon": r.lon, "spacing_m": r.spacing_m,
                                               "terrain_height_m": r.terrain_height_m, "current_height_m": r.current_height_m,
                                               "pending": r.pending, "loaded": r.loaded}}
    if args.json:
        print(json.dumps(data))
        return
    print(("terrain loaded: " if status.loaded else "terrain not loaded: ") + status.text())
    if r is not None and r.has_data:
        print(f"the vehicle's terrain at {r.lat:.7f}, {r.lon:.7f}: {r.terrain_height_m:.1f} m AMSL")
    for u in status.unserved:
        print(f"not served: {u.text()}")

