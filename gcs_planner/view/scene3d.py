"""The 3-D scene as plotly traces: terrain surface, threat cylinders, paths and mission markers.

Coordinates are the scenario's planning frame (x, y) and altitude AMSL (z), the frame in which
the checks judged the path, so what the page shows is what was checked. Every trace carries a
`meta` dict naming its role (`terrain`, `threat`, `threat-keepout`, `path`, ...) so that tests
and page scripts find traces by meaning, not by position.
"""

from __future__ import annotations

import numpy as np

from ..world.scenario import Scenario
from .page import rounded

TERRAIN_SAMPLES = 160  # per axis: the default scenario's ridges stay readable, the page stays < 1 MB of terrain
_FACETS = 48  # per cylinder
PATH_COLORS = ("#1f5fd0", "#e07b00", "#7b2cbf", "#00897b", "#c2185b", "#5d4037")
VIOLATION_RED = "#e00000"
# low green to high rock and snow: no blue, which on a map reads as water
TERRAIN_COLORS = [[0.0, "#2f6b34"], [0.3, "#8fae5a"], [0.6, "#c9b27c"], [0.85, "#a08064"], [1.0, "#f4f1ec"]]


def axis_titles(scenario: Scenario) -> tuple[str, str]:
    if scenario.terrain.frame == "pixel":
        return "x (column, pixel frame)", "y (row, pixel frame)"
    return "x east (m)", "y north (m)"


Box = tuple[float, float, float, float]  # x_min, x_max, y_min, y_max


def view_box(scenario: Scenario, paths: list[np.ndarray], margin: float = 0.12) -> Box:
    """The part of the flight area worth drawing: route(s), start, goal, threat danger zones, no-fly polygons.

    A mission map centres on the mission, not on the whole DEM: the default scenario's DEM is
    30 km across, its route 14 km, and at full extent the route is a thread lost in the relief.
    """
    lim = scenario.limits
    reach = scenario.threats.radii + lim.drone_size_m + lim.danger_distance_m
    xs = [scenario.start[0], scenario.goal[0], *(scenario.threats.centers[:, 0] - reach), *(scenario.threats.centers[:, 0] + reach)]
    ys = [scenario.start[1], scenario.goal[1], *(scenario.threats.centers[:, 1] - reach), *(scenario.threats.centers[:, 1] + reach)]
    for W in [*paths, *scenario.keep_outs]:  # inclusion fences may be the whole area: not a reason to zoom out
        xs += list(W[:, 0])
        ys += list(W[:, 1])
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    pad = margin * max(x1 - x0, y1 - y0, 1.0)
    ax0, ax1, ay0, ay1 = scenario.area
    return (max(ax0, x0 - pad), min(ax1, x1 + pad), max(ay0, y0 - pad), min(ay1, y1 + pad))


def terrain_trace(scenario: Scenario, box: Box, samples: int = TERRAIN_SAMPLES) -> dict:
    """The terrain over `box`, decimated to at most `samples` per axis (never finer than the DEM)."""
    x_min, x_max, y_min, y_max = box
    step = scenario.terrain.sample_step() * 2.0  # one DEM cell
    nx = int(min(samples, max(2, round((x_max - x_min) / step) + 1)))
    ny = int(min(samples, max(2, round((y_max - y_min) / step) + 1)))
    xs, ys = np.linspace(x_min, x_max, nx), np.linspace(y_min, y_max, ny)
    X, Y = np.meshgrid(xs, ys)
    Z = scenario.terrain.height(X, Y, scenario.cost.terrain_sampling)
    return {
        "type": "surface", "name": "terrain", "meta": {"role": "terrain"},
        "x": rounded(xs, 1), "y": rounded(ys, 1), "z": rounded(Z, 1),
        "colorscale": TERRAIN_COLORS, "showscale": False, "opacity": 1.0,
        "lighting": {"ambient": 0.65, "diffuse": 0.8, "roughness": 0.9, "specular": 0.05},
        "contours": {"z": {"show": False}},
        "hovertemplate": "terrain<br>x %{x:.0f}, y %{y:.0f}<br>%{z:.1f} m AMSL<extra></extra>",
    }


def altitude_range(scenario: Scenario, terrain: dict, paths_amsl: list[np.ndarray]) -> tuple[float, float]:
    """Bottom and top of the scene: the lowest terrain to above the band over the highest terrain."""
    z = np.asarray(terrain["z"], dtype=float)
    lo = float(np.nanmin(z))
    top = float(np.nanmax(z)) + scenario.limits.h_max_m
    for p in paths_amsl:
        top = max(top, float(np.max(p)))
    return lo, top + 0.1 * (top - lo)


def _cylinder(cx: float, cy: float, r: float, z0: float, z1: float, offset: int = 0) -> tuple[list, ...]:
    """The side of a vertical cylinder as a triangle mesh: a bottom and a top ring, two triangles a facet."""
    n = _FACETS
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    x = np.tile(cx + r * np.cos(theta), 2)
    y = np.tile(cy + r * np.sin(theta), 2)
    z = np.repeat([z0, z1], n)
    a = np.arange(n)
    b = (a + 1) % n
    i = np.concatenate([a, b]) + offset
    j = np.concatenate([b, n + b]) + offset
    k = np.concatenate([n + a, n + a]) + offset
    return rounded(x, 1), rounded(y, 1), rounded(z, 1), i.tolist(), j.tolist(), k.tolist()


def threat_traces(scenario: Scenario, z0: float, z1: float, legend_group: str = "threats") -> list[dict]:
    """One cylinder of radius R per threat, then one faint trace with every R + D keep-out the checks enforce.

    Cylinders are infinitely tall in the model; drawn from the lowest terrain to above the band.
    Meshes rather than surfaces: software WebGL (headless Chromium, laptops without a GPU) draws
    them with fewer passes.
    """
    out = []
    D = scenario.limits.drone_size_m
    shell: list[list] = [[], [], [], [], [], [], []]
    for k, ((cx, cy), r) in enumerate(zip(scenario.threats.centers, scenario.threats.radii)):
        label = f"threat {k}: R {r:g} m, keep-out R + D {r + D:g} m, centre ({cx:.0f}, {cy:.0f})"
        x, y, z, i, j, kk = _cylinder(float(cx), float(cy), float(r), z0, z1)
        out.append({"type": "mesh3d", "x": x, "y": y, "z": z, "i": i, "j": j, "k": kk, "name": f"threat {k}",
                    "meta": {"role": "threat", "index": k, "radius": float(r)}, "color": "#d62728", "opacity": 0.55,
                    "flatshading": True, "legendgroup": legend_group, "showlegend": k == 0,
                    "hovertext": [label] * len(x), "hoverinfo": "text"})
        x, y, z, i, j, kk = _cylinder(float(cx), float(cy), float(r) + D, z0, z1, offset=len(shell[0]))
        for part, values in zip(shell, (x, y, z, i, j, kk, [f"threat {k} keep-out R + D = {r + D:g} m"] * len(x))):
            part += values
    if out:
        out[0]["name"] = "threats (radius R)"
        x, y, z, i, j, kk, hover = shell
        out.append({"type": "mesh3d", "x": x, "y": y, "z": z, "i": i, "j": j, "k": kk, "name": "keep-out R + D",
                    "meta": {"role": "threat-keepout"}, "color": "#ff9c9c", "opacity": 0.2, "flatshading": True,
                    "legendgroup": legend_group, "showlegend": True, "hovertext": hover, "hoverinfo": "text"})
    return out


def _prism(ring: np.ndarray, z0: float, z1: float) -> tuple[list, ...]:
    """The walls of a vertical prism over a polygon ring (M, 2): two triangles per edge."""
    m = len(ring)
    x = np.tile(ring[:, 0], 2)
    y = np.tile(ring[:, 1], 2)
    z = np.repeat([z0, z1], m)
    a = np.arange(m)
    b = (a + 1) % m
    return (rounded(x, 1), rounded(y, 1), rounded(z, 1), np.concatenate([a, b]).tolist(),
            np.concatenate([b, m + b]).tolist(), np.concatenate([m + a, m + a]).tolist())


def zone_traces(scenario: Scenario, z0: float, z1: float) -> list[dict]:
    """No-fly polygons as dark-red prisms (hard keep-outs: no leg within D of one), inclusion
    fences as faint green walls (every leg must stay inside), one trace per polygon."""
    out = []
    for role, rings, color, opacity, word in (("no-fly", scenario.keep_outs, "#8b0000", 0.5, "no-fly polygon"),
                                              ("inclusion", scenario.inclusions, "#2ca02c", 0.12, "inclusion fence")):
        for k, ring in enumerate(rings):
            x, y, z, i, j, kk = _prism(np.asarray(ring, dtype=float), z0, z1)
            label = f"{word} {k} ({len(ring)} vertices)"
            out.append({"type": "mesh3d", "x": x, "y": y, "z": z, "i": i, "j": j, "k": kk, "name": f"{word}s" if k == 0 else label,
                        "meta": {"role": role, "index": k}, "color": color, "opacity": opacity, "flatshading": True,
                        "legendgroup": role, "showlegend": k == 0, "hovertext": [label] * len(x), "hoverinfo": "text"})
    return out


def labels(points: np.ndarray, texts: list[str], colors: list[str] | None = None, yshift: int = 12) -> list[dict]:
    """Scene annotations: text pinned to 3-D points, drawn as page text (cheap) rather than WebGL glyphs."""
    colors = colors or ["#111"] * len(texts)
    return [{"x": float(p[0]), "y": float(p[1]), "z": float(p[2]), "text": t, "showarrow": False, "yshift": yshift,
             "font": {"size": 11, "color": c}, "bgcolor": "rgba(255,255,255,0.6)"}
            for p, t, c in zip(points, texts, colors)]


def path_trace(W: np.ndarray, z_amsl: np.ndarray, *, name: str, color: str, hover: list[str] | None = None,
               marker_colors: list[str] | None = None, meta: dict | None = None) -> dict:
    """The path through its waypoints at their true altitude AMSL, one vertex per waypoint (numbers: `labels`)."""
    trace = {
        "type": "scatter3d", "mode": "lines+markers", "name": name,
        "meta": {"role": "path", **(meta or {})},
        "x": rounded(W[:, 0], 3), "y": rounded(W[:, 1], 3), "z": rounded(z_amsl, 3),
        "line": {"color": color, "width": 6},
        "marker": {"size": 4, "color": marker_colors or color, "line": {"color": "#000", "width": 1}},
    }
    if hover is not None:
        trace["hovertext"] = hover
        trace["hoverinfo"] = "text"
    return trace


def segments_trace(points: list[tuple[np.ndarray, np.ndarray]], *, name: str, color: str, role: str,
                   width: int = 10, dash: str = "solid") -> dict:
    """Separate 3-D segments in one trace (gaps as nulls), e.g. the legs that break a limit."""
    xs, ys, zs = [], [], []
    for a, b in points:
        xs += [float(a[0]), float(b[0]), None]
        ys += [float(a[1]), float(b[1]), None]
        zs += [float(a[2]), float(b[2]), None]
    return {"type": "scatter3d", "mode": "lines", "name": name, "meta": {"role": role}, "x": xs, "y": ys, "z": zs,
            "line": {"color": color, "width": width, "dash": dash}, "hoverinfo": "name"}


def marker_trace(x: float, y: float, z: float, *, name: str, symbol: str, color: str, hover: str) -> dict:
    return {"type": "scatter3d", "mode": "markers", "name": name, "meta": {"role": name.split()[0].lower()},
            "x": [x], "y": [y], "z": [z],
            "marker": {"size": 7, "symbol": symbol, "color": color, "line": {"color": "#000", "width": 1}},
            "hovertext": [hover], "hoverinfo": "text"}


def scene_layout(scenario: Scenario, box: Box, z_range: tuple[float, float], exaggeration: float) -> dict:
    """A 3-D scene at true scale times `exaggeration` vertically (aspect ratio from the data ranges)."""
    x_min, x_max, y_min, y_max = box
    xt, yt = axis_titles(scenario)
    return {
        "xaxis": {"title": {"text": xt}, "range": [x_min, x_max]},
        "yaxis": {"title": {"text": yt}, "range": [y_min, y_max]},
        "zaxis": {"title": {"text": "altitude AMSL (m)"}, "range": list(z_range)},
        "aspectmode": "manual",
        "aspectratio": aspect_ratio(box, z_range, exaggeration),
        "camera": {"eye": {"x": -1.0, "y": -1.5, "z": 0.85}},
    }


def aspect_ratio(box: Box, z_range: tuple[float, float], exaggeration: float) -> dict:
    """x:y:z proportional to the metres each axis spans (z times the exaggeration), largest side 1."""
    x_min, x_max, y_min, y_max = box
    sx, sy, sz = x_max - x_min, y_max - y_min, (z_range[1] - z_range[0]) * exaggeration
    # the pixel frame is drawn as the model reads it (1 pixel = 1 m, paper §2), the geometry the checks judged
    m = max(sx, sy)
    return {"x": sx / m, "y": sy / m, "z": sz / m}


def default_exaggeration(box: Box, z_range: tuple[float, float]) -> float:
    """The smallest of 1, 2, 3, 5, 10, 20 at which the relief spans at least a fifth of the wider side.

    At true scale (1×) a 14 km route over 400 m of relief is a flat sheet; the control on the page
    goes back to 1× at a click.
    """
    ratio = aspect_ratio(box, z_range, 1.0)["z"]
    for f in (1, 2, 3, 5, 10, 20):
        if ratio * f >= 0.2:
            return float(f)
    return 20.0
