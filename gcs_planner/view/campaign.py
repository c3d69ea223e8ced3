"""Campaign pages: `index.html` of `bench maps` (Table 5) and of `bench functions` (Table 2).

The tables are the ones the campaign wrote (`table5.md`, `table2.md`), shown as HTML; beside
them, per map, every algorithm's best path in one 3-D scene (click a legend entry to hide or
show it) and the mean convergence curves. The campaign code hands plain data in (scenarios,
waypoints, curves): this module knows no campaign machinery.
"""

from __future__ import annotations

import html
from typing import Mapping, Sequence

import numpy as np

from ..cost.geometry import path_geometry
from ..world.scenario import Scenario
from . import scene3d
from .page import Figure, Page, markdown_table_rows, table_html
from .panels import convergence_figure


def _settings_line(settings: Mapping) -> str:
    keep = {k: v for k, v in settings.items() if isinstance(v, (int, float, str, bool)) and k not in ("quiet",)}
    return '<p class="meta">' + " · ".join(f"{html.escape(k)} <b>{html.escape(str(v))}</b>" for k, v in keep.items()) + "</p>"


def map_scene(name: str, scenario: Scenario, paths: Mapping[str, np.ndarray]) -> Figure:
    """One map: terrain, threats, start/goal and each algorithm's best path (hover: waypoint, AMSL, AGL)."""
    W_all = [np.asarray(W, dtype=float) for W in paths.values()]
    box = scene3d.view_box(scenario, W_all)
    terrain = scene3d.terrain_trace(scenario, box)
    amsl = {label: path_geometry(np.asarray(W, dtype=float), scenario.terrain, scenario.cost.terrain_sampling).z_abs
            for label, W in paths.items()}
    z_range = scene3d.altitude_range(scenario, terrain, list(amsl.values()))
    data = [terrain, *scene3d.zone_traces(scenario, *z_range), *scene3d.threat_traces(scenario, *z_range)]
    for k, (label, W) in enumerate(paths.items()):
        W = np.asarray(W, dtype=float)
        hover = [f"<b>{html.escape(label)}</b> waypoint {j}<br>{z:.1f} m AMSL, {h:.1f} m above ground"
                 for j, (z, h) in enumerate(zip(amsl[label], W[:, 2]))]
        data.append(scene3d.path_trace(W, amsl[label], name=label, color=scene3d.PATH_COLORS[k % len(scene3d.PATH_COLORS)],
                                       hover=hover, meta={"algorithm": label}))
    E = np.array([scenario.start, scenario.goal], dtype=float)
    ends = np.column_stack([E[:, :2], E[:, 2] + scenario.terrain.height(E[:, 0], E[:, 1], scenario.cost.terrain_sampling)])
    for (x, y, z), label, symbol in zip(ends, ("START", "GOAL"), ("diamond", "x")):
        data.append(scene3d.marker_trace(x, y, z, name=label, symbol=symbol, color="#111", hover=f"{label.lower()} {z:.1f} m AMSL"))
    ve = scene3d.default_exaggeration(box, z_range)
    scene = scene3d.scene_layout(scenario, box, z_range, ve)
    scene["annotations"] = scene3d.labels(ends, ["START", "GOAL"])
    layout = {"scene": scene, "margin": {"l": 0, "r": 0, "t": 30, "b": 0}, "uirevision": "keep",
              "legend": {"x": 0.01, "y": 0.99, "bgcolor": "rgba(255,255,255,0.7)"},
              "title": {"text": f"{name}: best path of each algorithm (click a legend entry to toggle it; "
                                f"vertical exaggeration {ve:g}×)", "font": {"size": 13}}}
    return Figure(f"scene-{name}", data, layout, height_px=560)


def maps_index(table_md: str, scenarios: Mapping[str, Scenario], paths: Mapping[str, Mapping[str, np.ndarray]],
               curves: Mapping[str, Mapping[str, np.ndarray]], settings: Mapping) -> Page:
    page = Page("bench maps: paper Table 5")
    page.add("<h1>DEM-map campaign (paper Table 5)</h1>")
    page.add(_settings_line(settings))
    page.add(table_html(markdown_table_rows(table_md)))
    page.add('<p class="meta">Costs are the paper\'s cost F of each run\'s best path (inf when infeasible); '
             "the same table is in table5.md and table5.csv.</p>")
    for name, scenario in scenarios.items():
        page.add(f"<h2>{html.escape(name)}</h2>")
        if paths.get(name):
            page.add(map_scene(name, scenario, paths[name]))
        else:
            page.add('<p class="bad">No algorithm found a feasible path on this map.</p>')
        if curves.get(name):
            page.add(convergence_figure(dict(curves[name]), div=f"convergence-{name}",
                                        title=f"{name}: mean best cost over runs",
                                        ylabel="mean best cost (penalised while infeasible)"))
    return page


def functions_index(suites: Sequence[tuple[str, str, Mapping[str, Mapping[str, np.ndarray]]]], settings: Mapping) -> Page:
    """`suites`: (suite name, its Markdown table, {function: {algorithm: mean curve}}) in order."""
    page = Page("bench functions: paper Table 2")
    page.add("<h1>Benchmark-function campaign (paper Table 2)</h1>")
    page.add(_settings_line(settings))
    for name, table_md, curves in suites:
        page.add(f"<h2>{html.escape(name)}</h2>")
        page.add(table_html(markdown_table_rows(table_md)))
        for problem, lines in curves.items():
            page.add(convergence_figure(dict(lines), div=f"convergence-{name}-{problem}",
                                        title=f"{name} {problem}: mean best cost over runs", ylabel="mean best cost"))
    return page


def write_maps_pages(out_dir, table_md: str, scenarios: Mapping[str, Scenario],
                     paths: Mapping[str, Mapping[str, np.ndarray]], curves: Mapping[str, Mapping[str, np.ndarray]],
                     settings: Mapping) -> int:
    """`index.html` and `best_paths.json` (each map's best waypoints per algorithm, what the page draws)."""
    import json
    from pathlib import Path

    from ..fsutil import atomic_write_text

    out = Path(out_dir)
    atomic_write_text(out / "best_paths.json", json.dumps(
        {m: {label: np.round(np.asarray(W, dtype=float), 6).tolist() for label, W in per.items()} for m, per in paths.items()},
        indent=1) + "\n")
    return maps_index(table_md, scenarios, paths, curves, settings).write(out / "index.html")
