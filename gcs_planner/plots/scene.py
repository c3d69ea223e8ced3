"""Terrain, threat cylinders and paths: a 3-D view (paper Fig. 10) and a top view over contours (Fig. 11).

Figures are drawn with matplotlib's Agg backend and saved as PNG; nothing here needs a display.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..fsutil import atomic_write_bytes  # noqa: E402
from ..world.scenario import Scenario  # noqa: E402

_MAX_GRID = 120  # terrain samples per axis in the 3-D view: enough shape, fast to render


def _terrain_grid(scenario: Scenario, samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x_min, x_max, y_min, y_max = scenario.area
    xs = np.linspace(x_min, x_max, samples)
    ys = np.linspace(y_min, y_max, samples)
    X, Y = np.meshgrid(xs, ys)
    return X, Y, scenario.terrain.height(X, Y, scenario.cost.terrain_sampling)


def _abs_path(scenario: Scenario, W: np.ndarray) -> np.ndarray:
    return W[:, 2] + scenario.terrain.height(W[:, 0], W[:, 1], scenario.cost.terrain_sampling)


_DPI = 110
_PAD_PX = 11  # the 0.1 in that matplotlib's bbox_inches="tight" leaves around the drawing


def _save(fig, path: str | Path) -> None:
    """The figure as a PNG cropped to what is drawn on it.

    Why not `savefig(bbox_inches="tight")`: it lays the figure out twice, and a 3-D view's
    second pass re-projects every polygon (0.33 s against 0.19 s for map 4's view3d, measured
    in a warm process). One render, cropped to its non-white pixels, gives the same picture.
    """
    import io

    from PIL import Image

    fig.set_dpi(_DPI)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    plt.close(fig)
    ink = (rgba[..., :3] != 255).any(axis=-1)  # the figure's face is white
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if rows.size:
        rgba = rgba[max(rows[0] - _PAD_PX, 0): rows[-1] + 1 + _PAD_PX, max(cols[0] - _PAD_PX, 0): cols[-1] + 1 + _PAD_PX]
    buf = io.BytesIO()
    Image.fromarray(rgba).save(buf, format="png")
    atomic_write_bytes(path, buf.getvalue())


def _y_axis_note(scenario: Scenario) -> str:
    return "y (row, pixel frame)" if scenario.terrain.frame == "pixel" else "y north (m)"


def plot_3d(scenario: Scenario, paths: Mapping[str, np.ndarray], out: str | Path, title: str = "") -> None:
    """Terrain surface, threat cylinders from the ground to above the band, and each path in AMSL.

    matplotlib's 3-D axes have no depth buffer: by its own depth sort the surface hides the route.
    So depth sorting is off (`computed_zorder=False`) and the layers are stacked by hand: a
    translucent surface, then the cylinders, then each path with drop lines to the ground, then
    the start and goal markers on top, so the route is always visible above the terrain.
    """
    X, Y, Z = _terrain_grid(scenario, _MAX_GRID)
    fig = plt.figure(figsize=(9, 7))
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    ax.plot_surface(X, Y, Z, cmap="terrain", linewidth=0, antialiased=False, alpha=0.55, rcount=_MAX_GRID,
                    ccount=_MAX_GRID, zorder=1)
    top = float(np.nanmax(Z)) + scenario.limits.h_max_m
    theta = np.linspace(0, 2 * np.pi, 48)
    heights = np.array([float(np.nanmin(Z)), top])
    for (cx, cy), r in zip(scenario.threats.centers, scenario.threats.radii):
        T, H = np.meshgrid(theta, heights)
        ax.plot_surface(cx + r * np.cos(T), cy + r * np.sin(T), H, color="red", alpha=0.25, linewidth=0, zorder=2)
    for label, W in paths.items():
        z = _abs_path(scenario, W)
        ground = z - W[:, 2]
        for x, y, z0, z1 in zip(W[:, 0], W[:, 1], ground, z):  # drop lines: where each waypoint stands over the ground
            ax.plot([x, x], [y, y], [z0, z1], color="0.25", linewidth=0.6, zorder=3)
        ax.plot(W[:, 0], W[:, 1], z, marker="o", markersize=3, linewidth=2.2, label=label, zorder=4)
    s, g = scenario.start, scenario.goal
    ax.scatter(*s[:2], _abs_path(scenario, s[None])[0], color="k", marker="^", s=60, label="start", zorder=5,
               depthshade=False)
    ax.scatter(*g[:2], _abs_path(scenario, g[None])[0], color="k", marker="*", s=90, label="goal", zorder=5,
               depthshade=False)
    ax.set_xlabel("x (column, pixel frame)" if scenario.terrain.frame == "pixel" else "x east (m)")
    ax.set_ylabel(_y_axis_note(scenario))
    ax.set_zlabel("altitude AMSL (m)")
    ax.set_title(title or f"{scenario.name}: 3-D view")
    ax.legend(loc="upper left", fontsize=8)
    _save(fig, out)


def plot_top(scenario: Scenario, paths: Mapping[str, np.ndarray], out: str | Path, title: str = "") -> None:
    """Top view: terrain contours, threat radius (solid) and danger band (dashed), each path."""
    X, Y, Z = _terrain_grid(scenario, 300)
    fig, ax = plt.subplots(figsize=(8, 7))
    filled = ax.contourf(X, Y, Z, levels=20, cmap="terrain")
    ax.contour(X, Y, Z, levels=20, colors="k", linewidths=0.3, alpha=0.5)
    fig.colorbar(filled, ax=ax, label="terrain (m AMSL)")
    lim = scenario.limits
    for k, ((cx, cy), r) in enumerate(zip(scenario.threats.centers, scenario.threats.radii)):
        ax.add_patch(plt.Circle((cx, cy), r, color="red", alpha=0.35))
        ax.add_patch(plt.Circle((cx, cy), r + lim.drone_size_m + lim.danger_distance_m, fill=False, color="red", linestyle="--"))
        ax.annotate(str(k), (cx, cy), ha="center", va="center", fontsize=8)
    for ring in scenario.keep_outs:  # no-fly polygons: hard keep-outs
        ax.add_patch(plt.Polygon(ring, closed=True, color="darkred", alpha=0.45, hatch="//"))
    for ring in scenario.inclusions:
        ax.add_patch(plt.Polygon(ring, closed=True, fill=False, color="black", linestyle=":"))
    for label, W in paths.items():
        ax.plot(W[:, 0], W[:, 1], marker="o", markersize=3, linewidth=2, label=label)
    ax.plot(*scenario.start[:2], "k^", markersize=9, label="start")
    ax.plot(*scenario.goal[:2], "k*", markersize=12, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x (column, pixel frame)" if scenario.terrain.frame == "pixel" else "x east (m)")
    ax.set_ylabel(_y_axis_note(scenario))
    ax.set_title(title or f"{scenario.name}: top view")
    ax.legend(loc="best", fontsize=8)
    _save(fig, out)
