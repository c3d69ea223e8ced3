"""MAVLink 2 signing: accepted with the right key, refused without one or with a wrong one."""

from __future__ import annotations

import pytest

from gcs_planner.errors import InputError, LinkError, SigningFailure
from gcs_planner.mavlink.link import MissionLink
from gcs_planner.mavlink.signing import load_signing_key
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig

from .helpers import FAST, TRANSPORTS, plan_mission

pytestmark = pytest.mark.timeout(60)

KEY = bytes(range(32))
WRONG = bytes(range(1, 33))
PREVIOUS = plan_mission(2, start=(46.0, 7.0))


@pytest.mark.parametrize("listen", TRANSPORTS)
def test_right_key_uploads_and_verifies(listen):
    items = plan_mission(8)
    with MockVehicle(listen, VehicleConfig(signing_key=KEY)) as vehicle:
        with MissionLink(vehicle.url, signing_key=KEY, **FAST) as link:
            link.upload(items)
            assert link.verify(items) == []
        assert vehicle.mission() == items and vehicle.rejected_signatures == 0


def test_unsigned_ground_is_refused():
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(signing_key=KEY)) as vehicle:
        vehicle.load(PREVIOUS)
        with MissionLink(vehicle.url, item_timeout=0.05, retries=2, connect_timeout=5) as link:
            with pytest.raises(LinkError, match="the vehicle answered nothing .*give its signing key"):
                link.upload(plan_mission(3))
        assert vehicle.mission() == PREVIOUS
        assert vehicle.rejected_signatures > 0


def test_wrong_key_is_refused_both_ways():
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(signing_key=KEY)) as vehicle:
        vehicle.load(PREVIOUS)
        with pytest.raises(SigningFailure, match=r"no HEARTBEAT .* packets had an invalid signature \(wrong signing key\?\)"):
            MissionLink(vehicle.url, signing_key=WRONG, connect_timeout=0.5)
        assert vehicle.mission() == PREVIOUS
        assert vehicle.rejected_signatures > 0


def test_key_files_raw_hex_and_bad(tmp_path):
    (tmp_path / "raw").write_bytes(KEY)
    (tmp_path / "hex").write_text(KEY.hex().upper() + "\n")
    (tmp_path / "short").write_text("abcd")
    assert load_signing_key(tmp_path / "raw") == KEY
    assert load_signing_key(tmp_path / "hex") == KEY
    with pytest.raises(InputError, match="must be 32 raw bytes or 64 hex characters, got 4 hex characters"):
        load_signing_key(tmp_path / "short")
    with pytest.raises(InputError, match="cannot read signing key"):
        load_signing_key(tmp_path / "missing")
