"""ArduPilot SITL started by the tests themselves, from `../shared/sitl/` beside the checkout.

`start_sitl(kind, home, workdir)` boots `arducopter` or `arduplane` (the prebuilt binaries and
the parameter defaults autotest flies with, `../shared/sitl/README.md`) as its own process, in its
own working folder (SITL writes `eeprom.bin`, `logs/` and `terrain/` there), with `-w` (wiped
parameters and mission storage: every test starts clean), home at the mission's home, and an
instance number (`-I N`: its ports move to 5760 + 10 N) that no other running SITL holds: other
engineers' test runs start SITL on this machine at the same time, so an instance is claimed with
an exclusive lock file before its ports are tried. `Sitl.wait_ready()` returns once the vehicle
can take a mission and fly it (a HEARTBEAT, a HOME_POSITION, i.e. GPS and an EKF origin), and
`Sitl.stop()` ends the process by its PID (SIGTERM, then SIGKILL after a grace), which the
fixtures do on success, failure and Ctrl-C alike.

SITL serves MAVLink 2 on TCP: SERIAL0 on 5760 + 10 N (one client at a time; the link the tests
upload and fly over), SERIAL1 and SERIAL2 on 5762/5763 + 10 N (a second ground station, e.g.
`monitor` joining a flight). Its TCP servers bind every interface (SITL's `UARTDriver`); they
live only as long as a test.
"""

from __future__ import annotations

import atexit
import ctypes
import fcntl
import os
import signal
import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from gcs_planner.mavlink.wire import mavlink, mavutil

REPO = Path(__file__).resolve().parents[1]
SITL_DIR = REPO.parent / "shared" / "sitl"
FIRST_INSTANCE = 20  # far from the -I 0 a person starts by hand
LAST_INSTANCE = 99
# what each airframe needs: binary, --model, the autotest defaults
AIRFRAMES = {"copter": ("arducopter", "+", "copter.parm"), "plane": ("arduplane", "plane", "plane.parm")}
# SITL's simulated time runs this many times faster than the wall clock. ArduPilot's own timeouts
# (a mission upload abandoned after 8 s without an item, its 1 s re-requests) count simulated
# time, so at speedup S a ground station must answer within 8 / S wall seconds. Measured here at
# load average 9-11 (2 cores): every SITL test passed at 10, 30 and 50 (175, 109, 91 s for the
# lot: the machine's cores, not the speedup, bound it above ~30); 30 leaves our answers (a few ms)
# 0.27 s, with 50 as the margin.
DEFAULT_SPEEDUP = 30
_RUNNING: dict[int, "Sitl"] = {}  # by PID: stopped at interpreter exit if a test could not


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the test process dies, even by SIGKILL (Linux)."""
    ctypes.CDLL(None).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


@atexit.register
def _stop_leftovers() -> None:
    for sitl in list(_RUNNING.values()):
        sitl.stop()


def sitl_missing_reason(kind: str = "copter") -> str | None:
    """Why SITL cannot run here (None if it can): the skip message of every SITL test."""
    binary = SITL_DIR / AIRFRAMES[kind][0]
    if not binary.is_file():
        return f"ArduPilot SITL not found: {binary} is absent (../shared/sitl/ beside the checkout)"
    if not os.access(binary, os.X_OK):
        return f"ArduPilot SITL at {binary} is not executable"
    return None


def _ports(instance: int) -> list[tuple[int, int]]:
    """(socket type, port) SITL binds for instance N: SERIAL0-2 over TCP, its simulator's UDP ports."""
    base = 10 * instance
    return [(socket.SOCK_STREAM, 5760 + base), (socket.SOCK_STREAM, 5762 + base),
            (socket.SOCK_STREAM, 5763 + base), (socket.SOCK_DGRAM, 5501 + base), (socket.SOCK_DGRAM, 9005 + base)]


def _ports_free(instance: int) -> bool:
    for kind, port in _ports(instance):
        with socket.socket(socket.AF_INET, kind) as s:
            try:
                s.bind(("0.0.0.0", port))
            except OSError:
                return False
    return True


def _claim_instance() -> tuple[int, IO[Any]]:
    """An instance number no other SITL on this machine holds, and the lock that holds it for us."""
    for instance in range(FIRST_INSTANCE, LAST_INSTANCE + 1):
        lock = open(f"/tmp/gcs-planner-sitl-I{instance}.lock", "w")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        if _ports_free(instance):
            return instance, lock
        lock.close()
    raise RuntimeError(f"no free SITL instance in -I {FIRST_INSTANCE}..{LAST_INSTANCE}")


@dataclass
class Sitl:
    """One running SITL process. `url` is SERIAL0, `second_url` SERIAL1 (a second ground station)."""

    kind: str
    instance: int
    home: tuple[float, float, float, float]  # lat, lon, AMSL, heading
    workdir: Path
    speedup: float
    process: subprocess.Popen
    _lock: IO[Any] = field(repr=False)

    @property
    def url(self) -> str:
        return f"tcp:127.0.0.1:{5760 + 10 * self.instance}"

    @property
    def second_url(self) -> str:
        return f"tcp:127.0.0.1:{5762 + 10 * self.instance}"

    @property
    def log(self) -> Path:
        return self.workdir / "sitl.log"

    def log_tail(self, lines: int = 15) -> str:
        try:
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return "(no log)"

    def wait_listening(self, timeout: float = 60.0) -> None:
        """Until SERIAL0 accepts a TCP connection (one touch, closed at once: SITL boots on the
        first client and then accepts the next)."""
        deadline = time.monotonic() + timeout
        while True:
            if self.process.poll() is not None:
                raise RuntimeError(f"SITL exited with {self.process.returncode}:\n{self.log_tail()}")
            try:
                socket.create_connection(("127.0.0.1", 5760 + 10 * self.instance), timeout=2).close()
                return
            except OSError:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"SITL never served {self.url}:\n{self.log_tail()}") from None
                time.sleep(0.1)

    def wait_ready(self, timeout: float = 240.0, *, armable: bool = False) -> float:
        """Block until the vehicle has a home position (GPS lock, EKF origin): it then takes a
        mission. With `armable`, also until its pre-arm checks pass (SYS_STATUS health bit
        MAV_SYS_STATUS_PREARM_CHECK) and its EKF has an absolute horizontal position
        (EKF_STATUS_REPORT: "Need Position Estimate" refuses arming before), so that it arms. Returns the wall seconds it took.
        SITL boots only once a client has connected to SERIAL0, so this connection also starts it."""
        started = time.monotonic()
        deadline = started + timeout
        self.wait_listening(timeout)
        conn = mavutil.mavlink_connection(self.url, source_system=250, retries=0)
        wanted = [mavlink.MAVLINK_MSG_ID_HOME_POSITION]
        if armable:
            wanted += [mavlink.MAVLINK_MSG_ID_SYS_STATUS, mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT]
        have_home = prearm_ok = position_ok = False
        try:
            next_ask = 0.0
            while time.monotonic() < deadline:
                if self.process.poll() is not None:
                    raise RuntimeError(f"SITL exited with {self.process.returncode}:\n{self.log_tail()}")
                if time.monotonic() >= next_ask:
                    conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                    for msg_id in wanted:
                        conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, 0, 0, 0, 0, 0, 0)
                    next_ask = time.monotonic() + 1.0
                msg = conn.recv_match(type=["HOME_POSITION", "SYS_STATUS", "EKF_STATUS_REPORT"], blocking=True,
                                      timeout=0.5)
                kind = msg.get_type() if msg is not None else None
                if kind == "HOME_POSITION":
                    have_home = True
                elif kind == "SYS_STATUS":
                    prearm_ok = bool(msg.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK)
                elif kind == "EKF_STATUS_REPORT":
                    position_ok = bool(msg.flags & mavlink.EKF_POS_HORIZ_ABS)
                if have_home and (not armable or (prearm_ok and position_ok)):
                    return time.monotonic() - started
            raise TimeoutError(f"SITL was not ready (home {have_home}, pre-arm checks {prearm_ok}, position {position_ok}) within "
                               f"{timeout:g} s:\n{self.log_tail()}")
        finally:
            conn.close()

    def stop(self) -> None:
        """End the process by its PID: SIGTERM, SIGKILL if it has not gone within 15 s."""
        try:
            if self.process.poll() is None:
                os.kill(self.process.pid, signal.SIGTERM)
                try:
                    self.process.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    os.kill(self.process.pid, signal.SIGKILL)
                    self.process.wait(timeout=15)
        finally:
            self._lock.close()
            _RUNNING.pop(self.process.pid, None)


def start_sitl(kind: str, home: tuple[float, float, float, float], workdir: Path, *,
               speedup: float = DEFAULT_SPEEDUP, params: dict[str, float] | None = None) -> Sitl:
    """Start SITL of this airframe at `home` in `workdir` (its own folder) on a free instance.
    `params` (e.g. SIM_WIND_SPD) are defaults on top of the airframe's, in force from boot."""
    binary, model, defaults = AIRFRAMES[kind]
    workdir.mkdir(parents=True, exist_ok=True)
    defaults = str(SITL_DIR / defaults)
    if params:  # SITL reads a comma-separated list of default files, later ones winning
        extra = workdir / "extra.parm"
        extra.write_text("".join(f"{name} {value:g}\n" for name, value in params.items()))
        defaults += f",{extra}"
    instance, lock = _claim_instance()
    lat, lon, alt, heading = home
    cmd = [str(SITL_DIR / binary), "--model", model, "--speedup", f"{speedup:g}", "-w", "-I", str(instance),
           "--home", f"{lat:.7f},{lon:.7f},{alt:.2f},{heading:g}", "--defaults", defaults]
    with open(workdir / "sitl.log", "wb") as log:
        process = subprocess.Popen(cmd, cwd=workdir, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                   start_new_session=True,  # a Ctrl-C in the terminal reaches the tests, not SITL
                                   preexec_fn=_die_with_parent)
    sitl = Sitl(kind, instance, home, workdir, speedup, process, lock)
    _RUNNING[process.pid] = sitl
    try:
        sitl.wait_listening()
    except BaseException:
        sitl.stop()
        raise
    return sitl
