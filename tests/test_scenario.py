"""Scenario validation: every bad file is exit 2 with one line naming file, field and reason."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from gcs_planner.world.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", *args], capture_output=True, text=True, timeout=120)


def write_path(tmp_path: Path, points) -> Path:
    f = tmp_path / "path.json"
    f.write_text(json.dumps({"waypoints": points}))
    return f


def _del(*keys):
    def edit(d):
        t = d
        for k in keys[:-1]:
            t = t[k]
        del t[keys[-1]]
    return edit


def _set(value, *keys):
    def edit(d):
        t = d
        for k in keys[:-1]:
            t = t[k]
        t[keys[-1]] = value
    return edit


BAD = [
    ("missing key", _del("limits", "h_min_m"), "limits.h_min_m", "missing required key"),
    ("wrong type", _set("ten", "route", "interior_waypoints"), "route.interior_waypoints", "must be an integer"),
    ("negative radius", _set([{"center": [150.0, 250.0, 0.0], "radius_m": -5.0}], "threats"), "threats[0].radius_m", "must be positive"),
    ("start inside threat", _set([{"center": [12.0, 12.0, 0.0], "radius_m": 20.0}], "threats"), "route.start", "is inside threat 0"),
    ("start outside DEM", _set([900.0, 10.0, 150.0], "route", "start"), "route.start", "outside the DEM"),
    ("threats not tables", _set("none", "threats"), "threats", "must be [[threats]] tables"),
    ("unknown mode", _set("smooth", "cost", "smoothness"), "cost.smoothness", "unknown value 'smooth'"),
    ("unknown sampling", _set("cubic", "terrain", "sampling"), "terrain.sampling", "unknown value 'cubic'"),
    ("misspelt key", _set(3.0, "limits", "radius"), "limits.radius", "unknown key"),
    ("band upside down", _set(50.0, "limits", "h_max_m"), "limits.h_max_m", "must exceed h_min_m"),
    ("missing DEM", _set("nowhere.tif", "terrain", "file"), "terrain.file", "no such DEM file"),
    ("params not a table", lambda d: d.setdefault("optimizer", {}).update(params=5), "optimizer.params", "must be a table"),
    ("geo origin on pixel frame", lambda d: (d["terrain"].update(frame="pixel"), d.update(geo={"origin_lat": 1.0, "origin_lon": 2.0})),
     "geo", "needs the metric frame"),
]


@pytest.mark.parametrize("label, edit, field, reason", BAD, ids=[b[0] for b in BAD])
def test_bad_scenario_exit_2_one_line(make_scenario, tmp_path, label, edit, field, reason):
    scenario = make_scenario(edit=edit)
    p = write_path(tmp_path, [[10, 10, 150], [110, 10, 150], [210, 10, 150]])
    r = run_cli("evaluate", str(scenario), str(p))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert field in lines[0] and reason in lines[0] and str(scenario) in lines[0]


def test_not_toml(tmp_path):
    f = tmp_path / "x.toml"
    f.write_text("[terrain\nfile=")
    r = run_cli("evaluate", str(f), str(write_path(tmp_path, [[0, 0, 0], [1, 1, 1]])))
    assert r.returncode == 2 and "not valid TOML" in r.stderr and str(f) in r.stderr


def test_bad_path_file(make_scenario, tmp_path):
    p = write_path(tmp_path, [[10, 10, 150], [110, "x", 150]])
    r = run_cli("evaluate", str(make_scenario()), str(p))
    assert r.returncode == 2 and "waypoints[1]" in r.stderr and "three finite numbers" in r.stderr


def test_relative_paths_resolve_against_the_scenario(make_scenario, tmp_path, monkeypatch):
    scenario = make_scenario()
    monkeypatch.chdir(REPO)
    s = load_scenario(scenario)
    assert Path(s.terrain.source) == tmp_path / "flat.npy"


def test_dem_override(make_scenario, tmp_path):
    import numpy as np

    np.save(tmp_path / "other.npy", np.full((301, 301), 7.0))
    s = load_scenario(make_scenario(), dem=tmp_path / "other.npy")
    assert s.terrain.heights[0, 0] == 7.0


def test_evaluate_json_and_check_exit_codes(make_scenario, tmp_path):
    scenario = make_scenario()
    good = write_path(tmp_path, [[10, 10, 150], [110, 10, 150], [210, 10, 150]])
    r = run_cli("evaluate", str(scenario), str(good), "--json")
    body = json.loads(r.stdout)
    assert r.returncode == 0 and set(body) == {"F1", "F2", "F3", "F4", "total", "feasible", "violations"}
    assert body["F1"] == pytest.approx(200.0) and body["total"] == pytest.approx(1000.0) and body["feasible"]
    assert run_cli("check", str(scenario), str(good)).returncode == 0

    sharp = tmp_path / "sharp.json"
    sharp.write_text(json.dumps({"waypoints": [[10, 10, 150], [110, 10, 150], [10, 20, 150]]}))
    r = run_cli("check", str(scenario), str(sharp), "--json")
    body = json.loads(r.stdout)
    assert r.returncode == 1
    # back towards the start: the turn at waypoint 1, and the last waypoint (10, 20) is not the goal (210, 10)
    assert [(v["kind"], v["where"]) for v in body["violations"]] == [("endpoint", "waypoint 2"), ("turn", "waypoint 1")]
    assert body["violations"][0]["value"] == pytest.approx(math.hypot(200.0, 10.0))

    low = tmp_path / "low.json"
    low.write_text(json.dumps({"waypoints": [[10, 10, 150], [110, 10, 50], [210, 10, 150]]}))
    body = json.loads(run_cli("evaluate", str(scenario), str(low), "--json").stdout)
    assert body["F3"] is None and body["total"] is None and body["feasible"] is False


def test_quiet_before_or_after_the_verb():
    from gcs_planner.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(["--quiet", "plan"]).quiet and parser.parse_args(["plan", "--quiet"]).quiet
    assert not parser.parse_args(["plan"]).quiet and parser.parse_args(["bench", "maps", "--quiet"]).quiet
