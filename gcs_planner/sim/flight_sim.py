"""A flight model for the mocked vehicle: a small ArduCopter that flies its mission in AUTO.

It is a point mass with ArduPilot Copter's default speed limits (WPNAV_SPEED 10 m/s,
WPNAV_SPEED_UP 2.5 m/s, WPNAV_SPEED_DN 1.5 m/s, LAND_SPEED 0.5 m/s below 10 m, WPNAV_ACCEL
2.5 m/s²), a first-order lag on velocity (so corners are cut, as a real vehicle cuts them)
and a 2 m acceptance radius (WPNAV_RADIUS). Straight legs are flown in latitude/longitude,
re-aimed at the target every step, so a leg is straight in a local frame to well under a
metre over tens of kilometres.

What a rehearsal needs from ArduPilot, and where it came from (ArduCopter 4.x sources):

- modes by Copter's custom-mode numbers (STABILIZE 0, AUTO 3, GUIDED 4, LOITER 5, RTL 6,
  LAND 9, BRAKE 17); AUTO is refused without a mission (`ModeAuto::init`: more than one command) and,
  when armed on the ground, without a takeoff first ("Auto: Missing Takeoff Cmd");
- arming refused with COMMAND_ACK `MAV_RESULT_FAILED` and a STATUSTEXT: in AUTO, RTL or
  LAND ("Arm: Mode not armable"), and with no mission, as ArduPilot does with
  `ARMING_MIS_ITEMS` requiring a takeoff ("PreArm: Missing mission item: takeoff"); disarm
  refused in the air unless forced (param2 21196);
- on the ground in AUTO the mission waits for MAV_CMD_MISSION_START (ArduPilot's
  `auto_armed`), so the ground sequence is GUIDED, arm, AUTO, MISSION_START (DESIGN.md §4);
- every navigation command is flown as `mission.route` models it, the route the mission gate
  checked and the flight report compares with (built from where the vehicle is when an item
  starts, so lat/lon 0/0 and altitude 0 mean "here"): NAV_TAKEOFF climbs vertically;
  NAV_WAYPOINT and NAV_LOITER_TIME fly to their point and hold param1 seconds; NAV_LOITER_TURNS
  flies to its circle's edge and round it; NAV_LOITER_UNLIM holds at its point for good;
  NAV_LAND flies to its position, descends and disarms on touchdown; NAV_RETURN_TO_LAUNCH (and
  RTL mode) climbs to RTL_ALT 15 m if lower, returns, lands and disarms; a mission that ends in
  the air loiters in AUTO at its last waypoint (`ModeAuto::exit_mission`);
- a mission uploaded in flight changes ArduPilot's storage item by item; every item written
  while AUTO flies a waypoint restarts that command from storage (Copter's mission change
  detector); the completed upload keeps the current item, MISSION_SET_CURRENT /
  DO_SET_MISSION_CURRENT restarts navigation there (`sim.inflight`, from AP_Mission and Copter's
  ModeAuto);
- telemetry in simulated time, so `speedup` scales it as SITL's SIM_SPEEDUP does:
  GLOBAL_POSITION_INT, MISSION_CURRENT, SYS_STATUS, HOME_POSITION at `rates_hz`, and
  MISSION_ITEM_REACHED, STATUSTEXT and a HEARTBEAT when something happens. SIM_SPEEDUP is a
  parameter (PARAM_SET / PARAM_REQUEST_READ), as in SITL.

The ground under the vehicle is `ground(lat, lon)` (metres AMSL) if given, else flat at
home, like SITL without terrain. Where no home is given, the vehicle stands at the home item
(seq 0) of the first mission uploaded to it, as if SITL had been started there with `-l`.
Everything runs in the mocked vehicle's thread; tests read `armed`, `mode`, `commands`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Callable, Sequence

from ..mission.items import (CMD_NAV_LAND, CMD_NAV_LOITER_TIME, CMD_NAV_LOITER_TURNS, CMD_NAV_LOITER_UNLIM,
                             CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT, FRAME_GLOBAL_INT,
                             MissionItem)
from ..mission.route import DEFAULT_RTL_ALT_M, Circle, Route, RouteFrame, build_route, flown_items, rtl_altitude
from ..mavlink.protocol import COPTER_MODES, EARTH_RADIUS_M, distance_ne
from ..mavlink.wire import mavlink
from . import inflight

MODE_NAMES = {number: name for name, number in COPTER_MODES.items()}
FLOWN_MODES = ("STABILIZE", "AUTO", "GUIDED", "LOITER", "BRAKE", "RTL", "LAND")  # the modes this model flies
NOT_ARMABLE = ("AUTO", "RTL", "LAND")  # Copter's allows_arming() is false here by default
FORCE_MAGIC = (2989.0, 21196.0)  # param2 values that skip arming checks / force a disarm
# what AP_Mission's Mission_Command::type() calls each command in "Mission: 4 WP"
MISSION_TEXT = {CMD_NAV_TAKEOFF: "Takeoff", CMD_NAV_WAYPOINT: "WP", CMD_NAV_LAND: "Land", CMD_NAV_RETURN_TO_LAUNCH: "RTL",
                CMD_NAV_LOITER_UNLIM: "LoitUnlim", CMD_NAV_LOITER_TURNS: "LoitTurns", CMD_NAV_LOITER_TIME: "LoitTime"}
_MSG_ID_SET_MODE = mavlink.MAVLINK_MSG_ID_SET_MODE  # ArduPilot acknowledges the SET_MODE *message* with its id


class _Phase(StrEnum):
    """What the current target means."""

    TAKEOFF = "takeoff"  # the top of a takeoff climb
    WAYPOINT = "waypoint"  # a fly-to item's point (a circle's edge)
    CIRCLE = "circle"  # the next point round a LOITER_TURNS circle
    LAND_APPROACH = "land-approach"  # above the landing point
    LAND = "land"  # descending there
    RTL_CLIMB = "rtl-climb"
    RTL_RETURN = "rtl-return"
    HOLD = "hold"  # where the vehicle is


@dataclass
class SimParams:
    """ArduCopter's defaults for what shapes a flight; all in metres, seconds and hertz."""

    cruise_mps: float = 10.0  # WPNAV_SPEED
    climb_mps: float = 2.5  # WPNAV_SPEED_UP
    descent_mps: float = 1.5  # WPNAV_SPEED_DN (and LAND_SPEED_HIGH when 0)
    land_mps: float = 0.5  # LAND_SPEED, below land_slow_below_m
    land_slow_below_m: float = 10.0  # LAND_ALT_LOW
    accel_mps2: float = 2.5  # WPNAV_ACCEL
    lag_s: float = 1.0  # first-order response of velocity to its command
    approach_gain: float = 0.5  # commanded speed <= gain x distance near a target (1/s)
    radius_m: float = 2.0  # WPNAV_RADIUS
    rtl_alt_m: float = DEFAULT_RTL_ALT_M  # RTL_ALT
    require_takeoff_item: bool = True  # ARMING_MIS_ITEMS takeoff bit
    step_s: float = 0.05  # integration step, simulated
    max_lag_s: float = 0.25  # wall time the model catches up at most per call (SITL falls behind too)
    battery_full_v: float = 16.8
    battery_empty_v: float = 13.2
    endurance_s: float = 1800.0  # armed time from full to empty
    rates_hz: dict[str, float] = field(default_factory=lambda: {
        "GLOBAL_POSITION_INT": 4.0, "MISSION_CURRENT": 1.0, "SYS_STATUS": 1.0, "HOME_POSITION": 0.2})


class FlightModel:
    """The vehicle's state and behaviour; `MockVehicle(..., sim=FlightModel())` flies it."""

    def __init__(self, params: SimParams | None = None, *, speedup: float = 1.0,
                 home: tuple[float, float, float] | None = None,
                 ground: Callable[[float, float], float] | None = None) -> None:
        self.p = params or SimParams()
        self.speedup = float(speedup)
        self.ground_fn = ground
        # the vehicle's terrain database, which terrain-frame altitudes are held above (ArduPilot's
        # AP_Terrain: what it was served, `terrain_client`); None: above the ground it flies over
        self.terrain_fn: Callable[[float, float], float] | None = None
        self.home = home  # (lat, lon, alt AMSL); set again on arming, as ArduPilot does
        self.lat, self.lon, self.alt = home if home is not None else (0.0, 0.0, 0.0)
        self.positioned = home is not None
        self.vel = [0.0, 0.0, 0.0]  # north, east, up (m/s)
        self.mode = "STABILIZE"
        self.armed = False
        self.landed = True
        self.items: tuple[MissionItem, ...] = ()
        self.seq = 0  # MISSION_CURRENT
        self.mission_running = False  # AUTO is executing (ArduPilot's auto_armed on the ground)
        self.mission_complete = False
        self.commands: list[tuple[int, tuple[float, ...]]] = []  # every COMMAND_LONG received
        self.time_s = 0.0  # simulated seconds since boot
        self.armed_time_s = 0.0
        self._target: tuple[float, float, float] | None = None  # lat, lon, alt AMSL
        self._phase = _Phase.HOLD  # what the current target means
        self._hold_until: float | None = None
        self._hold_s = 0.0  # how long the current fly-to item holds at its point (inf: LOITER_UNLIM)
        self._circle: list[tuple[float, float, float]] = []  # the LOITER_TURNS ring still to fly (lat, lon, alt)
        self._frame: RouteFrame | None = None  # the local frame about home the route is built in
        self._frame_at: tuple[float, float] | None = None  # the home it is about
        self._wall: float | None = None
        self._next_due: dict[str, float] = {}
        self.mav: Any = None
        self._send_heartbeat: Callable[[], None] = lambda: None

    # ------------------------------------------------------------------ wiring to the vehicle

    def attach(self, mav: Any, heartbeat: Callable[[], None]) -> None:
        """The vehicle's MAVLink encoder (output goes through its faults) and its heartbeat."""
        self.mav = mav
        self._send_heartbeat = heartbeat

    def heartbeat_fields(self) -> tuple[int, int, int]:
        """(base_mode, custom_mode, system_status) as ArduCopter fills HEARTBEAT."""
        base = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
                | mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)
        if self.mode in ("AUTO", "GUIDED", "LOITER", "BRAKE", "RTL"):
            base |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        status = mavlink.MAV_STATE_STANDBY if self.landed else mavlink.MAV_STATE_ACTIVE
        return base, COPTER_MODES[self.mode], status

    @property
    def flying(self) -> bool:
        """Armed and off the ground: an upload now is an in-flight one (`sim.inflight`)."""
        return self.armed and not self.landed

    def mission_count(self, count: int) -> None:
        """MISSION_COUNT of a mission upload: in flight, ArduPilot's storage is truncated at once."""
        if self.flying:
            self.items = inflight.truncated(self.items, count)

    def mission_item(self, item: MissionItem) -> None:
        """One uploaded mission item: in flight, written into storage as it arrives; flying a
        waypoint in AUTO, Copter then restarts the command being flown from storage
        (`inflight.RESTARTED_TEXT`), or keeps its RAM copy when its item is past the new end."""
        if not self.flying:
            return
        self.items = inflight.written(self.items, item)
        if self.mode == "AUTO" and self.mission_running and self._phase is _Phase.WAYPOINT:
            if self.seq < len(self.items):
                self._start_item(self.seq)
                self.text(mavlink.MAV_SEVERITY_CRITICAL, inflight.RESTARTED_TEXT)
            else:
                self.text(mavlink.MAV_SEVERITY_CRITICAL, inflight.RESTART_FAILED_TEXT)

    def mission_changed(self, items: Sequence[MissionItem]) -> None:
        """A mission upload completed: fly this list from now on. On the ground the mission starts
        again at its beginning; in flight nothing that runs changes (ArduPilot's upload
        `complete` only says so): the current item stays until MISSION_SET_CURRENT."""
        self.items = tuple(items)
        if self.flying:
            self.text(mavlink.MAV_SEVERITY_INFO, inflight.UPLOAD_DONE_TEXT)
            return
        self.seq = 0
        self.mission_complete = False
        if not self.positioned and self.items and self.items[0].frame in (0, FRAME_GLOBAL_INT):
            home = self.items[0]
            self.lat, self.lon, self.alt = home.lat, home.lon, home.z
            self.home = (self.lat, self.lon, self.alt)
            self.positioned = True

    def set_current(self, seq: int) -> None:
        """MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT: restart navigation at `seq` when in AUTO."""
        self.seq = seq
        self.mission_complete = False
        if self.mode == "AUTO" and self.mission_running:
            self._start_item(seq)

    # ------------------------------------------------------------------ commands

    def on_command_long(self, msg: Any, peer: tuple[int, int]) -> None:
        """ARM/DISARM, DO_SET_MODE, MISSION_START, RTL/LAND/LOITER_UNLIM; others UNSUPPORTED."""
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        self.commands.append((msg.command, params))
        c = msg.command
        if c == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            result = self._arm(msg.param2 in FORCE_MAGIC) if msg.param1 == 1 else self._disarm(msg.param2 == 21196.0)
        elif c == mavlink.MAV_CMD_DO_SET_MODE:
            result = self._set_mode_common(int(msg.param1), int(msg.param2))
        elif c == mavlink.MAV_CMD_MISSION_START:
            result = self._mission_start(msg.param1, msg.param2)
        elif c in (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_LOITER_UNLIM):
            name = {mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: "RTL", mavlink.MAV_CMD_NAV_LAND: "LAND"}.get(c, "LOITER")
            result = self._ok(self.set_mode(name))
        else:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        self.mav.command_ack_send(c, result, 0, 0, *peer)

    def on_set_mode(self, msg: Any, peer: tuple[int, int]) -> None:
        """The legacy SET_MODE message; ArduPilot acknowledges it as command 11 (the message id)."""
        self.commands.append((_MSG_ID_SET_MODE, (float(msg.base_mode), float(msg.custom_mode))))
        self.mav.command_ack_send(_MSG_ID_SET_MODE, self._set_mode_common(msg.base_mode, msg.custom_mode), 0, 0, *peer)

    def on_param_set(self, msg: Any, peer: tuple[int, int]) -> None:
        """SIM_SPEEDUP is the one parameter: set it and echo PARAM_VALUE; others are unknown (silence)."""
        if self._param_id(msg) == "SIM_SPEEDUP" and msg.param_value > 0:
            self.speedup = float(msg.param_value)
            self._param_value()

    def on_param_request_read(self, msg: Any, peer: tuple[int, int]) -> None:
        if self._param_id(msg) == "SIM_SPEEDUP" or msg.param_index == 0:
            self._param_value()

    @staticmethod
    def _param_id(msg: Any) -> str:
        pid = msg.param_id
        return (pid.decode(errors="replace") if isinstance(pid, bytes) else str(pid)).rstrip("\x00")

    def _param_value(self) -> None:
        self.mav.param_value_send(b"SIM_SPEEDUP", self.speedup, mavlink.MAV_PARAM_TYPE_REAL32, 1, 0)

    @staticmethod
    def _ok(done: bool) -> int:
        return mavlink.MAV_RESULT_ACCEPTED if done else mavlink.MAV_RESULT_FAILED

    def _set_mode_common(self, base_mode: int, custom_mode: int) -> int:
        if not base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return mavlink.MAV_RESULT_UNSUPPORTED
        name = MODE_NAMES.get(custom_mode)
        if name not in FLOWN_MODES:
            self.text(mavlink.MAV_SEVERITY_WARNING, "No such mode" if name is None else f"Mode change to {name} failed: not simulated")
            return mavlink.MAV_RESULT_FAILED
        return self._ok(self.set_mode(name))

    def _has_mission(self) -> bool:
        return len(self.items) > 1  # AP_Mission::num_commands() > 1: more than home

    def set_mode(self, name: str) -> bool:
        """Change mode as Copter::set_mode does; False (with a STATUSTEXT) when the mode refuses."""
        if name == "AUTO":
            if not self._has_mission():
                self.text(mavlink.MAV_SEVERITY_WARNING, "Mode change to AUTO failed: init failed")
                return False
            flown = flown_items(self.items)
            if self.armed and self.landed and (not flown or flown[0].command != CMD_NAV_TAKEOFF):
                self.text(mavlink.MAV_SEVERITY_CRITICAL, "Auto: Missing Takeoff Cmd")
                return False
        if name == self.mode:
            return True
        self.mode = name
        self._hold_until = None
        self.mission_running = False
        if name == "AUTO" and not self.landed:
            self._run_mission()
        elif name == "RTL":
            self._start_rtl()
        elif name == "LAND":
            self._start_land(self.lat, self.lon)
        else:  # GUIDED, LOITER, BRAKE, STABILIZE: hold where we are (BRAKE stops at WPNAV_ACCEL here)
            self._hold()
        self._send_heartbeat()
        return True

    def _arm(self, forced: bool) -> int:
        if self.armed:
            return mavlink.MAV_RESULT_ACCEPTED
        if not forced:
            if self.mode in NOT_ARMABLE:
                self.text(mavlink.MAV_SEVERITY_CRITICAL, "Arm: Mode not armable")
                return mavlink.MAV_RESULT_FAILED
            if self.mode == "AUTO" and not self._has_mission():
                self.text(mavlink.MAV_SEVERITY_CRITICAL, "PreArm: Mode requires mission")
                return mavlink.MAV_RESULT_FAILED
            if self.p.require_takeoff_item and not any(it.command == CMD_NAV_TAKEOFF for it in self.items):
                self.text(mavlink.MAV_SEVERITY_CRITICAL, "PreArm: Missing mission item: takeoff")
                return mavlink.MAV_RESULT_FAILED
            if not self.positioned:
                self.text(mavlink.MAV_SEVERITY_CRITICAL, "PreArm: Need Position Estimate")
                return mavlink.MAV_RESULT_FAILED
        self.armed = True
        self.home = (self.lat, self.lon, self.alt)
        self._send_home()
        self.text(mavlink.MAV_SEVERITY_INFO, "Arming motors")
        self._send_heartbeat()
        return mavlink.MAV_RESULT_ACCEPTED

    def _disarm(self, forced: bool) -> int:
        if not self.armed:
            return mavlink.MAV_RESULT_ACCEPTED
        if not self.landed and not forced:
            return mavlink.MAV_RESULT_FAILED
        self._disarm_now()
        return mavlink.MAV_RESULT_ACCEPTED

    def _disarm_now(self) -> None:
        self.armed = False
        self.mission_running = False
        if not self.landed:  # a forced disarm in the air: the model drops to the ground
            self.alt = self._ground(self.lat, self.lon)
            self.landed = True
        self.vel = [0.0, 0.0, 0.0]
        self._target = None
        self.text(mavlink.MAV_SEVERITY_INFO, "Disarming motors")
        self._send_heartbeat()

    def _mission_start(self, first: float, last: float) -> int:
        if first != 0 or last != 0:
            return mavlink.MAV_RESULT_DENIED  # ArduPilot does not support a first/last item
        if not self.set_mode("AUTO"):
            return mavlink.MAV_RESULT_FAILED
        if self.armed and not self.mission_running:
            self._run_mission()
        return mavlink.MAV_RESULT_ACCEPTED

    # ------------------------------------------------------------------ mission execution

    def _run_mission(self) -> None:
        self.mission_running = True
        self.mission_complete = False
        self._start_item(max(self.seq, 1))

    def _home_alt(self) -> float:
        return self.home[2] if self.home is not None else 0.0

    def _route_from(self, seq: int, after_reaching: bool) -> Route:
        """The route from item `seq` on, as `mission.route` flies it, from where the vehicle is: the
        destination it has just reached, else its position (ArduCopter's default location, so
        lat/lon 0/0 and altitude 0 mean here)."""
        if self._frame is None or self._frame_at != self.home[:2]:
            self._frame = RouteFrame.local(self.home[0], self.home[1], ground_at=self.terrain_fn or self.ground_fn)
            self._frame_at = self.home[:2]
        reached = after_reaching and self._target is not None and self._phase is _Phase.WAYPOINT
        return build_route(self.items, self._frame, rtl_alt_m=self.p.rtl_alt_m, home=self.home, first_seq=seq,
                           start=self._target if reached else (self.lat, self.lon, self.alt))

    def _start_item(self, seq: int, after_reaching: bool = False) -> None:
        """Start flying mission item `seq`, or the next one the route flies (other commands are
        skipped); `after_reaching` the destination of the item before."""
        route = self._route_from(seq, after_reaching) if self.home is not None else None
        if route is None or not route.flown_seqs:
            return self._mission_end()
        self.seq = seq = route.flown_seqs[0]
        item, legs = self.items[seq], route.legs_of(seq)
        self._hold_until = None
        self._circle = []
        self.mav.mission_current_send(seq, len(self.items), mavlink.MISSION_STATE_ACTIVE, 0)
        if item.command == CMD_NAV_TAKEOFF:
            self.landed = False
            self._set_target(self.lat, self.lon, legs[0].end.z, _Phase.TAKEOFF)
        elif item.command == CMD_NAV_LAND:
            self._start_land(legs[-1].end.lat, legs[-1].end.lon)
        elif item.command == CMD_NAV_RETURN_TO_LAUNCH:
            self._start_rtl()
        else:  # a fly-to item: straight to its point (a circle's edge), then hold, circle or loiter for good
            end = legs[0].end
            self._hold_s = math.inf if item.command == CMD_NAV_LOITER_UNLIM else end.hold_s
            circle = legs[-1].circle
            if circle is not None:
                self._circle = self._ring(circle)
            self._set_target(end.lat, end.lon, end.z, _Phase.WAYPOINT)
        self.text(mavlink.MAV_SEVERITY_INFO, f"Mission: {seq} {MISSION_TEXT[item.command]}")

    def _ring(self, circle: Circle) -> list[tuple[float, float, float]]:
        """The circle's ring as targets, `turns` times round."""
        ring = circle.ring()
        lat, lon = self._frame.ref.to_wgs84(ring[:, 0], ring[:, 1])
        once = [(float(a), float(o), float(z)) for a, o, z in zip(lat[1:], lon[1:], ring[1:, 2])]
        return once * circle.turns

    def _mission_end(self) -> None:
        self.mission_complete = True
        self.mission_running = False
        self.mav.mission_current_send(self.seq, len(self.items), mavlink.MISSION_STATE_COMPLETE, 0)
        if self.landed:
            if self.armed:
                self._disarm_now()
        else:
            self._hold()  # ArduCopter loiters in AUTO at the end of a mission flown in the air

    def _item_done(self) -> None:
        """The current mission item is complete: report it and go on."""
        self.mav.mission_item_reached_send(self.seq)
        self.text(mavlink.MAV_SEVERITY_INFO, f"Reached command #{self.seq}")
        self._start_item(self.seq + 1, after_reaching=True)

    def _set_target(self, lat: float, lon: float, alt: float, phase: _Phase) -> None:
        self._target = (lat, lon, alt)
        self._phase = phase

    def _hold(self) -> None:
        if self.landed:
            self._target = None
        else:
            self._set_target(self.lat, self.lon, self.alt, _Phase.HOLD)

    def _start_land(self, lat: float, lon: float) -> None:
        if self.landed:
            self._target = None
            return
        self._set_target(lat, lon, self.alt, _Phase.LAND_APPROACH)

    def _start_rtl(self) -> None:
        if self.landed or self.home is None:
            self._target = None
            return
        self._set_target(self.lat, self.lon, rtl_altitude(self.alt, self._home_alt(), self.p.rtl_alt_m), _Phase.RTL_CLIMB)

    def _ground(self, lat: float, lon: float) -> float:
        return self.ground_fn(lat, lon) if self.ground_fn is not None else self._home_alt()

    # ------------------------------------------------------------------ time and physics

    def update(self, wall_now: float) -> None:
        """Advance the model to `wall_now` (monotonic seconds) x speedup, streaming as it goes."""
        if self._wall is None:
            self._wall = wall_now
        lag = min(wall_now - self._wall, self.p.max_lag_s)
        self._wall = wall_now
        steps = int(lag * self.speedup / self.p.step_s + 0.5)
        for _ in range(steps):
            self._step(self.p.step_s)
            self.time_s += self.p.step_s
            self._stream()

    def _step(self, dt: float) -> None:
        if self.armed:
            self.armed_time_s += dt
        if self._target is None or not self.armed:
            self.vel = [0.0, 0.0, 0.0]
            return
        lat, lon, alt = self._target
        north, east = distance_ne(self.lat, self.lon, lat, lon)
        up = alt - self.alt
        if self._phase == _Phase.LAND:  # hold over the landing point, descend at the landing rate
            ground = self._ground(self.lat, self.lon)
            cmd = self._limited(north, east, 0.0, self.p.cruise_mps)
            cmd[2] = -(self.p.land_mps if self.alt - ground < self.p.land_slow_below_m else self.p.descent_mps)
        else:
            cmd = self._limited(north, east, up, self.p.cruise_mps)
        a = self.p.accel_mps2 * dt
        for k in range(3):  # first-order lag toward the command, bounded by the acceleration limit
            dv = (cmd[k] - self.vel[k]) * min(1.0, dt / self.p.lag_s)
            self.vel[k] += max(-a, min(a, dv))
        self.lat += math.degrees(self.vel[0] * dt / EARTH_RADIUS_M)
        self.lon += math.degrees(self.vel[1] * dt / (EARTH_RADIUS_M * math.cos(math.radians(self.lat))))
        self.alt += self.vel[2] * dt
        self._check_progress()

    def _limited(self, north: float, east: float, up: float, cruise: float) -> list[float]:
        """Velocity toward (north, east, up): along the straight line, horizontal speed <= cruise,
        vertical <= climb or descent limit, and slowing near the target."""
        dist = math.sqrt(north * north + east * east + up * up)
        if dist < 1e-9:
            return [0.0, 0.0, 0.0]
        hor = math.hypot(north, east) / dist
        vert = up / dist
        speed = self.p.approach_gain * dist + 0.5  # never crawl: 0.5 m/s at the target itself
        if hor > 1e-9:
            speed = min(speed, cruise / hor)
        if vert > 1e-9:
            speed = min(speed, self.p.climb_mps / vert)
        elif vert < -1e-9:
            speed = min(speed, self.p.descent_mps / -vert)
        return [north / dist * speed, east / dist * speed, up / dist * speed]

    def _check_progress(self) -> None:
        lat, lon, alt = self._target
        north, east = distance_ne(self.lat, self.lon, lat, lon)
        dist = math.sqrt(north * north + east * east + (alt - self.alt) ** 2)
        phase = self._phase
        if phase == _Phase.LAND:
            ground = self._ground(self.lat, self.lon)
            if self.alt <= ground:
                self.alt = ground
                self._touchdown()
            return
        if dist > self.p.radius_m:
            return
        if phase == _Phase.LAND_APPROACH:
            self._set_target(lat, lon, alt, _Phase.LAND)
        elif phase == _Phase.RTL_CLIMB:
            self._set_target(self.home[0], self.home[1], alt, _Phase.RTL_RETURN)
        elif phase == _Phase.RTL_RETURN:
            self._set_target(self.home[0], self.home[1], alt, _Phase.LAND)
        elif phase == _Phase.CIRCLE:
            if self._circle:
                self._set_target(*self._circle.pop(0), _Phase.CIRCLE)
            else:
                self._item_done()
        elif phase == _Phase.WAYPOINT and self._circle:  # at the circle's edge: round it
            self._set_target(*self._circle.pop(0), _Phase.CIRCLE)
        elif phase in (_Phase.TAKEOFF, _Phase.WAYPOINT) and self.mode == "AUTO" and self.mission_running:
            if self._hold_until is None:
                self._hold_until = self.time_s + (self._hold_s if phase == _Phase.WAYPOINT else 0.0)
            if self.time_s >= self._hold_until:
                self._item_done()

    def _touchdown(self) -> None:
        self.landed = True
        self.vel = [0.0, 0.0, 0.0]
        self._target = None
        self.text(mavlink.MAV_SEVERITY_INFO, "Land complete")
        if self.mode == "AUTO" and self.mission_running:
            self.mav.mission_item_reached_send(self.seq)
            self._mission_end()  # a landing ends the route; the mission ends and disarms on the ground
        if self.armed:
            self._disarm_now()

    # ------------------------------------------------------------------ telemetry

    def _stream(self) -> None:
        for name, hz in self.p.rates_hz.items():
            if hz <= 0:
                continue
            due = self._next_due.get(name, 0.0)
            if self.time_s + 1e-9 >= due:
                self._next_due[name] = max(due + 1.0 / hz, self.time_s)
                self._send(name)

    def _send(self, name: str) -> None:
        if name == "GLOBAL_POSITION_INT":
            heading = (math.degrees(math.atan2(self.vel[1], self.vel[0])) % 360.0) if math.hypot(*self.vel[:2]) > 0.2 else 0.0
            self.mav.global_position_int_send(
                int(self.time_s * 1000), round(self.lat * 1e7), round(self.lon * 1e7), round(self.alt * 1000),
                round((self.alt - self._home_alt()) * 1000), round(self.vel[0] * 100), round(self.vel[1] * 100),
                round(-self.vel[2] * 100), round(heading * 100) % 36000)
        elif name == "MISSION_CURRENT":
            state = (mavlink.MISSION_STATE_COMPLETE if self.mission_complete
                     else mavlink.MISSION_STATE_ACTIVE if self.mission_running
                     else mavlink.MISSION_STATE_NOT_STARTED if self.items else mavlink.MISSION_STATE_NO_MISSION)
            self.mav.mission_current_send(self.seq, len(self.items), state, 0)
        elif name == "SYS_STATUS":
            used = min(self.armed_time_s / self.p.endurance_s, 1.0)
            volts = self.p.battery_full_v - used * (self.p.battery_full_v - self.p.battery_empty_v)
            sensors = mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
            self.mav.sys_status_send(sensors, sensors, sensors, 200, round(volts * 1000),
                                     1500 if self.armed else 50, round(100 * (1 - used)), 0, 0, 0, 0, 0, 0)
        elif name == "HOME_POSITION" and self.home is not None:
            self._send_home()

    def _send_home(self) -> None:
        lat, lon, alt = self.home
        self.mav.home_position_send(round(lat * 1e7), round(lon * 1e7), round(alt * 1000), 0.0, 0.0, 0.0,
                                    [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)

    def text(self, severity: int, text: str) -> None:
        """A STATUSTEXT, as ArduPilot reports arming refusals and mission progress."""
        if self.mav is not None:
            self.mav.statustext_send(severity, text.encode()[:50])
