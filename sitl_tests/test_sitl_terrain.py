"""ArduCopter SITL's terrain database filled by `gcs-planner serve-terrain` from the default scenario's DEM.

Offline, SITL (TERRAIN_ENABLE 1 in its defaults) asks for terrain around home and reports
`pending 56, loaded 0` for as long as nobody answers (../shared/sitl/README.md). With the server
running it must reach pending 0 with blocks loaded, and the terrain height it reports at its own
position must agree with our DEM there within 3 m (AP_Terrain interpolates its own 100 m grid of
whole metres). "Our DEM" is the terrain the route was checked on: the scenario's DEM as the checks
sample it (`RouteFrame.ground_at`, the mission gate's own lookup). Home sits on a slope of ~0.5
(50 m of rise between two 92 m rows of the shipped 3-arc-second grid): there the raw file's own
bilinear height is 392.0 m, the scenario's grid (resampled into its metric frame) 388.5 m and
SITL's 387.0 m, so the raw file is held to a looser 6 m. Skipped, saying so, where
../shared/sitl/ is absent.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.data import scenario_path, shipped_dem
from gcs_planner.mavlink.link import MissionLink
from gcs_planner.mission.route import RouteFrame
from gcs_planner.world.loader import load_scenario

pytestmark = pytest.mark.timeout(420)
ROOT = Path(__file__).resolve().parents[1]
START = (36.518342, -84.190257)  # the default scenario's route.start: its home


def checked_height(lat: float, lon: float) -> float:
    """The default scenario's DEM where the mission gate reads it."""
    return RouteFrame.for_scenario(load_scenario(scenario_path("default"))).ground_at(lat, lon)


def file_height(lat: float, lon: float) -> float:
    """The shipped 3-arc-second grid (ESRI ASCII, WGS84) itself, bilinear between cell centres."""
    path = shipped_dem()
    header = dict(line.split() for line in path.read_text().splitlines()[:6])
    grid = np.loadtxt(path, skiprows=6)
    xll, yll, cell, rows = float(header["xllcorner"]), float(header["yllcorner"]), float(header["cellsize"]), int(header["nrows"])
    col, row = (lon - xll) / cell - 0.5, (yll + rows * cell - lat) / cell - 0.5
    c0, r0 = int(np.floor(col)), int(np.floor(row))
    fc, fr = col - c0, row - r0
    top = grid[r0, c0] * (1 - fc) + grid[r0, c0 + 1] * fc
    bottom = grid[r0 + 1, c0] * (1 - fc) + grid[r0 + 1, c0 + 1] * fc
    return float(top * (1 - fr) + bottom * fr)


def terrain_check(url: str, lat: float, lon: float, timeout: float = 60.0) -> object:
    """SITL's TERRAIN_REPORT for a TERRAIN_CHECK at (lat, lon), asked on a link of our own."""
    with MissionLink(url) as link:
        deadline = time.monotonic() + timeout
        next_ask = 0.0
        while time.monotonic() < deadline:
            if time.monotonic() >= next_ask:
                link.mav.terrain_check_send(round(lat * 1e7), round(lon * 1e7))
                next_ask = time.monotonic() + 1.0
            msg = link._recv(time.monotonic() + 0.2)
            if (msg is not None and msg.get_type() == "TERRAIN_REPORT"
                    and (msg.lat, msg.lon) == (round(lat * 1e7), round(lon * 1e7)) and msg.spacing):
                return msg
    raise AssertionError(f"no TERRAIN_REPORT with data at {lat}, {lon} within {timeout:g} s")


def test_serve_terrain_fills_sitl_and_its_heights_are_our_dem(ardupilot):
    home = (*START, checked_height(*START), 0.0)
    sitl = ardupilot("copter", home)
    sitl.wait_ready()
    proc = subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "serve-terrain", "--connect", sitl.url,
                           "--scenario", "default", "--until-loaded", "--timeout", "240", "--json"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    report = out["report"]
    assert out["loaded"] and report["pending"] == 0 and report["loaded"] >= 56, out
    assert out["unserved"] == [] and out["pieces_sent"] >= report["loaded"]
    # the vehicle's own report: at its position (on the ground at home), terrain from its database
    assert abs(report["lat"] - START[0]) < 1e-4 and abs(report["lon"] - START[1]) < 1e-4
    assert report["spacing_m"] == 100  # TERRAIN_SPACING's default: it has data there
    assert report["terrain_height_m"] == pytest.approx(checked_height(report["lat"], report["lon"]), abs=3.0)
    assert report["terrain_height_m"] == pytest.approx(file_height(report["lat"], report["lon"]), abs=6.0)
    # the terrain stays on the vehicle after the server left: 1.5 km north-east, asked with TERRAIN_CHECK
    lat, lon = START[0] + 0.0095, START[1] + 0.012
    check = terrain_check(sitl.url, lat, lon)
    assert check.terrain_height == pytest.approx(checked_height(lat, lon), abs=3.0)
    assert check.terrain_height == pytest.approx(file_height(lat, lon), abs=6.0)
    # its heights there prove the blocks stayed loaded; `pending` is not asserted here: with no server
    # any more, AP_Terrain may queue a block round the asked point that nobody answers (seen once in
    # a full run: pending 1 with the heights right), which says nothing about what was served
    assert check.loaded >= 56


def arm_refusal(url: str) -> str | None:
    """GUIDED, then arm: None when armed (and disarmed again at once), else what SITL said (its
    STATUSTEXTs may come just after the refusing COMMAND_ACK: a second of them is read too)."""
    from gcs_planner.errors import VehicleRejected
    from gcs_planner.mavlink.flight import FlightLink
    from gcs_planner.mavlink.wire import mavlink

    with FlightLink(url) as link:
        link.set_mode("GUIDED")
        try:
            link.arm()
        except VehicleRejected as exc:
            said, until = [str(exc)], time.monotonic() + 2.0
            while (msg := link._recv(until)) is not None:
                if msg.get_type() == "STATUSTEXT":
                    said.append(msg.text)
            return "; ".join(said)
        link.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, what="disarming")
    return None


def test_upload_serves_a_terrain_mission_until_sitl_arms_it(ardupilot, tmp_path):
    """A terrain-frame mission reaching 3 km out: without a scenario nothing is served and SITL
    refuses to arm ("PreArm: waiting for terrain data", AP_Terrain::pre_arm_checks); `upload
    --scenario default` serves until SITL holds the mission's terrain, and it arms."""
    from gcs_planner import mission as m

    home = (*START, checked_height(*START), 0.0)
    sitl = ardupilot("copter", home)
    sitl.wait_ready(armable=True)
    lat, lon = START
    items = (m.home_item(lat, lon, home[2]),
             m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, lat, lon, 30.0, frame=10),
             m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, lat + 0.0095, lon + 0.012, 60.0, frame=10),
             m.MissionItem.at(3, m.CMD_NAV_WAYPOINT, lat + 0.019, lon + 0.024, 60.0, frame=10),
             m.MissionItem(4, 2, m.CMD_NAV_RETURN_TO_LAUNCH))
    path = tmp_path / "terrain.waypoints"
    m.write_mission(path, m.Mission(items, (), ()))

    def upload(*extra: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", "upload", str(path), "--connect", sitl.url,
                               "--force", *extra], capture_output=True, text=True, timeout=300, cwd=ROOT)

    bare = upload()
    assert bare.returncode == 0 and "no terrain served" in bare.stderr, bare.stderr
    refused = arm_refusal(sitl.url)
    assert refused is not None and "waiting for terrain data" in refused.lower(), refused
    served = upload("--scenario", "default", "--terrain-timeout", "240")
    assert served.returncode == 0, served.stderr
    assert "loaded:" in served.stderr
    deadline = time.monotonic() + 60
    while (refused := arm_refusal(sitl.url)) is not None:  # AP_Terrain checks the mission at 1 Hz
        assert time.monotonic() < deadline, refused
        time.sleep(1.0)


@pytest.mark.sitl_flight
@pytest.mark.timeout(900)
def test_plan_terrain_then_fly_arm_on_sitl(ardupilot, tmp_path):
    """Issue 23's rehearsal: `plan default --alt-frame terrain`, then `fly --arm` on SITL. fly serves
    the DEM (SITL refuses to arm a terrain mission without it), SITL flies the 14 km crossing above
    its terrain database, which is our DEM, over ground that follows it (SIM_TERRAIN 1), lands,
    and the flight report finds every limit kept: the band and the clearance above our DEM."""
    from gcs_planner import mission as m

    plan = tmp_path / "plan"
    run = lambda *args, timeout: subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args],  # noqa: E731
                                                capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    planned = run("plan", "default", "--alt-frame", "terrain", "--out", str(plan), timeout=600)
    assert planned.returncode == 0, planned.stderr
    home = m.read_mission(plan).items[0]
    sitl = ardupilot("copter", (home.lat, home.lon, home.z, 0.0))
    sitl.wait_ready(armable=True)
    flown = run("fly", str(plan), "--connect", sitl.url, "--arm", "--timeout", "700", timeout=800)
    assert flown.returncode == 0, flown.stderr
    assert "terrain: loaded:" in flown.stderr and "waiting for terrain data" not in flown.stderr.lower()
    report = json.loads((plan / "flight" / "flight.json").read_text())
    assert report["outcome"] == "landed" and report["violations"] == [], report["violations"]
    terrain, band = report["clearance"]["terrain"], report["clearance"]["altitude_band"]
    assert terrain["least_m"] >= terrain["limit_m"] == 30.0
    assert band["band_m"][0] <= band["min_m"] <= band["max_m"] <= band["band_m"][1]
    assert all(w["reached"] for w in report["waypoints"] if w["command"] == "waypoint")
