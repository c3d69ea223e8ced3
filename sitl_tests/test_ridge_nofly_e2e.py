"""The shipped WGS84 scenario with a GeoJSON no-fly polygon, end to end as an operator runs it:
plan -> mission files -> upload to the mocked vehicle -> download -> the same mission, fence included."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from gcs_planner import mission as m
from gcs_planner.mavlink.link import compare_items
from gcs_planner.sim.vehicle import MockVehicle

pytestmark = pytest.mark.timeout(180)
FAST = ["--item-timeout", "0.05", "--retries", "10"]


def run(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args], capture_output=True, text=True,
                          timeout=150, cwd=cwd)


def test_ridge_nofly_plans_uploads_and_downloads_the_same_mission(tmp_path):
    out = tmp_path / "out"
    plan = run("plan", "ridge_nofly", "--out", str(out), "--json", cwd=tmp_path)  # the scenario's own budget
    assert plan.returncode == 0, plan.stderr  # every hard limit holds, the polygon's included
    assert json.loads(plan.stdout)["scenario"]
    planned = m.read_mission(out)
    polygon = [it for it in planned.fence if it.command == m.CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION]
    assert len(polygon) == 5 and {it.param1 for it in polygon} == {5.0}
    with MockVehicle() as vehicle:
        up = run("upload", str(out), "--connect", vehicle.url, "--verify", *FAST)
        assert up.returncode == 0, up.stderr
        back = tmp_path / "back.plan"
        down = run("download", "--connect", vehicle.url, "--out", str(back), *FAST)
        assert down.returncode == 0, down.stderr
    got = m.read_mission(back)  # equal to the wire's precision (MAVLink's z and params are float32)
    assert compare_items(planned.items, got.items) == [] and compare_items(planned.fence, got.fence) == []
    assert len(got.items) == len(planned.items) and len(got.fence) == len(planned.fence)
