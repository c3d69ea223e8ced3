"""Flown over planned: a top view over the terrain with the threats' keep-out circles, and the
altitude profile along the flight with the terrain under it and the altitude band above it."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..world.scenario import Scenario  # noqa: E402


def plot_flight(scenario: Scenario | None, planned_xyz: np.ndarray, flown_xyz: np.ndarray,
                out: str | Path, title: str = "flown over planned") -> None:
    """planned_xyz (N, 3) and flown_xyz (M, 3) are planning-frame x, y and AMSL altitude."""
    fig, (top, prof) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1.1, 1]})
    if scenario is not None:
        x0, x1, y0, y1 = scenario.terrain.extent()
        xs, ys = np.linspace(x0, x1, 200), np.linspace(y0, y1, 200)
        X, Y = np.meshgrid(xs, ys)
        Z = scenario.terrain.height(X, Y, scenario.cost.terrain_sampling)
        top.contourf(X, Y, Z, levels=20, cmap="terrain", alpha=0.6)
        keep_out = scenario.threats.radii + scenario.limits.drone_size_m
        for k, ((cx, cy), r) in enumerate(zip(scenario.threats.centers, keep_out)):
            top.add_patch(plt.Circle((cx, cy), r, color="red", alpha=0.3))
            top.annotate(f"threat {k}", (cx, cy), ha="center", fontsize=8)
        for k, ring in enumerate(scenario.keep_outs):
            top.fill(ring[:, 0], ring[:, 1], color="purple", alpha=0.3)
            top.annotate(f"no-fly {k}", tuple(ring.mean(axis=0)), ha="center", fontsize=8)
    top.plot(planned_xyz[:, 0], planned_xyz[:, 1], "o--", color="navy", markersize=4, linewidth=1, label="planned")
    if len(flown_xyz):
        top.plot(flown_xyz[:, 0], flown_xyz[:, 1], "-", color="orange", linewidth=1.5, label="flown")
    pad = 0.15 * max(np.ptp(planned_xyz[:, 0]), np.ptp(planned_xyz[:, 1]), 500.0)  # the route, not the whole DEM
    top.set_xlim(planned_xyz[:, 0].min() - pad, planned_xyz[:, 0].max() + pad)
    top.set_ylim(planned_xyz[:, 1].min() - pad, planned_xyz[:, 1].max() + pad)
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.legend(loc="best", fontsize=8)
    top.set_title(title)

    if len(flown_xyz) > 1:
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(flown_xyz[:, :2], axis=0).T))])
        prof.plot(along / 1000, flown_xyz[:, 2], color="orange", label="flown AMSL")
        if scenario is not None:
            ground = scenario.terrain.height(flown_xyz[:, 0], flown_xyz[:, 1], scenario.cost.terrain_sampling)
            prof.fill_between(along / 1000, ground.min() - 20, ground, color="tan", label="terrain under the track")
            lim = scenario.limits
            prof.fill_between(along / 1000, ground + lim.h_min_m, ground + lim.h_max_m, color="green", alpha=0.12,
                              label=f"altitude band {lim.h_min_m:g}-{lim.h_max_m:g} m (at waypoints)")
            prof.plot(along / 1000, ground + lim.terrain_clearance_m, "--", color="brown", linewidth=0.8,
                      label=f"terrain clearance {lim.terrain_clearance_m:g} m")
            low = flown_xyz[:, 2] - ground < lim.terrain_clearance_m
            low[: int(np.argmax(flown_xyz[:, 2] - ground > lim.terrain_clearance_m))] = False  # not the takeoff
            low[len(low) - int(np.argmax((flown_xyz[::-1, 2] - ground[::-1]) > lim.terrain_clearance_m)):] = False
            if low.any():
                prof.plot(along[low] / 1000, flown_xyz[low, 2], "x", color="red", label="below the clearance")
        # planned waypoints at the along-track position of the flown sample nearest each
        near = [int(np.argmin(np.hypot(*(flown_xyz[:, :2] - p[:2]).T))) for p in planned_xyz]
        prof.plot(along[near] / 1000, planned_xyz[:, 2], "o", color="navy", markersize=4, label="planned waypoints")
    prof.set_xlabel("distance flown (km)")
    prof.set_ylabel("altitude AMSL (m)")
    if prof.get_legend_handles_labels()[0]:  # nothing flown yet (a timeout before takeoff): no legend
        prof.legend(loc="best", fontsize=8)
    prof.set_title("profile")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
