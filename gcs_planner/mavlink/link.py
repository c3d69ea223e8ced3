"""The ground side of the MAVLink mission protocol, on pymavlink, in MAVLink 2.

`MissionLink(url)` opens a connection, waits for the vehicle's HEARTBEAT to learn its system
and component ids, then `upload`, `download`, `clear` and `set_current` mission, fence or rally
lists. Every exchange retransmits after `item_timeout` and gives up after `retries`
retransmissions, and every operation also has an overall deadline, so each failure is a
`LinkError` with a sentence saying what was missing, never a hang. `compare_items` is the
verification: what the vehicle returned against what was sent.

The HEARTBEAT also names the autopilot (`link.autopilot`: ardupilot, px4 or generic), which
decides whether seq 0 is sent as home and what a readback may differ in (`autopilots`).

Connection strings (pymavlink's, plus two serial spellings; MAVSDK/QGC URLs such as
`udpin://0.0.0.0:14550` or `udp://:14550` are refused with the pymavlink spelling to use):
  udpin:HOST:PORT     listen for the vehicle (SITL's default output 14550)
  udpout:HOST:PORT    send to a vehicle listening on UDP
  tcp:HOST:PORT       connect to a vehicle (ArduPilot SITL serves tcp:127.0.0.1:5760)
  tcpin:HOST:PORT     wait for the vehicle to connect
  /dev/ttyUSB0,57600  serial:/dev/ttyACM0:115200  /dev/ttyACM0 (115200 baud)
"""

from __future__ import annotations

import math
import re
import time
from typing import Any, Callable, Sequence

from ..errors import (BadConnectionString, ConnectionFailed, InputError, LinkError, LinkTimeout, SigningFailure,
                      VehicleRejected)
from ..mission.items import (GLOBAL_FRAMES, MISSION_TYPE_ALL, MISSION_TYPE_FENCE, MISSION_TYPE_MISSION,
                             MISSION_TYPE_NAMES, MISSION_TYPE_RALLY, MissionItem, home_item, plain_frame, renumber)
from .autopilots import GENERIC, PX4, autopilot_of, expected_readback, wants_home_item
from .endpoints import parse_endpoint, resolve
from .protocol import ITEM_TYPES, REQUEST_TYPES, item_from_message, result_name, send_item
from .signing import enable_signing
from .wire import mavlink, mavutil

DEFAULT_ITEM_TIMEOUT_S = 1.5  # the mission protocol's suggested per-message timeout
DEFAULT_RETRIES = 5
GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = mavlink.MAV_COMP_ID_MISSIONPLANNER
_SERIAL = re.compile(r"^(?:serial:)?(?P<dev>/dev/[^,:]+|COM\d+)(?:[,:](?P<baud>\d+))?$")
_NETWORK_PREFIXES = ("udpin:", "udpout:", "udp:", "tcp:", "tcpin:")
_OTHER_TOOL_URL = re.compile(r"^(?P<scheme>[a-z]+)://(?P<rest>.*)$")
DEFAULT_BAUD = 115200
# MAV_MISSION_NO_SPACE this soon after the vehicle's boot (its SYSTEM_TIME.time_boot_ms) means its
# mission storage is not up yet, not a mission too large: ArduPilot SITL answers so for its first
# seconds, up to ~30 s on a loaded machine (../shared/sitl/README.md). Retried after these pauses
# (wall seconds; bounded: ~40 s in all), then reported as a mission too large for the vehicle.
BOOT_GRACE_S = 60.0
NO_SPACE_BACKOFF_S = (0.5, 1.0, 2.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0)


class ListLeftUnknown(LinkError):
    """An upload that failed after the vehicle had begun taking it (it accepted MISSION_COUNT and
    asked for items). ArduPilot writes mission and rally items into its storage as they arrive,
    so the vehicle may now hold old and new items mixed: nothing about its list is known until
    it is read back. `cause` is the failure itself (a timeout, a refused item, ...)."""

    def __init__(self, cause: LinkError, mission_type: int, items_taken: int, items_sent: int) -> None:
        name = MISSION_TYPE_NAMES[mission_type]
        super().__init__(f"{cause}; the vehicle's {name} is now unknown: it had taken {items_taken} of the "
                         f"{items_sent} new items, and ArduPilot writes items as they arrive, so it may hold old "
                         f"and new ones mixed; read it with `gcs-planner download`, and upload again before flying")
        self.cause = cause
        self.mission_type = mission_type
        self.items_taken = items_taken


def pymavlink_spelling(url: str) -> str | None:
    """The pymavlink form of a MAVSDK/QGC-style URL (`udpin://0.0.0.0:14550` ->
    `udpin:0.0.0.0:14550`, `udp://:14550` -> `udpin:0.0.0.0:14550`), or None if it is not one."""
    match = _OTHER_TOOL_URL.match(url)
    if match is None:
        return None
    scheme, rest = match["scheme"], match["rest"]
    if scheme == "serial":  # serial:///dev/ttyUSB0:57600
        device, _, baud = rest.rpartition(":") if rest.count(":") else (rest, "", "")
        return f"{device},{baud}" if baud.isdigit() else rest
    host, _, port = rest.rpartition(":")
    if scheme == "udp":  # MAVSDK's old udp://[host]:port listens
        scheme = "udpin"
    return f"{scheme}:{host or ('0.0.0.0' if scheme in ('udpin', 'tcpin') else '127.0.0.1')}:{port}"


def open_connection(url: str, source_system: int = GCS_SYSTEM_ID,
                    source_component: int = GCS_COMPONENT_ID, baud: int | None = None) -> Any:
    """A pymavlink connection for one of the documented connection strings; `baud` for serial
    devices (a baud rate in the string itself wins only if they agree)."""
    for name, value, low in (("source_system", source_system, 1), ("source_component", source_component, 0)):
        if not low <= value <= 255:
            raise InputError(None, name, f"must be within [{low}, 255], got {value}")
    spelling = pymavlink_spelling(url)
    if spelling is not None:
        raise BadConnectionString(f"{url!r} is another tool's URL form; pymavlink spells it {spelling!r}")
    serial = _SERIAL.match(url)
    if not serial and not url.startswith(_NETWORK_PREFIXES):
        raise BadConnectionString(f"unsupported connection string {url!r} (use udpin:, udpout:, tcp:, "
                                  "tcpin:HOST:PORT or a serial device like /dev/ttyUSB0,57600)")
    if serial and baud is not None and serial["baud"] and int(serial["baud"]) != baud:
        raise InputError(None, "baud", f"{baud} contradicts the baud rate {serial['baud']} in {url!r}")
    if baud is not None and baud <= 0:
        raise InputError(None, "baud", f"must be positive, got {baud}")
    if not serial:  # a typo is bad input (exit 2); an unresolvable host a link failure naming it
        resolve(parse_endpoint(url), url)
    try:
        if serial:
            conn = mavutil.mavlink_connection(serial["dev"], baud=int(serial["baud"] or baud or DEFAULT_BAUD),
                                              source_system=source_system, source_component=source_component)
        else:
            conn = mavutil.mavlink_connection(url, source_system=source_system,
                                              source_component=source_component, retries=0)
    except (ValueError, OverflowError) as exc:  # a malformed host or port: bad input, not a link failure
        raise BadConnectionString(f"{url}: {exc}") from None
    except OSError as exc:  # includes pyserial's SerialException (a missing or busy device)
        raise ConnectionFailed(f"cannot open {url}: {exc}") from None
    if isinstance(conn, mavutil.mavtcp):
        # pymavlink prints "EOF on TCP socket" and spins on a closed peer: make it an error
        def closed() -> None:
            raise ConnectionFailed(f"{url}: the vehicle closed the connection")
        conn.handle_eof = conn.handle_disconnect = closed
    return conn


def _same(a: float, b: float, rel: float) -> bool:
    """Equal to `rel` relative precision (absolute below 1); NaN equals NaN."""
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= rel * max(1.0, abs(a))


def compare_items(sent: Sequence[MissionItem], got: Sequence[MissionItem], *, autopilot: str = GENERIC,
                  skip_home: bool = True, alt_tol_m: float = 0.01, param_tol: float = 1e-4) -> list[str]:
    """Differences between a sent list and the list read back, one sentence each.

    Each sent item is first turned into what `autopilot` stores of it (`autopilots.
    expected_readback`: ArduPilot's +-1 land direction, dropped params, whole centimetres);
    frames are compared modulo INT/non-INT (PX4 returns 6 for 3); seq 0 is skipped for
    missions when `skip_home` (ArduPilot writes its real home there); lat/lon must match to the
    integer (1e-7 deg), altitude to 1 cm, params to float32 precision (NaN equals NaN).
    """
    diffs = [] if len(sent) == len(got) else [f"vehicle holds {len(got)} items, {len(sent)} were sent"]
    for sent_item, b in zip(sent, got):
        if skip_home and sent_item.seq == 0 and sent_item.mission_type == MISSION_TYPE_MISSION:
            continue
        a = expected_readback(sent_item, autopilot)
        where = f"item {a.seq}"
        if a.command != b.command:
            diffs.append(f"{where}: command {b.command}, sent {a.command}")
        if plain_frame(a.frame) != plain_frame(b.frame):
            diffs.append(f"{where}: frame {b.frame}, sent {a.frame}")
        if a.frame in GLOBAL_FRAMES and (a.x, a.y) != (b.x, b.y):
            diffs.append(f"{where}: position {b.x},{b.y}, sent {a.x},{a.y} (1e-7 deg)")
        if abs(a.z - b.z) > alt_tol_m:
            diffs.append(f"{where}: altitude {b.z:.3f} m, sent {a.z:.3f} m")
        for k, (pa, pb, raw) in enumerate(zip(a.params, b.params, sent_item.params), start=1):
            if not _same(pa, pb, param_tol):
                kept = "" if _same(pa, raw, 0.0) else f", kept as {pa:g}"
                diffs.append(f"{where}: param{k} {pb:g}, sent {raw:g}{kept}")
        if a.autocontinue != b.autocontinue:
            diffs.append(f"{where}: autocontinue {b.autocontinue}, sent {a.autocontinue}")
    return diffs


def _denied_hint(result: int) -> str:
    """What MAV_MISSION_DENIED means in practice: ArduPilot (and the mock) refuse a second
    source while one upload is in progress, and refuse reads until it ends."""
    if result != mavlink.MAV_MISSION_DENIED:
        return ""
    return ": another ground station is uploading to the vehicle (or its list is read-only); try again when it has finished"


class MissionLink:
    """A connection to one vehicle, for mission-protocol operations. Use as a context manager."""

    def __init__(self, url: str, *, signing_key: bytes | None = None, connect_timeout: float = 10.0,
                 item_timeout: float = DEFAULT_ITEM_TIMEOUT_S, retries: int = DEFAULT_RETRIES,
                 source_system: int = GCS_SYSTEM_ID, source_component: int = GCS_COMPONENT_ID,
                 baud: int | None = None) -> None:
        self.url = url
        self.item_timeout = item_timeout
        self.retries = retries
        self.bad_signatures = 0
        self.autopilot = GENERIC  # from the vehicle's HEARTBEAT: ardupilot, px4 or generic
        self._answers = 0  # replies accepted in the current operation; 0 suggests signing trouble
        # observers of every message received, whichever exchange reads it (the terrain server answers
        # TERRAIN_REQUESTs that arrive during an upload or a flight this way)
        self.taps: list[Callable[[Any], None]] = []
        self._conn = open_connection(url, source_system, source_component, baud)
        try:
            if signing_key is not None:
                enable_signing(self._conn.mav, signing_key)
            self.target_system, self.target_component = self._wait_heartbeat(connect_timeout)
        except BaseException:
            self._conn.close()
            raise

    def __enter__(self) -> MissionLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._conn.close()

    @property
    def wants_home_item(self) -> bool:
        """Whether mission seq 0 is home for this vehicle (ArduPilot) or a flown item (PX4)."""
        return wants_home_item(self.autopilot)

    @property
    def mav(self) -> Any:
        """The connection's MAVLink encoder (the current one: `FlightLink` reopens its connection)."""
        return self._conn.mav

    @property
    def _target(self) -> tuple[int, int]:
        return (self.target_system, self.target_component)

    # ------------------------------------------------------------------ receiving

    def _recv(self, until: float) -> Any | None:
        """The next message before `until` (monotonic), counting rejected signatures."""
        while True:
            msg = self._conn.recv_msg()
            if msg is not None:
                if msg.get_type() == "BAD_DATA":
                    self.bad_signatures += "signature" in str(getattr(msg, "reason", ""))
                    continue
                for tap in self.taps:
                    tap(msg)
                return msg
            remaining = until - time.monotonic()
            if remaining <= 0:
                return None
            self._conn.select(min(remaining, 0.05))

    def _from_target(self, msg: Any) -> bool:
        """From our vehicle, and for us (not an answer to another ground station on the link)."""
        return (msg.get_srcSystem() == self.target_system and msg.get_srcComponent() == self.target_component
                and getattr(msg, "target_system", 0) in (0, self._conn.mav.srcSystem)
                and getattr(msg, "target_component", 0) in (0, self._conn.mav.srcComponent))

    def _hint(self) -> str:
        if self.bad_signatures:
            return f"; {self.bad_signatures} packets had an invalid signature (wrong signing key?)"
        if self._answers == 0:
            return "; the vehicle answered nothing (if it requires MAVLink signing, give its signing key)"
        return ""

    def _wait_heartbeat(self, timeout: float) -> tuple[int, int]:
        """Ids of the first vehicle HEARTBEAT (not a GCS, not a component without autopilot)."""
        deadline = time.monotonic() + timeout
        next_beat = 0.0
        while (now := time.monotonic()) < deadline:
            if now >= next_beat:  # lets udpout:/tcp: vehicles learn where we are
                self._conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                next_beat = now + 1.0
            msg = self._recv(min(deadline, next_beat))
            if (msg is not None and msg.get_type() == "HEARTBEAT" and msg.type != mavlink.MAV_TYPE_GCS
                    and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID):
                self.autopilot = autopilot_of(msg.autopilot)
                return msg.get_srcSystem(), msg.get_srcComponent()
        hint = self._hint() if self.bad_signatures else ""
        raise self._timeout(f"no HEARTBEAT from a vehicle on {self.url} within {timeout:g} s{hint}")

    def _drain(self) -> None:
        """Start an operation: drop what is queued (late duplicates of an earlier exchange)."""
        self._answers = 0
        while self._recv(time.monotonic()) is not None:
            pass

    def _deadline(self, timeout: float | None, count: int) -> float:
        """Overall bound: the caller's, else room for every item to need a couple of retries."""
        budget = timeout if timeout is not None else 10.0 + 3 * self.item_timeout * max(count, 1)
        return time.monotonic() + budget

    def _exchange(self, send: Callable[[], None], accept: Callable[[Any], Any], what: str, deadline: float) -> Any:
        """Send, wait for a message `accept` takes; retransmit on timeout, up to `retries` times."""
        for _ in range(self.retries + 1):
            send()
            until = min(time.monotonic() + self.item_timeout, deadline)
            while (msg := self._recv(until)) is not None:
                if self._from_target(msg) and (answer := accept(msg)) is not None:
                    self._answers += 1
                    return answer
            if time.monotonic() >= deadline:
                raise self._timeout(f"operation deadline passed while waiting for {what}{self._hint()}")
        raise self._timeout(f"no {what} after {self.retries} retries ({self.item_timeout:g} s each){self._hint()}")

    def _timeout(self, message: str) -> LinkError:
        """A timeout, typed as a signing failure when rejected signatures explain the silence."""
        return SigningFailure(message) if self.bad_signatures else LinkTimeout(message)

    # ------------------------------------------------------------------ operations

    def upload(self, items: Sequence[MissionItem], mission_type: int = MISSION_TYPE_MISSION, *,
               timeout: float | None = None, on_item: Callable[[int], None] | None = None) -> None:
        """Write `items` (renumbered 0..n-1) as the vehicle's list of this type.

        Answers MISSION_REQUEST_INT and legacy MISSION_REQUEST (ArduPilot) with
        MISSION_ITEM_INT; done on MISSION_ACK accepted after the last item was sent.
        MAV_MISSION_NO_SPACE within `BOOT_GRACE_S` of the vehicle's boot is retried (its storage
        is still coming up), later it is a mission too large for the vehicle. A failure after
        the vehicle began taking items is `ListLeftUnknown`: its list may be a mixture now.
        """
        items = renumber(items, mission_type)
        name = MISSION_TYPE_NAMES[mission_type]
        for pause in (*NO_SPACE_BACKOFF_S, None):
            try:
                return self._upload_once(items, mission_type, timeout, on_item)
            except VehicleRejected as exc:
                if exc.result != mavlink.MAV_MISSION_NO_SPACE:
                    raise
                uptime = self.uptime_s()
                if pause is None or uptime is None or uptime >= BOOT_GRACE_S:
                    booting = uptime is not None and uptime < BOOT_GRACE_S
                    why = (f"still refused {len(NO_SPACE_BACKOFF_S)} retries later, {uptime:.0f} s after its boot"
                           if booting else f"the {name} is too large for the vehicle: {len(items)} items")
                    raise VehicleRejected(f"{exc}: {why}", exc.result, exc.result_name) from None
                time.sleep(pause)

    def _upload_once(self, items: tuple[MissionItem, ...], mission_type: int, timeout: float | None,
                     on_item: Callable[[int], None] | None) -> None:
        """One upload attempt: MISSION_COUNT, the items the vehicle asks for, its ACK."""
        name = MISSION_TYPE_NAMES[mission_type]
        deadline = self._deadline(timeout, len(items))
        self._drain()
        requested = -1  # the item the vehicle asked for last; -1 while MISSION_COUNT is unanswered
        last_sent = not items

        def send() -> None:
            if requested < 0:
                self._conn.mav.mission_count_send(*self._target, len(items), mission_type)
            else:
                send_item(self._conn.mav, self._target, items[requested])

        def accept(msg: Any) -> Any:
            kind = msg.get_type()
            if getattr(msg, "mission_type", None) != mission_type:
                return None
            if kind in REQUEST_TYPES and max(requested, 0) <= msg.seq < len(items):
                return msg  # a lower seq is a stale duplicate: requests only move forward
            if kind == "MISSION_ACK":
                if msg.type == mavlink.MAV_MISSION_INVALID_SEQUENCE:
                    # ArduPilot's answer to an item it did not ask for (MissionItemProtocol::
                    # handle_mission_item), e.g. our late answer to its re-request of an item it
                    # has since taken: it goes on asking for the one it wants (measured on Copter
                    # SITL at speedup 30 on a loaded machine, where this used to end the upload)
                    return None
                if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                    raise VehicleRejected(f"vehicle refused the {name} upload: {result_name(msg.type)}"
                                          f"{_denied_hint(msg.type)}", msg.type, result_name(msg.type))
                if last_sent:
                    return msg
            return None

        while True:
            waiting = "MISSION_ACK" if last_sent else f"request for {name} item {requested + 1}"
            try:
                msg = self._exchange(send, accept, waiting, deadline)
            except (LinkError, KeyboardInterrupt) as exc:
                if isinstance(exc, (LinkTimeout, KeyboardInterrupt)):
                    # tell the vehicle we gave up (the protocol's cancel), so it stops refusing other
                    # transfers now rather than after its own upload timeout (ArduPilot: 8 s)
                    self._conn.mav.mission_ack_send(*self._target, mavlink.MAV_MISSION_OPERATION_CANCELLED,
                                                    mission_type)
                swaps_whole = self.autopilot == PX4 and mission_type == MISSION_TYPE_MISSION
                if requested < 0 or swaps_whole or not isinstance(exc, LinkError):
                    # refused or unanswered at MISSION_COUNT: the list was not touched; PX4 writes a
                    # mission into its other dataman slot and swaps on completion
                    raise
                raise ListLeftUnknown(exc, mission_type, requested, len(items)) from exc
            if msg.get_type() == "MISSION_ACK":
                return
            requested = msg.seq
            last_sent = last_sent or requested == len(items) - 1
            if on_item is not None:
                on_item(requested)

    def download(self, mission_type: int = MISSION_TYPE_MISSION, *, timeout: float | None = None,
                 on_item: Callable[[int, int], None] | None = None) -> list[MissionItem]:
        """Read the vehicle's list of this type: REQUEST_LIST, COUNT, REQUEST_INT per item, ACK."""
        name = MISSION_TYPE_NAMES[mission_type]
        deadline = self._deadline(timeout, 0)
        self._drain()
        mav = self._conn.mav
        def refused(m: Any) -> None:
            """ArduPilot answers a read during another station's upload with a refusing ACK."""
            if m.get_type() == "MISSION_ACK" and m.mission_type == mission_type and m.type != mavlink.MAV_MISSION_ACCEPTED:
                raise VehicleRejected(f"vehicle refused to send its {name} list: {result_name(m.type)}"
                                      f"{_denied_hint(m.type)}", m.type, result_name(m.type))

        count = self._exchange(
            lambda: mav.mission_request_list_send(*self._target, mission_type),
            lambda m: refused(m) or (m.count if m.get_type() == "MISSION_COUNT" and m.mission_type == mission_type else None),
            f"MISSION_COUNT for the {name} list", deadline)
        if timeout is None:  # the default budget grows with the count we now know
            deadline = self._deadline(None, count)
        items = []
        for seq in range(count):
            msg = self._exchange(
                lambda: mav.mission_request_int_send(*self._target, seq, mission_type),
                lambda m: refused(m) or (m if (m.get_type() in ITEM_TYPES and m.seq == seq and m.mission_type == mission_type) else None),
                f"{name} item {seq} of {count}", deadline)
            items.append(item_from_message(msg))
            if on_item is not None:
                on_item(seq, count)
        mav.mission_ack_send(*self._target, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        return items

    def clear(self, mission_type: int = MISSION_TYPE_MISSION, *, timeout: float | None = None) -> None:
        """MISSION_CLEAR_ALL for one type (or MAV_MISSION_TYPE_ALL), confirmed by MISSION_ACK.

        ArduPilot has no protocol for MAV_MISSION_TYPE_ALL (`GCS_MAVLINK::handle_mission_clear_all`
        answers MAV_MISSION_UNSUPPORTED, measured on Copter 4.7 SITL): then each list is cleared
        in turn, mission, fence, rally."""
        try:
            self._clear_one(mission_type, timeout)
        except VehicleRejected as exc:
            if mission_type != MISSION_TYPE_ALL or exc.result != mavlink.MAV_MISSION_UNSUPPORTED:
                raise
            for each in (MISSION_TYPE_MISSION, MISSION_TYPE_FENCE, MISSION_TYPE_RALLY):
                self._clear_one(each, timeout)

    def _clear_one(self, mission_type: int, timeout: float | None) -> None:
        name = MISSION_TYPE_NAMES[mission_type]

        def accept(msg: Any) -> Any:
            if msg.get_type() != "MISSION_ACK" or msg.mission_type != mission_type:
                return None
            if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                raise VehicleRejected(f"vehicle refused to clear the {name} list: {result_name(msg.type)}", msg.type,
                                      result_name(msg.type))
            return msg

        self._drain()
        self._exchange(lambda: self._conn.mav.mission_clear_all_send(*self._target, mission_type),
                       accept, f"MISSION_ACK for clearing the {name} list", self._deadline(timeout, 0))

    def set_current(self, seq: int, *, timeout: float | None = None) -> None:
        """Make `seq` the active mission item: MAV_CMD_DO_SET_MISSION_CURRENT, confirmed by
        MISSION_CURRENT; vehicles without the command get the older MISSION_SET_CURRENT."""
        mav = self._conn.mav
        use_command = [True]

        def send() -> None:
            if use_command[0]:
                mav.command_long_send(*self._target, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 0,
                                      seq, 0, 0, 0, 0, 0, 0)
            else:
                mav.mission_set_current_send(*self._target, seq)

        def accept(msg: Any) -> Any:
            kind = msg.get_type()
            if kind == "MISSION_CURRENT" and msg.seq == seq:
                return msg
            if kind == "COMMAND_ACK" and msg.command == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
                if msg.result == mavlink.MAV_RESULT_UNSUPPORTED:
                    use_command[0] = False
                elif msg.result != mavlink.MAV_RESULT_ACCEPTED:
                    entry = mavlink.enums["MAV_RESULT"].get(msg.result)
                    label = entry.name if entry else str(msg.result)
                    raise VehicleRejected(f"vehicle refused item {seq} as current: {label}", msg.result, label)
            return None

        self._drain()
        self._exchange(send, accept, f"MISSION_CURRENT {seq}", self._deadline(timeout, 0))

    def _request_message(self, msg_id: int, kind: str, timeout: float | None) -> Any | None:
        """One message the vehicle sends on MAV_CMD_REQUEST_MESSAGE; None when it refuses, or says
        nothing within a couple of retries."""
        mav = self._conn.mav

        def accept(m: Any) -> Any:  # the message, or the vehicle's refusal to give one
            refused = (m.get_type() == "COMMAND_ACK" and m.command == mavlink.MAV_CMD_REQUEST_MESSAGE
                       and m.result != mavlink.MAV_RESULT_ACCEPTED)
            return m if m.get_type() == kind or refused else None

        self._drain()
        try:
            msg = self._exchange(
                lambda: mav.command_long_send(*self._target, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, msg_id,
                                              0, 0, 0, 0, 0, 0),
                accept, kind, time.monotonic() + (timeout or 3 * self.item_timeout))
        except LinkError:
            return None
        return msg if msg.get_type() == kind else None

    def home_position(self, *, timeout: float | None = None) -> MissionItem | None:
        """The vehicle's HOME_POSITION as a home item (AMSL), asked for with MAV_CMD_REQUEST_MESSAGE;
        None when the vehicle has none to give (no GPS fix yet) within a couple of retries."""
        msg = self._request_message(mavlink.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION", timeout)
        return None if msg is None else home_item(msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1000.0)

    def uptime_s(self, *, timeout: float | None = None) -> float | None:
        """Seconds since the vehicle booted (SYSTEM_TIME.time_boot_ms, asked for with
        MAV_CMD_REQUEST_MESSAGE); None when it does not say within a couple of retries."""
        msg = self._request_message(mavlink.MAVLINK_MSG_ID_SYSTEM_TIME, "SYSTEM_TIME", timeout)
        return None if msg is None else msg.time_boot_ms / 1000.0

    def request_telemetry(self) -> None:
        """Ask for the position and status streams a flight is followed by, as MAVProxy and
        Mission Planner do on connecting: REQUEST_DATA_STREAM, POSITION (GLOBAL_POSITION_INT) at
        4 Hz and EXTENDED_STATUS (SYS_STATUS, MISSION_CURRENT) at 2 Hz. ArduPilot streams nothing
        on a port until asked (measured on Copter 4.7 SITL: `fly` recorded no position at all); a
        rate request is telemetry configuration, not a command to the vehicle, and the mocked
        vehicle streams regardless."""
        for stream, hz in ((mavlink.MAV_DATA_STREAM_POSITION, 4), (mavlink.MAV_DATA_STREAM_EXTENDED_STATUS, 2)):
            self._conn.mav.request_data_stream_send(*self._target, stream, hz, 1)

    def verify(self, items: Sequence[MissionItem], mission_type: int = MISSION_TYPE_MISSION, *,
               timeout: float | None = None, skip_home: bool = True) -> list[str]:
        """Read the list back and compare with what this autopilot stores of what was sent; []
        means it holds the mission. `skip_home` ignores mission seq 0, ArduPilot's real home."""
        return compare_items(renumber(items, mission_type), self.download(mission_type, timeout=timeout),
                             autopilot=self.autopilot, skip_home=skip_home)
