"""`view.html` of one plan: 3-D scene, altitude profile, violations, convergence and cost breakdown.

What an operator used to Mission Planner's and QGroundControl's planning views expects before
a flight: the route over the terrain with numbered waypoints and home/takeoff/landing, the
terrain profile under the route with the tightest clearance called out, every broken limit in
red and listed, and the numbers the report gives. Everything is computed here from the
scenario and the waypoints with the same geometry, profile and check code the planner used.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..version import __version__
from ..checks.locate import violated_indices
from ..checks.path import Violation, check_path
from ..checks.profile import altitude_profile
from ..cost.geometry import path_geometry
from ..cost.model import CostBreakdown, CostModel
from ..world.scenario import Scenario
from . import flight_trace, scene3d
from .page import Figure, Page, to_json
from .panels import convergence_figure, cost_table, energy_html, gate_html, violations_html
from .profile_panel import profile_figure

if TYPE_CHECKING:
    from ..planning.pipeline import PlanOutcome


@dataclass
class PlanView:
    """Everything one plan page shows. `history` is None for a path given without a run."""

    scenario: Scenario
    waypoints: np.ndarray  # (N, 3) x, y, h above terrain
    cost: CostBreakdown
    violations: list[Violation]
    history: np.ndarray | None = None
    alt_frame: str = "relative"
    finish: str = "land"
    summary: dict = field(default_factory=dict)  # label -> text shown in the header (algorithm, seed, ...)
    gate: dict | None = None  # the mission gate's verdict on the items as uploaded (report.json mission.gate)
    flights: list[flight_trace.FlownTrack] = field(default_factory=list)  # flown tracks drawn over the plan


def _lat_lon(scenario: Scenario, W: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    if scenario.georef is None:
        return None
    return scenario.georef.to_wgs84(W[:, 0], W[:, 1])


def _hover(view: PlanView, z_abs: np.ndarray, geo, bad_points: set[int], bad_legs: set[int]) -> list[str]:
    """Per waypoint: seq, lat/lon, AMSL and above ground, turn angle and next-leg climb against the limits."""
    s, W, lim = view.scenario, view.waypoints, view.scenario.limits
    ll = _lat_lon(s, W)
    red = lambda text, bad: f'<span style="color:{scene3d.VIOLATION_RED}"><b>{text}</b></span>' if bad else text  # noqa: E731
    out = []
    for j in range(len(W)):
        lines = [f"<b>waypoint {j}</b> (mission seq {j + 2})"]
        if ll is not None:
            lines.append(f"lat {ll[0][j]:.7f}°, lon {ll[1][j]:.7f}°")
        h = W[j, 2]
        lines.append(f"{z_abs[j]:.1f} m AMSL, " + red(f"{h:.1f} m above ground", not lim.h_min_m <= h <= lim.h_max_m)
                     + f" (band {lim.h_min_m:g}–{lim.h_max_m:g})")
        if 0 < j < len(W) - 1:
            turn = geo.turn_deg[j - 1]
            lines.append(red(f"turn {turn:.1f}°", turn > lim.turn_max_deg) + f" (limit {lim.turn_max_deg:g}°)")
        if j < len(W) - 1:
            climb = geo.leg_climb_deg[j]
            length = float(np.hypot(*geo.leg_xy[j]))
            lines.append(red(f"next leg {climb:+.1f}° climb", abs(climb) > lim.climb_max_deg)
                         + f" (limit ±{lim.climb_max_deg:g}°), {length:.0f} m"
                         + (f' <span style="color:{scene3d.VIOLATION_RED}">leg {j} breaks a limit</span>' if j in bad_legs else ""))
        if j in bad_points:
            lines.append(red("breaks a limit here", True))
        out.append("<br>".join(lines))
    return out


def scene_figure(view: PlanView) -> tuple[Figure, dict]:
    """The 3-D figure and what its exaggeration control needs (base aspect ratio, default factor)."""
    s, W = view.scenario, view.waypoints
    geo = path_geometry(W, s.terrain, s.cost.terrain_sampling)
    z_abs = geo.z_abs
    bad_points, bad_legs = violated_indices(view.violations)
    flown = [np.column_stack([tr.x, tr.y]) for tr in view.flights]
    box = scene3d.view_box(s, [W, *flown])
    terrain = scene3d.terrain_trace(s, box)
    z_range = scene3d.altitude_range(s, terrain, [z_abs, *(tr.amsl_m for tr in view.flights)])
    data = [terrain, *scene3d.zone_traces(s, *z_range), *scene3d.threat_traces(s, *z_range)]
    colors = [scene3d.VIOLATION_RED if j in bad_points else scene3d.PATH_COLORS[0] for j in range(len(W))]
    data.append(scene3d.path_trace(W, z_abs, name="route (waypoints numbered)", color=scene3d.PATH_COLORS[0],
                                   hover=_hover(view, z_abs, geo, bad_points, bad_legs), marker_colors=colors))
    P = np.column_stack([W[:, :2], z_abs])
    if bad_legs:
        data.append(scene3d.segments_trace([(P[i], P[i + 1]) for i in sorted(bad_legs)], name="legs breaking a limit",
                                           color=scene3d.VIOLATION_RED, role="violations"))
    ground = s.terrain.height(W[[0, -1], 0], W[[0, -1], 1], s.cost.terrain_sampling)
    home = np.array([W[0, 0], W[0, 1], ground[0]])
    data.append(scene3d.marker_trace(*home, name="HOME (seq 0)", symbol="square", color="#222",
                                     hover=f"home (seq 0): ground under the start, {ground[0]:.1f} m AMSL"))
    data.append(scene3d.marker_trace(*P[0], name="TAKEOFF (seq 1)", symbol="diamond", color="#2ca02c",
                                     hover=f"NAV_TAKEOFF (seq 1) to {z_abs[0]:.1f} m AMSL"))
    legs = [(home, P[0])]
    if view.finish == "rtl":
        legs.append((P[-1], np.array([home[0], home[1], z_abs[-1]])))
        data.append(scene3d.marker_trace(home[0], home[1], z_abs[-1], name=f"RTL (seq {len(W) + 2})", symbol="x",
                                         color="#9467bd", hover=f"NAV_RETURN_TO_LAUNCH (seq {len(W) + 2})"))
    else:
        land = np.array([W[-1, 0], W[-1, 1], ground[1]])
        legs.append((P[-1], land))
        data.append(scene3d.marker_trace(*land, name=f"LAND (seq {len(W) + 2})", symbol="x", color="#9467bd",
                                         hover=f"NAV_LAND (seq {len(W) + 2}) at the goal, ground {ground[1]:.1f} m AMSL"))
    data.append(scene3d.segments_trace(legs, name="takeoff / landing", color="#555", role="mission-legs", width=3, dash="dash"))
    if view.finish == "rtl" and any("RTL" in str(v.get("where")) for v in (view.gate or {}).get("violations", [])):
        data.append(scene3d.segments_trace([legs[-1]], name="RTL return breaks a limit (mission gate)",
                                           color=scene3d.VIOLATION_RED, role="gate-violations", dash="dash"))
    data += flight_trace.scene_traces(view.flights)
    data += flight_trace.replanned_traces(view.flights)
    ve = scene3d.default_exaggeration(box, z_range)
    scene = scene3d.scene_layout(s, box, z_range, ve)
    scene["annotations"] = scene3d.labels(P, [str(j) for j in range(len(W))], colors) + scene3d.labels(
        np.array([home, legs[-1][1]]), ["HOME", "RTL" if view.finish == "rtl" else "LAND"], yshift=-14)
    layout = {"scene": scene, "margin": {"l": 0, "r": 0, "t": 30, "b": 0},
              "legend": {"x": 0.01, "y": 0.99, "bgcolor": "rgba(255,255,255,0.7)"}, "uirevision": "keep",
              "title": {"text": "route over the terrain (drag to rotate, scroll to zoom)", "font": {"size": 13}}}
    return Figure("scene3d", data, layout, height_px=640), {"base": scene3d.aspect_ratio(box, z_range, 1.0), "ve": ve}


_VE_CONTROL = """<div class="ctl">vertical exaggeration <input type="range" id="ve" min="1" max="20" step="1" value="{ve:g}">
<span id="ve-val">{ve:g}×</span> (1× = true vertical scale)</div>"""

_VE_SCRIPT = """
  var base = {base};
  var ve = document.getElementById('ve');
  ve.addEventListener('input', function () {{
    var f = Number(ve.value);
    document.getElementById('ve-val').textContent = f + '×';
    Plotly.relayout('scene3d', {{'scene.aspectratio': {{x: base.x, y: base.y, z: base.z * f}}}});
  }});
"""


def plan_page(view: PlanView) -> Page:
    s = view.scenario
    scene, control = scene_figure(view)
    profile = altitude_profile(s, view.waypoints, follows_terrain=view.alt_frame == "terrain")
    page = Page(f"{s.name}: plan view")
    page.add(f"<h1>{html.escape(s.name)}</h1>")
    facts = {**view.summary, "cost": "inf" if not np.isfinite(float(view.cost.total)) else f"{float(view.cost.total):,.2f}",
             "waypoints": str(len(view.waypoints)), "route": f"{profile.distance_m[-1]:,.0f} m horizontal",
             "tightest clearance": f"{profile.clearance_m[profile.tightest]:.1f} m (limit {profile.clearance_limit_m:g} m"
                                   + (f" = {profile.stated_limit_m:g} m + {profile.dem_accuracy_m:g} m DEM accuracy)"
                                      if profile.dem_accuracy_m > 0 else ")"),
             "mission": f"altitudes {view.alt_frame}, finish {view.finish}"}
    page.add('<p class="meta">' + " · ".join(f"{html.escape(k)}: <b>{html.escape(str(v))}</b>" for k, v in facts.items())
             + f" · gcs-planner {__version__}</p>")
    page.add("<h2>Hard limits</h2>")
    page.add(violations_html(view.violations))
    page.add(gate_html(view.gate))
    if energy := energy_html(view.gate):  # a battery or a wind declared
        page.add(energy)
    page.add("<h2>3-D view</h2>")
    page.add(_VE_CONTROL.format(ve=control["ve"]))
    page.add(scene)
    page.add("<h2>Altitude profile</h2>")
    page.add(profile_figure(view, profile))
    page.add("<h2>Cost breakdown</h2>")
    page.add(cost_table(view))
    page.add("<h2>Convergence</h2>")
    if view.history is not None:
        page.add(convergence_figure({view.summary.get("algorithm", "best"): view.history}))
    else:
        page.add('<p class="meta">No convergence curve: this path was given, not planned here.</p>')
    page.script = _VE_SCRIPT.format(base=to_json(control["base"]))
    return page


def write_plan_view(path: str | Path, view: PlanView) -> int:
    """Write `view.html` atomically; returns its size in bytes."""
    return plan_page(view).write(path)


def view_of_outcome(outcome: "PlanOutcome", *, alt_frame: str, finish: str, gate: dict | None = None) -> PlanView:
    """The page of a fresh plan: its path, cost, violations, convergence history and mission gate."""
    return PlanView(outcome.scenario, outcome.waypoints, outcome.cost, outcome.violations, outcome.result.history,
                    alt_frame, finish, {"algorithm": outcome.algorithm, "seed": str(outcome.seed),
                                        "planned in": f"{outcome.timings_s['total']:.2f} s"}, gate)


def view_of_path(scenario: Scenario, W: np.ndarray, report: dict | None = None, kernel: str = "auto") -> PlanView:
    """The page of any path: cost and violations recomputed; history, frame and finish from a report if given."""
    W = np.asarray(W, dtype=float)
    report = report or {}
    history = report.get("convergence")
    mission = report.get("mission") or {}
    summary = {k: str(report[k]) for k in ("algorithm", "seed") if k in report}
    return PlanView(scenario, W, CostModel.from_scenario(scenario, kernel).evaluate(W), check_path(scenario, W),
                    None if not history else np.array([np.inf if v is None else v for v in history], dtype=float),
                    mission.get("alt_frame", "relative"), mission.get("finish", "land"), summary, mission.get("gate"))
