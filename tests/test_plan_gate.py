"""The planner and its gate agree (issue 19 item 6): every feasible path `plan_path` returns becomes,
in every altitude frame flown as the straight legs it planned (AMSL, relative), a mission the gate
accepts after the mission's encoding (int32 lat/lon x 1e7, float32 altitude, the WGS84 round trip).
A terrain-frame mission is flown following the terrain (issue 23 item 3, docs/mission-files.md):
over rugged ground its legs climb the slopes, which the straight path never promised, so there the
gate may add climbs, and only climbs (the clearance above the ground is the band's)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.checks.mission import check_mission
from gcs_planner.cost.geometry import segment_distances
from gcs_planner.cost.margin import GATE_MARGIN
from gcs_planner.mission.build import ALT_FRAMES, path_to_mission
from gcs_planner.mission.items import AltFrame, Mission
from gcs_planner.planning.pipeline import plan_path
from gcs_planner.planning.stored import as_stored
from gcs_planner.world.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "gcs_planner" / "data" / "scenarios"


def stored(mission: Mission) -> Mission:
    """The mission as MAVLink carries it: altitudes as float32 (lat/lon are int32 already)."""
    return dataclasses.replace(mission, items=tuple(dataclasses.replace(it, z=float(np.float32(it.z)))
                                                     for it in mission.items))


STRAIGHT_FRAMES = tuple(f for f in ALT_FRAMES if f is not AltFrame.TERRAIN)


def gate_violations(scenario, W, frames=ALT_FRAMES) -> list[str]:
    out = []
    for frame in frames:
        gate = check_mission(stored(path_to_mission(scenario, W, alt_frame=frame)), scenario=scenario)
        out += [f"{frame}: {v.message}" for v in gate.violations]
    return out


def test_every_feasible_plan_on_the_paper_maps_passes_the_gate(paper_dem):
    """Maps 1-4 x seeds 1-30 x rwoa/hybrid at a small budget; 240 plans, all but a few feasible.

    Small enough to stay near a minute on the shared machine: R*WOA with 2 whales (so 2 RRT*
    paths, its costly part), the hybrid with 2 seeds and 1 polish, through the scenario's
    [optimizer.params] as a user would set them."""
    failures, feasible, over_terrain = [], 0, set()
    for k in (1, 2, 3, 4):
        s = load_scenario(REPO / f"missions/paper/map{k}.toml", dem=paper_dem)
        s = dataclasses.replace(s, optimizer=dataclasses.replace(s.optimizer, params={"max_seeds": 2, "polish": 1}))
        for algorithm in ("rwoa", "hybrid"):
            for seed in range(1, 31):
                out = plan_path(s, algorithm=algorithm, pop_size=2 if algorithm == "rwoa" else 8, iters=3, seed=seed)
                if out.violations:
                    continue
                feasible += 1
                failures += [f"map{k} {algorithm} seed {seed} {m}" for m in gate_violations(s, out.waypoints, STRAIGHT_FRAMES)]
                terrain = check_mission(stored(path_to_mission(s, out.waypoints, alt_frame=AltFrame.TERRAIN)), scenario=s)
                over_terrain |= {str(v.kind) for v in terrain.violations}
    assert failures == []
    assert feasible >= 200
    assert over_terrain <= {"climb"}


@pytest.mark.parametrize("name", ["default", "ridge_nofly"])
def test_shipped_scenarios_plan_into_missions_the_gate_accepts(name):
    s = load_scenario(SHIPPED / f"{name}.toml")
    feasible = 0
    for algorithm in ("rwoa", "hybrid"):
        for seed in (1, 2, 3):
            out = plan_path(s, algorithm=algorithm, pop_size=60, iters=20, seed=seed)
            if not out.violations:
                feasible += 1
                assert gate_violations(s, out.waypoints) == [], (algorithm, seed)
    assert feasible >= 3


def test_a_path_pressed_against_a_keep_out_still_passes_the_gate(make_scenario):
    """No danger band (S = 0): the shortest way round the cylinder hugs R + D, so the search
    presses legs against it. Without the margin, 2 of these 10 seeds came back a few millimetres
    from R + D and the mission, rounded to 1e-7 degree, crossed it (measured)."""

    def edit(d):
        d["route"] = {"start": [10.0, 150.0, 150.0], "goal": [290.0, 150.0, 150.0], "interior_waypoints": 4}
        d["limits"]["danger_distance_m"] = 0.0
        d["threats"] = [{"center": [150.0, 147.0, 150.0], "radius_m": 30.0}]
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}
        d["cost"]["smoothness"] = "spso"

    s = load_scenario(make_scenario(edit=edit))
    keep_out = 30.0 + 1.0
    closest = []
    for seed in range(1, 11):
        out = plan_path(s, algorithm="hybrid", pop_size=100, iters=30, seed=seed)
        assert out.violations == [] and gate_violations(s, out.waypoints) == [], seed
        closest.append(float(segment_distances(out.waypoints, s.threats.centers).min()) - keep_out)
    assert min(closest) >= GATE_MARGIN.distance - 0.01  # the margin, less the ~8 mm the encoding may take
    assert min(closest) < 0.25  # the search did press against the keep-out (the grid seed starts 1 m and a quarter cell off)


def test_the_stored_path_is_its_own_mission(make_scenario):
    """`as_stored` is what the mission encodes: storing it again changes nothing, bit for bit."""
    s = load_scenario(make_scenario(edit=lambda d: d.update(geo={"origin_lat": 47.0, "origin_lon": 8.0})))
    W = np.array([[10.0, 10.0, 150.0], [123.456789, 77.7777777, 160.0], [210.0, 10.0, 150.0]])
    once = as_stored(s, W)
    assert 0 < np.abs(once - W)[:, :2].max() < 0.01 and np.array_equal(once[:, 2], W[:, 2])
    assert np.array_equal(as_stored(s, once), once)
    a, b = (path_to_mission(s, V).items for V in (W, once))
    assert [(it.x, it.y) for it in a] == [(it.x, it.y) for it in b]
