"""`gcs-planner mock-vehicle`: the mocked MAVLink vehicle (`gcs_planner.sim`), for trying uploads and
flights without hardware; with `--sim` it flies its mission as a small ArduCopter."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..data import scenario_path
from . import options

SPEEDUP = options.bounded_float(0.0, 1000.0, low_open=True)  # SITL's SIM_SPEEDUP range is similar


def register(sub: Any, bench_sub: Any) -> None:
    p = sub.add_parser("mock-vehicle", help="run the mocked MAVLink vehicle (for QGC, MAVProxy, tests)")
    p.add_argument("--listen", default="udpin:127.0.0.1:14551", metavar="URL",
                   help="udpin:HOST:PORT, tcpin:HOST:PORT, or udpout:HOST:PORT to reach a listening GCS")
    p.add_argument("--autopilot", choices=["ardupilot", "px4"],  # Autopilot's values (mavlink.autopilots loads pymavlink)
                   help="store and read back items as this firmware does (default: every field verbatim)")
    _fault_options(p)
    p.add_argument("--signing-key", metavar="FILE", help="require MAVLink 2 signing with this key (32 raw bytes or 64 hex)")
    p.add_argument("--duration", type=options.duration_s, metavar="S", help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--json", action="store_true", help="print the URL as JSON")
    p.add_argument("--terrain", action="store_true",
                   help="ask the ground station for terrain as ArduPilot's AP_Terrain does (TERRAIN_ENABLE 1; try serve-terrain)")
    _sim_options(p)
    p.set_defaults(func=cmd_mock_vehicle)


def _fault_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--loss", type=options.rate, default=0.0, help="packet loss rate in [0, 1], each direction")
    p.add_argument("--dup", type=options.rate, default=0.0, help="packet duplication rate in [0, 1], each direction")
    p.add_argument("--delay", type=options.delay_s, default=0.0, metavar="S", help="delay of every outgoing packet, [0, 60]")
    p.add_argument("--seed", type=options.seed, default=0, help="seed of the fault RNG")


def _sim_options(p: argparse.ArgumentParser) -> None:
    """`mock-vehicle --sim`: the mocked vehicle flies its mission."""
    p.add_argument("--sim", action="store_true", help="fly the mission (arm, modes, AUTO) as a simulated ArduCopter")
    p.add_argument("--speedup", type=SPEEDUP, default=1.0, metavar="N", help="with --sim: simulated time runs N x wall time")
    p.add_argument("--home", metavar="LAT,LON,ALT", help="with --sim: start here (default: the first uploaded mission's home)")
    p.add_argument("--scenario", metavar="FILE", help="with --sim: the ground under the vehicle is this scenario's DEM "
                   "(a file, or a shipped scenario by name: default)")


def _sim_from_args(args: argparse.Namespace) -> Any:
    """The flight model `mock-vehicle --sim` asks for, or None."""
    if not args.sim:
        return None
    from ..sim.flight_sim import FlightModel

    from ..values import wgs84_position

    home = wgs84_position(args.home, "--home") if args.home else None
    ground = None
    if args.scenario:
        from ..outputs.flight_report import ground_amsl
        from ..world.loader import load_scenario

        ground = ground_amsl(load_scenario(scenario_path(args.scenario)))
    return FlightModel(speedup=args.speedup, home=home, ground=ground)


def cmd_mock_vehicle(args: argparse.Namespace) -> int:
    from ..mavlink.autopilots import Autopilot
    from ..mavlink.signing import load_signing_key
    from ..sim.terrain_client import TerrainConfig
    from ..sim.vehicle import Faults, MockVehicle, VehicleConfig

    key = load_signing_key(args.signing_key) if args.signing_key else None
    faults = Faults(loss_in=args.loss, loss_out=args.loss, dup_in=args.dup, dup_out=args.dup,
                    delay_s=args.delay, seed=args.seed)
    config = VehicleConfig(autopilot=Autopilot(args.autopilot) if args.autopilot else None, signing_key=key,
                           duration=args.duration, terrain=TerrainConfig() if args.terrain else None)
    with MockVehicle(args.listen, config, faults=faults, sim=_sim_from_args(args)) as vehicle:
        text = f"mock vehicle listening; connect with --connect {vehicle.url}"
        print(json.dumps({"url": vehicle.url}) if args.json else text)
        sys.stdout.flush()  # a script reading the URL from a pipe must get it now
        vehicle.wait()
    return 0
