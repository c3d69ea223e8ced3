"""The mocked vehicle: a real MAVLink 2 peer on a real socket, for tests, the bench and demos.

It speaks the vehicle side of the mission protocol like a small ArduPilot quadrotor: HEARTBEAT,
upload (it asks with MISSION_REQUEST_INT, or legacy MISSION_REQUEST like ArduPilot), download,
clear and set-current, for mission, fence and rally lists. It accepts INT and non-INT frame
numbers, and an upload replaces the stored list only once it completes, so an interrupted
upload leaves the previous mission intact. Faults are injected per packet, from a seeded RNG:
loss and duplication in each direction, delay, reordering, a NACK for one item, silence after
item k. With a signing key it signs its output and ignores unsigned or wrongly signed input.

    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(autopilot="ardupilot")) as vehicle:
        with MissionLink(vehicle.url) as link: ...

`VehicleConfig` says who it is; `autopilot="ardupilot"` or `"px4"` makes it store and read back items the way that firmware does
(`mock_firmware`: ArduPilot's home at seq 0 and per-command fields, PX4's yaw wrapping and
refusals), announce that autopilot in its HEARTBEAT and answer a HOME_POSITION request; the
default keeps every field verbatim. The messages it answers are listed in one table
(`MockVehicle._handlers`), the flight model's (`sim=`) among them.

Listen strings: `udpin:HOST:PORT` (ground uses `vehicle.url` = udpout:...), `tcpin:HOST:PORT`
(ground uses tcp:...), `udpout:HOST:PORT` (the vehicle sends to a GCS listening there, as SITL
does to QGroundControl on 14550). Port 0 picks a free port.
"""

from __future__ import annotations

import heapq
import random
import select
import socket
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

from ..errors import ConnectionFailed
from ..mission.items import MISSION_TYPE_ALL, MISSION_TYPE_FENCE, MISSION_TYPE_MISSION, MISSION_TYPE_RALLY, MissionItem
from ..mavlink.endpoints import parse_endpoint
from .mock_firmware import CMAC_HOME, FIRMWARES
from .terrain_client import TerrainClient, TerrainConfig
from ..mavlink.protocol import item_from_message, send_float_item, send_item
from ..mavlink.signing import enable_signing
from ..mavlink.wire import mavlink

if TYPE_CHECKING:
    from .flight_sim import FlightModel

_LIST_TYPES = (MISSION_TYPE_MISSION, MISSION_TYPE_FENCE, MISSION_TYPE_RALLY)
_REREQUEST_GAP_S = 0.02
_MAX_UDP_PEERS = 8


@dataclass
class Faults:
    """What goes wrong on the link, per packet. "in" is ground to vehicle, "out" the reverse."""

    loss_in: float = 0.0
    loss_out: float = 0.0
    dup_in: float = 0.0
    dup_out: float = 0.0
    delay_s: float = 0.0  # added to every outgoing packet
    reorder: float = 0.0  # probability an outgoing packet is held back behind later ones
    nack_seq: int | None = None  # refuse this upload item with `nack_result`
    nack_result: int = mavlink.MAV_MISSION_DENIED
    silent_after: int | None = None  # after receiving upload item k, send nothing more
    seed: int = 0

    @classmethod
    def lossy(cls, loss: float, dup: float = 0.0, seed: int = 0) -> Faults:
        """The same loss and duplication rate in both directions."""
        return cls(loss_in=loss, loss_out=loss, dup_in=dup, dup_out=dup, seed=seed)


class _Transport:
    """One socket endpoint: receive datagrams/stream chunks, send to every ground station heard.

    Over UDP every packet goes to every ground station address heard from (up to
    `_MAX_UDP_PEERS`), as a radio or MAVProxy's outputs deliver it to every GCS on the link:
    each ground side picks out what is addressed to its own system and component id.
    Answering only whoever sent last would hand one uploader's requests to the other.
    """

    def __init__(self, listen: str) -> None:
        end = parse_endpoint(listen, ("udpin", "tcpin", "udpout"), field="listen")  # a typo is bad input
        scheme, host, port = end.scheme, end.host, end.port
        self.scheme, self.peer, self.client = scheme, None, None
        self.peers: dict[tuple[str, int], None] = {}  # UDP ground stations heard, oldest first
        kind = socket.SOCK_STREAM if scheme == "tcpin" else socket.SOCK_DGRAM
        self.sock = socket.socket(socket.AF_INET, kind)
        try:
            if scheme == "udpout":
                self.peer = (host, int(port))
                self.sock.bind((host, 0))
            else:
                self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                self.sock.bind((host, int(port)))
                if scheme == "tcpin":
                    self.sock.listen(1)
        except OSError as exc:
            self.sock.close()
            raise ConnectionFailed(f"cannot listen on {listen}: {exc.strerror}") from None
        self.sock.setblocking(False)
        self.host, self.port = self.sock.getsockname()

    @property
    def url(self) -> str:
        """The connection string the ground side uses to reach this endpoint."""
        if self.scheme == "udpout":
            return f"udpin:{self.peer[0]}:{self.peer[1]}"
        return f"{'tcp' if self.scheme == 'tcpin' else 'udpout'}:{self.host}:{self.port}"

    def sockets(self) -> list[socket.socket]:
        return [s for s in (self.sock, self.client) if s is not None]

    def receive(self, ready: socket.socket) -> tuple[bytes, bool]:
        """Bytes from a ready socket, and whether a new peer appeared."""
        if self.scheme == "tcpin" and ready is self.sock:
            if self.client is not None:
                self.client.close()
            self.client, _ = self.sock.accept()
            self.client.setblocking(False)
            return b"", True
        try:
            if ready is self.client:
                data = self.client.recv(65536)
                if not data:
                    self.client.close()
                    self.client = None
                return data, False
            data, addr = self.sock.recvfrom(65536)
        except (BlockingIOError, ConnectionError):
            return b"", False
        if self.scheme == "udpout":  # we send to the one address we were given
            return data, False
        new_peer = addr not in self.peers
        self.peers.pop(addr, None)
        self.peers[addr] = None  # most recent last
        while len(self.peers) > _MAX_UDP_PEERS:
            self.peers.pop(next(iter(self.peers)))
        return data, new_peer

    def send(self, data: bytes) -> None:
        try:
            if self.scheme == "tcpin":
                if self.client is not None:
                    self.client.sendall(data)
            else:
                for peer in ([self.peer] if self.scheme == "udpout" else list(self.peers)):
                    self.sock.sendto(data, peer)
        except OSError:
            pass  # a vanished peer is the ground side's problem to notice

    def close(self) -> None:
        for s in self.sockets():
            s.close()


class _Outbox:
    """pymavlink writes packed packets here; faults decide whether, how often and when they leave."""

    def __init__(self, vehicle: MockVehicle) -> None:
        self.vehicle = vehicle
        self.queue: list[tuple[float, int, bytes]] = []
        self.counter = 0

    def write(self, data: bytes) -> None:
        v = self.vehicle
        f, rng = v.faults, v.rng
        if v.silent or rng.random() < f.loss_out:
            return
        copies = 2 if rng.random() < f.dup_out else 1
        for _ in range(copies):
            hold = 0.05 + f.delay_s if rng.random() < f.reorder else 0.0
            self.counter += 1
            heapq.heappush(self.queue, (time.monotonic() + f.delay_s + hold, self.counter, bytes(data)))

    def flush(self, transport: _Transport) -> float | None:
        """Send what is due; the time until the next packet is due, if any."""
        while self.queue and self.queue[0][0] <= time.monotonic():
            transport.send(heapq.heappop(self.queue)[2])
        return self.queue[0][0] - time.monotonic() if self.queue else None


@dataclass
class _Upload:
    """An upload in progress: nothing is stored until every item has arrived."""

    mission_type: int
    count: int
    peer: tuple[int, int]
    items: list[MissionItem] = field(default_factory=list)
    last_activity: float = field(default_factory=time.monotonic)
    retries: int = 0


@dataclass(frozen=True)
class VehicleConfig:
    """Who the mocked vehicle is and how its firmware behaves; `MockVehicle(url, VehicleConfig(...))`.

    `autopilot` picks the storage rules (`mock_firmware`: None keeps every field verbatim,
    "ardupilot" or "px4" store as those firmwares do; with a flight model None is "ardupilot");
    `home` is where an ArduPilot or PX4 mock without a flight model stands (ArduPilot's seq 0 and
    HOME_POSITION); with one, the flight model's home is the vehicle's (`MockVehicle.home`).
    `capacity` is the longest list it takes (longer: MAV_MISSION_NO_SPACE). `no_space_for_s` answers every MISSION_COUNT with
    MAV_MISSION_NO_SPACE for that long after start, as ArduPilot does while its storage comes
    up after boot; `uptime_at_start_s` is the vehicle's time since boot when the mock starts
    (SYSTEM_TIME.time_boot_ms counts on from it). `item_timeout` and `retries` are the vehicle's
    own re-requests during an upload; `duration` stops it after that many seconds. `terrain` gives
    it ArduPilot's terrain database, asking the ground station for terrain (`terrain_client`).
    """

    autopilot: str | None = None
    home: tuple[float, float, float] = CMAC_HOME
    signing_key: bytes | None = None
    system_id: int = 1
    component_id: int = 1
    capacity: int = 700
    request_int: bool = True  # ask with MISSION_REQUEST_INT, else legacy MISSION_REQUEST
    item_timeout: float = 1.5
    retries: int = 5
    heartbeat_s: float = 1.0
    duration: float | None = None
    no_space_for_s: float = 0.0
    uptime_at_start_s: float = 0.0
    terrain: TerrainConfig | None = None  # ArduPilot's terrain database (`terrain_client`); None: TERRAIN_ENABLE 0

    def __post_init__(self) -> None:
        if self.autopilot not in FIRMWARES:
            raise ValueError(f"autopilot must be one of {', '.join(str(k) for k in FIRMWARES)}, got {self.autopilot!r}")


class MockVehicle:
    """A MAVLink vehicle in a background thread; a context manager exposing `url`.

    `faults` and `silent` may be reassigned while it runs (a test restoring the link);
    `mission(type)` and `load(items, type)` read and preset the stored lists thread-safely.
    """

    def __init__(self, listen: str = "udpin:127.0.0.1:0", config: VehicleConfig = VehicleConfig(), *,
                 faults: Faults | None = None, sim: FlightModel | None = None) -> None:
        self.config = config
        self.sim = sim  # a flight model (flight_sim.FlightModel) that flies the stored mission
        # the flight model flies ArduCopter's modes: a flying mock is one unless told otherwise
        firmware = config.autopilot or ("ardupilot" if sim is not None else None)
        self.firmware = FIRMWARES[firmware](self.home)
        self.faults = faults or Faults()
        self.rng = random.Random(self.faults.seed)
        self.silent = False
        self.rejected_signatures = 0
        self.received: Counter[str] = Counter()  # message types heard from the ground, for tests
        self.current_seq = 0
        self._lists: dict[int, tuple[Any, ...]] = {t: () for t in _LIST_TYPES}  # in the firmware's form
        self._last_ack: tuple[tuple[int, int], int, int] | None = None  # (peer, type, count) of the last completed upload
        # (source, type, items as a download returns them) per upload stored
        self.commits: list[tuple[tuple[int, int], int, tuple[MissionItem, ...]]] = []
        self._upload: _Upload | None = None
        self._started = time.monotonic()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._transport = _Transport(listen)
        self._outbox = _Outbox(self)
        self.mav = mavlink.MAVLink(self._outbox, srcSystem=config.system_id, srcComponent=config.component_id)
        self.mav.robust_parsing = True
        if config.signing_key is not None:
            enable_signing(self.mav, config.signing_key)
        # what the vehicle answers, by message type; anything else is heard and ignored
        self._handlers: dict[str, Callable[[Any, tuple[int, int]], None]] = {
            "MISSION_COUNT": self._on_mission_count,
            "MISSION_ITEM_INT": self._on_mission_item, "MISSION_ITEM": self._on_mission_item,
            "MISSION_ACK": self._on_mission_ack,
            "MISSION_REQUEST_LIST": self._on_mission_request_list,
            "MISSION_REQUEST_INT": self._on_mission_request, "MISSION_REQUEST": self._on_mission_request,
            "MISSION_CLEAR_ALL": self._on_mission_clear_all,
            "MISSION_SET_CURRENT": self._on_mission_set_current,
            "COMMAND_LONG": self._on_command_long,
        }
        if sim is not None:
            sim.attach(self.mav, self._heartbeat)
            self._handlers.update({"SET_MODE": sim.on_set_mode, "PARAM_SET": sim.on_param_set,
                                   "PARAM_REQUEST_READ": sim.on_param_request_read})
        self.terrain = TerrainClient(self, config.terrain) if config.terrain is not None else None
        if self.terrain is not None:
            self._handlers.update(self.terrain.handlers(self._handlers["COMMAND_LONG"]))
        self._thread = threading.Thread(target=self._run, name="mock-vehicle", daemon=True)

    # ------------------------------------------------------------------ life cycle

    @property
    def url(self) -> str:
        return self._transport.url

    @property
    def port(self) -> int:
        return self._transport.port

    def start(self) -> MockVehicle:
        self._started = time.monotonic()
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5)
        self._transport.close()

    def __enter__(self) -> MockVehicle:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def wait(self) -> None:
        """Block until `duration` has passed or `stop()` was called (from another thread)."""
        while self._thread.is_alive():
            self._thread.join(timeout=0.2)

    def home(self) -> tuple[float, float, float] | None:
        """The vehicle's one home (ArduPilot's seq 0, HOME_POSITION): a flying mock's is where its
        flight model stands (`--home`, else the first uploaded mission's, reset on arming, as
        SITL's is where it booted and armed), None until it has one; else `config.home`."""
        return self.sim.home if self.sim is not None else self.config.home

    def mission(self, mission_type: int = MISSION_TYPE_MISSION) -> tuple[MissionItem, ...]:
        """The stored list of this type, as the vehicle returns it to a download."""
        with self._lock:
            return tuple(self.firmware.readback(c, seq) for seq, c in enumerate(self._lists[mission_type]))

    def load(self, items: tuple[MissionItem, ...], mission_type: int = MISSION_TYPE_MISSION) -> None:
        """Preload a stored list (as if uploaded earlier; items the firmware refuses are dropped)."""
        stored = (self.firmware.store(it) for it in items)
        with self._lock:
            self._lists[mission_type] = tuple(c for result, c in stored if c is not None)

    # ------------------------------------------------------------------ the loop

    def _run(self) -> None:
        end = None if self.config.duration is None else time.monotonic() + self.config.duration
        next_beat = time.monotonic()
        while not self._stop.is_set() and (end is None or time.monotonic() < end):
            now = time.monotonic()
            if now >= next_beat:
                self._heartbeat()
                next_beat = now + self.config.heartbeat_s
            self._check_upload_timeout(now)
            if self.sim is not None:
                self.sim.update(now)
            if self.terrain is not None:
                self.terrain.tick()
            due = self._outbox.flush(self._transport)
            wait = 0.02 if due is None else min(0.02, max(due, 0.0))
            ready, _, _ = select.select(self._transport.sockets(), [], [], wait)
            for sock in ready:
                data, new_peer = self._transport.receive(sock)
                if new_peer:
                    self._heartbeat()  # answer a new ground station at once, not within a second
                for msg in self.mav.parse_buffer(data) or []:
                    self._receive(msg)

    def _heartbeat(self) -> None:
        base, custom, status = (self.sim.heartbeat_fields() if self.sim is not None
                                else (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0, mavlink.MAV_STATE_STANDBY))
        self.mav.heartbeat_send(mavlink.MAV_TYPE_QUADROTOR, self.firmware.heartbeat_autopilot, base, custom, status)

    def _receive(self, msg: Any) -> None:
        if msg.get_type() == "BAD_DATA":
            self.rejected_signatures += "signature" in str(getattr(msg, "reason", ""))
            return
        if self.rng.random() < self.faults.loss_in:
            return
        if getattr(msg, "target_system", self.mav.srcSystem) not in (0, self.mav.srcSystem):
            return
        self.received[msg.get_type()] += 1
        handler = self._handlers.get(msg.get_type())
        if handler is None:
            return
        for _ in range(2 if self.rng.random() < self.faults.dup_in else 1):
            handler(msg, (msg.get_srcSystem(), msg.get_srcComponent()))

    # ------------------------------------------------------------------ upload (ground -> vehicle)

    def _request(self, up: _Upload) -> None:
        seq = len(up.items)
        send = self.mav.mission_request_int_send if self.config.request_int else self.mav.mission_request_send
        send(*up.peer, seq, up.mission_type)
        up.last_activity = time.monotonic()

    def _ack(self, peer: tuple[int, int], result: int, mission_type: int) -> None:
        self.mav.mission_ack_send(*peer, result, mission_type)

    def _busy(self, peer: tuple[int, int]) -> bool:
        """Another source's upload is in progress (ArduPilot's MissionItemProtocol `receiving`).

        ArduPilot keeps one transfer per list type; the mock keeps one transfer of any type, so
        it refuses a second source whatever the type (documented in docs/mavlink.md)."""
        return self._upload is not None and self._upload.peer != peer

    def _on_mission_count(self, msg: Any, peer: tuple[int, int]) -> None:
        if msg.mission_type not in _LIST_TYPES:
            return self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, msg.mission_type)
        if self._busy(peer):  # as ArduPilot: one uploader at a time; the same source may restart
            return self._ack(peer, mavlink.MAV_MISSION_DENIED, msg.mission_type)
        if msg.count > self.config.capacity or self._booting():
            return self._ack(peer, mavlink.MAV_MISSION_NO_SPACE, msg.mission_type)
        up = self._upload
        if up is not None and (up.mission_type, up.count) == (msg.mission_type, msg.count) and not up.items:
            return self._request(up)  # a retransmitted COUNT
        if msg.count == 0:
            self._commit(_Upload(msg.mission_type, 0, peer))
            return
        self._upload = _Upload(msg.mission_type, msg.count, peer)
        if self.sim is not None and msg.mission_type == MISSION_TYPE_MISSION:
            self.sim.mission_count(msg.count)  # in flight: ArduPilot truncates its storage now
        self._request(self._upload)

    def _on_mission_item(self, msg: Any, peer: tuple[int, int]) -> None:
        up = self._upload
        if self._busy(peer):  # an item from a source that is not uploading
            return self._ack(peer, mavlink.MAV_MISSION_DENIED, msg.mission_type)
        if up is None or up.mission_type != msg.mission_type:
            if self._last_ack == (peer, msg.mission_type, msg.seq + 1):
                self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, msg.mission_type)  # our ACK was lost
            return
        if msg.seq != len(up.items):
            # the ground resent the previous item: our request was lost, ask again (but not for
            # a network duplicate arriving right behind the original)
            if msg.seq == len(up.items) - 1 and time.monotonic() - up.last_activity > _REREQUEST_GAP_S:
                self._request(up)
            return
        result, stored = self.firmware.store(item_from_message(msg))
        if result != mavlink.MAV_MISSION_ACCEPTED:
            self._upload = None
            return self._ack(peer, result, msg.mission_type)
        if msg.seq == self.faults.nack_seq:
            self._upload = None
            return self._ack(peer, self.faults.nack_result, msg.mission_type)
        up.items.append(stored)
        up.retries = 0
        if self.sim is not None and up.mission_type == MISSION_TYPE_MISSION:
            self.sim.mission_item(self.firmware.readback(stored, msg.seq))  # in flight: written as it arrives
        if self.faults.silent_after is not None and msg.seq >= self.faults.silent_after:
            self.silent = True
        if len(up.items) == up.count:
            self._commit(up)
        else:
            self._request(up)

    def _on_mission_ack(self, msg: Any, peer: tuple[int, int]) -> None:
        """The uploader cancelling its own transfer (MAV_MISSION_OPERATION_CANCELLED), as PX4 honours."""
        up = self._upload
        if (up is not None and up.peer == peer and up.mission_type == msg.mission_type
                and msg.type == mavlink.MAV_MISSION_OPERATION_CANCELLED):
            self._upload = None  # the stored list was never touched

    def _commit(self, up: _Upload) -> None:
        with self._lock:
            self._lists[up.mission_type] = tuple(up.items)
            self.commits.append((up.peer, up.mission_type,
                                 tuple(self.firmware.readback(c, seq) for seq, c in enumerate(up.items))))
            if up.mission_type == MISSION_TYPE_MISSION:
                self.current_seq = 0
                if self.sim is not None:  # in flight the current item stays (sim.inflight)
                    self.sim.mission_changed(tuple(self.firmware.readback(c, seq) for seq, c in enumerate(up.items)))
                    self.current_seq = self.sim.seq
        self._upload = None
        self._last_ack = (up.peer, up.mission_type, up.count)
        self._ack(up.peer, mavlink.MAV_MISSION_ACCEPTED, up.mission_type)

    def _check_upload_timeout(self, now: float) -> None:
        up = self._upload
        if up is None or now - up.last_activity < self.config.item_timeout:
            return
        if up.retries >= self.config.retries:
            self._upload = None  # give up; the stored list was never touched
            return self._ack(up.peer, mavlink.MAV_MISSION_OPERATION_CANCELLED, up.mission_type)
        up.retries += 1
        self._request(up)

    # ------------------------------------------------------------------ download, clear, current

    def _receiving(self, mission_type: int) -> bool:
        return self._upload is not None and self._upload.mission_type == mission_type

    def _on_mission_request_list(self, msg: Any, peer: tuple[int, int]) -> None:
        if self._receiving(msg.mission_type):  # ArduPilot refuses reads until the upload ends
            return self._ack(peer, mavlink.MAV_MISSION_DENIED, msg.mission_type)
        if msg.mission_type in _LIST_TYPES:
            self.mav.mission_count_send(*peer, len(self.mission(msg.mission_type)), msg.mission_type)

    def _on_mission_request(self, msg: Any, peer: tuple[int, int]) -> None:
        if self._receiving(msg.mission_type):
            return self._ack(peer, mavlink.MAV_MISSION_DENIED, msg.mission_type)
        with self._lock:
            items = self._lists[msg.mission_type] if msg.mission_type in _LIST_TYPES else ()
        if msg.seq >= len(items):
            return self._ack(peer, mavlink.MAV_MISSION_INVALID_SEQUENCE, msg.mission_type)
        send = send_item if msg.get_type() == "MISSION_REQUEST_INT" else send_float_item
        send(self.mav, peer, self.firmware.readback(items[msg.seq], msg.seq))

    def _on_mission_clear_all(self, msg: Any, peer: tuple[int, int]) -> None:
        types = _LIST_TYPES if msg.mission_type == MISSION_TYPE_ALL else (msg.mission_type,)
        if not set(types) <= set(_LIST_TYPES) or (msg.mission_type == MISSION_TYPE_ALL
                                                  and not self.firmware.clears_all_types):
            return self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, msg.mission_type)
        if any(self._receiving(t) for t in types):  # ArduPilot: MAV_MISSION_ERROR while receiving
            return self._ack(peer, mavlink.MAV_MISSION_ERROR, msg.mission_type)
        with self._lock:
            for t in types:
                self._lists[t] = ()
            self.current_seq = 0
        self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, msg.mission_type)

    def _set_current(self, seq: int) -> bool:
        total = len(self.mission())
        if 0 <= seq < total:
            self.current_seq = seq
            if self.sim is not None:
                self.sim.set_current(seq)
        self.mav.mission_current_send(self.current_seq, total)
        return self.current_seq == seq

    def _on_mission_set_current(self, msg: Any, peer: tuple[int, int]) -> None:
        self._set_current(msg.seq)

    def uptime_s(self) -> float:
        """The vehicle's time since boot, as its SYSTEM_TIME says."""
        return self.config.uptime_at_start_s + time.monotonic() - self._started

    def _booting(self) -> bool:
        """Still within `no_space_for_s` of start, when ArduPilot's storage is not up yet."""
        return time.monotonic() - self._started < self.config.no_space_for_s

    def _on_request_message(self, msg: Any, peer: tuple[int, int]) -> None:
        """MAV_CMD_REQUEST_MESSAGE for SYSTEM_TIME, and for HOME_POSITION (ArduPilot and PX4
        modes); anything else unsupported."""
        wanted = int(msg.param1)
        home = self.firmware.gives_home_position and wanted == mavlink.MAVLINK_MSG_ID_HOME_POSITION
        ok = home or wanted == mavlink.MAVLINK_MSG_ID_SYSTEM_TIME
        self.mav.command_ack_send(msg.command, mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_UNSUPPORTED,
                                  0, 0, *peer)
        if home:
            position = self.home()
            if position is None:  # ArduPilot's send_home_position: nothing until home is set
                return
            lat, lon, alt = position
            self.mav.home_position_send(round(lat * 1e7), round(lon * 1e7), round(alt * 1000), 0, 0, 0,
                                        [1, 0, 0, 0], 0, 0, 0)
        elif ok:
            self.mav.system_time_send(int(time.time() * 1e6), int(self.uptime_s() * 1000) & 0xFFFFFFFF)

    def _on_command_long(self, msg: Any, peer: tuple[int, int]) -> None:
        if msg.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
            return self._on_request_message(msg, peer)
        if self.sim is not None and msg.command != mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            return self.sim.on_command_long(msg, peer)  # arm, modes, mission start
        if msg.command != mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        else:
            ok = 0 <= int(msg.param1) < len(self.mission())
            result = mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED
        self.mav.command_ack_send(msg.command, result, 0, 0, *peer)
        if result == mavlink.MAV_RESULT_ACCEPTED:
            self._set_current(int(msg.param1))
