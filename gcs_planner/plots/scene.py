"""Terrain, threat cylinders and paths: a 3-D view (paper Fig. 10) and a top view over contours (Fig. 11).

Figures are drawn with matplotlib's Agg backend and saved as PNG; nothing here needs a display.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..fsutil import atomic_write_bytes  # noqa: E402
from ..world.scenario import Scenario  # noqa: E402
from ..world.choices import TerrainFrame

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


@dataclass
class Backdrop:
    """A view with everything but the paths drawn: its figure, axes and the rendered pixels.

    Why: terrain and threats are most of a view's drawing and do not depend on the path, so a
    plan's picture worker draws them while the path is still being planned (`picture_workers`)
    and, once the path is known, draws only the path's artists over the saved pixels (matplotlib's
    blitting: `restore_region` then `draw_artist`). The axes limits are fixed by the backdrop;
    a path inside the planning area and the altitude band lies within them.
    """

    fig: Any
    ax: Any
    pixels: Any  # canvas.copy_from_bbox(fig.bbox)
    limits: tuple  # the axes limits the pixels were drawn with

    def close(self) -> None:
        """Free the figure (pyplot keeps every open one)."""
        plt.close(self.fig)


def _limits(ax) -> tuple:
    return (ax.get_xlim(), ax.get_ylim(), ax.get_zlim()) if hasattr(ax, "get_zlim") else (ax.get_xlim(), ax.get_ylim())


def _render(fig, ax) -> Backdrop:
    fig.set_dpi(_DPI)
    fig.canvas.draw()
    return Backdrop(fig, ax, fig.canvas.copy_from_bbox(fig.bbox), _limits(ax))


def blit(backdrop: Backdrop, artists: list) -> np.ndarray:
    """The figure with `artists` added, as a full draw shows it: an (H, W, 4) RGBA copy.

    Drawn over the backdrop's pixels, in zorder (the order a full draw uses), where the axes
    limits stay those of the backdrop; a path that reaches beyond them (a `--force`d path above
    the band or outside the area) moves the limits, and then the whole figure is drawn again.
    """
    fig, ax = backdrop.fig, backdrop.ax
    ax.autoscale_view()  # the limits a full draw would take with the artists' data
    if _limits(ax) != backdrop.limits:
        fig.canvas.draw()
    else:
        fig.canvas.restore_region(backdrop.pixels)
        for artist in sorted(artists, key=lambda a: a.get_zorder()):
            ax.draw_artist(artist)
    return np.array(fig.canvas.buffer_rgba())


def _write_png(rgba: np.ndarray, path: str | Path) -> None:
    """Write the pixels as a PNG cropped to what is drawn on them.

    Why not `savefig(bbox_inches="tight")`: it lays the figure out twice, and a 3-D view's
    second pass re-projects every polygon (0.33 s against 0.19 s for map 4's view3d, measured
    in a warm process). One render, cropped to its non-white pixels, gives the same picture.
    """
    import io

    from PIL import Image

    ink = (rgba[..., :3] != 255).any(axis=-1)  # the figure's face is white
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if rows.size:
        rgba = rgba[max(rows[0] - _PAD_PX, 0): rows[-1] + 1 + _PAD_PX, max(cols[0] - _PAD_PX, 0): cols[-1] + 1 + _PAD_PX]
    buf = io.BytesIO()
    # opaque, so RGB; zlib level 3: 2.5x faster to encode than RGBA at level 6, and smaller (map 4's view3d)
    Image.fromarray(np.ascontiguousarray(rgba[..., :3])).save(buf, format="png", compress_level=3)
    atomic_write_bytes(path, buf.getvalue())


def _finish(backdrop: Backdrop, artists: list, path: str | Path) -> None:
    rgba = blit(backdrop, artists)
    backdrop.close()
    _write_png(rgba, path)


def _y_axis_note(scenario: Scenario) -> str:
    return "y (row, pixel frame)" if scenario.terrain.frame == TerrainFrame.PIXEL else "y north (m)"


def _x_axis_note(scenario: Scenario) -> str:
    return "x (column, pixel frame)" if scenario.terrain.frame == TerrainFrame.PIXEL else "x east (m)"


def backdrop_3d(scenario: Scenario, title: str = "") -> Backdrop:
    """The 3-D view's terrain surface and threat cylinders (ground to above the band), drawn.

    matplotlib's 3-D axes have no depth buffer: by its own depth sort the surface hides the route.
    So depth sorting is off (`computed_zorder=False`) and the layers are stacked by hand: a
    translucent surface, then the cylinders here; `finish_3d` adds each path with drop lines to
    the ground and the start and goal markers on top, so the route is always visible.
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
    # the altitude band above the terrain is in the box, threats or none: a path flying in it
    # keeps the backdrop's limits, so it is drawn over the backdrop's pixels (`blit`)
    ax.auto_scale_xyz(X[0, [0, -1]], Y[[0, -1], 0], heights, had_data=True)
    ax.set_xlabel(_x_axis_note(scenario))
    ax.set_ylabel(_y_axis_note(scenario))
    ax.set_zlabel("altitude AMSL (m)")
    ax.set_title(title or f"{scenario.name}: 3-D view")
    return _render(fig, ax)


def finish_3d(backdrop: Backdrop, scenario: Scenario, paths: Mapping[str, np.ndarray], out: str | Path) -> None:
    """Each path in AMSL with drop lines to the ground, start and goal, and the legend, over the backdrop."""
    _finish(backdrop, path_artists_3d(backdrop.ax, scenario, paths), out)


def path_artists_3d(ax, scenario: Scenario, paths: Mapping[str, np.ndarray]) -> list:
    """The 3-D view's path artists, added to `ax` (not drawn)."""
    artists = []
    for label, W in paths.items():
        z = _abs_path(scenario, W)
        ground = z - W[:, 2]
        for x, y, z0, z1 in zip(W[:, 0], W[:, 1], ground, z):  # drop lines: where each waypoint stands over the ground
            artists += ax.plot([x, x], [y, y], [z0, z1], color="0.25", linewidth=0.6, zorder=3)
        artists += ax.plot(W[:, 0], W[:, 1], z, marker="o", markersize=3, linewidth=2.2, label=label, zorder=4)
    for point, marker, size, label in ((scenario.start, "^", 8, "start"), (scenario.goal, "*", 11, "goal")):
        artists += ax.plot([point[0]], [point[1]], [_abs_path(scenario, point[None])[0]], color="k", marker=marker,
                           markersize=size, linestyle="none", label=label, zorder=5)
    artists.append(ax.legend(loc="upper left", fontsize=8))
    return artists


def plot_3d(scenario: Scenario, paths: Mapping[str, np.ndarray], out: str | Path, title: str = "") -> None:
    """Terrain surface, threat cylinders from the ground to above the band, and each path in AMSL (paper Fig. 10)."""
    finish_3d(backdrop_3d(scenario, title), scenario, paths, out)


def backdrop_top(scenario: Scenario, title: str = "") -> Backdrop:
    """The top view's terrain contours, threat radius (solid) and danger band (dashed), no-fly zones, drawn
    (everything drawn beneath lines: the threats' numbers are text, drawn above, with the paths)."""
    X, Y, Z = _terrain_grid(scenario, 300)
    fig, ax = plt.subplots(figsize=(8, 7))
    filled = ax.contourf(X, Y, Z, levels=20, cmap="terrain")
    ax.contour(X, Y, Z, levels=20, colors="k", linewidths=0.3, alpha=0.5)
    fig.colorbar(filled, ax=ax, label="terrain (m AMSL)")
    lim = scenario.limits
    for k, ((cx, cy), r) in enumerate(zip(scenario.threats.centers, scenario.threats.radii)):
        ax.add_patch(plt.Circle((cx, cy), r, color="red", alpha=0.35))
        ax.add_patch(plt.Circle((cx, cy), r + lim.drone_size_m + lim.danger_distance_m, fill=False, color="red", linestyle="--"))
    for ring in scenario.keep_outs:  # no-fly polygons: hard keep-outs
        ax.add_patch(plt.Polygon(ring, closed=True, color="darkred", alpha=0.45, hatch="//"))
    for ring in scenario.inclusions:
        ax.add_patch(plt.Polygon(ring, closed=True, fill=False, color="black", linestyle=":"))
    ax.set_aspect("equal")
    ax.set_xlabel(_x_axis_note(scenario))
    ax.set_ylabel(_y_axis_note(scenario))
    ax.set_title(title or f"{scenario.name}: top view")
    return _render(fig, ax)


def finish_top(backdrop: Backdrop, scenario: Scenario, paths: Mapping[str, np.ndarray], out: str | Path) -> None:
    """Each path, start and goal, and the legend, over the top view's backdrop."""
    _finish(backdrop, path_artists_top(backdrop.ax, scenario, paths), out)


def path_artists_top(ax, scenario: Scenario, paths: Mapping[str, np.ndarray]) -> list:
    """The top view's path artists, added to `ax` (not drawn), with the threats' numbers: text
    is drawn above lines, so they belong with the paths, not in the backdrop beneath them."""
    artists = [ax.annotate(str(k), (cx, cy), ha="center", va="center", fontsize=8)
               for k, (cx, cy) in enumerate(scenario.threats.centers)]
    for label, W in paths.items():
        artists += ax.plot(W[:, 0], W[:, 1], marker="o", markersize=3, linewidth=2, label=label)
    artists += ax.plot(*scenario.start[:2], "k^", markersize=9, label="start")
    artists += ax.plot(*scenario.goal[:2], "k*", markersize=12, label="goal")
    artists.append(ax.legend(loc="best", fontsize=8))
    return artists


def plot_top(scenario: Scenario, paths: Mapping[str, np.ndarray], out: str | Path, title: str = "") -> None:
    """Top view over contours (paper Fig. 11): terrain, threats, no-fly zones and each path."""
    finish_top(backdrop_top(scenario, title), scenario, paths, out)
