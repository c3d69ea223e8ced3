"""Files and wire against their other readers: pymavlink's `mavwp` both ways (NaN yaw included),
the deprecated *_INT frame numbers accepted on reading but never written, and the MAVLink
message conversions (`mavlink.protocol`) against pymavlink's own encoder and decoder."""

from __future__ import annotations

import math

import pytest

from gcs_planner import mission as m
from gcs_planner.mavlink import protocol
from gcs_planner.mavlink.wire import mavlink

NAN = math.nan


def nav_mission() -> m.Mission:
    at = m.MissionItem.at
    return m.Mission((m.home_item(47.3977419, 8.5455938, 488.25),
                      at(1, 22, 47.3977419, 8.5455938, 30.0, params=(0.0, 0.0, 0.0, NAN)),
                      at(2, 16, 47.3980001, 8.5460009, 40.5, params=(0.0, 0.0, 0.0, NAN)),
                      at(3, 16, 47.3981235, 8.5459243, 41.0, params=(1.0, 2.0, 0.0, 90.0), frame=10),
                      at(4, 21, 47.3982469, 8.5458477, 0.0, params=(0.0, 0.0, 0.0, NAN)),
                      m.MissionItem(5, m.FRAME_MISSION, m.CMD_NAV_RETURN_TO_LAUNCH)))


def test_frames_are_0_3_10_in_every_writer(tmp_path):
    mission = nav_mission()
    lines = m.waypoints_text(mission.items).splitlines()[1:]
    assert [line.split("\t")[2] for line in lines] == ["0", "3", "3", "10", "3", "2"]
    assert [line.split("\t")[7] for line in lines] == ["0.0", "NaN", "NaN", "90.0", "NaN", "0.0"]
    plan = m.plan_dict(mission)["mission"]["items"]
    assert [it["frame"] for it in plan] == [3, 3, 10, 3, 2]
    assert [it["params"][3] for it in plan] == [None, None, 90.0, None, 0.0]


@pytest.mark.parametrize("deprecated, plain", [(5, 0), (6, 3), (11, 10)])
def test_int_frame_numbers_are_still_read(deprecated, plain):
    text = f"QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.0\t8.0\t400.0\t1\n1\t0\t{deprecated}\t16\t0\t0\t0\tnan\t47.1\t8.1\t50.0\t1\n"
    item = m.parse_waypoints(text).items[1]
    assert (item.frame, item.x, item.y, math.isnan(item.param4)) == (plain, 471000000, 81000000, True)


def test_pymavlink_mavwp_reads_and_writes_what_we_do(tmp_path):
    """Our file -> mavwp (every field, to 1e-7 deg) -> its own save -> our reader (mavwp saves
    lat/lon with 6 decimals, so to 1e-6 deg); NaN yaw survives both ways."""
    from pymavlink import mavwp

    mission = nav_mission()
    ours = tmp_path / "ours.waypoints"
    m.write_waypoints(ours, mission)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(ours)) == len(mission.items)
    for mine, theirs in zip(mission.items, (loader.wp(i) for i in range(loader.count()))):
        assert (theirs.seq, theirs.frame, theirs.command, theirs.current, theirs.autocontinue) == (
            mine.seq, mine.frame, mine.command, mine.current, mine.autocontinue)
        for a, b in zip(mine.params, (theirs.param1, theirs.param2, theirs.param3, theirs.param4)):
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, abs=1e-6)
        assert theirs.x == pytest.approx(mine.x / 1e7, abs=1e-9) and theirs.y == pytest.approx(mine.y / 1e7, abs=1e-9)
        assert theirs.z == pytest.approx(mine.z, abs=1e-6)
    theirs_path = tmp_path / "theirs.waypoints"
    loader.save(str(theirs_path))
    back = m.read_mission(theirs_path).items
    for mine, got in zip(mission.items, back):
        assert (got.seq, got.frame, got.command, got.autocontinue) == (mine.seq, mine.frame, mine.command,
                                                                        mine.autocontinue)
        assert abs(got.x - mine.x) <= 10 and abs(got.y - mine.y) <= 10  # mavwp keeps 6 decimals
        assert [math.isnan(p) for p in got.params] == [math.isnan(p) for p in mine.params]


class _Capture:
    """A pymavlink MAVLink instance writing into a list, so a test decodes exactly what was sent."""

    def __init__(self):
        self.packets = []
        self.mav = mavlink.MAVLink(self, srcSystem=255, srcComponent=190)

    def write(self, data):
        self.packets.append(bytes(data))

    def decoded(self):
        rx = mavlink.MAVLink(None)
        return [rx.parse_char(p) for p in self.packets]


def test_send_item_is_mission_item_int_field_for_field():
    it = nav_mission().items[3]
    cap = _Capture()
    protocol.send_item(cap.mav, (1, 1), m.renumber([it], m.MISSION_TYPE_FENCE)[0])
    (msg,) = cap.decoded()
    assert msg.get_type() == "MISSION_ITEM_INT"
    assert (msg.target_system, msg.target_component, msg.seq, msg.frame, msg.command, msg.current,
            msg.autocontinue, msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z,
            msg.mission_type) == (1, 1, 0, 10, 16, 0, 1, 1.0, 2.0, 0.0, 90.0, 473981235, 85459243, 41.0, 1)
    assert protocol.item_from_message(msg) == m.renumber([it], m.MISSION_TYPE_FENCE)[0]


def test_float_item_scales_degrees_and_back():
    it = m.MissionItem.at(7, 16, -35.25, 149.125, 12.5, params=(1.0, 2.0, 3.0, 4.0),
                          mission_type=m.MISSION_TYPE_RALLY)  # float32-exact degrees
    cap = _Capture()
    protocol.send_float_item(cap.mav, (3, 4), it)
    (msg,) = cap.decoded()
    assert msg.get_type() == "MISSION_ITEM"
    assert (msg.target_system, msg.target_component, msg.seq, msg.frame, msg.x, msg.y, msg.z) == (
        3, 4, 7, 3, -35.25, 149.125, 12.5)
    assert (msg.param1, msg.param2, msg.param3, msg.param4, msg.mission_type) == (1.0, 2.0, 3.0, 4.0, 2)
    assert protocol.item_from_message(msg) == it
    local = m.MissionItem(0, 1, 16, x=12345, y=-6789)  # frame 1, MAV_FRAME_LOCAL_NED: metres x 1e4
    cap = _Capture()
    protocol.send_float_item(cap.mav, (1, 1), local)
    (msg,) = cap.decoded()
    assert (msg.x, msg.y) == pytest.approx((1.2345, -0.6789)) and protocol.item_from_message(msg) == local


def test_result_names():
    """common.xml's descriptions, without the final full stop; the enum's end marker has none."""
    assert protocol.result_name(mavlink.MAV_MISSION_NO_SPACE) == "MAV_MISSION_NO_SPACE (Mission items exceed storage space)"
    assert protocol.result_name(mavlink.MAV_MISSION_INVALID_PARAM5_X) == (
        "MAV_MISSION_INVALID_PARAM5_X (x / param5 has an invalid value)")
    assert protocol.result_name(mavlink.MAV_MISSION_ACCEPTED) == "MAV_MISSION_ACCEPTED (mission accepted OK)"
    assert protocol.result_name(mavlink.MAV_MISSION_RESULT_ENUM_END) == "MAV_MISSION_RESULT_ENUM_END"
    assert protocol.result_name(250) == "unknown mission result 250"
