"""README.md's "Python API" block runs exactly as written: the shipped default planned,
checked, written to a plan folder and uploaded with verify to a mocked vehicle listening where
the block says (`udpin:127.0.0.1:14550`, as `gcs-planner mock-vehicle --listen` would)."""

from __future__ import annotations

import contextlib
import io
import re
import warnings
from pathlib import Path

import pytest

from gcs_planner.mission.files import read_mission
from gcs_planner.mission.items import MISSION_TYPE_FENCE
from gcs_planner.sim.vehicle import MockVehicle

README = Path(__file__).resolve().parents[1] / "README.md"
PORT = 14550
pytestmark = pytest.mark.timeout(300)


def python_api_block() -> str:
    """The one ```python block of the README's "## Python API" section."""
    text = README.read_text(encoding="utf-8")
    section = text.split("\n## Python API\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"^```python\n(.*?)^```$", section, flags=re.S | re.M)
    assert len(blocks) == 1, "the section holds exactly one python block"
    return blocks[0]


def start_vehicle() -> tuple[MockVehicle, str]:
    """The mocked vehicle on the README's port; if that port is taken on this machine, on a free
    one, and the block's URL changed to it (said as a warning)."""
    try:
        return MockVehicle(f"udpin:127.0.0.1:{PORT}"), f"udpout:127.0.0.1:{PORT}"  # binds here, runs in `with`
    except OSError as exc:
        vehicle = MockVehicle("udpin:127.0.0.1:0")
        warnings.warn(f"port {PORT} is taken ({exc}): the README block runs against port {vehicle.port} instead")
        return vehicle, f"udpout:127.0.0.1:{vehicle.port}"


def test_the_readme_python_block_runs_as_written(tmp_path, monkeypatch):
    block = python_api_block()
    assert "subprocess" not in block and "gcs-planner " not in block.replace("# ", "")  # no CLI in it
    assert f'gp.connect("udpout:127.0.0.1:{PORT}")' in block
    monkeypatch.chdir(tmp_path)  # the block writes out/default relative to where it runs
    vehicle, url = start_vehicle()
    out = io.StringIO()
    with vehicle, contextlib.redirect_stdout(out):
        exec(compile(block.replace(f"udpout:127.0.0.1:{PORT}", url), "README.md (Python API)", "exec"), {})
        held, held_fence = vehicle.mission(), vehicle.mission(MISSION_TYPE_FENCE)
    printed = out.getvalue().splitlines()
    # the plan folder the block wrote, and what the vehicle now holds: that folder's mission, its fence
    written = read_mission(tmp_path / "out" / "default")
    for name in ("mission.waypoints", "mission.plan", "mission.geojson", "path.json", "report.json", "view.html"):
        assert (tmp_path / "out" / "default" / name).is_file(), name
    assert [(it.command, it.x, it.y) for it in held[1:]] == [(it.command, it.x, it.y) for it in written.items[1:]]
    assert len(held_fence) == len(written.fence) == 4  # the default scenario's four threat cylinders
    assert printed[0].startswith("Jacksboro fault survey: total ") and printed[0].endswith("passes every hard limit: True")
    assert printed[1] == f"uploaded {{'mission': {len(written.items)}, 'fence': 4}} to system 1, verified: True"
