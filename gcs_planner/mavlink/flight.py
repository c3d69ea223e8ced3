"""The ground side of flying: start a mission only when asked, then follow the flight.

`FlightLink` is a `MissionLink` (upload, verify, ...) that can also command ArduPilot's
ground start — GUIDED, arm, AUTO, MAV_CMD_MISSION_START (DESIGN.md §4) — each confirmed by
its COMMAND_ACK, a refusal raised as `VehicleRejected` with the vehicle's own STATUSTEXT
("PreArm: ..."), and a fail-safe (`FailSafe`: hold, RTL, land, as the vehicle's mode) for a
flight that must not fly on along its mission. Nothing here is sent unless a caller asks: `follow` and `watch_only` send only
a GCS HEARTBEAT, which commands nothing and lets a `udpout:`/`tcpin:` vehicle find us.

`follow` turns the vehicle's stream into a `FlightRecord` — GLOBAL_POSITION_INT samples on the
vehicle's own clock (time_boot_ms, so a sped-up simulator's record is in simulated seconds),
MISSION_ITEM_REACHED (or, when those were lost, reached items inferred from MISSION_CURRENT
advancing), mode and arming changes, STATUSTEXT, HOME_POSITION, the battery's SYS_STATUS and
BATTERY_STATUS (for the energy flown) — and yields events as they happen. Silence longer than `link_timeout` is a link loss: it is recorded as a gap, the
connection is reopened every `link_timeout` until the vehicle is heard again, and the record
carries on. Once following, every message received updates the record, whichever exchange read
it (an in-flight upload's too), and `follow` yields its events next. Everything received goes to a `.tlog` in pymavlink's format (what `mavfile.recv_msg` writes:
an 8-byte big-endian microsecond timestamp, then the packet), which MAVExplorer, MAVProxy
and Mission Planner replay.
"""

from __future__ import annotations

import math
import socket
import struct
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, Callable, Iterator

from ..errors import ConnectionFailed, LinkError, VehicleRejected
from ..mission.items import CMD_NAV_LAND, CMD_NAV_RETURN_TO_LAUNCH, MissionItem
from ..mission.route import Route, RouteFrame, build_route, flown_items
from .link import MissionLink, open_connection
from .protocol import COPTER_MODES, distance_ne
from .signing import enable_signing
from .wire import mavlink, mavutil


class Outcome(StrEnum):
    """How a followed flight ended (flight.json's `outcome`)."""

    WATCHING = "watching"  # not ended yet
    LANDED = "landed"  # disarmed after flying
    COMPLETE = "complete"  # a mission ending in the air completed (the vehicle loiters)
    TIMEOUT = "timeout"  # the caller's deadline passed
    INTERRUPTED = "interrupted"  # the caller stopped watching (Ctrl-C)


class FailSafe(StrEnum):
    """What a vehicle is told to do when it must not fly on along its mission (`fly --on-no-route`):
    stop and hold where it is, return to launch, or land where it is."""

    HOLD = "hold"
    RTL = "rtl"
    LAND = "land"


# The mode each fail-safe is on ArduPilot, by the modes its HEARTBEAT's MAV_TYPE has (pymavlink's
# tables): Copter's BRAKE stops at once and holds (LOITER would drift on with the sticks' input);
# Plane has neither and circles in LOITER; Rover and Boat stop in HOLD. PX4's are its AUTO sub-modes
# (pymavlink's px4_map: "LOITER" is QGroundControl's Hold).
ARDUPILOT_FAIL_SAFE_MODES = {FailSafe.HOLD: ("BRAKE", "LOITER", "HOLD"), FailSafe.RTL: ("RTL",),
                             FailSafe.LAND: ("LAND",)}
PX4_FAIL_SAFE_MODES = {FailSafe.HOLD: "LOITER", FailSafe.RTL: "RTL", FailSafe.LAND: "LAND"}


class EventKind(StrEnum):
    """What `follow` saw happen."""

    SAMPLE = "sample"
    REACHED = "reached"
    MODE = "mode"
    ARMED = "armed"
    DISARMED = "disarmed"
    TEXT = "text"
    LINK_LOST = "link-lost"
    LINK_RESTORED = "link-restored"
    DONE = "done"


@dataclass(frozen=True)
class Sample:
    """One GLOBAL_POSITION_INT, with what the vehicle said last about its mode and mission."""

    t_s: float  # vehicle time since boot
    lat: float
    lon: float
    alt_m: float  # AMSL
    rel_alt_m: float  # above home
    vn: float  # m/s north, east, down
    ve: float
    vd: float
    seq: int  # the mission item being flown to (MISSION_CURRENT)
    mode: str
    armed: bool


@dataclass(frozen=True)
class PowerSample:
    """What the vehicle said of its battery (SYS_STATUS, BATTERY_STATUS) at vehicle time `t_s`."""

    t_s: float
    voltage_v: float | None
    current_a: float | None  # None: the vehicle does not measure it
    consumed_j: float | None = None  # BATTERY_STATUS energy_consumed (hJ on the wire); None when unknown


@dataclass
class Reached:
    seq: int
    t_s: float | None  # vehicle time; None if only inferred after a link loss
    inferred: bool = False


@dataclass
class LinkGap:
    lost_wall: float  # time.time() when the link was declared lost
    last_t_s: float | None  # the last vehicle time heard before
    restored_wall: float | None = None
    first_t_s: float | None = None  # the first vehicle time heard after

    @property
    def seconds(self) -> float | None:
        return None if self.restored_wall is None else self.restored_wall - self.lost_wall


@dataclass
class Event:
    """What `follow` yields."""

    kind: EventKind
    text: str = ""
    sample: Sample | None = None


@dataclass(frozen=True)
class PlanVersion:
    """One mission of the flight: the one it took off with (number 1) and each one replanned and
    made current in the air (`api.inflight`). `first_seq` is its first item flown (the junction
    with the version before: items before it are the previous version's, unchanged), `t_s` the
    vehicle time it became current (None before take-off), `reason` why it was made."""

    number: int
    items: tuple[MissionItem, ...]
    first_seq: int
    reason: str
    t_s: float | None = None
    planning_s: float | None = None  # wall time the planner took
    cost: float | None = None  # the planner's cost of the new route


@dataclass(frozen=True)
class ZoneAppeared:
    """A zone announced during the flight (a watched file, `add_zones`), in WGS84, at vehicle time `t_s`."""

    t_s: float | None
    source: str  # the file it came from, and the feature
    circle: bool
    lat: tuple[float, ...]  # a circle's centre, or a polygon's vertices
    lon: tuple[float, ...]
    radius_m: float = 0.0


@dataclass(frozen=True)
class FailSafeTaken:
    """A fail-safe commanded during the flight: at vehicle time `t_s`, the mode it became, and why."""

    t_s: float | None
    action: str
    mode: str
    reason: str


@dataclass(frozen=True)
class ReplanDecided:
    """One decision on announced zones (`api.inflight`): at vehicle time `t_s`, on what (`trigger`,
    the zone files), `outcome` ("unchanged", "new route", "fail-safe"), why, and the wall seconds
    of its parts: planning (the decision included), the gate, the upload with read-back and switch
    (`phases_s`: "upload", "verify", "set current"); `detect_s` from the file change seen to its
    zones read; `latency_s` from the change seen to the new mission verified on board."""

    t_s: float | None
    trigger: str
    outcome: str
    reason: str
    detect_s: float | None = None
    latency_s: float | None = None
    planning_s: float | None = None
    gate_s: float | None = None
    upload_s: float | None = None
    phases_s: dict[str, float] = field(default_factory=dict)


@dataclass
class FlightRecord:
    """Everything the flight report needs, and nothing it must not have lost."""

    items: tuple[MissionItem, ...]  # the mission as uploaded
    home_at_seq0: bool = True  # ArduPilot keeps home in seq 0; PX4 (upload --skip-home) flies it
    samples: list[Sample] = field(default_factory=list)
    reached: dict[int, Reached] = field(default_factory=dict)
    gaps: list[LinkGap] = field(default_factory=list)
    texts: list[tuple[float | None, int, str]] = field(default_factory=list)  # (t_s, severity, text)
    modes: list[tuple[float | None, str]] = field(default_factory=list)
    home: tuple[float, float, float] | None = None  # lat, lon, alt AMSL from HOME_POSITION
    battery_v: float | None = None
    power: list[PowerSample] = field(default_factory=list)  # the battery's telemetry, once a position gave a time
    outcome: Outcome = Outcome.WATCHING
    mode: str = ""
    armed: bool = False
    was_armed: bool = False
    seq: int = 0
    mission_state: int = 0
    _route: tuple | None = field(default=None, repr=False, compare=False)  # (frame, home, Route), the last built
    # replanning in flight (`fly --watch`): every mission version, the zones that appeared, the fail-safes taken
    versions: list[PlanVersion] = field(default_factory=list)
    decisions: list[ReplanDecided] = field(default_factory=list)
    zones: list[ZoneAppeared] = field(default_factory=list)
    fail_safes: list[FailSafeTaken] = field(default_factory=list)

    @property
    def first_seq(self) -> int:
        return 1 if self.home_at_seq0 else 0

    def switch_to(self, version: PlanVersion) -> None:
        """The vehicle now flies `version` (its items verified on board and made current): the
        route, the reached items and the report follow it from here."""
        self.items = version.items
        self.versions.append(version)
        self._route = None
    last_heard_s: float | None = None  # monotonic time of the vehicle's last message (follow)

    def state(self, now: float) -> str:
        """The vehicle as last heard: armed or not, mode, mission item, and, when that is stale (the
        link lost, or nothing for STALE_STATE_S), how long ago. Not the link's view: after a link
        loss the reopened connection knows nothing, and said "disarmed, mode unknown" of a vehicle
        whose last telemetry was armed in AUTO (issue 21)."""
        text = f"{'armed' if self.armed else 'disarmed'}, mode {self.mode or 'unknown'}, mission item {self.seq} of {len(self.items) - 1}"
        lost = bool(self.gaps) and self.gaps[-1].restored_wall is None
        if self.last_heard_s is not None and (lost or now - self.last_heard_s > STALE_STATE_S):
            text += f", as last heard {now - self.last_heard_s:.1f} s ago" + (" before the link was lost" if lost else "")
        return text

    @property
    def nav_seqs(self) -> list[int]:
        """Seqs the vehicle navigates to, in order, as `mission.route` flies them (ArduPilot's
        home, seq 0, is not one; nothing after a NAV_LAND, RTL or LOITER_UNLIM is)."""
        return [it.seq for it in flown_items(self.items, self.first_seq)]

    def route(self, frame: RouteFrame | None = None) -> Route:
        """The route these items make (`mission.route`), about the vehicle's home once HOME_POSITION
        said it (else item 0, as the gate takes it), in `frame` (default: the local frame about
        home, no terrain)."""
        home = self.home
        if self._route is None or self._route[0] is not frame or self._route[1] != home:
            if not self.items and home is None:
                home = (0.0, 0.0, 0.0)
            lat, lon = home[:2] if home is not None else (self.items[0].lat, self.items[0].lon)
            route = build_route(self.items, frame or RouteFrame.local(lat, lon), home=home, first_seq=self.first_seq)
            self._route = (frame, self.home, route)
        return self._route[2]

    @property
    def t_s(self) -> float | None:
        return self.samples[-1].t_s if self.samples else None

    def reached_in_order(self) -> list[int]:
        return [seq for seq in self.nav_seqs if seq in self.reached]

    def energy_used_j(self, t0: float, t1: float) -> float | None:
        """Energy drawn from vehicle time t0 to t1: BATTERY_STATUS's own count when the vehicle
        keeps one, else voltage x current integrated (trapezoids) over SYS_STATUS; None when
        neither was heard twice in that window."""
        inside = [p for p in self.power if t0 - 1e-9 <= p.t_s <= t1 + 1e-9]
        counted = [p for p in inside if p.consumed_j is not None]
        if len(counted) >= 2:
            return counted[-1].consumed_j - counted[0].consumed_j
        watts = [(p.t_s, p.voltage_v * p.current_a) for p in inside
                 if p.consumed_j is None and p.voltage_v is not None and p.current_a is not None]
        if len(watts) < 2:
            return None
        return sum(0.5 * (w0 + w1) * (b - a) for (a, w0), (b, w1) in zip(watts, watts[1:]))


STALE_STATE_S = 2.0  # two missed 1 Hz HEARTBEATs: the state shown is then given with its age
RECEIVE_BUFFER_BYTES = 4 << 20


@contextmanager
def first_interrupt_stops() -> Iterator[Callable[[], bool]]:
    """Ctrl-C as a flag that `follow` polls, not an exception raised wherever the signal lands.

    Why: a KeyboardInterrupt can land where Python swallows it (in a finalizer: "Exception
    ignored in ..."), and `follow` then ran on after the vehicle vanished, reconnecting forever
    (issue 21: 1 run in 7). The first SIGINT sets the flag and puts the previous handler back,
    so a second Ctrl-C interrupts at once. Outside the main thread (no signals there) the flag
    is never set.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    flag = threading.Event()
    previous = signal.getsignal(signal.SIGINT)

    def first(signum: int, frame: Any) -> None:
        flag.set()
        signal.signal(signal.SIGINT, previous)

    signal.signal(signal.SIGINT, first)
    try:
        yield flag.is_set
    finally:
        signal.signal(signal.SIGINT, previous)


def _enlarge_receive_buffer(conn: Any) -> None:
    """A sped-up simulator streams hundreds of datagrams a second in bursts; the kernel's default
    UDP buffer (~208 KiB, ~250 datagrams) overflows when a loaded machine deschedules us. Ask
    for 4 MiB (the OS caps it at net.core.rmem_max); a serial link has no socket and is left alone."""
    sock = getattr(conn, "port", None)
    if isinstance(sock, socket.socket):
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        except OSError:
            pass


def mode_name(heartbeat: Any) -> str:
    """ArduPilot or PX4 mode name of a HEARTBEAT, as MAVProxy prints it."""
    return mavutil.mode_string_v10(heartbeat)


class FlightLink(MissionLink):
    """A mission link that can start a mission on request and follow a flight."""

    def __init__(self, url: str, *, tlog: Path | None = None, signing_key: bytes | None = None,
                 **kwargs: Any) -> None:
        self.tlog = tlog
        self._record: FlightRecord | None = None  # the flight being followed (`follow`), fed by every receive
        self._pending: list[Event] = []  # what the vehicle's messages did to it, not yet yielded
        self._tlog = open(tlog, "ab") if tlog is not None else None  # before connecting: log the first HEARTBEAT too
        try:
            super().__init__(url, signing_key=signing_key, **kwargs)
        except BaseException:
            self._close_tlog()
            raise
        self._signing_key = signing_key
        _enlarge_receive_buffer(self._conn)
        self.texts: list[str] = []  # STATUSTEXT heard during the last command

    def _close_tlog(self) -> None:
        if self._tlog is not None:
            self._tlog.close()
            self._tlog = None

    def close(self) -> None:
        self._close_tlog()
        super().close()

    def _recv(self, until: float) -> Any | None:
        """Every message received also goes to the .tlog, as mavfile.recv_msg logs it (pymavlink's
        UDP links do not log, so we write the same record: 8-byte big-endian usec + packet)."""
        msg = super()._recv(until)
        if msg is not None and self._tlog is not None:
            self._tlog.write(struct.pack(">Q", int(time.time() * 1.0e6) & ~3) + msg.get_msgbuf())
        return msg

    def _record_tap(self, msg: Any) -> None:
        """A tap (`MissionLink.taps`) while following: the record goes on while an in-flight upload
        or a command holds the link; every position the vehicle sends is one, whichever exchange read it."""
        if self._record is not None and self._from_target(msg):
            self._pending.extend(self._absorb(self._record, msg))

    def heartbeat(self) -> Any | None:
        """The vehicle's last HEARTBEAT (pymavlink keeps the last message of each type per system)."""
        state = self._conn.sysid_state.get(self.target_system)
        return state.messages.get("HEARTBEAT") if state is not None else None

    def is_armed(self) -> bool:
        hb = self.heartbeat()
        return bool(hb is not None and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def mode(self) -> str:
        hb = self.heartbeat()
        return mode_name(hb) if hb is not None else "unknown"

    # ------------------------------------------------------------------ commands (only when asked)

    def command(self, command: int, *params: float, what: str, ack_id: int | None = None,
                timeout: float | None = None) -> None:
        """COMMAND_LONG, retransmitted with a rising confirmation until its COMMAND_ACK; a result
        other than ACCEPTED raises VehicleRejected naming the result and the vehicle's STATUSTEXT."""
        ack_id = command if ack_id is None else ack_id
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        confirmation = [0]
        self.texts = []

        def send() -> None:
            self._conn.mav.command_long_send(*self._target, command, confirmation[0], *p)
            confirmation[0] = min(confirmation[0] + 1, 255)

        def accept(msg: Any) -> Any:
            if msg.get_type() == "STATUSTEXT":
                self.texts.append(msg.text)
            elif msg.get_type() == "COMMAND_ACK" and msg.command == ack_id:
                return msg
            return None

        self._drain()
        ack = self._exchange(send, accept, f"COMMAND_ACK for {what}", self._deadline(timeout, 0))
        if ack.result != mavlink.MAV_RESULT_ACCEPTED:
            entry = mavlink.enums["MAV_RESULT"].get(ack.result)
            label = entry.name if entry else str(ack.result)
            said = f" ({'; '.join(self.texts)})" if self.texts else ""
            raise VehicleRejected(f"vehicle refused {what}: {label}{said}", ack.result, label)

    def modes(self) -> dict[str, int]:
        """The vehicle's ArduPilot custom modes by name, from its HEARTBEAT's MAV_TYPE (Copter's
        and Plane's numbers differ: Copter's AUTO, 3, is Plane's TRAINING); Copter's when no
        HEARTBEAT names a type pymavlink knows."""
        hb = self.heartbeat()
        return (mavutil.mode_mapping_byname(hb.type) if hb is not None else None) or COPTER_MODES

    def set_mode(self, name: str, *, timeout: float | None = None) -> None:
        """An ArduPilot mode by name, with MAV_CMD_DO_SET_MODE (custom mode), numbered for this
        vehicle's type."""
        self.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, self.modes()[name],
                     what=f"mode {name}", timeout=timeout)

    def fail_safe(self, action: FailSafe, *, timeout: float | None = None) -> str:
        """Command `action` (hold, RTL, land) as this vehicle's mode, confirmed by its COMMAND_ACK;
        the mode's name. Only a flight the operator started (`--arm`) or is following calls this."""
        hb = self.heartbeat()
        if hb is not None and hb.autopilot == mavlink.MAV_AUTOPILOT_PX4:
            name = PX4_FAIL_SAFE_MODES[action]
            base, main, sub = mavutil.px4_map[name]
            self.command(mavlink.MAV_CMD_DO_SET_MODE, base, main, sub, what=f"mode {name}", timeout=timeout)
            return name
        modes = self.modes()
        name = next((m for m in ARDUPILOT_FAIL_SAFE_MODES[action] if m in modes), None)
        if name is None:
            raise VehicleRejected(f"this vehicle has no mode for {action}: use another --on-no-route",
                                  mavlink.MAV_RESULT_UNSUPPORTED, "MAV_RESULT_UNSUPPORTED")
        self.set_mode(name, timeout=timeout)
        return name

    def arm(self, *, timeout: float | None = None) -> None:
        self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, what="arming", timeout=timeout)

    def start_mission(self, *, timeout: float | None = None) -> None:
        """ArduPilot's ground start: GUIDED, arm, AUTO, MAV_CMD_MISSION_START (0, 0)."""
        hb = self.heartbeat()
        if hb is not None and hb.autopilot != mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
            raise VehicleRejected("starting a mission is implemented for ArduPilot's modes only: start it from the "
                                  "vehicle's own ground station and follow it without arming",
                                  mavlink.MAV_RESULT_UNSUPPORTED, "MAV_RESULT_UNSUPPORTED")
        if self.modes() != COPTER_MODES:  # a plane, rover or sub: not Copter's ground start
            raise VehicleRejected("starting a mission is implemented for ArduCopter's ground start (GUIDED, arm, AUTO) "
                                  "only: start this vehicle's mission from its own ground station and follow it "
                                  "without arming", mavlink.MAV_RESULT_UNSUPPORTED, "MAV_RESULT_UNSUPPORTED")
        self.set_mode("GUIDED", timeout=timeout)
        self.arm(timeout=timeout)
        self.set_mode("AUTO", timeout=timeout)
        self.command(mavlink.MAV_CMD_MISSION_START, 0, 0, what="mission start", timeout=timeout)

    def set_sim_speedup(self, speedup: float, *, timeout: float = 3.0) -> bool:
        """Set SITL's SIM_SPEEDUP parameter; False when the vehicle has none (not a simulator)."""
        mav = self._conn.mav
        try:
            self._exchange(
                lambda: mav.param_set_send(*self._target, b"SIM_SPEEDUP", float(speedup), mavlink.MAV_PARAM_TYPE_REAL32),
                lambda m: m if m.get_type() == "PARAM_VALUE" and m.param_id.rstrip("\x00") == "SIM_SPEEDUP"
                and abs(m.param_value - speedup) < 1e-3 else None,
                "PARAM_VALUE SIM_SPEEDUP", time.monotonic() + timeout)
        except LinkError:  # no answer: no such parameter
            return False
        return True

    # ------------------------------------------------------------------ following

    def _reopen(self) -> None:
        """A fresh connection to the same URL (the old socket may be dead: TCP EOF, a new address)."""
        try:
            self._conn.close()
        except OSError:
            pass
        self._conn = open_connection(self.url)
        _enlarge_receive_buffer(self._conn)
        if self._signing_key is not None:
            enable_signing(self._conn.mav, self._signing_key)
        self.request_telemetry()

    def follow(self, record: FlightRecord, *, link_timeout: float = 3.0,
               deadline: float | None = None, stop: Callable[[], bool] | None = None) -> Iterator[Event]:
        """Events of the flight until it ends (disarmed after flying, or a mission completed in the
        air), `deadline` (monotonic) passes, or `stop()` says so (outcome "interrupted": see
        `first_interrupt_stops`). Sends nothing but GCS HEARTBEATs."""
        last_heard = time.monotonic()
        next_beat = next_reopen = 0.0
        gap: LinkGap | None = None
        if self._record is not record:
            self._record, self._pending = record, []
            if self._record_tap not in self.taps:
                self.taps.append(self._record_tap)
            if (hb := self.heartbeat()) is not None:  # the state commands just changed (their ACKs came first)
                record.last_heard_s = last_heard
                yield from self._absorb(record, hb)
        self.request_telemetry()  # ArduPilot streams nothing until asked
        while True:
            yield from self._take_pending()  # what arrived during another exchange (an in-flight upload)
            if record.outcome in (Outcome.LANDED, Outcome.COMPLETE):
                yield Event(EventKind.DONE, record.outcome)
                return
            now = time.monotonic()
            if stop is not None and stop():
                record.outcome = Outcome.INTERRUPTED
                yield Event(EventKind.DONE, Outcome.INTERRUPTED)
                return
            if deadline is not None and now >= deadline:
                record.outcome = Outcome.TIMEOUT
                yield Event(EventKind.DONE, Outcome.TIMEOUT)
                return
            if now >= next_beat:
                try:
                    self._conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                except OSError:
                    pass
                next_beat = now + 1.0
            try:
                msg = self._recv(min(now + 0.1, next_beat))
            except (ConnectionFailed, OSError):
                msg, last_heard = None, min(last_heard, now - link_timeout)  # a dead socket: lost at once
            if msg is None or not self._from_target(msg):
                if gap is None and now - last_heard > link_timeout:
                    gap = LinkGap(time.time(), record.t_s)
                    record.gaps.append(gap)
                    next_reopen = now
                    yield Event(EventKind.LINK_LOST, f"link lost: nothing from the vehicle for {link_timeout:g} s "
                                             f"(last heard at t={record.t_s or 0:.1f} s); reconnecting")
                if gap is not None and now >= next_reopen:
                    try:
                        self._reopen()
                    except (ConnectionFailed, OSError):
                        pass
                    next_reopen = now + link_timeout
                continue
            last_heard = record.last_heard_s = now
            events = self._take_pending()
            if gap is not None and record.samples and msg.get_type() == "GLOBAL_POSITION_INT":
                gap.restored_wall, gap.first_t_s = time.time(), record.t_s
                yield Event(EventKind.LINK_RESTORED, f"link restored after {gap.seconds:.1f} s; vehicle time "
                                             f"{gap.last_t_s or 0:.1f} -> {gap.first_t_s:.1f} s")
                gap = None
            yield from events
            if record.outcome in (Outcome.LANDED, Outcome.COMPLETE):
                yield Event(EventKind.DONE, record.outcome)
                return

    def _take_pending(self) -> list[Event]:
        events, self._pending = self._pending, []
        return events

    def _absorb(self, record: FlightRecord, msg: Any) -> Iterator[Event]:
        """Update the record with one message from the vehicle; the events it makes."""
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type == mavlink.MAV_TYPE_GCS:
                return
            armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            mode = mode_name(msg)
            if mode != record.mode:
                record.mode = mode
                record.modes.append((record.t_s, mode))
                yield Event(EventKind.MODE, f"mode {mode}")
            if armed != record.armed:
                record.armed = armed
                if armed:
                    record.was_armed = True
                    yield Event(EventKind.ARMED, "armed")
                else:
                    yield Event(EventKind.DISARMED, "disarmed")
                    if record.was_armed:
                        record.outcome = Outcome.LANDED
        elif kind == "GLOBAL_POSITION_INT":
            s = Sample(msg.time_boot_ms / 1000.0, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0,
                       msg.relative_alt / 1000.0, msg.vx / 100.0, msg.vy / 100.0, msg.vz / 100.0,
                       record.seq, record.mode, record.armed)
            if record.samples and s.t_s <= record.samples[-1].t_s:
                return  # a duplicate or a reordered packet
            record.samples.append(s)
            yield Event(EventKind.SAMPLE, sample=s)
        elif kind == "MISSION_ITEM_REACHED":
            if msg.seq not in record.reached:
                record.reached[msg.seq] = Reached(msg.seq, record.t_s)
                yield Event(EventKind.REACHED, f"reached item {msg.seq}")
        elif kind == "MISSION_CURRENT":
            yield from self._current(record, msg)
        elif kind == "STATUSTEXT":
            record.texts.append((record.t_s, msg.severity, msg.text))
            yield Event(EventKind.TEXT, msg.text)
        elif kind == "HOME_POSITION":
            record.home = (msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1000.0)
        elif kind == "SYS_STATUS" and msg.voltage_battery != 65535:
            record.battery_v = msg.voltage_battery / 1000.0
            if record.t_s is not None:
                amps = msg.current_battery / 100.0 if msg.current_battery != -1 else None  # cA; -1: not measured
                record.power.append(PowerSample(record.t_s, record.battery_v, amps))
        elif kind == "BATTERY_STATUS" and record.t_s is not None and msg.energy_consumed != -1:
            volts = msg.voltages[0] / 1000.0 if msg.voltages[0] != 65535 else None  # mV of the first cell group
            amps = msg.current_battery / 100.0 if msg.current_battery != -1 else None
            record.power.append(PowerSample(record.t_s, volts, amps, msg.energy_consumed * 100.0))

    @staticmethod
    def _current(record: FlightRecord, msg: Any) -> Iterator[Event]:
        """MISSION_CURRENT: items skipped over while armed were reached even if their
        MISSION_ITEM_REACHED was lost (a link gap); a completed mission flown in the air ends it."""
        previous, record.seq = record.seq, msg.seq
        record.mission_state = getattr(msg, "mission_state", 0)
        complete = record.mission_state == mavlink.MISSION_STATE_COMPLETE and record.was_armed
        if (record.armed and msg.seq > previous) or complete:
            last = msg.seq + 1 if complete else msg.seq  # a completed mission has done its current item too
            for seq in record.nav_seqs:
                if min(previous, msg.seq) <= seq < last and seq not in record.reached:
                    record.reached[seq] = Reached(seq, None, inferred=True)
                    yield Event(EventKind.REACHED, f"reached item {seq} (inferred from MISSION_CURRENT)")
        nav = record.nav_seqs
        if (record.mission_state == mavlink.MISSION_STATE_COMPLETE and record.armed and nav
                and record.items[nav[-1]].command not in (CMD_NAV_LAND, CMD_NAV_RETURN_TO_LAUNCH)
                and nav[-1] in record.reached):
            record.outcome = Outcome.COMPLETE


def next_target(record: FlightRecord) -> tuple[int, float | None]:
    """The item being flown to and the horizontal distance to where it takes the vehicle (the
    route's point for it: "here" for lat/lon 0/0, home for RTL) from the last sample."""
    seq = record.seq
    if not record.samples or not 0 < seq < len(record.items):
        return seq, None
    target, s = record.route().target(seq), record.samples[-1]
    if target is None:
        return seq, None
    return seq, math.hypot(*distance_ne(s.lat, s.lon, target.lat, target.lon))

