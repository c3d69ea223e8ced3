"""The planning pipeline end to end: paper maps pass every hard limit, seeds reproduce, the gate holds."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.mission.files import read_mission
from gcs_planner.planning.pipeline import plan_path
from gcs_planner.world.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_paper_map_plan_passes_every_hard_limit(paper_dem, k):
    s = load_scenario(REPO / f"missions/paper/map{k}.toml", dem=paper_dem)
    out = plan_path(s)  # the paper's budget: 500 whales, 200 iterations
    assert out.violations == [], [v.message for v in out.violations]
    assert out.cost.feasible and 4000 < float(out.cost.total) < 8000  # Table 5 scale


def test_same_seed_same_path(paper_dem):
    # the hybrid: the same seed, the same path; its first seed, the grid route fitted to the limits,
    # depends on no seed (issue 25), so where it wins two seeds may well agree: R*WOA's
    # populations show that the seed reaches the planner
    s = load_scenario(REPO / "missions/paper/map2.toml", dem=paper_dem)
    a = plan_path(s, pop_size=40, iters=15, seed=3)
    b = plan_path(s, pop_size=40, iters=15, seed=3)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    c = plan_path(s, algorithm="rwoa", pop_size=40, iters=15, seed=3)
    d = plan_path(s, algorithm="rwoa", pop_size=40, iters=15, seed=4)
    assert not np.array_equal(c.waypoints, d.waypoints)


def test_plan_default_writes_everything_consistently(tmp_path):
    out = tmp_path / "out"
    r = run_cli("plan", "--pop", "40", "--iters", "15", "--out", str(out), "--json")
    assert r.returncode in (0, 1), r.stderr
    report = json.loads(r.stdout)
    names = {"path.json", "mission.waypoints", "mission.plan", "mission.geojson", "report.md", "report.json",
             "view3d.png", "topview.png", "convergence.png"}
    assert names <= {p.name for p in out.iterdir()}
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".out.")]  # no staging left behind

    # the path file re-scores to the reported total
    ev = json.loads(run_cli("evaluate", str(REPO / "gcs_planner/data/scenarios/default.toml"), str(out / "path.json"), "--json").stdout)
    assert ev["total"] == pytest.approx(report["cost"]["total"], rel=1e-9)

    # mission: home, takeoff, one waypoint per path point, land; lat/lon agree with pymavlink's loader
    mission = read_mission(out)
    W = np.array(report["waypoints"])
    assert len(mission.items) == len(W) + 3 and [it.command for it in mission.items[:2]] == [16, 22]
    assert mission.items[-1].command == 21 and len(mission.fence) == 4
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    loader.load(str(out / "mission.waypoints"))
    for ours, theirs in zip(mission.items, (loader.wp(i) for i in range(loader.count()))):
        assert abs(ours.x / 1e7 - theirs.x) < 1e-7 and abs(ours.y / 1e7 - theirs.y) < 1e-7
    s = load_scenario(REPO / "gcs_planner/data/scenarios/default.toml")
    lat, lon = s.georef.to_wgs84(W[:, 0], W[:, 1])
    got = np.array([[it.x / 1e7, it.y / 1e7] for it in mission.items[2:-1]])
    np.testing.assert_allclose(got, np.column_stack([lat, lon]), atol=1e-7)

    import geojson  # the GeoJSON output is RFC 7946 as the geojson package validates it

    assert geojson.loads((out / "mission.geojson").read_text()).is_valid


def _walled(make_scenario):
    terrain = np.zeros((301, 301))
    terrain[:, 150] = 500.0  # a wall no path in the band can clear

    def edit(d):
        d["route"] = {"start": [10.0, 150.0, 150.0], "goal": [290.0, 150.0, 150.0], "interior_waypoints": 4}
        d["limits"]["terrain_clearance_m"] = 10.0
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}
        d["optimizer"] = {"population": 20, "iterations": 5}

    return make_scenario(terrain=terrain, edit=edit)


def test_gate_refuses_and_writes_nothing(make_scenario, tmp_path):
    out = tmp_path / "gated"
    r = run_cli("plan", str(_walled(make_scenario)), "--out", str(out))
    assert r.returncode == 1
    # the wall's doing: a leg through it, or one climbing over the limit to a waypoint on its top
    assert "hard limit" in r.stderr and ("terrain" in r.stderr or "climb of" in r.stderr or "descent of" in r.stderr) and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_force_writes_and_reports_violations(make_scenario, tmp_path):
    out = tmp_path / "forced"
    r = run_cli("plan", str(_walled(make_scenario)), "--out", str(out), "--force")
    assert r.returncode == 1
    report = json.loads((out / "report.json").read_text())
    assert not report["checks"]["passed"]
    assert any(v["kind"] in ("terrain", "climb") for v in report["checks"]["violations"])
    assert (out / "mission.waypoints").is_file()


def test_plan_bad_budget_is_input_error(tmp_path):
    r = run_cli("plan", "--pop", "1", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "--pop" in r.stderr


def test_atomic_writes_get_normal_permissions(tmp_path):
    import os

    from gcs_planner.fsutil import atomic_write_text

    f = tmp_path / "a.txt"
    atomic_write_text(f, "x")
    mask = os.umask(0)
    os.umask(mask)
    assert f.stat().st_mode & 0o777 == 0o666 & ~mask and f.read_text() == "x"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_plan_bad_arguments_are_one_line_input_errors(make_scenario, tmp_path):
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    for args, where in (
        (["--seed", "-1", "--out", str(tmp_path / "a")], "--seed"),
        (["--pop", "20", "--iters", "2", "--out", str(not_a_folder)], "output folder is an existing file"),
    ):
        r = run_cli("plan", str(_walled(make_scenario)), *args)
        assert r.returncode == 2 and where in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_bad_optimizer_parameter_value(make_scenario):
    def edit(d):
        d["optimizer"] = {"algorithm": "rwoa", "params": {"inertia": "sideways"}, "population": 10, "iterations": 2}
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}

    from gcs_planner.errors import InputError

    with pytest.raises(InputError, match="optimizer.params.*sideways"):
        plan_path(load_scenario(make_scenario(edit=edit)))
