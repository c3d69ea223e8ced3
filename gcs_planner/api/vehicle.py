"""Talk to a vehicle: `with connect(url) as vehicle: vehicle.upload(mission, verify=True)`.

`connect` waits for the vehicle's HEARTBEAT (which names the autopilot) and gives a `Vehicle`:
upload (through the mission gate first, then mission, fence and rally as a pair, the previous
pair put back if a later list fails), verify, download, clear, and the flight: start the
mission (only when asked), follow it. Failures are `LinkError`s (exit 3 in the CLI), bad input
`InputError`s, a mission that breaks a hard limit `HardLimitsBroken` (unless forced).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Sequence

from ..checks.mission import DEFAULT_RTL_ALT_M, MissionCheck, check_mission
from ..errors import LinkError
from ..mavlink.autopilots import Autopilot
from ..mavlink.download import ALL_LISTS, Download, download_mission
from ..mavlink.flight import Event, FailSafe, FlightLink, FlightRecord
from ..mavlink.link import DEFAULT_ITEM_TIMEOUT_S, DEFAULT_RETRIES, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from ..mavlink.signing import load_signing_key
from ..mavlink.upload import MissionType, UploadOptions, UploadResult, mission_lists, upload_lists
from ..mission.build import fence_items_from_scenario
from ..mission.items import MISSION_TYPE_MISSION, Mission, MissionItem, renumber
from ..world.scenario import Scenario
from .checking import checked_rtl_alt, mission_of
from .gate import refuse_unless_forced

DEFAULT_CONNECT_TIMEOUT_S = 10.0  # the wait for the first HEARTBEAT when no timeout is given


@dataclass(frozen=True)
class Upload:
    """A mission through the gate, ready to send: the lists (`mavlink.upload.mission_lists`), the
    gate's result (its `violations` are there only when forced; `assumptions` say what it could
    not know), and the home choice."""

    lists: dict[int, tuple[MissionItem, ...]]
    check: MissionCheck
    skip_home: bool | None = None


def gate_upload(mission: Mission | str | os.PathLike, *, scenario: Scenario | None = None,
                fence: Sequence[MissionItem] | None = None, skip_home: bool | None = None,
                rtl_alt_m: float = DEFAULT_RTL_ALT_M, force: bool = False, source: str | None = None) -> Upload:
    """The mission gate before a byte goes on the wire, and the lists that then go up.

    `mission`: a `Mission`, or a .waypoints/.plan file or plan folder (`source`, the name
    messages give it, defaults to that path). `scenario`: what the mission is checked against
    (threats, terrain, no-fly zones); `fence`: items replacing the mission's own fence
    (`fence_of(scenario)` sends the scenario's threats). Malformed is an `InputError` always; a
    broken hard limit is `HardLimitsBroken` unless `force`.
    """
    loaded, path = mission_of(mission)
    source = source or path
    fence_items = loaded.fence if fence is None else tuple(fence)
    check = check_mission(Mission(loaded.items, fence_items, loaded.rally), scenario=scenario,
                          rtl_alt_m=checked_rtl_alt(rtl_alt_m), source=source)
    refuse_unless_forced(check.violations, force=force, subject=f"{source}: mission" if source else "mission",
                         consequence="nothing sent", action="sends it anyway")
    return Upload(mission_lists(loaded, fence=fence_items, skip_home=skip_home), check, skip_home)


def fence_of(scenario: Scenario) -> list[MissionItem]:
    """The scenario's threat cylinders and no-fly polygons as fence items (exclusion circles and
    polygons, inclusion fences as such)."""
    return fence_items_from_scenario(scenario)


class Vehicle:
    """One connected vehicle (from `connect`); a context manager that closes the link."""

    def __init__(self, link: FlightLink, timeout_s: float | None = None):
        self.link = link
        self.timeout_s = timeout_s  # each operation's deadline; None: scales with the list

    def __enter__(self) -> Vehicle:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self.link.close()

    @property
    def target_system(self) -> int:
        return self.link.target_system

    @property
    def target_component(self) -> int:
        return self.link.target_component

    @property
    def autopilot(self) -> Autopilot:
        """The firmware its HEARTBEAT names: decides home at seq 0 and what a readback returns."""
        return Autopilot(self.link.autopilot)

    # ------------------------------------------------------------------ mission lists

    def upload(self, mission: Mission | Upload | str | os.PathLike, *, verify: bool = False,
               skip_home: bool | None = None, scenario: Scenario | None = None,
               fence: Sequence[MissionItem] | None = None, rtl_alt_m: float = DEFAULT_RTL_ALT_M,
               force: bool = False, quiet: bool = True, set_current: int | Callable[[], int] | None = None) -> UploadResult:
        """Gate `mission` (see `gate_upload`; an `Upload` is already gated) and send its lists as a
        pair; with `verify`, read each back and compare (`VerificationFailed`). On a failure after
        one list was replaced, the previous lists are restored and the error says so in a note.
        `set_current` (with `verify`): the item to make current once the mission was read back, an
        in-flight switch (`UploadOptions.set_current`).
        """
        if not isinstance(mission, Upload):
            mission = gate_upload(mission, scenario=scenario, fence=fence, skip_home=skip_home, rtl_alt_m=rtl_alt_m,
                                  force=force)
        options = UploadOptions(verify=verify, skip_home=mission.skip_home, timeout_s=self.timeout_s, quiet=quiet,
                                set_current=set_current)
        return upload_lists(self.link, mission.lists, options)

    def verify(self, mission: Mission, mission_type: MissionType = MissionType.MISSION) -> list[str]:
        """What differs between the vehicle's list and `mission`'s (home at seq 0, as planned and as
        `upload` takes it), as this autopilot stores it; [] when it holds the mission. Home is
        not compared: ArduPilot keeps its own there, PX4 was never sent one."""
        items = mission.of_type(mission_type)
        if mission_type == MissionType.MISSION and not self.link.wants_home_item:
            items = items[1:]
        return self.link.verify(items, mission_type, timeout=self.timeout_s, skip_home=self.link.wants_home_item)

    def download(self, lists: Sequence[MissionType] = ALL_LISTS, *, quiet: bool = True) -> Download:
        """The vehicle's mission (and fence and rally points, by default) as one `Mission`, home first."""
        return download_mission(self.link, [MissionType.parse(t) for t in lists], timeout_s=self.timeout_s, quiet=quiet)

    def read_list(self, mission_type: MissionType = MissionType.MISSION) -> tuple[MissionItem, ...]:
        """One list as the vehicle holds and numbers it (PX4's mission without a home item), no
        progress bar: what `monitor` follows."""
        return tuple(self.link.download(MissionType.parse(mission_type), timeout=self.timeout_s))

    def clear(self, mission_type: MissionType | str = MissionType.MISSION) -> None:
        """Clear one list (or `MissionType.ALL`)."""
        self.link.clear(MissionType.parse(mission_type), timeout=self.timeout_s)

    # ------------------------------------------------------------------ flight

    def is_armed(self) -> bool:
        return self.link.is_armed()

    def mode(self) -> str:
        """The flight mode its last HEARTBEAT names ("unknown" before one)."""
        return self.link.mode()

    def require_disarmed(self) -> None:
        """LinkError unless the vehicle is disarmed: a flight is uploaded and started only on the
        ground (a vehicle already flying is watched, `gcs-planner monitor`, never re-tasked)."""
        if self.is_armed():
            raise LinkError(f"the vehicle is armed ({self.mode()}): fly uploads only to a disarmed vehicle; "
                            "watch it with `gcs-planner monitor`")

    def set_sim_speedup(self, speedup: float) -> bool:
        """Set a simulator's SIM_SPEEDUP; False when the vehicle has none (not a simulator)."""
        return self.link.set_sim_speedup(speedup)

    def fail_safe(self, action: FailSafe) -> str:
        """Command a fail-safe (hold, RTL, land) as this vehicle's mode (`FlightLink.fail_safe`); the
        mode's name. For a flight in the air that must not fly on along its mission."""
        return self.link.fail_safe(FailSafe(action))

    def start_mission(self) -> None:
        """ArduPilot's ground start: GUIDED, arm, AUTO, MISSION_START, each confirmed. Nothing else
        in this class commands the vehicle, but `fail_safe` and an upload with `set_current`."""
        self.link.start_mission()

    def follow(self, record: FlightRecord, *, link_timeout_s: float = 3.0, deadline: float | None = None,
               stop: Callable[[], bool] | None = None) -> Iterator[Event]:
        """The flight's events until it ends, `deadline` (time.monotonic) passes or `stop()` says so
        (`mavlink.flight.first_interrupt_stops`: Ctrl-C), filling `record`; sends only GCS
        HEARTBEATs. A silence of `link_timeout_s` is a link loss, recorded."""
        return self.link.follow(record, link_timeout=link_timeout_s, deadline=deadline, stop=stop)


def flight_record(sent: UploadResult) -> FlightRecord:
    """An empty record of the flight of the mission `sent` (as it went up: home at seq 0 or not)."""
    return FlightRecord(renumber(sent.lists[MISSION_TYPE_MISSION], MISSION_TYPE_MISSION), home_at_seq0=sent.home_sent)


def connect(url: str, *, signing_key: bytes | str | Path | None = None, timeout_s: float | None = None,
            heartbeat_timeout_s: float | None = None, item_timeout_s: float = DEFAULT_ITEM_TIMEOUT_S,
            retries: int = DEFAULT_RETRIES, baud: int | None = None, source_system: int = GCS_SYSTEM_ID,
            source_component: int = GCS_COMPONENT_ID, tlog: str | Path | None = None) -> Vehicle:
    """Open a link to a vehicle and wait for its HEARTBEAT.

    `url` is a pymavlink connection string: `udpout:HOST:PORT` (a vehicle listening on UDP),
    `udpin:0.0.0.0:14550` (wait for it), `tcp:HOST:5760`, `/dev/ttyUSB0,57600`. `signing_key`:
    the 32-byte MAVLink 2 key, or its key file. `timeout_s`: each operation's deadline (None:
    scales with the list), and the wait for the first HEARTBEAT unless `heartbeat_timeout_s`
    says otherwise (default 10 s). `item_timeout_s` and `retries`: the mission protocol's
    retransmissions. `tlog`: record everything received to this .tlog file.

    A mocked vehicle (`gcs-planner mock-vehicle`) stores and returns items as ArduPilot does:

    >>> import gcs_planner as gp
    >>> from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig
    >>> scenario = gp.load_scenario()
    >>> result = gp.plan(scenario, gp.PlanOptions(algorithm="rwoa", population=20, iterations=3, seed=7, force=True))
    >>> with MockVehicle(config=VehicleConfig(autopilot="ardupilot")) as mock, connect(mock.url) as vehicle:
    ...     sent = vehicle.upload(result.mission, scenario=scenario, force=True, verify=True)
    ...     held = vehicle.download()
    ...     vehicle.clear(gp.MissionType.ALL)
    ...     after = vehicle.download()
    >>> vehicle.autopilot, sent.verified, sent.home_sent  # ArduPilot keeps home at seq 0: sent
    (<Autopilot.ARDUPILOT: 'ardupilot'>, True, True)
    >>> sent.counts, held.counts  # home, takeoff, 14 waypoints, land; the scenario's 4 threats
    ({'mission': 17, 'fence': 4}, {'mission': 17, 'fence': 4, 'rally': 0})
    >>> after.counts
    {'mission': 0, 'fence': 0, 'rally': 0}

    A MAVSDK or QGroundControl URL is refused with pymavlink's spelling:

    >>> connect("udpin://0.0.0.0:14550")
    Traceback (most recent call last):
    ...
    gcs_planner.errors.BadConnectionString: connection: 'udpin://0.0.0.0:14550' is another tool's URL form; pymavlink spells it 'udpin:0.0.0.0:14550'
    """
    key = load_signing_key(signing_key) if isinstance(signing_key, (str, os.PathLike)) else signing_key
    link = FlightLink(url, tlog=Path(tlog) if tlog is not None else None, signing_key=key,
                      connect_timeout=next(t for t in (heartbeat_timeout_s, timeout_s, DEFAULT_CONNECT_TIMEOUT_S)
                                           if t is not None),
                      item_timeout=item_timeout_s, retries=retries, baud=baud, source_system=source_system,
                      source_component=source_component)
    return Vehicle(link, timeout_s)
