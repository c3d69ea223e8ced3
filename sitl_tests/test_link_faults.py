"""Uploads under loss, duplication, delay, reordering, NACKs and silence: identical or a clean
LinkError within the deadline, and never a half-replaced mission on the vehicle."""

from __future__ import annotations

import time

import pytest

from gcs_planner import mission as m
from gcs_planner.errors import LinkError, LinkTimeout, VehicleRejected
from gcs_planner.mavlink.link import ListLeftUnknown, MissionLink, compare_items
from gcs_planner.sim.vehicle import Faults, MockVehicle, VehicleConfig
from gcs_planner.mavlink.wire import mavlink

from .helpers import FAST, TRANSPORTS, plan_mission

pytestmark = pytest.mark.timeout(90)

PREVIOUS = plan_mission(3, start=(46.0, 7.0))


def upload_or_fail_cleanly(vehicle: MockVehicle, items, deadline_s: float) -> str | None:
    """Upload and read back; on LinkError the vehicle must still hold PREVIOUS or all of `items`."""
    try:
        with MissionLink(vehicle.url, **FAST) as link:
            link.upload(items, timeout=deadline_s)
            assert link.verify(items, timeout=deadline_s) == []
    except LinkError as exc:
        assert vehicle.mission() in (PREVIOUS, items), "a failed upload left a partial mission"
        return str(exc)
    assert compare_items(items, vehicle.mission(), skip_home=False) == []
    return None


@pytest.mark.parametrize("listen", TRANSPORTS)
@pytest.mark.parametrize("loss, seed", [(0.1, 1), (0.3, 3), (0.3, 4)])
def test_lossy_duplicating_link_ends_identical_or_fails_cleanly(listen, loss, seed):
    items = plan_mission(15)
    deadline_s = 20.0
    with MockVehicle(listen, faults=Faults.lossy(loss, dup=0.1, seed=seed)) as vehicle:
        vehicle.load(PREVIOUS)
        started = time.monotonic()
        failure = upload_or_fail_cleanly(vehicle, items, deadline_s=deadline_s)
        elapsed = time.monotonic() - started
    # upload and read-back each have the deadline; a failure must come by then, not hang
    assert elapsed < 2 * deadline_s + 5.0
    if loss <= 0.1:
        assert failure is None, f"a 15-item upload at {loss:.0%} loss must get through: {failure}"
    elif failure is not None:
        assert failure.startswith(("no ", "operation deadline passed")), failure


def test_delay_and_reordering_still_identical():
    items = plan_mission(15)
    faults = Faults(delay_s=0.01, reorder=0.3, dup_out=0.2, dup_in=0.2, seed=5)
    with MockVehicle(faults=faults) as vehicle:
        assert upload_or_fail_cleanly(vehicle, items, deadline_s=20) is None


@pytest.mark.parametrize("listen", TRANSPORTS)
def test_interrupted_upload_leaves_previous_mission_intact(listen):
    items = plan_mission(10)
    with MockVehicle(listen, faults=Faults(silent_after=5)) as vehicle:
        vehicle.load(PREVIOUS)
        with MissionLink(vehicle.url, **FAST) as link:
            with pytest.raises(ListLeftUnknown, match=r"^no request for mission item 6 after 10 retries.*; the "
                               r"vehicle's mission is now unknown: it had taken 5 of the 13 new items") as err:
                link.upload(items, timeout=10)
            assert isinstance(err.value.cause, LinkTimeout) and err.value.items_taken == 5
            # the link comes back: the vehicle must still fly the previous mission
            vehicle.silent = False
            vehicle.faults = Faults()
            assert link.download() == list(PREVIOUS)


def test_nack_is_named():
    with MockVehicle(faults=Faults(nack_seq=4, nack_result=mavlink.MAV_MISSION_DENIED)) as vehicle:
        vehicle.load(PREVIOUS)
        with MissionLink(vehicle.url, **FAST) as link, pytest.raises(ListLeftUnknown) as err:
            link.upload(plan_mission(6))
        refusal = err.value.cause  # item 4 refused, after items 0-3 were taken: the list is unknown
        assert isinstance(refusal, VehicleRejected) and refusal.result == mavlink.MAV_MISSION_DENIED
        assert refusal.result_name.startswith("MAV_MISSION_DENIED (")
        assert str(err.value).startswith("vehicle refused the mission upload: MAV_MISSION_DENIED")
        assert "it had taken 4 of the 9 new items" in str(err.value) and "gcs-planner download" in str(err.value)
        assert vehicle.mission() == PREVIOUS


def test_no_space_is_named():
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(capacity=5, uptime_at_start_s=600)) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        with pytest.raises(VehicleRejected, match="refused the fence upload: MAV_MISSION_NO_SPACE"):
            link.upload(plan_mission(6), m.MISSION_TYPE_FENCE)


def test_unsupported_frame_is_named():
    bad = (m.MissionItem(0, 21, m.CMD_NAV_WAYPOINT),)  # MAV_FRAME_LOCAL_FRD: not a mission frame here
    with MockVehicle() as vehicle, MissionLink(vehicle.url, **FAST) as link:
        with pytest.raises(LinkError, match="MAV_MISSION_UNSUPPORTED_FRAME"):
            link.upload(bad)


def test_operation_deadline_bounds_a_slow_vehicle():
    """A vehicle that answers, but slower than the deadline allows, ends in a LinkError."""
    with MockVehicle(faults=Faults(delay_s=0.03)) as vehicle:
        with MissionLink(vehicle.url, item_timeout=0.2, retries=3) as link:
            with pytest.raises(ListLeftUnknown, match="operation deadline passed while waiting for request for mission item") as err:
                link.upload(plan_mission(40), timeout=0.3)
            assert isinstance(err.value.cause, LinkTimeout)


def test_vehicle_abandons_an_upload_the_ground_walked_away_from():
    """A ground that sends COUNT and one item, then nothing: the vehicle re-requests, cancels,
    and still holds its previous mission."""
    from gcs_planner.mavlink.link import open_connection
    from gcs_planner.mavlink.protocol import send_item

    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(item_timeout=0.05, retries=2)) as vehicle:
        vehicle.load(PREVIOUS)
        conn = open_connection(vehicle.url)
        try:
            conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            conn.mav.mission_count_send(1, 1, 5, m.MISSION_TYPE_MISSION)
            first = conn.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=5)
            assert first is not None and first.seq == 0
            send_item(conn.mav, (1, 1), plan_mission(3)[0])
            requests = []
            while (msg := conn.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=5)):
                if msg.get_type() == "MISSION_ACK":
                    break
                requests.append(msg.seq)
        finally:
            conn.close()
    assert requests == [1, 1, 1]  # the request and two re-requests
    assert msg is not None and msg.type == mavlink.MAV_MISSION_OPERATION_CANCELLED
    assert vehicle.mission() == PREVIOUS


def test_vehicle_stops_by_itself_after_its_duration():
    vehicle = MockVehicle("udpin:127.0.0.1:0", VehicleConfig(duration=0.1)).start()
    vehicle.wait()
    vehicle.stop()
    with pytest.raises(LinkTimeout, match="no HEARTBEAT"):
        MissionLink(vehicle.url, connect_timeout=0.2)


def test_no_space_while_the_vehicle_boots_is_retried():
    """ArduPilot answers NO_SPACE while its storage comes up after boot (up to ~30 s on a loaded
    machine): within BOOT_GRACE_S of the vehicle's boot (its SYSTEM_TIME) the upload is retried."""
    items = plan_mission(6)
    config = VehicleConfig(autopilot="ardupilot", no_space_for_s=1.5)
    with MockVehicle("udpin:127.0.0.1:0", config) as vehicle, MissionLink(vehicle.url, **FAST) as link:
        link.upload(items)
        assert vehicle.received["MISSION_COUNT"] >= 2  # refused at least once, then taken
        assert link.verify(items) == []


def test_no_space_long_after_boot_is_a_mission_too_large_with_its_size():
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(capacity=5, uptime_at_start_s=600)) as vehicle, \
            MissionLink(vehicle.url, **FAST) as link:
        with pytest.raises(VehicleRejected, match=r"MAV_MISSION_NO_SPACE \(.*\): the mission is too large for the "
                           r"vehicle: 9 items$") as err:
            link.upload(plan_mission(6))
        assert err.value.result == mavlink.MAV_MISSION_NO_SPACE
        assert vehicle.received["MISSION_COUNT"] == 1  # booted 10 minutes ago: no retry


def test_no_space_retries_are_bounded_by_the_boot_window():
    """A vehicle 59 s after boot refusing for lack of room: retried until its uptime passes 60 s,
    then reported as too large."""
    with MockVehicle("udpin:127.0.0.1:0", VehicleConfig(capacity=5, uptime_at_start_s=59.0)) as vehicle, \
            MissionLink(vehicle.url, **FAST) as link:
        with pytest.raises(VehicleRejected, match="the mission is too large for the vehicle: 9 items"):
            link.upload(plan_mission(6))
        assert vehicle.received["MISSION_COUNT"] >= 2
        assert vehicle.uptime_s() >= 60.0
