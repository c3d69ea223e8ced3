"""A wheel install plans from an empty folder: the installed package, not the checkout, finds its
default scenario and DEM (issue 11: `…/site-packages/missions/default.toml: no such scenario file`)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _run(*args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=240, **kwargs)


@pytest.mark.timeout(300)
def test_wheel_installed_package_plans_the_default_from_an_empty_folder(tmp_path):
    pytest.importorskip("setuptools", minversion="68")
    src = tmp_path / "src"  # build from a copy: setuptools writes build/ beside the sources
    shutil.copytree(REPO / "gcs_planner", src / "gcs_planner", ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    wheels = tmp_path / "wheels"
    built = _run(sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", wheels, src)
    assert built.returncode == 0, built.stderr
    (wheel,) = wheels.glob("gcs_planner-*.whl")
    site = tmp_path / "site"
    installed = _run(sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", site, wheel)
    assert installed.returncode == 0, installed.stderr

    empty = tmp_path / "empty"
    empty.mkdir()
    # the installed package first; its dependencies from this interpreter's environment
    # (numpy kernel: a fresh install would spend ~15 s compiling the numba one, which other tests cover)
    env = {**os.environ, "PYTHONPATH": str(site), "GCS_PLANNER_KERNEL": "numpy"}
    where = _run(sys.executable, "-c", "import gcs_planner; print(gcs_planner.__file__)", cwd=empty, env=env)
    assert Path(where.stdout.strip()).is_relative_to(site), where
    listing = _run(site / "bin" / "gcs-planner", "scenarios", cwd=empty, env=env)
    assert listing.returncode == 0 and "default (default)" in listing.stdout and str(site) in listing.stdout, listing
    plan = _run(site / "bin" / "gcs-planner", "--quiet", "plan", "--out", "out", "--pop", "20", "--iters", "4", "--force",
                cwd=empty, env=env)
    assert plan.returncode in (0, 1), plan.stderr  # 1: the tiny budget may break a limit; --force writes anyway
    assert {"mission.plan", "mission.waypoints", "path.json"} <= {p.name for p in (empty / "out").iterdir()}
