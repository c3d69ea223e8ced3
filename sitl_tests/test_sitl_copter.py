"""Against the real autopilot: ArduCopter 4.7 SITL from ../shared/sitl/, started by each test.

What the mocked vehicle was written to imitate, checked against the thing itself: plan folders
(mission, fence circles and no-fly polygons, rally points) uploaded and verified by the CLI as a
user runs it, read back field by field against what ArduPilot's storage keeps (worked out here
from AP_Mission / AC_PolyFence_loader / AP_Rally, not from gcs_planner.mavlink.autopilots),
cleared; the previous pair put back after a failed fence; a failed upload leaving a mixed
mission; NO_SPACE right after boot retried; MAVLink 2 signing; README's quick start and upload
example as written. Skipped, saying so, where ../shared/sitl/ is absent. The flights are in
test_sitl_flights.py.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gcs_planner import mission as m
from gcs_planner.errors import LinkError, LinkTimeout, VehicleRejected
from gcs_planner.mavlink.link import ListLeftUnknown, MissionLink
from gcs_planner.mavlink.wire import mavlink

from .helpers import plan_mission

pytestmark = pytest.mark.timeout(300)
ROOT = Path(__file__).resolve().parents[1]
KEY = bytes(range(32))


def cli(*args: str, cwd: Path = ROOT, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)


def home_of(folder: Path) -> tuple[float, float, float, float]:
    """SITL's --home for a plan: its mission's home item (lat, lon, AMSL), heading 0."""
    home = m.read_mission(folder).items[0]
    return (home.x * 1e-7, home.y * 1e-7, home.z, 0.0)


@pytest.fixture(scope="module")
def ridge_plan(tmp_path_factory) -> Path:
    """`plan ridge_nofly` (threat circles and a no-fly polygon in its fence), with two rally
    points added to its mission.plan, as a user would draw them in QGroundControl."""
    folder = tmp_path_factory.mktemp("ridge") / "plan"
    proc = cli("plan", "ridge_nofly", "--out", str(folder), timeout=600)
    assert proc.returncode == 0, proc.stderr
    mission = m.read_mission(folder)
    home = mission.items[0]
    rally = tuple(m.MissionItem.at(i, m.CMD_NAV_RALLY_POINT, home.x * 1e-7 + d, home.y * 1e-7 - d, alt,
                                   mission_type=m.MISSION_TYPE_RALLY)
                  for i, (d, alt) in enumerate([(0.002, 60.75), (0.004, 80.2)]))
    m.write_plan(folder / "mission.plan", m.Mission(mission.items, mission.fence, rally))
    return folder


# ---------------------------------------------------------------------------- what ArduPilot keeps


def _f32(v: float) -> float:
    return float(np.float32(v))


def ardupilot_keeps(it: m.MissionItem) -> dict:
    """The fields ArduPilot Copter returns for an item it stored, worked out from its C++:
    AP_Mission packs a NAV command's param1 into a uint16 and drops params 2-4 (NAV_LAND keeps
    param4's sign as a loiter direction: NaN is not negative, so +1), an altitude as int32
    centimetres; AC_PolyFence_loader keeps a circle's radius or a vertex count and nothing else;
    AP_Rally whole metres (int16). MissionItemProtocol's get_item answers fence and rally with a
    zeroed packet, so their autocontinue is 0."""
    if it.mission_type == m.MISSION_TYPE_FENCE:
        return dict(command=it.command, frame=m.FRAME_GLOBAL, x=it.x, y=it.y, z=0.0, autocontinue=0,
                    params=(_f32(it.param1), 0.0, 0.0, 0.0))
    if it.mission_type == m.MISSION_TYPE_RALLY:
        return dict(command=it.command, frame=m.FRAME_GLOBAL_RELATIVE_ALT, x=it.x, y=it.y, z=float(int(it.z)),
                    autocontinue=0, params=(0.0, 0.0, 0.0, 0.0))
    p4 = (-1.0 if it.param4 < 0 else 1.0) if it.command == m.CMD_NAV_LAND else 0.0
    # `packet.z * 100.0f` in float32, truncated toward zero into an int32: float32(-134.88) is
    # -134.87999, so a negative altitude read back and sent again comes back 1 cm nearer zero
    return dict(command=it.command, frame=it.frame, x=it.x, y=it.y, z=math.trunc(_f32(_f32(it.z) * 100.0)) / 100,
                autocontinue=1, params=(float(int(it.param1)), 0.0, 0.0, p4))


def assert_holds(sent: tuple[m.MissionItem, ...], got: list[m.MissionItem], home: tuple[float, ...] | None = None):
    """Field by field: what the vehicle returned is what ArduPilot keeps of what was sent."""
    assert len(got) == len(sent)
    for a, b in zip(sent, got):
        if home is not None and a.seq == 0 and a.mission_type == m.MISSION_TYPE_MISSION:
            # seq 0 is ArduPilot's own home: where SITL was started, at the altitude its EKF and
            # barometer settle on (measured within 0.1 m of --home's)
            assert (b.x, b.y) == (round(home[0] * 1e7), round(home[1] * 1e7)) and abs(b.z - home[2]) < 0.5
            continue
        want = ardupilot_keeps(a)
        assert (b.command, b.frame, b.x, b.y, b.autocontinue) == (want["command"], want["frame"], want["x"],
                                                                  want["y"], want["autocontinue"]), (a, b)
        assert b.z == pytest.approx(want["z"], abs=1e-4), (a, b)
        assert b.params == pytest.approx(want["params"], abs=1e-6), (a, b)


# ---------------------------------------------------------------------------- the plan folder, by the CLI


def test_plan_folder_with_fence_polygons_and_rally_uploads_verifies_reads_back_and_clears(ardupilot, ridge_plan,
                                                                                          tmp_path):
    sent = m.read_mission(ridge_plan)
    assert any(it.command == m.CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION for it in sent.fence)  # the no-fly polygon
    assert any(it.command == m.CMD_NAV_FENCE_CIRCLE_EXCLUSION for it in sent.fence)  # the threat circles
    sitl = ardupilot("copter", home_of(ridge_plan))
    sitl.wait_ready()
    proc = cli("upload", str(ridge_plan), "--connect", sitl.url, "--verify", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["uploaded"] == {"mission": len(sent.items), "fence": len(sent.fence),
                                                   "rally": len(sent.rally)}

    with MissionLink(sitl.url, connect_timeout=30) as link:  # field by field, every list
        assert_holds(m.renumber(sent.items, m.MISSION_TYPE_MISSION), link.download(), home=sitl.home)
        assert_holds(m.renumber(sent.fence, m.MISSION_TYPE_FENCE), link.download(m.MISSION_TYPE_FENCE))
        assert_holds(m.renumber(sent.rally, m.MISSION_TYPE_RALLY), link.download(m.MISSION_TYPE_RALLY))

    back = tmp_path / "back.plan"  # the download verb's file holds the same fence and rally
    proc = cli("download", "--connect", sitl.url, "--out", str(back))
    assert proc.returncode == 0, proc.stderr
    got = m.read_mission(back)
    assert [(it.command, it.x, it.y, it.param1) for it in got.fence] == \
        [(it.command, it.x, it.y, _f32(it.param1)) for it in sent.fence]
    assert [(it.x, it.y, it.z) for it in got.rally] == [(it.x, it.y, float(int(it.z))) for it in sent.rally]
    assert [(it.command, it.x, it.y) for it in got.items[1:]] == [(it.command, it.x, it.y) for it in sent.items[1:]]

    proc = cli("clear", "--connect", sitl.url, "--type", "all")  # ArduPilot refuses TYPE_ALL: one list at a time
    assert (proc.returncode, proc.stdout.strip()) == (0, "cleared all"), proc.stderr
    with MissionLink(sitl.url, connect_timeout=30) as link:
        assert [link.download(t) for t in (m.MISSION_TYPE_MISSION, m.MISSION_TYPE_FENCE, m.MISSION_TYPE_RALLY)] \
            == [[], [], []]


def test_readme_quick_start_and_upload_example_work_as_written(ardupilot, tmp_path):
    """README: `gcs-planner plan --out out/default`, then the upload example with SITL's
    connection string in place of the mock's."""
    proc = cli("plan", "--out", "out/default", cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    folder = tmp_path / "out" / "default"
    sitl = ardupilot("copter", home_of(folder))
    sitl.wait_ready()
    proc = cli("upload", "out/default", "--connect", sitl.url, "--fence", "default", "--verify", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    mission = m.read_mission(folder)
    assert proc.stdout.strip().startswith(f"uploaded {len(mission.items)} mission items, ")
    assert proc.stdout.strip().endswith("to system 1 component 1 (verified)")


def test_a_failed_second_list_puts_the_previous_pair_back(ardupilot, ridge_plan, tmp_path):
    """Mission and fence of the ridge plan on the vehicle; then a plan whose fence the vehicle
    refuses (more circles than its fence storage holds): the new mission must not stay with the
    old fence."""
    sitl = ardupilot("copter", home_of(ridge_plan))
    sitl.wait_ready()
    first = m.read_mission(ridge_plan)
    assert cli("upload", str(ridge_plan), "--connect", sitl.url).returncode == 0
    home = first.items[0]
    other = tmp_path / "other.plan"
    shifted = tuple(replace(it, x=it.x + 1000) if it.seq else it for it in first.items)  # 11 m north
    big_fence = tuple(m.MissionItem.at(i, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, home.x * 1e-7 + 0.05 + 1e-4 * i,
                                       home.y * 1e-7, 0.0, frame=m.FRAME_GLOBAL, params=(20.0,),
                                       mission_type=m.MISSION_TYPE_FENCE) for i in range(400))
    m.write_plan(other, m.Mission(shifted, big_fence))
    with MissionLink(sitl.url, connect_timeout=30) as link:  # past the boot window: NO_SPACE means too large
        while (uptime := link.uptime_s()) is None or uptime < 61:
            time.sleep(0.5)
        held = (tuple(link.download()), tuple(link.download(m.MISSION_TYPE_FENCE)))
    proc = cli("upload", str(other), "--connect", sitl.url, "--force")
    assert proc.returncode == 3, proc.stderr
    assert "the fence upload failed after the mission; restored the vehicle's previous mission" in proc.stderr
    assert "MAV_MISSION_NO_SPACE" in proc.stderr and "the fence is too large for the vehicle: 400 items" in proc.stderr
    with MissionLink(sitl.url, connect_timeout=30) as link:
        # what was read back before, sent again: ArduPilot keeps it as it keeps any upload
        mission, fence = link.download(), link.download(m.MISSION_TYPE_FENCE)
    assert_holds(held[0], mission, home=sitl.home)
    assert_holds(held[1], fence)
    # the first plan, to 2 cm: its truncation to the centimetre, and 1 cm more on the second trip
    assert all(abs(a.z - b.z) < 0.02 for a, b in zip(first.items[1:], mission[1:]))


# ---------------------------------------------------------------------------- the link against the real thing


HOME = (47.3977419, 8.5455938, 488.0, 0.0)


def test_a_failed_upload_leaves_old_and_new_items_mixed_and_says_so(ardupilot):
    """ArduPilot writes each item as it arrives: an upload refused at item 10 leaves items 1-9
    of the new mission in front of the old one's 10-22. The error says the mission is unknown."""
    sitl = ardupilot("copter", HOME)
    sitl.wait_ready()
    old = m.renumber(plan_mission(20), m.MISSION_TYPE_MISSION)
    new = list(m.renumber(plan_mission(20, start=(HOME[0] + 0.001, HOME[1] + 0.001)), m.MISSION_TYPE_MISSION))
    new[10] = replace(new[10], param1=math.nan)  # AP_Mission::sanity_check_params: MAV_MISSION_INVALID_PARAM1
    with MissionLink(sitl.url, connect_timeout=30) as link:
        link.upload(old)
        with pytest.raises(ListLeftUnknown, match=r"vehicle refused the mission upload: MAV_MISSION_INVALID_PARAM1.*"
                           r"the vehicle's mission is now unknown: it had taken 10 of the 23 new items.*"
                           r"gcs-planner download") as err:
            link.upload(new)
        assert isinstance(err.value.cause, VehicleRejected)
        held = link.download()
    positions = [(it.x, it.y) for it in held]
    assert positions[1:10] == [(it.x, it.y) for it in new[1:10]]
    assert positions[10:] == [(it.x, it.y) for it in old[10:]]


def test_no_space_right_after_boot_is_retried_and_a_mission_too_large_is_named(ardupilot):
    sitl = ardupilot("copter", HOME)
    items = m.renumber(plan_mission(12), m.MISSION_TYPE_MISSION)
    with MissionLink(sitl.url, connect_timeout=30) as link:  # at once: its storage is still coming up
        attempts = []
        once = link._upload_once
        link._upload_once = lambda *a: (attempts.append(link.uptime_s()), once(*a))[1]
        link.upload(items)
        print(f"\nupload accepted after {len(attempts)} attempt(s), vehicle uptimes {attempts}")
        assert link.verify(items) == []
        while (uptime := link.uptime_s()) is None or uptime < 61:
            time.sleep(0.5)
        with pytest.raises(VehicleRejected, match=r"MAV_MISSION_NO_SPACE .*: the mission is too large for the "
                           r"vehicle: 2000 items$") as err:
            link.upload(m.renumber(plan_mission(1997), m.MISSION_TYPE_MISSION))
        assert err.value.result == mavlink.MAV_MISSION_NO_SPACE
        assert link.verify(items) == []  # refused at MISSION_COUNT: nothing was touched


def test_signing_set_up_on_the_vehicle_ignores_unsigned_and_takes_signed(ardupilot):
    """SETUP_SIGNING installs the key (GCS_Signing.cpp, handle_setup_signing: saved and active at
    once, on every channel). Then SERIAL1 ignores an unsigned upload and takes a signed one. SERIAL0
    takes unsigned packets still: ArduPilot's accept_unsigned_callback "always accept[s] channel 0,
    assumed to be secure channel" (the USB port on a flight controller) - that is what it accepts."""
    sitl = ardupilot("copter", HOME)
    sitl.wait_ready()
    items = m.renumber(plan_mission(5), m.MISSION_TYPE_MISSION)
    with MissionLink(sitl.url, connect_timeout=30) as link:
        timestamp = int((time.time() - 1420070400) * 100_000)  # 10 us units since 2015, as MAVProxy sends
        link._conn.mav.setup_signing_send(link.target_system, link.target_component, KEY, timestamp)
        # no ACK exists for SETUP_SIGNING: the vehicle's packets carrying a signature say the key is in
        deadline = time.monotonic() + 30
        while not ((msg := link._conn.recv_match(blocking=True, timeout=1)) is not None
                   and msg.get_msgbuf()[0] == 0xFD and msg.get_msgbuf()[2] & mavlink.MAVLINK_IFLAG_SIGNED):
            assert time.monotonic() < deadline, "the vehicle never signed a packet after SETUP_SIGNING"
    with MissionLink(sitl.second_url, connect_timeout=10, signing_key=KEY) as link:
        link.upload(items)
        assert link.verify(items) == []
    unsigned = m.renumber(plan_mission(7), m.MISSION_TYPE_MISSION)
    with MissionLink(sitl.second_url, connect_timeout=10, item_timeout=0.5, retries=3) as link:
        with pytest.raises(LinkTimeout, match="the vehicle answered nothing"):
            link.upload(unsigned)
    with MissionLink(sitl.url, connect_timeout=10, signing_key=KEY) as link:
        assert link.verify(items) == []  # the unsigned upload changed nothing
    with MissionLink(sitl.url, connect_timeout=10) as link:  # channel 0 takes unsigned
        link.upload(unsigned)
    with MissionLink(sitl.second_url, connect_timeout=10, signing_key=KEY) as link:
        assert link.verify(unsigned) == []
    with pytest.raises(LinkError):  # with a wrong key, nothing the vehicle signs is accepted
        MissionLink(sitl.second_url, connect_timeout=5, signing_key=bytes(32 * [7]))
