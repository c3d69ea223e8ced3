"""view.html, profile.png and `gcs-planner view` without a browser: the numbers the page embeds.

The browser tests (test_view_browser.py) check what Chromium draws; these check, fast and
everywhere, that the data put into the page is right, against expectations derived by hand.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.checks.path import check_path
from gcs_planner.checks.profile import altitude_profile, tightest_clearance
from gcs_planner.cost.geometry import leg_terrain_margin, path_geometry
from gcs_planner.mission.pathfile import save_path
from gcs_planner.data import scenario_path
from gcs_planner.world.loader import load_scenario
from gcs_planner.view.plan_page import view_of_path, write_plan_view

WALL = 80.0  # a one-cell wall across the route, at column 150 (x = 150.5 m)


def page_figures(html: str) -> dict[str, dict]:
    """The figures a page embeds, by div id, parsed back from its JSON."""
    start = html.index("var figures = ") + len("var figures = ")
    end = html.index(";\n  window.gcsView", start)
    return {f["div"]: f for f in json.loads(html[start:end])}


def role(fig: dict, name: str) -> list[dict]:
    return [t for t in fig["data"] if (t.get("meta") or {}).get("role") == name]


def walled_scenario(make_scenario, clearance_m: float = 100.0) -> Path:
    terrain = np.zeros((301, 301))
    terrain[:, 150] = WALL

    def edit(d):
        d["route"] = {"start": [10.0, 150.0, 150.0], "goal": [290.0, 150.0, 150.0], "interior_waypoints": 1}
        d["limits"]["terrain_clearance_m"] = clearance_m
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}

    return make_scenario(terrain=terrain, edit=edit)


W_OVER_WALL = np.array([[10.0, 150.0, 150.0], [200.0, 150.0, 150.0], [290.0, 150.0, 150.0]])


def test_profile_finds_the_wall_at_the_checks_samples(make_scenario):
    s = load_scenario(walled_scenario(make_scenario))
    p = altitude_profile(s, W_OVER_WALL)
    # flight level 150 m AMSL over flat ground, 80 m wall: 70 m clearance, on leg 0, 140.5 m from the start
    assert p.clearance_m.min() == pytest.approx(150.0 - WALL)
    assert p.leg[p.tightest] == 0 and p.distance_m[p.tightest] == pytest.approx(150.5 - 10.0)
    assert p.distance_m[-1] == pytest.approx(280.0) and list(p.waypoint_distance_m) == [0.0, 190.0, 280.0]
    # the same points as the checks: per-leg minima agree with leg_terrain_margin
    geo = path_geometry(W_OVER_WALL, s.terrain, "bilinear")
    margins = leg_terrain_margin(W_OVER_WALL, geo.z_abs, s.terrain, "bilinear")
    per_leg = [p.clearance_m[p.leg == i].min() for i in range(2)]
    np.testing.assert_allclose(per_leg, margins)
    assert tightest_clearance(s, W_OVER_WALL) == {"min_m": 70.0, "leg": 0, "distance_m": 140.5, "limit_m": 100.0}


def test_page_embeds_path_threats_profile_and_violations(make_scenario, tmp_path):
    s = load_scenario(walled_scenario(make_scenario))
    violations = check_path(s, W_OVER_WALL)
    assert [v.kind for v in violations] == ["terrain"]  # leg 0 passes 70 m over the wall, limit 100 m
    out = tmp_path / "view.html"
    size = write_plan_view(out, view_of_path(s, W_OVER_WALL))
    text = out.read_text()
    assert size == out.stat().st_size and "<script src" not in text and "<link" not in text  # self-contained
    figs = page_figures(text)

    (path,) = role(figs["scene3d"], "path")
    np.testing.assert_allclose(np.column_stack([path["x"], path["y"]]), W_OVER_WALL[:, :2])
    np.testing.assert_allclose(path["z"], W_OVER_WALL[:, 2])  # flat ground at 0: AMSL = height above ground
    assert "mission seq 3" in path["hovertext"][1] and "lat 47.00" in path["hovertext"][0]
    assert len(role(figs["scene3d"], "threat")) == 1 and len(role(figs["scene3d"], "threat-keepout")) == 1
    (red,) = role(figs["scene3d"], "violations")
    assert red["x"] == [10.0, 200.0, None]  # leg 0 only

    (tight,) = role(figs["profile"], "min-clearance")
    assert tight["y"] == [70.0] and tight["meta"]["leg"] == 0
    assert len(role(figs["profile"], "profile-violations")) == 2  # altitude and clearance panels
    assert violations[0].message in text.replace("&#x27;", "'")
    assert "convergence" not in figs  # a given path has no run


def test_pages_of_a_clean_path_have_no_red(make_scenario, tmp_path):
    s = load_scenario(walled_scenario(make_scenario, clearance_m=30.0))
    assert check_path(s, W_OVER_WALL) == []  # 70 m over the wall, limit 30 m
    write_plan_view(tmp_path / "v.html", view_of_path(s, W_OVER_WALL))
    text = (tmp_path / "v.html").read_text()
    figs = page_figures(text)
    assert not role(figs["scene3d"], "violations") and not role(figs["profile"], "profile-violations")
    assert "All hard limits pass" in text


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args], capture_output=True, text=True, timeout=300)


def test_view_verb_on_a_path_and_bad_input(make_scenario, tmp_path):
    scenario = walled_scenario(make_scenario)
    save_path(tmp_path / "p.json", W_OVER_WALL)
    r = run_cli("view", str(scenario), str(tmp_path / "p.json"), "--out", str(tmp_path / "page.html"))
    assert r.returncode == 0 and "BREAKS 1 hard limit" in r.stdout, r.stderr
    figs = page_figures((tmp_path / "page.html").read_text())
    assert len(role(figs["scene3d"], "path")[0]["x"]) == 3
    for args, words in ((["view", str(tmp_path / "missing")], "no such plan folder"),
                        (["view", str(scenario), str(tmp_path / "nope.json")], "no such path file"),
                        (["view", "a", "b", "c"], "expected PLAN_DIR or SCENARIO PATH.json")):
        r = run_cli(*args)
        assert r.returncode == 2 and words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_plan_writes_view_and_profile_and_view_rebuilds_them(tmp_path):
    out = tmp_path / "plan"
    r = run_cli("plan", "--pop", "30", "--iters", "5", "--finish", "rtl", "--out", str(out), "--force")
    assert r.returncode in (0, 1), r.stderr
    assert {"view.html", "profile.png"} <= {p.name for p in out.iterdir()}
    report = json.loads((out / "report.json").read_text())
    s = load_scenario(scenario_path(None))
    W = np.array(json.loads((out / "path.json").read_text())["waypoints"])
    geo = path_geometry(W, s.terrain, s.cost.terrain_sampling)
    assert report["terrain_clearance"]["min_m"] == pytest.approx(
        leg_terrain_margin(W, geo.z_abs, s.terrain, s.cost.terrain_sampling).min(), abs=1e-3)
    assert len(report["convergence"]) == 6  # iters + 1
    figs = page_figures((out / "view.html").read_text())
    assert role(figs["profile"], "min-clearance")[0]["y"][0] == pytest.approx(report["terrain_clearance"]["min_m"], abs=1e-3)
    assert (out / "view.html").stat().st_size < 8e6  # the budget for the default scenario
    # the mission gate's verdict on the items as uploaded: the default's RTL return crosses threats 0 and 1
    gate = report["mission"]["gate"]["violations"]
    assert gate and (out / "view.html").read_text().count("<li><b>") == len(gate) + len(report["checks"]["violations"])
    assert role(figs["scene3d"], "gate-violations") and role(figs["scene3d"], "rtl")
    (out / "view.html").unlink()
    r = run_cli("view", str(out))
    assert r.returncode == 0, r.stderr
    rebuilt = page_figures((out / "view.html").read_text())
    assert rebuilt["convergence"]["data"][0]["y"] == figs["convergence"]["data"][0]["y"]


def test_bench_functions_index_has_each_suite_table_and_curves(tmp_path):
    out = tmp_path / "functions"
    r = run_cli("bench", "functions", "--runs", "2", "--pop", "6", "--iters", "4", "--functions", "F1,F5",
                "--algos", "woa,rwoa", "--shifted", "--out", str(out))
    assert r.returncode == 0, r.stderr
    text = (out / "index.html").read_text()
    figs = page_figures(text)
    assert set(figs) == {"convergence-table2-F1", "convergence-table2-F5",
                         "convergence-table2_shifted-F1s", "convergence-table2_shifted-F5s"}
    for fig in figs.values():
        assert [t["name"] for t in fig["data"]] == ["WOA", "R*WOA"] and all(len(t["y"]) == 5 for t in fig["data"])
    for suite in ("table2", "table2_shifted"):  # every row of the suite's Markdown table is a row on the page
        lines = [line for line in (out / f"{suite}.md").read_text().splitlines() if line.startswith("|")]
        header, rule, *rows = [[c.strip() for c in line.strip("|").split("|")] for line in lines]
        assert set("".join(rule)) <= set("-:") and len(rows) == 2 * 6  # two functions, six statistics each
        assert "<tr>" + "".join(f"<th>{c}</th>" for c in header) + "</tr>" in text
        for cells in rows:
            assert "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>" in text, cells


def test_no_fly_polygons_are_prisms_and_a_crossing_leg_is_red(tmp_path):
    """ridge_nofly: its straight start-goal line crosses the shipped no-fly polygon (so its description says)."""
    s = load_scenario(scenario_path("ridge_nofly"))
    assert len(s.keep_outs) >= 1
    W = np.linspace(s.start, s.goal, 3)
    violations = check_path(s, W)
    crossing = {int(v.where.split()[1]) for v in violations if v.kind == "no-fly"}
    assert crossing  # the straight line enters the polygon
    write_plan_view(tmp_path / "v.html", view_of_path(s, W))
    figs = page_figures((tmp_path / "v.html").read_text())
    prisms = role(figs["scene3d"], "no-fly")
    assert len(prisms) == len(s.keep_outs)
    for prism, ring in zip(prisms, s.keep_outs):  # the walls stand on the polygon's own vertices
        m = len(ring)
        np.testing.assert_allclose(np.column_stack([prism["x"][:m], prism["y"][:m]]), ring, atol=0.05)
        assert len(prism["i"]) == 2 * m and prism["z"][0] < prism["z"][m]
    (red,) = role(figs["scene3d"], "violations")
    drawn = {round(x, 3) for x in red["x"] if x is not None}
    assert all(round(float(W[i, 0]), 3) in drawn for i in crossing)


def test_flown_track_is_drawn_with_every_recorded_sample(make_scenario, tmp_path):
    """A flight 3 m beside the planned legs, with a link gap: every track.csv row is a vertex of the
    3-D flown trace at its AMSL, the gap breaks the line, and on the profile each sample sits at its
    distance along the planned route (known by construction)."""
    import csv

    from synthetic_flight import flight_along, write_flight

    from gcs_planner.view.flight_trace import read_flight

    s = load_scenario(walled_scenario(make_scenario))
    P, seq, along, ground = flight_along(s, W_OVER_WALL, offset_m=3.0)
    write_flight(tmp_path / "flight", s, P, seq, ground, gap_after=10)
    plain = view_of_path(s, W_OVER_WALL)
    write_plan_view(tmp_path / "plain.html", plain)
    flown_view = view_of_path(s, W_OVER_WALL)
    flown_view.flights = [read_flight(tmp_path / "flight", s)]
    write_plan_view(tmp_path / "view.html", flown_view)
    before = page_figures((tmp_path / "plain.html").read_text())
    figs = page_figures((tmp_path / "view.html").read_text())
    assert len(figs["scene3d"]["data"]) == len(before["scene3d"]["data"]) + 1
    assert len(figs["profile"]["data"]) == len(before["profile"]["data"]) + 2

    rows = list(csv.DictReader(open(tmp_path / "flight" / "track.csv")))
    (flown,) = role(figs["scene3d"], "flown")
    assert flown["x"][11] is None and flown["x"][10] is not None  # the link gap after sample 10
    xyz = np.array([[x, y, z] for x, y, z in zip(flown["x"], flown["y"], flown["z"]) if x is not None])
    assert len(xyz) == len(rows) == len(P)
    np.testing.assert_allclose(xyz[:, 2], [float(r["alt_amsl_m"]) for r in rows], atol=1e-3)
    np.testing.assert_allclose(xyz[:, :2], P[:, :2], atol=0.02)  # lat/lon to 7 decimals: ~1 cm
    assert np.all(np.abs(xyz[5:-5, 1] - 153.0) < 0.02)  # 3 m to the left of the legs (which run east at y 150)

    (prof,) = role(figs["profile"], "profile-flown")
    (clear,) = role(figs["profile"], "clearance-flown")
    assert prof["legendgroup"] == clear["legendgroup"] and clear["showlegend"] is False  # one legend entry toggles both
    d = np.array([v for v in prof["x"] if v is not None])
    np.testing.assert_allclose(d, along / 1000.0, atol=2e-4)  # km; x - 10 along the straight route
    np.testing.assert_allclose([v for v in clear["y"] if v is not None], [float(r["agl_m"]) for r in rows], atol=1e-2)


def test_view_verb_draws_a_flight_and_names_a_missing_one(make_scenario, tmp_path):
    from synthetic_flight import flight_along, write_flight

    s = load_scenario(scenario := walled_scenario(make_scenario))
    save_path(tmp_path / "p.json", W_OVER_WALL)
    P, seq, _, ground = flight_along(s, W_OVER_WALL)
    write_flight(tmp_path / "f", s, P, seq, ground)
    r = run_cli("view", str(scenario), str(tmp_path / "p.json"), "--flight", str(tmp_path / "f"))
    assert r.returncode == 0 and "1 flown track(s)" in r.stdout, r.stderr
    assert len(role(page_figures((tmp_path / "view.html").read_text())["scene3d"], "flown")) == 1
    r = run_cli("view", str(scenario), str(tmp_path / "p.json"), "--flight", str(tmp_path), "--out", str(tmp_path / "x.html"))
    assert r.returncode == 2 and "track.csv" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.html").exists()


def test_a_bad_track_csv_is_named_by_file_column_and_row(make_scenario, tmp_path):
    from gcs_planner.errors import InputError
    from gcs_planner.view.flight_trace import read_flight

    s = load_scenario(walled_scenario(make_scenario))
    (tmp_path / "track.csv").write_text("t_s,lat,lon,alt_amsl_m,agl_m,seq\n0,47.0,8.0,150,150,1\n1,47.0,eight,150,150,3\n")
    with pytest.raises(InputError, match=r"track\.csv: lon: row 3: not a number: 'eight'"):
        read_flight(tmp_path, s)
    (tmp_path / "track.csv").write_text("t_s,lat,lon,alt_amsl_m,seq\n")
    with pytest.raises(InputError, match=r"track\.csv: agl_m: column missing"):
        read_flight(tmp_path, s)


def test_page_json_turns_every_non_finite_number_into_null():
    """JSON has no NaN or inf: a plain-float row, numpy scalars, tuples, a row whose sum overflows
    and nested dicts all come out as JSON that a strict parser reads, gaps as null."""
    from gcs_planner.view.page import to_json

    value = [[1.0, float("nan"), 2.0], [1e308, 1e308], [np.float64(1.5), np.float64("inf")], (1.0, -float("inf")),
             {"a": [3.0, 4.5]}, np.array([[0.25, np.nan]]), [], "</script>"]
    text = to_json(value)
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in the page's JSON")) == [
        [1.0, None, 2.0], [1e308, 1e308], [1.5, None], [1.0, None], {"a": [3.0, 4.5]}, [[0.25, None]], [], "</script>"]
    assert "</" not in text


def test_pages_inline_the_vendored_plotly_js_bundle(tmp_path):
    """The page carries plotly.js's gl3d partial bundle of the stated version, whole, once; the
    browser tests (test_view_browser.py) show that it draws every trace type the pages use."""
    from gcs_planner.view.page import PLOTLY_JS_VERSION, Page, plotly_js

    js = plotly_js()
    assert js.startswith("/**\n* plotly.js (gl3d - minified) v" + PLOTLY_JS_VERSION + "\n")
    assert 1_000_000 < len(js) < 3_000_000
    Page("t").write(tmp_path / "p.html")
    assert (tmp_path / "p.html").read_text().count(js) == 1
