"""The PNGs for reports: view3d.png shows the route above the terrain, profile.png draws the profile."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from cycler import cycler
from matplotlib import image

from gcs_planner.checks.path import check_path
from gcs_planner.plots.profile import plot_profile
from gcs_planner.plots.scene import plot_3d
from gcs_planner.data import scenario_path
from gcs_planner.world.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]
MAGENTA = np.array([1.0, 0.0, 1.0])  # a route colour that no terrain colour map comes near


def _magenta_pixels(png: Path) -> tuple[int, int]:
    """(route-coloured pixels in the plot, in the legend's corner)."""
    img = image.imread(png)[..., :3]
    h, w = img.shape[:2]
    near = np.linalg.norm(img - MAGENTA, axis=-1) < 0.25
    legend = int(near[: int(0.2 * h), : int(0.3 * w)].sum())
    return int(near.sum()) - legend, legend


def _route_pixels_in_view3d(scenario, W: np.ndarray, png: Path) -> tuple[int, int]:
    """plot_3d of the route W drawn magenta: (its pixels in the plot, in the legend's corner)."""
    with matplotlib.rc_context({"axes.prop_cycle": cycler(color=["#ff00ff"])}):
        plot_3d(scenario, {"route": W}, png)
    return _magenta_pixels(png)


def test_view3d_route_is_drawn_over_the_terrain(tmp_path):
    # the default scenario's straight start-goal line at 150 m: with matplotlib's own depth sort the
    # surface covered it and about as many route pixels showed in the plot as in the legend's sample
    # line (82 vs 91, measured before the fix); drawn last, the route shows over its whole length (~1,100)
    s = load_scenario(scenario_path(None))
    W = np.linspace(s.start, s.goal, 14)
    W[1:-1, 2] = 150.0
    in_plot, in_legend = _route_pixels_in_view3d(s, W, tmp_path / "view3d.png")
    assert in_legend > 0 and in_plot > 5 * in_legend, (in_plot, in_legend)


def test_profile_png_marks_broken_legs_in_red(make_scenario, tmp_path):
    terrain = np.zeros((301, 301))
    terrain[:, 150] = 80.0

    def edit(d):
        d["route"] = {"start": [10.0, 150.0, 150.0], "goal": [290.0, 150.0, 150.0], "interior_waypoints": 1}
        d["limits"]["terrain_clearance_m"] = 100.0

    s = load_scenario(make_scenario(terrain=terrain, edit=edit))
    W = np.array([[10.0, 150.0, 150.0], [200.0, 150.0, 150.0], [290.0, 150.0, 150.0]])
    red = lambda png: int((np.linalg.norm(image.imread(png)[..., :3] - np.array([0.878, 0.0, 0.0]), axis=-1) < 0.1).sum())  # noqa: E731
    plot_profile(s, W, tmp_path / "clean.png")
    plot_profile(s, W, tmp_path / "forced.png", violations=check_path(s, W))
    assert np.var(image.imread(tmp_path / "clean.png")[..., :3]) > 1e-3  # not blank
    assert red(tmp_path / "forced.png") > red(tmp_path / "clean.png") + 500  # leg 0 drawn red on both panels


def test_paths_drawn_over_a_backdrop_are_what_a_full_redraw_shows():
    """A plan's views are drawn in two steps (terrain and threats while planning, the path after);
    the second step blits over the first's pixels. The result must be pixel for pixel what
    matplotlib draws when it renders the whole figure again, for both views."""
    from gcs_planner.plots.scene import backdrop_3d, backdrop_top, blit, path_artists_3d, path_artists_top

    s = load_scenario(scenario_path(None))
    W = np.linspace(s.start, s.goal, 14)
    W[1:-1, 2] = 150.0
    W[4:9, 1] += 400.0  # a bend, so the path's shape matters
    high = W.copy()
    high[4:9, 2] = 2000.0  # a --force'd path far above the band: beyond the 3-D box
    outside = W.copy()
    outside[6, 0] = s.area[1] + 5000.0  # and beyond the top view's area
    for make, artists_of, beyond in ((backdrop_3d, path_artists_3d, high), (backdrop_top, path_artists_top, outside)):
        for path in (W, beyond):
            backdrop = make(s)
            try:
                blitted = blit(backdrop, artists_of(backdrop.ax, s, {"route": path}))
                backdrop.fig.canvas.draw()
                full = np.asarray(backdrop.fig.canvas.buffer_rgba())
            finally:
                backdrop.close()
            assert blitted.shape == full.shape
            assert np.var(blitted[..., :3]) > 0  # not blank
            assert (blitted != full).any(axis=-1).sum() == 0, (make.__name__, path is beyond)


def test_view3d_route_shows_without_threats(make_scenario, tmp_path):
    """No threat cylinder reaches up to the band: the 3-D box must still hold a route flying in
    it (the backdrop's limits covered the terrain only, and the route was drawn off the box)."""
    ridge = np.tile(20.0 * np.sin(np.arange(301) / 40.0), (301, 1))

    def edit(d):
        d["threats"] = []

    s = load_scenario(make_scenario(terrain=ridge, edit=edit))
    W = np.linspace(s.start, s.goal, 8)
    W[1:-1, 2] = 150.0
    in_plot, in_legend = _route_pixels_in_view3d(s, W, tmp_path / "view3d.png")
    assert in_legend > 0 and in_plot > 5 * in_legend, (in_plot, in_legend)
    from gcs_planner.plots.scene import backdrop_3d

    backdrop = backdrop_3d(s)  # the box holds the band over the highest terrain (20 m + h_max 200 m)
    backdrop.close()
    assert backdrop.limits[2][1] >= ridge.max() + s.limits.h_max_m - 1.0
