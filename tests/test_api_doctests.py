"""The examples in the public API's docstrings run, and print what they say (doctest); the
python blocks of docs/api.md run (README's has its own test, with a vehicle to talk to)."""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest

MODULES = ["gcs_planner", "gcs_planner.api.scenarios", "gcs_planner.api.planner", "gcs_planner.api.checking",
           "gcs_planner.api.gate", "gcs_planner.api.vehicle", "gcs_planner.api.flight", "gcs_planner.world.scenario"]
pytestmark = pytest.mark.timeout(300)


@pytest.mark.parametrize("name", MODULES)
def test_the_docstring_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS, report=True)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {name} failed (printed above)"


def test_the_api_page_examples_run(tmp_path, monkeypatch):
    page = (Path(__file__).resolve().parents[1] / "docs" / "api.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^```python\n(.*?)^```$", page, flags=re.S | re.M)
    assert blocks
    monkeypatch.chdir(tmp_path)
    for k, block in enumerate(blocks):
        exec(compile(block, f"docs/api.md, python block {k + 1}", "exec"), {})
