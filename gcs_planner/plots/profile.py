"""`profile.png`: the altitude profile along the route, for reports (the HTML view has the live one).

Same data as the page's profile (`checks.profile.altitude_profile`, the checks' own terrain samples):
terrain, the h_min..h_max band over it, the flight altitude with numbered waypoints, and the
terrain clearance below with its limit and the tightest point marked; legs that break a limit
are drawn in red. With a battery declared, the battery left along the route on its own axis
(`mission.energy.BatteryProfile`), red when it lands below the reserve.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..checks.locate import violated_indices  # noqa: E402
from ..checks.path import Violation  # noqa: E402
from ..checks.profile import altitude_profile  # noqa: E402
from ..fsutil import atomic_write_bytes  # noqa: E402
from ..mission.energy import BatteryProfile  # noqa: E402
from ..world.scenario import Scenario  # noqa: E402
from ..world.choices import TerrainFrame


def plot_profile(scenario: Scenario, W: np.ndarray, out: str | Path, *, violations: Sequence[Violation] = (),
                 title: str = "", battery: BatteryProfile | None = None) -> None:
    p = altitude_profile(scenario, W)
    div, unit = (1.0, "distance along the route (model m = pixels)") if scenario.terrain.frame == TerrainFrame.PIXEL \
        else (1000.0, "distance along the route (km)")
    d = p.distance_m / div
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 5.6), sharex=True, gridspec_kw={"height_ratios": [2.4, 1]})
    try:
        low = float(np.min(p.terrain_m))
        base = low - 0.06 * (float(np.max(p.altitude_m)) - low)
        top.fill_between(d, base, p.terrain_m, color="#a47c55", alpha=0.7, label="terrain", linewidth=0)
        top.fill_between(d, p.terrain_m + p.h_min_m, p.terrain_m + p.h_max_m, color="#2ca02c", alpha=0.15,
                         label=f"band {p.h_min_m:g}–{p.h_max_m:g} m above ground")
        top.plot(d, p.altitude_m, color="#1f5fd0", linewidth=2, label="flight altitude")
        bad = violated_indices(violations)[1]
        if bad:
            mask = np.isin(p.leg, sorted(bad))
            top.plot(d, np.where(mask, p.altitude_m, np.nan), color="#e00000", linewidth=3.5, label="leg breaking a limit")
            bottom.plot(d, np.where(mask, p.clearance_m, np.nan), color="#e00000", linewidth=3)
        wd = p.waypoint_distance_m / div
        top.plot(wd, p.waypoint_altitude_m, "o", color="#1f5fd0", markersize=4)
        for j, (x, z) in enumerate(zip(wd, p.waypoint_altitude_m)):
            top.annotate(str(j), (x, z), textcoords="offset points", xytext=(0, 5), ha="center", fontsize=7)
        top.set_ylim(bottom=base)
        top.set_ylabel("m AMSL")
        top.legend(loc="upper left", fontsize=7, ncol=2)
        top.grid(alpha=0.3)
        top.set_title(title or f"{scenario.name}: altitude profile")
        if battery is not None:
            _battery_line(top.twinx(), battery, wd)
        bottom.plot(d, p.clearance_m, color="#444", linewidth=1.2, label="terrain clearance")
        bottom.axhline(p.clearance_limit_m, color="#e00000", linestyle="--", linewidth=1,
                       label=f"limit {p.clearance_limit_m:g} m" + (f" ({p.stated_limit_m:g} m + {p.dem_accuracy_m:g} m DEM accuracy)"
                                                                 if p.dem_accuracy_m > 0 else ""))
        if p.dem_accuracy_m > 0:  # the clearance the scenario states, without the DEM's accuracy
            bottom.axhline(p.stated_limit_m, color="#ff9800", linestyle=":", linewidth=1,
                           label=f"{p.stated_limit_m:g} m without the DEM accuracy")
        i = p.tightest
        c = float(p.clearance_m[i])
        bottom.plot([d[i]], [c], "v", color="#e00000" if c < p.clearance_limit_m else "#ff9800", markersize=9,
                    markeredgecolor="k")
        right_half = d[i] > 0.5 * (float(d[0]) + float(d[-1]))  # the note reads toward the middle, inside the axes
        bottom.annotate(f"tightest {c:.1f} m (leg {int(p.leg[i])})", (d[i], c), textcoords="offset points",
                        xytext=(-6, 6) if right_half else (6, 6), ha="right" if right_half else "left", fontsize=8)
        bottom.set_ylim(min(0.0, float(np.min(p.clearance_m))) - 5, float(np.max(p.clearance_m)) * 1.15 + 5)
        bottom.set_ylabel("clearance (m)")
        bottom.set_xlabel(unit)
        bottom.legend(loc="upper right", fontsize=7)
        bottom.grid(alpha=0.3)
        # fixed margins, not tight_layout(): measuring every label cost 0.08 s of a 0.28 s picture
        fig.subplots_adjust(left=0.075, right=0.985 if battery is None else 0.93, top=0.94, bottom=0.1, hspace=0.1)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100, pil_kwargs={"compress_level": 3})
    finally:
        plt.close(fig)
    atomic_write_bytes(out, buf.getvalue())


BATTERY_COLOR = "#d08000"


def _battery_line(ax, b: BatteryProfile, wd: np.ndarray) -> None:
    """Full at the start, after the take-off, at each waypoint, landed; the reserve dashed."""
    x = [wd[0], wd[0], *wd, wd[-1]]
    y = [b.full_wh, b.after_takeoff_wh, *b.at_waypoints_wh, b.landed_wh]
    ax.plot(x, y, color="#e00000" if b.landed_wh < b.reserve_wh else BATTERY_COLOR, linewidth=1.8, label="battery left")
    ax.axhline(b.reserve_wh, color=BATTERY_COLOR, linestyle="--", linewidth=1, label=f"reserve {b.reserve_wh:.1f} Wh")
    ax.set_ylim(0.0, b.full_wh * 1.05)
    ax.set_ylabel("battery left (Wh)")
    ax.legend(loc="upper right", fontsize=7)
