"""The examples in the public API's docstrings run, and print what they say (doctest)."""

from __future__ import annotations

import doctest
import importlib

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
