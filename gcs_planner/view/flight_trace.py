"""The flown track on a plan's page: a second trace in the 3-D scene, flown altitude on the profile.

After a rehearsal an operator wants flown over planned where they checked the plan, not in a
second tool. A flight record folder (`fly`/`monitor` write it: track.csv, flight.json) is read
here as plain files: view sits below outputs, which writes the record, so it parses the record
rather than importing its writer. The track is placed in the scenario's planning frame with the
scenario's own georeference (as the flight report places it), at its true altitude AMSL. A flight
replanned in flight (`fly --watch`) also brings its plan versions and the zones that appeared,
each with the time it appeared (flight.json's "replanning").

On the profile, the flown altitude is drawn against distance along the *planned* route: each
sample is projected onto the leg the vehicle was flying (from the mission item it was flying to,
`seq` in track.csv), so flown and planned altitude and the terrain under the route share one
x-axis and a climb lag or a dip shows at the place of the plan where it happened. Distance along
the flown track would shift every feature by the accumulated corner cutting and the takeoff climb.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..world.scenario import Scenario
from .page import rounded

FLOWN_COLORS = ("#e07b00", "#00897b", "#c2185b", "#5d4037")  # not the route's blue, nor the violations' red
_COLUMNS = ("t_s", "lat", "lon", "alt_amsl_m", "agl_m", "seq")
PLAN_FIRST_WAYPOINT_SEQ = 2  # a plan's mission: home 0, takeoff 1, waypoint j at seq j + 2


@dataclass(frozen=True)
class PlanVersionLine:
    """A mission replanned in flight (`fly --watch`): its route from the junction on, planning frame, AMSL."""

    number: int
    t_s: float | None  # vehicle time it became current
    x: np.ndarray
    y: np.ndarray
    amsl_m: np.ndarray


@dataclass(frozen=True)
class AppearedZone:
    """A zone announced during the flight, at vehicle time `t_s`: a circle (centre, radius) or a polygon's ring."""

    source: str
    t_s: float | None
    x: np.ndarray  # the circle's centre, or the polygon's vertices
    y: np.ndarray
    radius_m: float  # 0 for a polygon


@dataclass(frozen=True)
class FlownTrack:
    """One flight's samples in the scenario's planning frame."""

    name: str  # legend label
    t_s: np.ndarray  # vehicle time
    x: np.ndarray
    y: np.ndarray
    amsl_m: np.ndarray
    agl_m: np.ndarray  # above the DEM as the flight report measured it; NaN where the record has none
    seq: np.ndarray  # mission item being flown to (MISSION_CURRENT)
    first_waypoint_seq: int  # mission seq of the plan's waypoint 0 as the vehicle numbered it
    gap_after: np.ndarray  # (n - 1,) True where a link gap lies between sample i and i + 1
    versions: tuple[PlanVersionLine, ...] = ()  # the plan versions after the first (flight.json "replanning")
    zones: tuple[AppearedZone, ...] = ()  # the zones that appeared in flight

    def __len__(self) -> int:
        return len(self.t_s)


def _float(path: Path, row: int, col: str, text: str) -> float:
    if col == "agl_m" and text == "":
        return math.nan  # a record made without a scenario has no height above the DEM
    try:
        return float(text)
    except ValueError:
        raise InputError(path, col, f"row {row}: not a number: {text!r}") from None


def read_flight(folder: str | Path, scenario: Scenario, name: str | None = None) -> FlownTrack:
    """The flight record in `folder` (track.csv; flight.json for link gaps and item numbering)."""
    folder = Path(folder)
    path = folder / "track.csv"
    if not path.is_file():
        raise InputError(path, None, "no such file: not a flight record folder (`fly`/`monitor` --out)")
    if scenario.georef is None:
        raise InputError(scenario.source, "geo", "the scenario has no georeference: a flown track cannot be placed on it")
    with path.open(newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        missing = [c for c in _COLUMNS if c not in (reader.fieldnames or ())]
        if missing:
            raise InputError(path, missing[0], "column missing")
        values = [[_float(path, i + 2, c, (row[c] or "").strip()) for c in _COLUMNS] for i, row in enumerate(reader)]
    if not values:
        raise InputError(path, None, "holds no position sample")
    t, lat, lon, amsl, agl, seq = np.array(values, dtype=float).T
    x, y = scenario.georef.from_wgs84(lat, lon)
    report = _flight_json(folder / "flight.json")
    gap_after = np.zeros(len(t) - 1, dtype=bool)
    for g in report.get("link_gaps") or ():
        span = g.get("vehicle_t_s") or ()
        if len(span) == 2 and all(isinstance(v, (int, float)) for v in span):
            # the report rounds the gap's ends to 0.1 s; a gap lasts seconds, so its middle finds the interval
            mid = 0.5 * (span[0] + span[1])
            gap_after |= (t[:-1] < mid) & (t[1:] >= mid)
    first_wp = min((w["seq"] for w in report.get("waypoints") or () if w.get("command") == "waypoint"),
                   default=PLAN_FIRST_WAYPOINT_SEQ)
    versions, zones = _replanned(report.get("replanning"), scenario)
    return FlownTrack(name or "flown track", t, np.asarray(x), np.asarray(y), amsl, agl,
                      seq.astype(int), int(first_wp), gap_after, versions, zones)


def _replanned(section, scenario: Scenario) -> tuple[tuple[PlanVersionLine, ...], tuple[AppearedZone, ...]]:
    """flight.json's "replanning" section in the planning frame: optional (a flight without
    `--watch` has none, an unreadable one draws nothing), so never an error."""
    if not isinstance(section, dict):
        return (), ()
    georef = scenario.georef
    versions, zones = [], []
    try:
        for v in section.get("plan_versions") or ():
            route = np.array(v.get("route") or (), dtype=float).reshape(-1, 3)
            if v.get("version", 1) > 1 and len(route):
                x, y = georef.from_wgs84(route[:, 0], route[:, 1])
                versions.append(PlanVersionLine(int(v["version"]), v.get("t_s"), np.asarray(x), np.asarray(y), route[:, 2]))
        for z in section.get("zones") or ():
            x, y = georef.from_wgs84(np.array(z["lat"], dtype=float), np.array(z["lon"], dtype=float))
            zones.append(AppearedZone(str(z.get("source", "zone")), z.get("t_s"), np.asarray(x), np.asarray(y),
                                      float(z.get("radius_m") or 0.0)))
    except (KeyError, TypeError, ValueError):
        return (), ()
    return tuple(versions), tuple(zones)


def _flight_json(path: Path) -> dict:
    """flight.json if it is there and readable: optional (gaps, numbering), so never an error."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _with_gaps(values: np.ndarray, gap_after: np.ndarray, decimals: int) -> list:
    """Values as a list with a null after every sample a link gap follows (plotly breaks the line there)."""
    out = rounded(values, decimals)
    for i in np.flatnonzero(gap_after)[::-1]:
        out.insert(int(i) + 1, None)
    return out


def scene_traces(tracks: list[FlownTrack]) -> list[dict]:
    """One 3-D line per flight, every recorded sample a vertex, at its altitude AMSL."""
    out = []
    for k, tr in enumerate(tracks):
        custom = np.column_stack([tr.t_s, tr.agl_m, tr.seq]).round(2).tolist()
        for i in np.flatnonzero(tr.gap_after)[::-1]:
            custom.insert(int(i) + 1, [None, None, None])
        out.append({
            "type": "scatter3d", "mode": "lines", "name": tr.name, "legendgroup": f"flown-{k}",
            "meta": {"role": "flown", "index": k, "samples": len(tr)},
            "x": _with_gaps(tr.x, tr.gap_after, 3), "y": _with_gaps(tr.y, tr.gap_after, 3),
            "z": _with_gaps(tr.amsl_m, tr.gap_after, 3), "customdata": custom,
            "line": {"color": FLOWN_COLORS[k % len(FLOWN_COLORS)], "width": 4},
            "hovertemplate": (f"{tr.name}<br>t %{{customdata[0]:.1f}} s, flying to item %{{customdata[2]}}"
                              "<br>%{z:.1f} m AMSL, %{customdata[1]:.1f} m above the DEM<extra></extra>"),
        })
    return out


def replanned_traces(tracks: list[FlownTrack]) -> list[dict]:
    """Each plan version replanned in flight, dashed from its junction on, and each zone that
    appeared, as a ring at the altitude flown (a cylinder's edge, a polygon's outline), labelled
    with the vehicle time it appeared."""
    out = []
    for k, tr in enumerate(tracks):
        for v in tr.versions:
            when = f" (t={v.t_s:g} s)" if v.t_s is not None else ""
            out.append({"type": "scatter3d", "mode": "lines+markers", "name": f"{tr.name}: plan version {v.number}{when}",
                        "meta": {"role": "plan-version", "index": k, "version": v.number},
                        "x": rounded(v.x, 3), "y": rounded(v.y, 3), "z": rounded(v.amsl_m, 3),
                        "line": {"color": "#1565c0", "width": 5, "dash": "dash"}, "marker": {"size": 2}})
        z_ring = float(np.nanmax(tr.amsl_m)) if len(tr) else 0.0
        for zone in tr.zones:
            if zone.radius_m > 0:
                a = np.linspace(0.0, 2 * np.pi, 73)
                x, y = zone.x[0] + zone.radius_m * np.cos(a), zone.y[0] + zone.radius_m * np.sin(a)
            else:
                x, y = np.append(zone.x, zone.x[0]), np.append(zone.y, zone.y[0])
            when = f" (appeared t={zone.t_s:g} s)" if zone.t_s is not None else ""
            out.append({"type": "scatter3d", "mode": "lines", "name": f"zone {zone.source}{when}",
                        "meta": {"role": "zone-appeared", "index": k},
                        "x": rounded(x, 3), "y": rounded(y, 3), "z": [round(z_ring, 1)] * len(x),
                        "line": {"color": "#d50000", "width": 6}})
    return out


def along_route(tr: FlownTrack, W: np.ndarray, waypoint_distance_m: np.ndarray) -> np.ndarray:
    """Each sample's distance along the planned route: projected onto the leg into the item it was
    flying to (clipped to that leg), so corners and the takeoff climb stay where the plan has them."""
    n = len(W)
    leg = np.clip(tr.seq - tr.first_waypoint_seq - 1, 0, n - 2)  # flying to waypoint j: on leg j - 1
    a, b = W[leg, :2], W[leg + 1, :2]
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    p = np.column_stack([tr.x, tr.y])
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    return waypoint_distance_m[leg] + t * np.sqrt(length2)


def profile_traces(tracks: list[FlownTrack], W: np.ndarray, waypoint_distance_m: np.ndarray, div: float,
                   finish: str) -> list[dict]:
    """Per flight: flown altitude AMSL on the profile, and its height above the DEM on the clearance
    panel, one legend entry for both. The samples after the last waypoint are drawn at the goal for a
    landing; an RTL's return is not on the route, so the profile stops at the last waypoint."""
    out = []
    last_wp_seq = lambda tr: tr.first_waypoint_seq + len(W) - 1  # noqa: E731
    for k, tr in enumerate(tracks):
        keep = tr.seq <= last_wp_seq(tr) + (0 if finish == "rtl" else 1)
        d = np.where(keep, along_route(tr, np.asarray(W, dtype=float), waypoint_distance_m) / div, np.nan)
        color = FLOWN_COLORS[k % len(FLOWN_COLORS)]
        common = {"type": "scatter", "mode": "lines", "legendgroup": f"flown-{k}", "x": _with_gaps(d, tr.gap_after, 4)}
        out.append({**common, "name": tr.name, "meta": {"role": "profile-flown", "index": k},
                    "y": _with_gaps(np.where(keep, tr.amsl_m, np.nan), tr.gap_after, 2),
                    "line": {"color": color, "width": 1.5}, "hovertemplate": "flown %{y:.1f} m AMSL<extra></extra>"})
        out.append({**common, "name": f"{tr.name}: above the DEM", "showlegend": False, "xaxis": "x2", "yaxis": "y2",
                    "meta": {"role": "clearance-flown", "index": k},
                    "y": _with_gaps(np.where(keep, tr.agl_m, np.nan), tr.gap_after, 2),
                    "line": {"color": color, "width": 1.2}, "hovertemplate": "flown clearance %{y:.1f} m<extra></extra>"})
    return out
