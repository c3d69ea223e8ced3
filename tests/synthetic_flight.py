"""A flight record folder (track.csv, flight.json) as `fly` writes one, built from a planned path.

Cheaper than flying the mock and known by construction: the samples follow the planned legs a
fixed offset to the side, so every vertex and every distance along the route is known in the
planning frame before anything is drawn.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from gcs_planner.cost.geometry import path_geometry
from gcs_planner.world.scenario import Scenario

FIELDS = ["t_s", "lat", "lon", "alt_amsl_m", "alt_rel_m", "agl_m", "ground_speed_mps", "seq", "mode", "armed"]


def flight_along(scenario: Scenario, W: np.ndarray, offset_m: float = 3.0, step_m: float = 20.0):
    """Samples (n, 3) of x, y, AMSL: a climb at the start, every leg `offset_m` to its left, a descent at
    the goal; with the mission seq flown to (waypoint j is seq j + 2), the distance along the route of
    each sample, and the ground under it."""
    s = scenario.cost.terrain_sampling
    z = path_geometry(W, scenario.terrain, s).z_abs
    g0, g1 = scenario.terrain.height(W[[0, -1], 0], W[[0, -1], 1], s)
    pts, seqs, along = [], [], []
    for h in np.linspace(g0, z[0], 5):  # takeoff (seq 1), straight up
        pts.append([W[0, 0], W[0, 1], h]), seqs.append(1), along.append(0.0)
    done = 0.0
    for j in range(len(W) - 1):
        d = W[j + 1, :2] - W[j, :2]
        length = float(np.hypot(*d))
        left = np.array([-d[1], d[0]]) / length * offset_m
        for t in np.arange(0.0, 1.0, step_m / length):
            xy = W[j, :2] + t * d + left
            pts.append([xy[0], xy[1], z[j] + t * (z[j + 1] - z[j])]), seqs.append(j + 3), along.append(done + t * length)
        done += length
    for h in np.linspace(z[-1], g1, 5):  # landing (seq N + 2) at the goal
        pts.append([W[-1, 0], W[-1, 1], h]), seqs.append(len(W) + 2), along.append(done)
    P = np.array(pts)
    return P, np.array(seqs), np.array(along), scenario.terrain.height(P[:, 0], P[:, 1], s)


def write_flight(folder: Path, scenario: Scenario, P: np.ndarray, seq: np.ndarray, ground: np.ndarray,
                 gap_after: int | None = None) -> list[dict]:
    """track.csv and flight.json into `folder`, one sample a second; a link gap after sample
    `gap_after` if given. Returns the rows as written."""
    folder.mkdir(parents=True, exist_ok=True)
    lat, lon = scenario.georef.to_wgs84(P[:, 0], P[:, 1])
    t = np.arange(len(P), dtype=float)
    if gap_after is not None:
        t[gap_after + 1:] += 10.0
    rows = [{"t_s": t[i], "lat": f"{lat[i]:.7f}", "lon": f"{lon[i]:.7f}", "alt_amsl_m": round(P[i, 2], 3),
             "alt_rel_m": round(P[i, 2] - ground[0], 3), "agl_m": round(P[i, 2] - ground[i], 2), "ground_speed_mps": 10.0,
             "seq": int(seq[i]), "mode": "AUTO", "armed": 1} for i in range(len(P))]
    with (folder / "track.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    n_wp = int(seq.max()) - 2
    waypoints = [{"seq": 1, "command": "takeoff"}] + [{"seq": k, "command": "waypoint"} for k in range(2, n_wp + 2)] + \
        [{"seq": n_wp + 2, "command": "land"}]
    gaps = [] if gap_after is None else [{"seconds": 10.0, "vehicle_t_s": [t[gap_after], t[gap_after + 1]]}]
    (folder / "flight.json").write_text(json.dumps({"link_gaps": gaps, "waypoints": waypoints}))
    return rows
