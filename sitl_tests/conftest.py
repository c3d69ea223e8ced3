"""Test hygiene: every integration test checks that no mocked-vehicle thread is left running."""

from __future__ import annotations

import threading

import pytest


@pytest.fixture(autouse=True)

def no_leftover_vehicles():
    yield
    alive = [t.name for t in threading.enumerate() if t.name == "mock-vehicle" and t.is_alive()]
    assert not alive, f"mocked vehicle threads left running: {alive}"
