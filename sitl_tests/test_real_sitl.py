"""Upload and verify against a real SITL autopilot named by GCS_SITL_URL (ArduPilot or PX4).

For example, with ArduPilot: `sim_vehicle.py -v ArduCopter` then
`GCS_SITL_URL=tcp:127.0.0.1:5760 python -m pytest sitl_tests/test_real_sitl.py`; PX4 SITL:
`GCS_SITL_URL=udpin:0.0.0.0:14540`. Without the variable the test is skipped.
"""

from __future__ import annotations

import os

import pytest

from gcs_planner import mission as m
from gcs_planner.mavlink.link import MissionLink

from .helpers import fence_circles, plan_mission

URL = os.environ.get("GCS_SITL_URL")
pytestmark = [pytest.mark.timeout(120),
              pytest.mark.skipif(not URL, reason="GCS_SITL_URL is not set (e.g. tcp:127.0.0.1:5760 for ArduPilot SITL)")]

CMAC = (-35.3632621, 149.1652374)  # ArduPilot SITL's default home


def test_upload_and_verify_on_real_sitl():
    items = plan_mission(10, start=CMAC)
    fence = tuple(m.MissionItem.at(f.seq, f.command, CMAC[0] + 0.001 * (f.seq + 1), CMAC[1], 0.0,
                                   frame=f.frame, params=f.params, mission_type=f.mission_type)
                  for f in fence_circles())
    with MissionLink(URL, connect_timeout=30) as link:
        link.upload(items)
        assert link.verify(items) == []
        link.upload(fence, m.MISSION_TYPE_FENCE)
        assert link.verify(fence, m.MISSION_TYPE_FENCE) == []
        link.set_current(2)
        link.clear(m.MISSION_TYPE_FENCE)
        assert link.download(m.MISSION_TYPE_FENCE) == []
