"""The altitude-profile panel: terrain, band and flight altitude along the route, and the clearance.

Drawn from `checks.profile.altitude_profile`, the checks' own terrain samples, so the tightest
clearance it marks is the one the checks judged (and the one report.json records).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..checks.locate import violated_indices
from ..checks.profile import AltitudeProfile, altitude_profile
from ..mission.energy import BatteryProfile, battery_profile
from . import flight_trace, scene3d
from .page import Figure, rounded

if TYPE_CHECKING:
    from ..world.scenario import Scenario
    from .plan_page import PlanView


def _distance_unit(s: "Scenario") -> tuple[float, str]:
    return (1.0, "distance along the route (model metres = pixels)") if s.terrain.frame == "pixel" \
        else (1000.0, "distance along the route (km)")


def _limit_name(p: AltitudeProfile) -> str:
    if p.dem_accuracy_m > 0:
        return f"clearance limit {p.clearance_limit_m:g} m ({p.stated_limit_m:g} m + {p.dem_accuracy_m:g} m DEM accuracy)"
    return f"clearance limit {p.clearance_limit_m:g} m"


def _values(traces: list[dict], role: str) -> np.ndarray:
    """The finite y values of the traces with `role` (nulls and NaN dropped)."""
    y = np.array([v for t in traces if t["meta"]["role"] == role for v in t["y"] if v is not None], dtype=float)
    return y[np.isfinite(y)]


def profile_figure(view: "PlanView", p: AltitudeProfile | None = None) -> Figure:
    """Terrain, band and flight altitude along the route (top) and the terrain clearance (bottom)."""
    s = view.scenario
    p = p or altitude_profile(s, view.waypoints, follows_terrain=view.alt_frame == "terrain")
    div, unit = _distance_unit(s)
    d = rounded(p.distance_m / div, 4)
    bad_points, bad_legs = violated_indices(view.violations)
    clearance = p.clearance_m
    i = p.tightest
    data = [
        {"type": "scatter", "x": d, "y": rounded(p.terrain_m), "name": "terrain", "meta": {"role": "profile-terrain"},
         "fill": "tozeroy", "fillcolor": "rgba(150,110,70,0.55)", "line": {"color": "#7a5230", "width": 1},
         "hovertemplate": "terrain %{y:.1f} m AMSL<extra></extra>"},
        {"type": "scatter", "x": d, "y": rounded(p.terrain_m + p.h_min_m), "name": f"band {p.h_min_m:g}–{p.h_max_m:g} m above ground",
         "meta": {"role": "band-low"}, "line": {"color": "rgba(40,160,60,0.7)", "width": 1, "dash": "dot"},
         "legendgroup": "band", "hoverinfo": "skip"},
        {"type": "scatter", "x": d, "y": rounded(p.terrain_m + p.h_max_m), "name": "band", "meta": {"role": "band-high"},
         "fill": "tonexty", "fillcolor": "rgba(40,160,60,0.15)", "line": {"color": "rgba(40,160,60,0.7)", "width": 1, "dash": "dot"},
         "legendgroup": "band", "showlegend": False, "hoverinfo": "skip"},
        {"type": "scatter", "x": d, "y": rounded(p.altitude_m), "name": "flight altitude", "meta": {"role": "profile-altitude"},
         "line": {"color": scene3d.PATH_COLORS[0], "width": 2.5}, "hovertemplate": "flight %{y:.1f} m AMSL<extra></extra>"},
        {"type": "scatter", "mode": "markers+text", "x": rounded(p.waypoint_distance_m / div, 4),
         "y": rounded(p.waypoint_altitude_m), "name": "waypoints", "meta": {"role": "profile-waypoints"},
         "text": [str(j) for j in range(len(view.waypoints))], "textposition": "top center",
         "marker": {"size": 7, "color": [scene3d.VIOLATION_RED if j in bad_points else scene3d.PATH_COLORS[0]
                                         for j in range(len(view.waypoints))]},
         "hovertemplate": "waypoint %{text}: %{y:.1f} m AMSL<extra></extra>"},
        {"type": "scatter", "x": d, "y": rounded(clearance, 3), "name": "terrain clearance", "meta": {"role": "clearance"},
         "xaxis": "x2", "yaxis": "y2", "line": {"color": "#444", "width": 1.5},
         "hovertemplate": "clearance %{y:.1f} m<extra></extra>"},
        {"type": "scatter", "x": [d[0], d[-1]], "y": [p.clearance_limit_m] * 2, "name": _limit_name(p),
         "meta": {"role": "clearance-limit"}, "xaxis": "x2", "yaxis": "y2", "mode": "lines",
         "line": {"color": scene3d.VIOLATION_RED, "width": 1, "dash": "dash"}, "hoverinfo": "name"},
        {"type": "scatter", "mode": "markers+text", "x": [d[i]], "y": [round(float(clearance[i]), 3)],
         "name": "tightest clearance", "meta": {"role": "min-clearance", "leg": int(p.leg[i])}, "xaxis": "x2", "yaxis": "y2",
         "text": [f"tightest {clearance[i]:.1f} m (leg {int(p.leg[i])})"], "textposition": "top right",
         "marker": {"size": 11, "symbol": "triangle-down",
                    "color": scene3d.VIOLATION_RED if clearance[i] < p.clearance_limit_m else "#ff9800",
                    "line": {"color": "#000", "width": 1}},
         "hovertemplate": "tightest clearance %{y:.2f} m<extra></extra>"},
    ]
    if p.dem_accuracy_m > 0:  # the clearance without the DEM's accuracy, the limit the scenario states
        data.append({"type": "scatter", "x": [d[0], d[-1]], "y": [p.stated_limit_m] * 2,
                     "name": f"clearance {p.stated_limit_m:g} m without the DEM accuracy",
                     "meta": {"role": "clearance-stated"}, "xaxis": "x2", "yaxis": "y2", "mode": "lines",
                     "line": {"color": "#ff9800", "width": 1, "dash": "dot"}, "hoverinfo": "name"})
    if bad_legs:
        mask = np.isin(p.leg, sorted(bad_legs))
        gap = lambda a: [round(float(v), 3) if m else None for v, m in zip(a, mask)]  # noqa: E731
        dd = [v if m else None for v, m in zip(d, mask)]
        data.append({"type": "scatter", "x": dd, "y": gap(p.altitude_m), "name": "legs breaking a limit",
                     "meta": {"role": "profile-violations"}, "line": {"color": scene3d.VIOLATION_RED, "width": 4},
                     "hoverinfo": "name"})
        data.append({"type": "scatter", "x": dd, "y": gap(clearance), "showlegend": False, "xaxis": "x2", "yaxis": "y2",
                     "meta": {"role": "profile-violations"}, "line": {"color": scene3d.VIOLATION_RED, "width": 3},
                     "hoverinfo": "skip", "name": "legs breaking a limit"})
    flown = flight_trace.profile_traces(view.flights, view.waypoints, p.waypoint_distance_m, div, view.finish)
    data += flown
    flown_z = np.concatenate([p.altitude_m, _values(flown, "profile-flown")])  # the axes include the flights
    clearance_all = np.concatenate([clearance, _values(flown, "clearance-flown")])
    top = float(max(np.max(flown_z), np.max(p.terrain_m) + p.h_max_m))
    low = float(min(np.min(p.terrain_m), np.min(flown_z)))
    pad = 0.06 * (top - low)
    layout = {
        "margin": {"l": 60, "r": 20, "t": 70, "b": 45}, "hovermode": "x unified",
        "title": {"text": "altitude profile (sampled where the checks sample the terrain)", "font": {"size": 13}},
        "xaxis": {"anchor": "y", "showticklabels": False},
        "xaxis2": {"anchor": "y2", "matches": "x", "title": {"text": unit}},
        "yaxis": {"domain": [0.36, 1.0], "title": {"text": "m AMSL"}, "range": [low - pad, top + pad]},
        "yaxis2": {"domain": [0.0, 0.28], "title": {"text": "clearance (m)"},
                   "range": [min(0.0, float(np.min(clearance_all))) - 5, float(np.max(clearance_all)) * 1.1 + 5]},
        "legend": {"orientation": "h", "x": 0, "y": 1.0, "yanchor": "bottom"},
    }
    battery = battery_profile((view.gate or {}).get("energy"), len(view.waypoints))
    if battery is not None:  # the scenario declares a battery: what is left along the route, on its own axis
        data += _battery_traces(battery, rounded(p.waypoint_distance_m / div, 4))
        layout["margin"]["r"] = 70
        layout["yaxis3"] = {"overlaying": "y", "side": "right", "title": {"text": "battery left (Wh)"},
                            "range": [0.0, battery.full_wh * 1.05], "showgrid": False}
    return Figure("profile", data, layout, height_px=460)


def _battery_traces(b: BatteryProfile, wd: list[float]) -> list[dict]:
    """The battery left (full, after the take-off, at each waypoint, landed) and the reserve line."""
    x = [wd[0], wd[0], *wd, wd[-1]]
    y = [b.full_wh, b.after_takeoff_wh, *b.at_waypoints_wh, b.landed_wh]
    below = b.landed_wh < b.reserve_wh
    return [{"type": "scatter", "x": x, "y": [round(v, 2) for v in y], "name": "battery left", "meta": {"role": "battery"},
             "yaxis": "y3", "line": {"color": scene3d.VIOLATION_RED if below else "#d08000", "width": 2},
             "hovertemplate": "battery %{y:.1f} Wh<extra></extra>"},
            {"type": "scatter", "x": [wd[0], wd[-1]], "y": [round(b.reserve_wh, 2)] * 2, "mode": "lines",
             "name": f"reserve {b.reserve_wh:.1f} Wh", "meta": {"role": "battery-reserve"}, "yaxis": "y3",
             "line": {"color": "#d08000", "width": 1, "dash": "dash"}, "hoverinfo": "name"}]
