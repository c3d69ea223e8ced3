"""A wheel install plans from an empty folder: the installed package, not the checkout, finds its
default scenario and DEM (issue 11: `…/site-packages/missions/default.toml: no such scenario file`);
and its uninstall leaves nothing behind, numba's cache included (issue 20)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _run(*args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=400, **kwargs)


def build_wheel(tmp_path: Path) -> Path:
    """The package's wheel, built (without network) from a copy of the sources."""
    pytest.importorskip("setuptools", minversion="68")
    src = tmp_path / "src"  # build from a copy: setuptools writes build/ beside the sources
    shutil.copytree(REPO / "gcs_planner", src / "gcs_planner", ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    wheels = tmp_path / "wheels"
    built = _run(sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", wheels, src)
    assert built.returncode == 0, built.stderr
    (wheel,) = wheels.glob("gcs_planner-*.whl")
    return wheel


@pytest.mark.timeout(300)
def test_wheel_installed_package_plans_the_default_from_an_empty_folder(tmp_path):
    wheel = build_wheel(tmp_path)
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


@pytest.mark.timeout(600)
def test_uninstall_leaves_nothing_behind_after_a_numba_plan(tmp_path):
    """`pip install .`, a plan with the numba kernel, `pip uninstall`: nothing of the package stays.
    
    Issue 20: the first `plan` of a wheel install wrote numba's cache (`*.nbi`, `*.nbc`) into
    `site-packages/gcs_planner/cost/__pycache__/`; pip's uninstall does not know those files, so a
    bare `site-packages/gcs_planner/` stayed behind and, as a namespace package, shadowed a later
    editable install in subprocesses. numba's cache now goes to the user's cache directory
    (`$XDG_CACHE_HOME` or `~/.cache`, `gcs-planner/numba`), or to `NUMBA_CACHE_DIR` when set."""
    pytest.importorskip("numba")
    wheel = build_wheel(tmp_path)
    venv = tmp_path / "venv"
    assert _run(sys.executable, "-m", "venv", "--without-pip", venv).returncode == 0
    python = venv / "bin" / "python"
    site = Path(_run(python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip())
    site.mkdir(parents=True, exist_ok=True)
    home, empty = tmp_path / "home", tmp_path / "empty"
    empty.mkdir()
    # the new venv's interpreter, with this environment's packages (pip, numba, ...) behind its own
    (site / "test-dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME", "PYTHONPATH")}
    env.update(HOME=str(home), GCS_PLANNER_KERNEL="numba")
    pip = [python, "-m", "pip", "--disable-pip-version-check"]
    installed = _run(*pip, "install", "--no-deps", "-q", wheel, cwd=empty, env=env)
    assert installed.returncode == 0, installed.stderr
    assert (site / "gcs_planner" / "__init__.py").is_file()
    where = _run(python, "-c", "import gcs_planner; print(gcs_planner.__file__)", cwd=empty, env=env)
    assert Path(where.stdout.strip()).is_relative_to(site), where
    plan = _run(python, "-m", "gcs_planner", "--quiet", "plan", "--out", "out", "--pop", "20", "--iters", "4",
                "--force", cwd=empty, env=env)
    assert plan.returncode in (0, 1), plan.stderr  # 1: the tiny budget may break a limit; --force writes anyway
    cache = home / ".cache" / "gcs-planner" / "numba"
    assert list(cache.rglob("*.nbi")), f"numba wrote no cache into {cache}"
    assert not list(site.rglob("*.nbi")) and not list(site.rglob("*.nbc"))

    removed = _run(*pip, "uninstall", "-y", "-q", "gcs-planner", cwd=empty, env=env)
    assert removed.returncode == 0, removed.stderr
    assert not (site / "gcs_planner").exists(), sorted(str(p) for p in (site / "gcs_planner").rglob("*"))
