"""Test hygiene and the ArduPilot SITL fixture.

Every integration test checks that no mocked-vehicle thread is left running. `ardupilot` starts
real ArduPilot SITL processes from ../shared/sitl/ (skipping, saying so, where it is absent) and
stops each by its PID when the test ends, passed, failed or interrupted (`ardupilot_sitl`).
With GCS_REQUIRE_SITL=1 (as .ci/run sets) an absent SITL fails those tests instead. Flights that
take minutes carry the `sitl_flight` marker: `pytest -m sitl_flight` runs them alone,
`-m "not sitl_flight"` everything else.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import Callable

import pytest

from .ardupilot_sitl import DEFAULT_SPEEDUP, Sitl, sitl_missing_reason, start_sitl


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "sitl_flight: a flight on ArduPilot SITL (minutes of wall time)")


@pytest.fixture(autouse=True)
def no_leftover_vehicles():
    yield
    alive = [t.name for t in threading.enumerate() if t.name == "mock-vehicle" and t.is_alive()]
    assert not alive, f"mocked vehicle threads left running: {alive}"


@pytest.fixture
def ardupilot(tmp_path: Path) -> Callable[..., Sitl]:
    """`ardupilot(kind, home)` starts SITL ("copter" or "plane") at home (lat, lon, AMSL, heading)
    in its own folder under this test's tmp_path and on its own instance; all are stopped after."""
    started: list[Sitl] = []

    def start(kind: str = "copter", home: tuple[float, float, float, float] = (-35.3632621, 149.1652374, 584.09, 0),
              *, speedup: float = DEFAULT_SPEEDUP, params: dict[str, float] | None = None) -> Sitl:
        reason = sitl_missing_reason(kind)
        if reason is not None:
            if os.environ.get("GCS_REQUIRE_SITL") == "1":  # CI (.ci/run): SITL must be there
                pytest.fail(reason)
            pytest.skip(reason)
        sitl = start_sitl(kind, home, tmp_path / f"sitl-{kind}-{len(started)}", speedup=speedup, params=params)
        started.append(sitl)
        return sitl

    try:
        yield start
    finally:
        for sitl in started:
            sitl.stop()
