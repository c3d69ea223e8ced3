"""The route as flown: what a vehicle does with a mission, in metres with AMSL altitudes.

One model, read by every reader of a mission's meaning: the mission gate (`checks.mission`)
holds its legs to the limits, the flight report and the live alerts (`outputs`) compare a
flight with it, and the simulator (`sim.flight_sim`) flies it. Built once from the items, a
`RouteFrame` (where positions land in metres, the ground under them) and the RTL altitude, it
yields typed legs. How each command is flown is ArduCopter's (`ModeAuto`, `AP_Mission`):

- NAV_TAKEOFF climbs vertically where the vehicle stands (Copter ignores the item's lat/lon)
  to the item's altitude, or stays where it is if already higher;
- NAV_WAYPOINT, NAV_LOITER_TIME, NAV_LOITER_TURNS and NAV_LOITER_UNLIM fly straight to the
  item's position (`loc_from_cmd`: lat/lon 0/0 means the current position, altitude 0 the
  current altitude); a waypoint then holds param1 seconds, LOITER_TIME holds param1 seconds,
  LOITER_TURNS circles param1 whole turns of radius |param3| (Copter's CIRCLE_RADIUS, 10 m,
  when 0; counter-clockwise when param3 < 0) about it, entering and leaving the circle at its
  edge nearest the vehicle, and LOITER_UNLIM holds there for good: nothing after it is flown;
- NAV_LAND flies at the current altitude to its position (none when lat/lon is 0/0, or within
  `SAME_POINT_M`), then descends to the ground;
- NAV_RETURN_TO_LAUNCH climbs vertically to the RTL altitude if below it, flies straight home
  at max(current altitude, home + RTL_ALT) and lands (`rtl_altitude`);
- other commands (DO_CHANGE_SPEED, ...) do not move the vehicle; nothing is flown after the
  first NAV_LAND, NAV_RETURN_TO_LAUNCH or NAV_LOITER_UNLIM.

Altitudes become AMSL once, here (`AltFrame.to_amsl`): relative ones above home, terrain-frame
ones above the frame's ground under the item (above home when no DEM is known).

A leg to a terrain-frame item is not a straight line: ArduCopter's `AC_WPNav::set_wp_destination`
(terrain_alt true) turns the leg's origin into a height above the terrain under it, moves the
target along the track from that height to the destination's, and adds the terrain offset under
the vehicle at every step (`advance_wp_target_along_track`, `get_terrain_offset`); ArduPlane's
`set_target_altitude_proportion_terrain` interpolates the same two heights by the leg's
proportion. So the leg's flown altitude is the ground along the track plus the height above it
interpolated between the ends (`Route.profile`, `LegProfile`), and a terrain-frame LOITER_TURNS
circle keeps its centre's height above the ground all round (`AC_Circle`, `Route.flown_ring`); a
leg to an AMSL or relative item stays straight whatever its origin was. An altitude kept from the current position (a terrain-frame
item's altitude 0, a terrain-frame NAV_LAND's approach: `ModeAuto::shift_alt_to_current_alt`) keeps
the current height above terrain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Callable, Sequence

import numpy as np

from ..errors import InputError
from ..world.georef import GeoReference
from ..world.scenario import Scenario
from .items import (CMD_NAV_LAND, CMD_NAV_LOITER_TIME, CMD_NAV_LOITER_TURNS, CMD_NAV_LOITER_UNLIM,
                    CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT, AltFrame, MissionItem)

__all__ = ["FLOWN_COMMANDS", "POSITIONED_COMMANDS", "FLY_TO_COMMANDS", "DEFAULT_RTL_ALT_M", "MAX_RTL_ALT_M",
           "DEFAULT_CIRCLE_RADIUS_M", "LegKind", "Stop", "RouteFrame", "RoutePoint", "Leg", "LegProfile", "Circle", "Route",
           "build_route", "flown_items",
           "rtl_altitude", "georeference", "ground_amsl"]

# The navigation commands the model flies; every one of them is flown as the module docstring says.
FLOWN_COMMANDS = frozenset({CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT, CMD_NAV_LOITER_UNLIM, CMD_NAV_LOITER_TURNS,
                            CMD_NAV_LOITER_TIME, CMD_NAV_LAND, CMD_NAV_RETURN_TO_LAUNCH})
POSITIONED_COMMANDS = FLOWN_COMMANDS - {CMD_NAV_RETURN_TO_LAUNCH}  # commands whose lat/lon/alt mean a place
FLY_TO_COMMANDS = frozenset({CMD_NAV_WAYPOINT, CMD_NAV_LOITER_TIME, CMD_NAV_LOITER_TURNS, CMD_NAV_LOITER_UNLIM})
_ENDS_ROUTE = (CMD_NAV_LAND, CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_LOITER_UNLIM)  # nothing is flown after these
_HOLDS_PARAM1 = (CMD_NAV_WAYPOINT, CMD_NAV_LOITER_TIME)  # param1 is a hold time in seconds
DEFAULT_RTL_ALT_M = 15.0  # ArduPilot Copter RTL_ALT default (1500 cm above home)
MAX_RTL_ALT_M = 10_000.0  # the highest RTL altitude the gate accepts (the CLI's --rtl-alt, the API's rtl_alt_m)
DEFAULT_CIRCLE_RADIUS_M = 10.0  # ArduPilot Copter CIRCLE_RADIUS default, used when param3 is 0
SAME_POINT_M = 0.5  # a NAV_LAND this close to the current position descends where it is
LOCAL_SAMPLE_STEP_M = 5.0  # a terrain-following leg's sampling over a ground without a DEM grid (the simulator's)


class LegKind(StrEnum):
    """What the vehicle does on a leg (the names `check` prints and report.json keeps)."""

    TAKEOFF = "takeoff"  # vertical climb
    CRUISE = "cruise"  # straight line between two points, held to every limit
    CIRCLE = "circle"  # LOITER_TURNS about a centre, entered and left at the same edge point
    LANDING = "landing"  # vertical descent to the ground
    RTL = "rtl"  # the return home at the RTL altitude (climb included)


class Stop(StrEnum):
    """What a point of the route is."""

    HOME = "home"
    TAKEOFF = "takeoff"  # the top of a takeoff climb
    ITEM = "item"  # a waypoint or loiter item's position
    CIRCLE_EDGE = "circle edge"  # where a LOITER_TURNS circle is entered and left
    LAND_APPROACH = "land approach"  # above a NAV_LAND's position, at the altitude flown there
    RTL = "rtl"  # the top of an RTL climb, and home at the RTL altitude
    POSITION = "position"  # where a vehicle in the air starts the route (`build_route`'s start): a cruise point
    GROUND = "ground"  # a touchdown


def georeference(scenario: Scenario) -> GeoReference:
    """The scenario's georeference; InputError naming the scenario when it has none."""
    if scenario.georef is None:
        raise InputError(
            scenario.source, "geo",
            "the scenario has no georeference: add [geo] origin_lat/origin_lon or use a DEM with a CRS",
        )
    return scenario.georef


@dataclass(frozen=True)
class RouteFrame:
    """WGS84 positions as planar metres, and the ground AMSL under them where it is known.

    With a scenario: its planning frame (its georeference) and its DEM, where the plan was
    checked. Without one: an azimuthal-equidistant frame centred on home (the same for the
    gate, the report and the simulator) and no ground, or `ground_at` (lat, lon) -> metres
    AMSL when the caller knows one (the simulator's terrain).
    """

    ref: GeoReference
    scenario: Scenario | None = None
    ground_at_fn: Callable[[float, float], float] | None = None

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> RouteFrame:
        return cls(georeference(scenario), scenario)

    @classmethod
    def local(cls, home_lat: float, home_lon: float, ground_at: Callable[[float, float], float] | None = None) -> RouteFrame:
        return cls(GeoReference.from_origin(home_lat, home_lon), None, ground_at)

    @classmethod
    def of(cls, scenario: Scenario | None, home_lat: float, home_lon: float) -> RouteFrame:
        """The scenario's frame if there is one, else the local frame about home."""
        return cls.for_scenario(scenario) if scenario is not None else cls.local(home_lat, home_lon)

    def xy(self, lat, lon) -> tuple[np.ndarray, np.ndarray]:
        """Planar metres of WGS84 degrees (arrays of any shape, scalars as 1-element arrays)."""
        return self.ref.from_wgs84(np.atleast_1d(np.asarray(lat, dtype=float)),
                                   np.atleast_1d(np.asarray(lon, dtype=float)))

    def ground(self, x, y) -> np.ndarray | None:
        """Ground AMSL under planar points, or None where no ground is known."""
        x, y = np.atleast_1d(np.asarray(x, dtype=float)), np.atleast_1d(np.asarray(y, dtype=float))
        if self.scenario is not None:
            return self.scenario.terrain.height(x, y, self.scenario.cost.terrain_sampling)
        if self.ground_at_fn is not None:
            lat, lon = self.ref.to_wgs84(x, y)
            return np.array([self.ground_at_fn(float(a), float(o)) for a, o in zip(lat, lon)])
        return None

    def ground_at(self, lat: float, lon: float) -> float | None:
        """Ground AMSL at one WGS84 position, or None."""
        g = self.ground(*self.xy(lat, lon))
        return None if g is None else float(g[0])

    def sample_step(self) -> float:
        """Step along a terrain-following leg: the DEM's own (`Terrain.sample_step`, where the checks
        sample it), else `LOCAL_SAMPLE_STEP_M`."""
        return self.scenario.terrain.sample_step() if self.scenario is not None else LOCAL_SAMPLE_STEP_M


def ground_amsl(scenario: Scenario) -> Callable[[float, float], float]:
    """(lat, lon) -> the scenario's DEM height AMSL there: the terrain under a simulated vehicle,
    and under terrain-frame items written as AMSL (GeoJSON)."""
    frame = RouteFrame.for_scenario(scenario)

    def at(lat: float, lon: float) -> float:
        return frame.ground_at(lat, lon)

    return at


@dataclass(frozen=True)
class RoutePoint:
    """A point of the route: planar metres, AMSL, and the WGS84 position it came from."""

    x: float
    y: float
    z: float  # metres AMSL
    lat: float
    lon: float
    stop: Stop
    seq: int | None = None  # the item that brings the vehicle here; None for home
    hold_s: float = 0.0  # how long the vehicle stays before going on
    label: str = "home"  # how checks and reports name it: "item 4", "item 1 (takeoff)", "home"

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class Circle:
    """A LOITER_TURNS circle: `turns` times about `centre` at radius `radius_m`, from `edge`."""

    centre: RoutePoint
    edge: RoutePoint
    radius_m: float
    turns: int
    clockwise: bool = True
    follows_terrain: bool = False  # a terrain-frame centre: flown at its height above the ground all round (`Route.flown_ring`)

    @classmethod
    def of_item(cls, it: MissionItem) -> tuple[float, int, bool]:
        """(radius m, whole turns, clockwise) as ArduPilot stores a LOITER_TURNS: param1 turns as a
        byte, |param3| as whole metres (tens above 255), CIRCLE_RADIUS when 0; param3 < 0 is counter-clockwise."""
        r = abs(it.param3)
        radius = float(int(r)) if r <= 255 else float(int(r / 10) * 10)
        return (radius if radius > 0 else DEFAULT_CIRCLE_RADIUS_M), min(max(int(it.param1), 0), 255), it.param3 >= 0

    def ring(self, vertices: int = 72) -> np.ndarray:
        """(vertices + 1, 3) points x, y, AMSL once round the circle, in its direction, from the edge back to it."""
        a0 = math.atan2(self.edge.y - self.centre.y, self.edge.x - self.centre.x)
        a = a0 + np.linspace(0.0, -2.0 * math.pi if self.clockwise else 2.0 * math.pi, vertices + 1)
        return np.column_stack([self.centre.x + self.radius_m * np.cos(a), self.centre.y + self.radius_m * np.sin(a),
                                np.full(vertices + 1, self.centre.z)])


@dataclass(frozen=True)
class Leg:
    """One stretch of the flight: the item it flies, and from where to where."""

    kind: LegKind
    seq: int  # the mission item flown
    start: RoutePoint
    end: RoutePoint
    where: str  # "item 1", "item 4 -> item 5", "item 17 -> home (item 18)"
    circle: Circle | None = None
    follows_terrain: bool = False  # a cruise leg to a terrain-frame item: flown as `Route.profile` says, not straight

    @property
    def horizontal_m(self) -> float:
        if self.circle is not None:
            return 2.0 * math.pi * self.circle.radius_m * self.circle.turns
        return float(math.hypot(self.end.x - self.start.x, self.end.y - self.start.y))

    @property
    def climb_m(self) -> float:
        """Altitude change, negative for a descent."""
        return self.end.z - self.start.z

    @property
    def angle_deg(self) -> float | None:
        """Climb angle of a cruise leg; None for the others (vertical, level or a circle)."""
        if self.kind is not LegKind.CRUISE:
            return None
        return math.degrees(math.atan2(self.climb_m, self.horizontal_m))


@dataclass(frozen=True)
class LegProfile:
    """A terrain-following leg as flown, sampled along its track every `RouteFrame.sample_step`:
    the ground under each sample plus the height above it, interpolated between the leg's ends."""

    distance_m: np.ndarray  # (S,) horizontal distance from the leg's start, 0 first and the leg's length last
    xy: np.ndarray  # (S, 2) planar position
    ground_m: np.ndarray  # (S,) ground AMSL under each sample
    height_m: np.ndarray  # (S,) height above that ground

    @property
    def amsl_m(self) -> np.ndarray:
        return self.ground_m + self.height_m

    @property
    def slope_deg(self) -> np.ndarray:
        """(S - 1,) climb angle (negative: descent) from each sample to the next."""
        return np.degrees(np.arctan2(np.diff(self.amsl_m), np.diff(self.distance_m)))

    @property
    def steepest_deg(self) -> float:
        """The climb or descent angle of largest magnitude along the leg (the first, on a tie)."""
        slopes = self.slope_deg
        return float(slopes[int(np.argmax(np.abs(slopes)))])

    @property
    def least_height_m(self) -> float:
        return float(np.min(self.height_m))


def _follow_terrain(frame: RouteFrame, start: RoutePoint, end: RoutePoint) -> LegProfile:
    """The profile of a leg from `start` to a terrain-frame `end`: sampled at both ends and every
    `frame.sample_step()` between (as `cost.geometry.leg_samples` samples a leg), each sample at the
    ground there plus the ends' heights above their ground, interpolated linearly along the track."""
    a, b = start.xy, end.xy
    length = float(math.hypot(*(b - a)))
    count = max(math.ceil(length / frame.sample_step()) + 1, 2)
    t = np.arange(count) / (count - 1)
    xy = a + t[:, None] * (b - a)
    ground = frame.ground(np.concatenate([xy[:, 0], [a[0], b[0]]]), np.concatenate([xy[:, 1], [a[1], b[1]]]))
    if ground is None:  # no ground known: heights above home, a straight line
        ground = np.full(count + 2, 0.0)
    h0, h1 = start.z - ground[-2], end.z - ground[-1]
    return LegProfile(t * length, xy, ground[:count], h0 + t * (h1 - h0))


@dataclass(frozen=True)
class Route:
    """The flown route: every leg in order, the cruise polyline the limits hold on, the RTL return."""

    home: RoutePoint  # on the ground at home
    legs: tuple[Leg, ...]
    cruise: tuple[RoutePoint, ...]  # from the top of the takeoff through every positioned item
    rtl_return: tuple[RoutePoint, RoutePoint] | None  # the straight return home at the RTL altitude
    frame: RouteFrame | None = None  # where the route was built: the ground a terrain-following leg follows

    def profile(self, leg: Leg) -> LegProfile | None:
        """The flown profile of a terrain-following leg; None for a straight one."""
        if not leg.follows_terrain or self.frame is None:
            return None
        return _follow_terrain(self.frame, leg.start, leg.end)

    def flown_ring(self, circle: Circle) -> np.ndarray:
        """`circle.ring()` as flown: at the centre's altitude, or for a terrain-frame centre at the
        centre's height above the ground all round (AC_Circle::set_center with an ABOVE_TERRAIN
        location holds that height, adding the terrain offset under the vehicle)."""
        ring = circle.ring()
        ground = self.frame.ground(np.append(ring[:, 0], circle.centre.x), np.append(ring[:, 1], circle.centre.y)) \
            if circle.follows_terrain and self.frame is not None else None
        if ground is not None:
            ring[:, 2] = ground[:-1] + circle.centre.z - ground[-1]
        return ring

    @property
    def circles(self) -> tuple[Circle, ...]:
        return tuple(leg.circle for leg in self.legs if leg.circle is not None)

    @property
    def flown_seqs(self) -> tuple[int, ...]:
        """The items flown, in order, each once."""
        return tuple(dict.fromkeys(leg.seq for leg in self.legs))

    def legs_of(self, seq: int) -> tuple[Leg, ...]:
        return tuple(leg for leg in self.legs if leg.seq == seq)

    def target(self, seq: int) -> RoutePoint | None:
        """Where item `seq` leaves the vehicle (the ground, for a landing or RTL); None if not flown."""
        legs = self.legs_of(seq)
        return legs[-1].end if legs else None

    def checked_points(self) -> tuple[RoutePoint, ...]:
        """The cruise points the path checks hold: without a takeoff the route starts at home on
        the ground, which is no cruise point (kept only when it is needed to make a leg); a
        vehicle's position in the air (`Stop.POSITION`) is one."""
        if self.cruise[0].stop is Stop.HOME and len(self.cruise) > 2:
            return self.cruise[1:]
        return self.cruise


def flown_items(items: Sequence[MissionItem], first_seq: int = 1) -> list[MissionItem]:
    """The navigation items of `items[first_seq:]` the vehicle flies, in order, up to the first
    that ends the route (NAV_LAND, NAV_RETURN_TO_LAUNCH, NAV_LOITER_UNLIM)."""
    out = []
    for it in items[first_seq:]:
        if it.command in FLOWN_COMMANDS:
            out.append(it)
            if it.command in _ENDS_ROUTE:
                break
    return out


def rtl_altitude(current_amsl: float, home_amsl: float, rtl_alt_m: float) -> float:
    """The altitude RTL returns at: the current one, or RTL_ALT above home if that is higher."""
    return max(current_amsl, home_amsl + rtl_alt_m)


class _Builder:
    """The route, item by item: the current point, the legs so far."""

    def __init__(self, frame: RouteFrame, home: RoutePoint, start: RoutePoint,
                 positions: dict[int, tuple[float, float]]) -> None:
        self.frame = frame
        self.home = home
        self.positions = positions  # seq -> (x, y) of every flown item, converted at once
        self.cruise = [start]
        self.legs: list[Leg] = []
        self.rtl_return: tuple[RoutePoint, RoutePoint] | None = None

    @property
    def here(self) -> RoutePoint:
        return self.cruise[-1]

    def ground(self, x: float, y: float) -> float:
        g = self.frame.ground(x, y)
        return self.home.z if g is None else float(g[0])

    def amsl(self, it: MissionItem, x: float, y: float) -> float:
        frame = AltFrame.of_mav(it.frame) or AltFrame.RELATIVE
        ground = self.ground(x, y) if frame is AltFrame.TERRAIN else self.home.z
        return frame.to_amsl(it.z, home_amsl=self.home.z, ground_amsl=ground)

    def point(self, it: MissionItem, stop: Stop, label: str, *, keep_altitude: bool = False) -> RoutePoint:
        """The item's position (the current one for lat/lon 0/0) at its altitude (the current
        one when `keep_altitude`, or when a fly-to item gives 0: in the item's frame, so a
        terrain-frame item keeps the current height above terrain)."""
        here = self.here
        if it.x == 0 and it.y == 0:
            x, y, lat, lon = here.x, here.y, here.lat, here.lon
        else:
            (x, y), lat, lon = self.positions[it.seq], it.lat, it.lon
        if not (keep_altitude or it.z == 0):
            z = self.amsl(it, x, y)
        elif _follows_terrain(it):
            z = here.z - self.ground(here.x, here.y) + self.ground(x, y)
        else:
            z = here.z
        hold = max(it.param1, 0.0) if it.command in _HOLDS_PARAM1 else 0.0
        return RoutePoint(x, y, z, lat, lon, stop, it.seq, hold, label)

    def fly_to(self, p: RoutePoint, it: MissionItem) -> None:
        self.legs.append(Leg(LegKind.CRUISE, it.seq, self.here, p, f"{self.here.label} -> {p.label}",
                             follows_terrain=_follows_terrain(it)))
        self.cruise.append(p)

    def takeoff(self, it: MissionItem) -> None:
        here = self.here
        top = replace(here, z=max(self.amsl(it, here.x, here.y), here.z), stop=Stop.TAKEOFF, seq=it.seq,
                      hold_s=0.0, label=f"item {it.seq} (takeoff)")
        self.legs.append(Leg(LegKind.TAKEOFF, it.seq, here, top, f"item {it.seq}"))
        self.cruise[-1] = top

    def circle(self, it: MissionItem) -> None:
        centre = self.point(it, Stop.ITEM, f"item {it.seq}")
        radius, turns, clockwise = Circle.of_item(it)
        dx, dy = self.here.x - centre.x, self.here.y - centre.y
        d = math.hypot(dx, dy)
        ux, uy = (dx / d, dy / d) if d > 0 else (1.0, 0.0)  # the edge nearest the vehicle (east of a centre it is on)
        ex, ey = centre.x + radius * ux, centre.y + radius * uy
        lat, lon = self.frame.ref.to_wgs84(np.array([ex]), np.array([ey]))
        edge = RoutePoint(ex, ey, centre.z, float(lat[0]), float(lon[0]), Stop.CIRCLE_EDGE, it.seq, 0.0,
                          f"item {it.seq} (circle edge)")
        self.fly_to(edge, it)
        self.legs.append(Leg(LegKind.CIRCLE, it.seq, edge, edge, f"item {it.seq}",
                             Circle(centre, edge, radius, turns, clockwise, _follows_terrain(it))))

    def land(self, it: MissionItem) -> None:
        p = self.point(it, Stop.LAND_APPROACH, f"item {it.seq} (land approach)", keep_altitude=True)
        if math.hypot(p.x - self.here.x, p.y - self.here.y) > SAME_POINT_M:
            self.fly_to(p, it)
        here = self.here
        down = replace(here, z=self.ground(here.x, here.y), stop=Stop.GROUND, seq=it.seq, hold_s=0.0,
                       label=f"item {it.seq}")
        self.legs.append(Leg(LegKind.LANDING, it.seq, here, down, f"item {it.seq}"))

    def rtl(self, it: MissionItem, rtl_alt_m: float) -> None:
        here, home = self.here, self.home
        z = rtl_altitude(here.z, home.z, rtl_alt_m)
        top = replace(here, z=z, stop=Stop.RTL, seq=it.seq, hold_s=0.0, label=f"RTL (item {it.seq}) from {here.label}")
        above_home = replace(home, z=z, stop=Stop.RTL, seq=it.seq, label="home")
        self.rtl_return = (top, above_home)
        self.legs.append(Leg(LegKind.RTL, it.seq, here, above_home, f"{here.label} -> home (item {it.seq})"))
        self.legs.append(Leg(LegKind.LANDING, it.seq, above_home, replace(home, seq=it.seq, stop=Stop.GROUND),
                             f"home (item {it.seq})"))


def build_route(items: Sequence[MissionItem], frame: RouteFrame, *, rtl_alt_m: float = DEFAULT_RTL_ALT_M,
                home: tuple[float, float, float] | None = None, first_seq: int = 1,
                start: tuple[float, float, float] | None = None) -> Route:
    """The route a vehicle flies through `items[first_seq:]`.

    `home` (lat, lon, AMSL) is where relative altitudes and RTL refer to: the vehicle's own home
    when it is known (HOME_POSITION), else item 0 (AMSL if its frame is, else the ground there).
    The vehicle starts at `start` (lat, lon, AMSL), by default on the ground at home.
    """
    flown = flown_items(items, first_seq)
    home_at = (home[0], home[1]) if home is not None else (items[0].lat, items[0].lon)  # item 0 is home by convention
    start_at = (start[0], start[1]) if start is not None else home_at
    xs, ys = frame.xy([home_at[0], start_at[0], *(it.lat for it in flown)], [home_at[1], start_at[1], *(it.lon for it in flown)])
    if home is None:  # item 0's altitude if AMSL, else the ground there
        item0 = items[0]
        g = frame.ground(xs[:1], ys[:1])
        alt = item0.z if AltFrame.of_mav(item0.frame) is AltFrame.AMSL else (0.0 if g is None else float(g[0]))
        home = (item0.lat, item0.lon, alt)
    home_point = RoutePoint(float(xs[0]), float(ys[0]), float(home[2]), home[0], home[1], Stop.HOME)
    begin = home_point if start is None else RoutePoint(float(xs[1]), float(ys[1]), float(start[2]), start[0], start[1],
                                                        Stop.POSITION, label="start")
    b = _Builder(frame, home_point, begin, {it.seq: (float(x), float(y)) for it, x, y in zip(flown, xs[2:], ys[2:])})
    for it in flown:
        if it.command == CMD_NAV_TAKEOFF:
            b.takeoff(it)
        elif it.command == CMD_NAV_LOITER_TURNS:
            b.circle(it)
        elif it.command in FLY_TO_COMMANDS:
            b.fly_to(b.point(it, Stop.ITEM, f"item {it.seq}"), it)
        elif it.command == CMD_NAV_LAND:
            b.land(it)
        else:
            b.rtl(it, rtl_alt_m)
    return Route(home_point, tuple(b.legs), tuple(b.cruise), b.rtl_return, frame)


def _follows_terrain(it: MissionItem) -> bool:
    """Whether the vehicle flies to `it` at a height above terrain (AC_WPNav's terrain_alt)."""
    return AltFrame.of_mav(it.frame) is AltFrame.TERRAIN
