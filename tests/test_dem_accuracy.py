"""The DEM's vertical accuracy joins the terrain clearance, once, for planning and every check.

A path held 40 m above flat ground (its least clearance, by hand: 40 m) passes a 30 m clearance
and fails it over a DEM whose heights may read 16 m high (SRTM's LE90): 30 + 16 = 46 m > 40 m.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from gcs_planner.api.scenarios import load_scenario as api_load_scenario
from gcs_planner.checks.mission import check_mission
from gcs_planner.checks.path import check_path
from gcs_planner.checks.profile import tightest_clearance
from gcs_planner.cli import main
from gcs_planner.cost.model import CostModel
from gcs_planner.errors import InputError
from gcs_planner.mission.build import path_to_mission
from gcs_planner.outputs.report import plan_report_markdown
from gcs_planner.world.loader import load_scenario

W = np.array([[10.0, 150.0, 40.0], [110.0, 150.0, 40.0], [210.0, 150.0, 40.0]])  # 40 m above flat ground
LEAST_M = 40.0


def with_accuracy(accuracy=None):
    def edit(d):
        d["limits"].update(h_min_m=35.0, terrain_clearance_m=30.0)
        d["route"] = {"start": [10.0, 150.0, 40.0], "goal": [210.0, 150.0, 40.0], "interior_waypoints": 1}
        d["geo"] = {"origin_lat": 47.0, "origin_lon": 8.0}
        if accuracy is not None:
            d["terrain"]["vertical_accuracy_m"] = accuracy
    return edit


@pytest.fixture
def files(make_scenario):
    return make_scenario(edit=with_accuracy()), make_scenario(edit=with_accuracy(16.0), name="srtm.toml")


def terrain_of(violations):
    return [(v.value, v.limit) for v in violations if v.kind == "terrain"]


def test_the_path_checks_hold_the_clearance_plus_the_accuracy(files):
    plain, srtm = (load_scenario(f) for f in files)
    assert terrain_of(check_path(plain, W)) == []
    assert terrain_of(check_path(srtm, W)) == [(pytest.approx(LEAST_M), 46.0)] * 2  # both legs
    assert srtm.limits.terrain_clearance_m == 46.0 and srtm.limits.stated_clearance_m == 30.0
    assert plain.limits.dem_accuracy_m == 0.0 and plain.limits.terrain_clearance_m == 30.0


def test_planning_sees_it_too(files):
    """The cost model's limit excess counts the 6 m below 46 m on each leg (none below 30 m)."""
    plain, srtm = (load_scenario(f) for f in files)
    assert float(CostModel.from_scenario(plain).evaluate(W).limit_excess) == 0.0
    assert float(CostModel.from_scenario(srtm).evaluate(W).limit_excess) == pytest.approx(2 * (46.0 - LEAST_M))


@pytest.mark.parametrize("frame", ["relative", "terrain"])
def test_the_mission_gate_holds_it(files, frame):
    plain, srtm = (load_scenario(f) for f in files)
    assert check_mission(path_to_mission(plain, W, alt_frame=frame), scenario=plain).passed
    found = terrain_of(check_mission(path_to_mission(srtm, W, alt_frame=frame), scenario=srtm).violations)
    assert found and all(v == pytest.approx(LEAST_M, abs=0.01) and limit == 46.0 for v, limit in found)


def test_the_api_and_cli_override_replace_the_files_accuracy(files, tmp_path, capsys):
    plain, srtm = files
    assert api_load_scenario(plain, dem_accuracy_m=16.0).limits.terrain_clearance_m == 46.0
    assert api_load_scenario(srtm, dem_accuracy_m=4.0).limits.terrain_clearance_m == 34.0  # GLO-30's figure replaces SRTM's
    with pytest.raises(InputError, match="dem_accuracy_m"):
        api_load_scenario(plain, dem_accuracy_m=float("nan"))
    path = tmp_path / "path.json"
    path.write_text(json.dumps({"waypoints": W.tolist()}))
    assert main(["check", str(plain), str(path)]) == 0
    assert main(["check", str(plain), str(path), "--dem-accuracy", "16"]) == 1
    assert "clearance 46 m" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["check", str(plain), str(path), "--dem-accuracy", "-1"])
    assert exit_.value.code == 2


def test_a_negative_accuracy_in_the_file_is_refused(make_scenario):
    with pytest.raises(InputError, match="terrain.vertical_accuracy_m: must not be negative"):
        load_scenario(make_scenario(edit=with_accuracy(-1.0)))


def test_the_report_shows_the_clearance_with_and_without_it(files):
    plain, srtm = (load_scenario(f) for f in files)
    assert set(tightest_clearance(plain, W)) == {"min_m", "leg", "distance_m", "limit_m"}  # as before
    t = tightest_clearance(srtm, W)
    assert (t["limit_m"], t["limit_without_accuracy_m"], t["dem_accuracy_m"]) == (46.0, 30.0, 16.0)
    assert t["min_m"] == pytest.approx(LEAST_M) and t["min_worst_case_m"] == pytest.approx(LEAST_M - 16.0)
    report = {"scenario": {}, "terrain_clearance": t, "cost": dict.fromkeys(("F1", "F2", "F3", "F4", "total"), 1.0)
              | {"feasible": True, "weights": [1, 1, 1, 1]}, "checks": {"passed": True, "violations": []},
              "algorithm": "x", "seed": 1, "settings": {}, "evaluations": 1, "mission": {"alt_frame": "relative", "finish": "land"},
              "timings_s": {"total": 1.0, "rrt_init": 0.0, "optimise": 1.0, "check": 0.0}, "waypoints": W.tolist()}
    report["scenario"] = {"name": "n", "file": "f", "terrain": "t", "frame": "metric", "sampling": "bilinear",
                          "smoothness": "spso", "georeference": None}
    text = plan_report_markdown(report)
    assert "limit 46 m = 30 m clearance + 16 m DEM vertical accuracy; 24.0 m above the ground" in text


def test_the_view_shows_both_limits(files, tmp_path):
    from gcs_planner.view.plan_page import view_of_path, write_plan_view

    plain, srtm = (load_scenario(f) for f in files)
    write_plan_view(tmp_path / "srtm.html", view_of_path(srtm, W))
    page = (tmp_path / "srtm.html").read_text()
    assert "limit 46 m = 30 m + 16 m DEM accuracy" in page  # the facts line
    assert "clearance 30 m without the DEM accuracy" in page and '"clearance-stated"' in page  # the profile's second line
    write_plan_view(tmp_path / "plain.html", view_of_path(plain, W))
    assert "DEM accuracy" not in (tmp_path / "plain.html").read_text()


def test_upload_refuses_the_flag_without_a_scenario(files, tmp_path, capsys):
    from gcs_planner.mission import write_mission

    plain = load_scenario(files[0])
    write_mission(tmp_path / "m.waypoints", path_to_mission(plain, W))
    assert main(["upload", str(tmp_path / "m.waypoints"), "--connect", "udpout:127.0.0.1:9", "--dem-accuracy", "16"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--dem-accuracy: needs --scenario or --fence: the DEM accuracy is a margin" in err[0]
