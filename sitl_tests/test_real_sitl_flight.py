"""The flight test against a real ArduPilot SITL named by GCS_SITL_URL (skipped without it).

Start SITL at the test mission's home, e.g.
`sim_vehicle.py -v ArduCopter -l -35.3632621,149.1652374,584,0` (CMAC, SITL's default), then
`GCS_SITL_URL=tcp:127.0.0.1:5760 python -m pytest sitl_tests/test_real_sitl_flight.py`. The
test sets SIM_SPEEDUP 10, uploads a 5-leg mission, starts it (GUIDED, arm, AUTO,
MISSION_START) and follows it to the landing, as `gcs-planner fly --arm` does.
"""

from __future__ import annotations

import os
import time

import pytest

from gcs_planner.errors import VehicleRejected
from gcs_planner.mavlink.flight import FlightLink, FlightRecord
from gcs_planner.outputs.flight_report import flight_report

from .test_flight import line_mission

URL = os.environ.get("GCS_SITL_URL")
pytestmark = [pytest.mark.timeout(600),
              pytest.mark.skipif(not URL, reason="GCS_SITL_URL is not set (e.g. tcp:127.0.0.1:5760 for ArduPilot SITL)")]
CMAC = (-35.3632621, 149.1652374)


def test_fly_a_mission_on_real_sitl(tmp_path):
    items = line_mission(5, lat0=CMAC[0], lon0=CMAC[1])
    with FlightLink(URL, connect_timeout=30, tlog=tmp_path / "flight.tlog") as link:
        assert not link.is_armed()
        link.set_sim_speedup(10)
        link.upload(items)
        assert link.verify(items) == []
        # SITL needs its EKF and GPS before it arms: retry the ground start for up to a minute
        end = time.monotonic() + 60
        while True:
            try:
                link.start_mission()
                break
            except VehicleRejected:  # PreArm: ... while SITL initialises
                if time.monotonic() > end:
                    raise
                time.sleep(2)
        record = FlightRecord(items)
        for _ in link.follow(record, deadline=time.monotonic() + 400):
            pass
    report = flight_report(record)
    assert report["outcome"] == "landed", report
    assert report["all_reached_in_order"] and report["waypoints_reached"] == "7/7"
    assert all(g["cross_track_max_m"] <= 10 for g in report["legs"] if "cross_track_max_m" in g)
