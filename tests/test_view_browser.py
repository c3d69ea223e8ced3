"""The HTML views in a real headless Chromium, opened from file://, as an operator would open them.

One browser session for the module (starting Chromium costs ~1 s; each page ~1-5 s with
software WebGL on two shared cores). Every wait is bounded (`open_page`'s timeout, and
pytest-timeout per test). Screenshots are kept in test-artifacts/ (git-ignored) for a person to
look at. Skipped, with the reason, where Chromium or chromedriver is not installed; CI installs
both (.ci/run).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest

import browser
from gcs_planner.mission import read_mission
from gcs_planner.mission.pathfile import save_path
from gcs_planner.data import scenario_path
from gcs_planner.world.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]
ARTIFACTS = Path(os.environ.get("GCS_TEST_ARTIFACTS", REPO / "test-artifacts"))
PAGE_TIMEOUT_S = 90.0

pytestmark = [pytest.mark.timeout(240)]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args], capture_output=True, text=True,
                          timeout=300)


@pytest.fixture(scope="module")
def chromium():
    if importlib.util.find_spec("selenium") is None:
        pytest.skip("selenium is not installed (pip install -e '.[test]')")
    if browser.find_chromium() is None:
        pytest.skip("no Chromium here: install Debian's chromium and chromium-driver (CI does, in .ci/run)")
    d = browser.start_browser(width=1400, height=1000, page_load_timeout_s=PAGE_TIMEOUT_S)
    try:
        yield d
    finally:
        d.quit()


def assert_offline_and_clean(loaded: browser.Loaded) -> None:
    """No console error, and every request the page made stayed on this disk (the page itself, data: URIs)."""
    errors = [e["message"] for e in loaded.console if e.get("level") == "SEVERE"]
    assert errors == [], errors
    assert loaded.url in loaded.requests
    leaving = [u for u in loaded.requests if urlparse(u).scheme not in ("file", "data", "blob")]
    assert leaving == [], leaving


def keep_screenshot(d, element_id: str, name: str) -> bytes:
    from selenium.webdriver.common.by import By

    el = d.find_element(By.ID, element_id)
    d.execute_script("arguments[0].scrollIntoView();", el)
    png = el.screenshot_as_png
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    (ARTIFACTS / name).write_bytes(png)
    return png


def assert_not_blank(png: bytes) -> None:
    # a white or single-colour picture has variance ~0; terrain, threats and a route give far more
    assert browser.screenshot_variance(png) > 1e-3


@pytest.fixture(scope="module")
def forced_plan(tmp_path_factory) -> Path:
    """A small-budget default plan, --force'd so its files exist whether or not it passes."""
    out = tmp_path_factory.mktemp("view") / "default"
    r = run_cli("plan", "--pop", "40", "--iters", "15", "--out", str(out), "--force")
    assert r.returncode in (0, 1), r.stderr
    return out


def test_plan_page_in_chromium(chromium, forced_plan):
    loaded = browser.open_page(chromium, forced_plan / "view.html", timeout_s=PAGE_TIMEOUT_S)
    assert_offline_and_clean(loaded)
    report = json.loads((forced_plan / "report.json").read_text())
    W = np.array(json.loads((forced_plan / "path.json").read_text())["waypoints"])
    s = load_scenario(scenario_path(None))

    # the route: one vertex per mission waypoint, at path.json's x, y and at its h over the DEM
    (route,) = browser.traces(loaded, "scene3d", "path")
    waypoints = read_mission(forced_plan).items[2:-1]  # after home and takeoff, before the landing
    assert {it.command for it in waypoints} == {16}  # NAV_WAYPOINT
    assert len(route["x"]) == len(W) == len(waypoints)
    np.testing.assert_allclose(np.column_stack([route["x"], route["y"]]), W[:, :2], atol=1e-3)
    np.testing.assert_allclose(route["z"], W[:, 2] + s.terrain.height(W[:, 0], W[:, 1], "bilinear"), atol=1e-3)
    for j, it in enumerate(waypoints):  # the hover names the mission item and its position as written
        assert f"mission seq {it.seq}" in route["hovertext"][j] and f"lat {it.x / 1e7:.7f}" in route["hovertext"][j]

    assert len(browser.traces(loaded, "scene3d", "threat")) == len(s.threats) == 4
    (tight,) = browser.traces(loaded, "profile", "min-clearance")
    assert tight["y"][0] == pytest.approx(report["terrain_clearance"]["min_m"], abs=1e-3)
    clearance = browser.traces(loaded, "profile", "clearance")[0]["y"]
    assert min(clearance) == pytest.approx(report["terrain_clearance"]["min_m"], abs=1e-3)

    # violations: listed one by one, and the red traces exist exactly when a leg breaks a limit
    listed = chromium.execute_script("return document.querySelectorAll('#violations li').length;")
    assert listed == len(report["checks"]["violations"])
    leg_broken = any(v["where"].startswith("leg") for v in report["checks"]["violations"])
    assert bool(browser.traces(loaded, "scene3d", "violations")) == leg_broken
    assert bool(browser.traces(loaded, "profile", "profile-violations")) == leg_broken

    # the vertical-exaggeration control rescales z only
    base = chromium.execute_script("var a = document.getElementById('scene3d').layout.scene.aspectratio;"
                                   "var ve = document.getElementById('ve'); var f0 = Number(ve.value);"
                                   "ve.value = 1; ve.dispatchEvent(new Event('input'));"
                                   "var b = document.getElementById('scene3d').layout.scene.aspectratio;"
                                   "return [a.x, a.z, f0, b.x, b.z];")
    assert base[3] == pytest.approx(base[0]) and base[4] == pytest.approx(base[1] / base[2])
    assert_not_blank(keep_screenshot(chromium, "scene3d", "plan_scene3d.png"))
    assert_not_blank(keep_screenshot(chromium, "profile", "plan_profile.png"))


def test_violations_are_red_on_both_panels(chromium, make_scenario, tmp_path):
    """A path over a wall it cannot clear: the terrain violation is listed and drawn red in 3-D and profile."""
    terrain = np.zeros((301, 301))
    terrain[:, 150] = 80.0

    def edit(d):
        d["route"] = {"start": [10.0, 150.0, 150.0], "goal": [290.0, 150.0, 150.0], "interior_waypoints": 1}
        d["limits"]["terrain_clearance_m"] = 100.0
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}

    scenario = make_scenario(terrain=terrain, edit=edit)
    save_path(tmp_path / "p.json", np.array([[10.0, 150.0, 150.0], [200.0, 150.0, 150.0], [290.0, 150.0, 150.0]]))
    assert run_cli("view", str(scenario), str(tmp_path / "p.json")).returncode == 0
    loaded = browser.open_page(chromium, tmp_path / "view.html", timeout_s=PAGE_TIMEOUT_S)
    assert_offline_and_clean(loaded)
    (red3d,) = browser.traces(loaded, "scene3d", "violations")
    assert red3d["x"][:2] == [10.0, 200.0]  # leg 0, which crosses the wall
    red_profile = browser.traces(loaded, "profile", "profile-violations")
    assert len(red_profile) == 2 and all(t["y"][0] is not None for t in red_profile)
    text = chromium.execute_script("return document.getElementById('violations').innerText;")
    assert "leg 0 (waypoints 0-1) comes within 70.0 m of the terrain" in text
    assert_not_blank(keep_screenshot(chromium, "profile", "violation_profile.png"))


@pytest.fixture(scope="module")
def maps_index(tmp_path_factory) -> Path:
    dem = REPO.parent / "shared" / "dem" / "ChrismasTerrain.tif"
    if not dem.is_file():
        pytest.skip(f"the paper's DEM is not at {dem}")
    out = tmp_path_factory.mktemp("maps") / "maps"
    r = run_cli("bench", "maps", "--runs", "2", "--pop", "16", "--iters", "4", "--maps", "2", "--algos", "ga,rwoa",
                "--dem", str(dem), "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out


def test_bench_maps_index_in_chromium(chromium, maps_index):
    loaded = browser.open_page(chromium, maps_index / "index.html", timeout_s=PAGE_TIMEOUT_S)
    assert_offline_and_clean(loaded)
    best = json.loads((maps_index / "best_paths.json").read_text())["Map2"]
    assert best, "no feasible best path to draw"
    s = load_scenario(REPO / "missions/paper/map2.toml", dem=REPO.parent / "shared/dem/ChrismasTerrain.tif")
    routes = {t["meta"]["algorithm"]: t for t in browser.traces(loaded, "scene-Map2", "path")}
    assert set(routes) == set(best)
    for label, W in best.items():
        W = np.array(W)
        assert len(routes[label]["x"]) == len(W) == s.n_waypoints + 2
        np.testing.assert_allclose(np.column_stack([routes[label]["x"], routes[label]["y"]]), W[:, :2], atol=1e-3)
    assert len(browser.traces(loaded, "scene-Map2", "threat")) == len(s.threats)
    curves = browser.traces(loaded, "convergence-Map2", "convergence")
    assert [c["meta"]["label"] for c in curves] == ["GA", "R*WOA"] and all(len(c["y"]) == 5 for c in curves)
    rows = chromium.execute_script("return document.querySelectorAll('table.tbl tr').length;")
    table = (maps_index / "table5.md").read_text().strip().splitlines()
    assert rows == len(table) - 1  # every row of table5.md but its |---| rule
    assert_not_blank(keep_screenshot(chromium, "scene-Map2", "maps_scene_Map2.png"))


def test_plan_page_with_a_flown_track_in_chromium(chromium, forced_plan, tmp_path):
    """`view PLAN_DIR --flight DIR`: the page renders clean, with one more 3-D trace and two more profile
    traces (flown altitude, flown clearance), the 3-D one holding every track.csv sample."""
    import csv

    from synthetic_flight import flight_along, write_flight
    from test_view import page_figures

    s = load_scenario(scenario_path(None))
    W = np.array(json.loads((forced_plan / "path.json").read_text())["waypoints"])
    P, seq, _, ground = flight_along(s, W, offset_m=4.0, step_m=50.0)
    write_flight(tmp_path / "flight", s, P, seq, ground)
    r = run_cli("view", str(forced_plan), "--flight", str(tmp_path / "flight"), "--out", str(tmp_path / "view.html"))
    assert r.returncode == 0, r.stderr
    plain = page_figures((forced_plan / "view.html").read_text())  # the page without the flight, as embedded
    loaded = browser.open_page(chromium, tmp_path / "view.html", timeout_s=PAGE_TIMEOUT_S)
    assert_offline_and_clean(loaded)
    assert len(loaded.figures["scene3d"]) == len(plain["scene3d"]["data"]) + 1
    assert len(loaded.figures["profile"]) == len(plain["profile"]["data"]) + 2
    (flown,) = browser.traces(loaded, "scene3d", "flown")
    rows = list(csv.DictReader(open(tmp_path / "flight" / "track.csv")))
    assert len(flown["x"]) == len(rows)
    np.testing.assert_allclose(flown["z"], [float(r["alt_amsl_m"]) for r in rows], atol=1e-3)
    assert_not_blank(keep_screenshot(chromium, "scene3d", "flown_scene3d.png"))
