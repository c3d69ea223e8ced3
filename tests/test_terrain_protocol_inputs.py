"""The terrain server against what a vehicle or a DEM may hand it: malformed requests, a fault in
the tap, heights the DEM does not know outside the flight area, a slow pace, a route's blocks at
any grid spacing, the ground round a clipped [area], and ArduPilot's grid re-derived in single
precision.

Expected values are worked out here (by hand, from the ramp or flat DEM, and ArduPilot's formulas
as test_terrain_protocol.py re-derives them), never by the code under test.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from gcs_planner.api.vehicle import connect
from gcs_planner.mavlink import terrain_grid
from gcs_planner.mavlink.terrain import TerrainServer, dem_heights, mission_area, serve_until
from gcs_planner.mavlink.wire import mavlink
from gcs_planner.mission.items import CMD_NAV_WAYPOINT, MissionItem, home_item
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig
from gcs_planner.world.loader import load_scenario
from terrain_case import CELL, N, ramp_dem, ramp_edit
from test_terrain_protocol import (AEQD, DEADLINE_S, LSF, FakeLink, ap_offset, block_corner, fast_terrain, home_block,
                                   home_of, lon_scale, piece_points, serve_all)
from test_terrain_protocol import scenario as scenario  # noqa: F401  (the fixture)

FULL = (1 << 56) - 1


# ---------------------------------------------------------------------------- B1: malformed requests


@pytest.mark.parametrize("lat, lon, spacing, named", [
    (364_700_000, -842_300_000, 0, "spacing 0 m"),  # grid_spacing 0 divided by zero
    (910_000_000, 0, 100, "lat 91.0000000"),  # beyond the pole: NaN heights cast to an index
    (364_700_000, 1_810_000_000, 100, "lon 181.0000000"),
])
def test_a_malformed_request_is_ignored_and_told_once(scenario, lat, lon, spacing, named):
    link, refused = FakeLink(), []
    server = TerrainServer(dem_heights(scenario), on_refused=refused.append)
    with server.attach(link):
        for _ in range(3):  # the vehicle asks again every 2 s: told once
            link.vehicle_says("terrain_request", lat, lon, spacing, FULL)
            serve_all(server, link)
    assert link.data() == {}
    assert len(refused) == 1 and server.status().refused == tuple(refused)
    assert "TERRAIN_REQUEST" in refused[0].text() and named in refused[0].text() and "ignored" in refused[0].text()
    assert "1 malformed requests ignored" in server.status().text()


def test_dem_heights_is_nan_at_positions_that_are_no_positions(scenario):
    at = dem_heights(scenario)
    lat, lon = home_of(scenario)[:2]
    got = at(np.array([np.nan, lat, 91.0, lat, np.inf]), np.array([lon, np.nan, lon, 200.0, lon]))
    assert np.isnan(got).all()


def test_a_fault_in_the_tap_is_told_and_never_ends_the_exchange(scenario):
    """A server whose heights raise (a bug) inside a real link's receive loop: the link keeps
    receiving (the vehicle's reports keep arriving) and the fault is told once, naming the request."""
    def broken(lat, lon):
        raise RuntimeError("disk gone")

    refused, reports = [], []
    config = VehicleConfig(autopilot="ardupilot", home=home_of(scenario), terrain=fast_terrain())
    with MockVehicle(config=config) as mock, connect(mock.url, item_timeout_s=0.2) as vehicle:
        server = TerrainServer(broken, on_refused=refused.append, on_report=reports.append)
        with server.attach(vehicle.link):
            deadline = time.monotonic() + DEADLINE_S
            while not (refused and len(reports) > 5):  # raises here if the fault escapes the tap
                assert time.monotonic() < deadline, (refused, len(reports))
                serve_until(vehicle.link, server, deadline=time.monotonic() + 0.2, done=lambda: False)
    assert len(refused) == 1 and "RuntimeError: disk gone" in refused[0].text()
    assert refused[0].asked.startswith("TERRAIN_REQUEST lat ")


# ---------------------------------------------------------------------------- B2: unknown heights outside the area


@pytest.fixture(params=[-9999.0, 1e30], ids=["minus9999", "1e30"])
def striped(request, make_scenario):
    """A flat 300 m DEM whose columns from 600 on (x >= 6000 m) hold an undeclared nodata value,
    east of a flight area x, y in [1000, 5000] (which the loader checks, and passes)."""
    dem = np.full((N, N), 300.0)
    dem[:, 600:] = request.param

    def edit(d):
        ramp_edit(d)
        d["area"] = {"x": [1000.0, 5000.0], "y": [1000.0, 5000.0]}

    return load_scenario(make_scenario(terrain=dem, edit=edit))


def test_heights_outside_the_plausible_range_are_not_served(striped):
    """The 100 m block over the strip's edge: a piece is sent only when none of its points reads a
    strip cell (bilinear reads cell centres 5995 and 6005 for x between them, so a point must lie
    at x <= 5995); every height sent is the flat 300, each packs on the wire, the rest is told."""
    spacing = 100
    lat, lon = (float(v) for v in striped.georef.to_wgs84(np.array(5200.0), np.array(3000.0)))
    lat_e7, lon_e7 = round(lat * 1e7), round(lon * 1e7)
    ref = (math.floor(lat) * 10_000_000, math.floor(lon) * 10_000_000)
    north = (lat_e7 - ref[0]) * LSF
    east = (lon_e7 - ref[1]) * LSF * lon_scale(int((ref[0] + lat_e7) / 2))
    gx, gy = int(north / spacing) // 24, int(east / spacing) // 28
    corner = block_corner(ref, gx, gy, spacing)

    def clean(bit):
        la, lo = piece_points(ref, gx, gy, spacing, bit)
        x, y = AEQD.transform(lo, la)
        return bool(((x >= CELL / 2) & (x <= 5995.0) & (y >= CELL / 2) & (y <= N * CELL - CELL / 2)).all())

    expected = [bit for bit in range(56) if clean(bit)]
    assert 0 < len(expected) < 56  # the block does straddle the strip's edge
    link, told = FakeLink(), []
    server = TerrainServer(dem_heights(striped), on_unserved=told.append)
    with server.attach(link):
        for _ in range(2):
            link.vehicle_says("terrain_request", corner[0], corner[1], spacing, FULL)
            serve_all(server, link)
    sent = link.data()
    assert sorted(sent) == expected
    assert all(v == 300 for data in sent.values() for v in data)
    wire = mavlink.MAVLink(None)
    for bit, data in sent.items():
        wire.terrain_data_encode(corner[0], corner[1], spacing, bit, data).pack(wire)
    assert len(told) == 1 and told[0].pieces == 56 - len(expected) and "not sent" in told[0].text()


def test_a_height_beyond_int16_is_never_sent():
    """A heights source (not the DEM's) giving 40 km: TERRAIN_DATA's int16 cannot carry it."""
    link = FakeLink()
    server = TerrainServer(lambda lat, lon: np.full(np.shape(lat), 40_000.0))
    corner = block_corner((360_000_000, -850_000_000), 3, 4, 100)
    with server.attach(link):
        link.vehicle_says("terrain_request", corner[0], corner[1], 100, FULL)
        serve_all(server, link)
    assert link.data() == {} and len(server.status().unserved) == 1


# ---------------------------------------------------------------------------- B4: a pace below 1 Hz


def test_a_pace_below_one_a_second_keeps_sending(scenario):
    """--rate 0.5: one TERRAIN_DATA every 2 s of (simulated) time, never stalling after the first."""
    ref, gx, gy = home_block(scenario, 100)
    corner = block_corner(ref, gx, gy, 100)
    link = FakeLink()
    server = TerrainServer(dem_heights(scenario), rate_hz=0.5)
    with server.attach(link):
        link.vehicle_says("terrain_request", corner[0], corner[1], 100, FULL)  # the first piece at once
        assert len(link.data()) == 1
        t0 = time.monotonic() + 1000.0  # long after: the bucket is full (one message)
        counts = []
        for k in range(10):
            server.pump(now=t0 + 2.0 * k)
            counts.append(len(link.data()))
            server.pump(now=t0 + 2.0 * k + 1.0)  # half a token: nothing more
            counts.append(len(link.data()))
    assert counts == [n for k in range(10) for n in (2 + k, 2 + k)]


# ---------------------------------------------------------------------------- B6: every block under a leg


def from_corner(ref: tuple[int, int], north: float, east: float) -> tuple[float, float]:
    """The point (degrees) whose get_distance_NE from the degree corner is (north, east)."""
    lat_e7 = ref[0] + north / LSF
    return lat_e7 * 1e-7, (ref[1] + east / (LSF * lon_scale(int((ref[0] + int(lat_e7)) / 2)))) * 1e-7


def block_of(ref: tuple[int, int], lat: float, lon: float, spacing: int) -> tuple[int, int]:
    lat_e7, lon_e7 = round(lat * 1e7), round(lon * 1e7)
    north = (lat_e7 - ref[0]) * LSF
    east = (lon_e7 - ref[1]) * LSF * lon_scale(int((ref[0] + lat_e7) / 2))
    return int(north / spacing) // 24, int(east / spacing) // 28


@pytest.mark.parametrize("spacing", [30, 100])
def test_a_leg_clipping_a_blocks_corner_gets_that_block_checked(spacing):
    """A leg from block (k-1, j) to block (k, j-1) passing 3 m north and east of their shared
    corner P (block (k, j)'s south-west corner; blocks every 24 spacings north, 28 east): it
    crosses (k, j) over about 8.5 m, so the mission's area holds a point in each of the three
    blocks, and no other."""
    ref, k, j = (36 * 10_000_000, -85 * 10_000_000), 7, 9
    pn, pe = k * 24 * spacing, j * 28 * spacing
    a = from_corner(ref, pn + 3.0 - 200.0, pe + 3.0 + 200.0)
    b = from_corner(ref, pn + 3.0 + 200.0, pe + 3.0 - 200.0)
    assert (block_of(ref, *a, spacing), block_of(ref, *b, spacing)) == ((k - 1, j), (k, j - 1))
    items = (home_item(*a, 300.0), MissionItem.at(1, CMD_NAV_WAYPOINT, *b, 50.0, frame=10))
    points = mission_area(items, spacing)
    assert {block_of(ref, lat, lon, spacing) for lat, lon in points} == {(k - 1, j), (k, j), (k, j - 1)}


def test_the_mission_is_checked_at_the_spacing_the_vehicle_says(scenario):
    """Until the vehicle names its grid spacing the mission counts as one point missing; a
    TERRAIN_REPORT with spacing 30 lays its points on that grid and the server TERRAIN_CHECKs them."""
    ref = (36 * 10_000_000, -85 * 10_000_000)
    pn, pe = 60 * 24 * 30, 100 * 28 * 30  # a block corner inside the ramp DEM's degree square
    a, b = from_corner(ref, pn + 3.0 - 200.0, pe + 3.0 + 200.0), from_corner(ref, pn + 3.0 + 200.0, pe + 3.0 - 200.0)
    items = (home_item(*a, 300.0), MissionItem.at(1, CMD_NAV_WAYPOINT, *b, 50.0, frame=10))
    link = FakeLink()
    server = TerrainServer(lambda lat, lon: np.full(np.shape(lat), 300.0))
    with server.attach(link):
        server.check_mission(items)
        assert server.status().points_missing == 1
        link.vehicle_says("terrain_report", round(a[0] * 1e7), round(a[1] * 1e7), 30, 300.0, 0.0, 0, 56)
        serve_all(server, link)
    checked = [args for name, args in link.sent if name == "terrain_check_send"]
    assert {block_of(ref, la * 1e-7, lo * 1e-7, 30) for la, lo in checked} == {(59, 100), (60, 100), (60, 99)}
    assert server.status().points_missing == len({tuple(c) for c in checked}) == 5  # home, the waypoint, 3 blocks


# ---------------------------------------------------------------------------- the grid, re-derived in float32


F = np.float32


def ap_grid_info(lat: int, lon: int, spacing: int) -> tuple[int, int, int, int, int, int]:
    """AP_Terrain::calculate_grid_info as the C++ computes it in single precision (the reviewer's
    re-derivation): (block index north, east, row, column in the block, block corner lat, lon)."""
    def cdiv(x, y):
        return int(x / y) if (x >= 0) == (y > 0) else -(abs(x) // abs(y))

    lsf, lsf_inv = F(0.011131884502145034), F(89.83204953368922)
    ref_lat = cdiv(lat - 9_999_999 if lat < 0 else lat, 10**7) * 10**7
    ref_lon = cdiv(lon - 9_999_999 if lon < 0 else lon, 10**7) * 10**7
    north = F(F(lat - ref_lat) * lsf)
    east = F(F(lon - ref_lon) * lsf * F(lon_scale(cdiv(ref_lat + lat, 2))))
    ix, iy = int(north / F(spacing)), int(east / F(spacing))
    gx, gy = ix // 24, iy // 28
    dlat = int(F(gx * 24 * spacing) * lsf_inv)
    dlon = int(F(gy * 28 * spacing) * lsf_inv / F(lon_scale(ref_lat + cdiv(dlat, 2))))
    return gx, gy, ix % 24, iy % 28, ref_lat + dlat, ref_lon + dlon


@pytest.mark.parametrize("spacing", [30, 100])
def test_the_grid_agrees_with_a_single_precision_rederivation(spacing):
    """The mocked vehicle lays its blocks with the server's own `terrain_grid`, so a mock rehearsal
    cannot catch a grid error: here the grid is compared with ArduPilot's maths redone in float32
    at random points round the ramp's origin, the antimeridian, the southern hemisphere and 60 N.
    Block and cell must agree (a point within float32's rounding of a grid line may fall either
    side: at most 1 in 100 may); the block's corner within 2e-7 degree (`offset_latlng` is float
    or double as the build's `ftype`; the server echoes the request's corner, never its own)."""
    rng = np.random.default_rng(7)
    differ = total = 0
    for lat0, lon0 in ((36.47, -84.23), (-33.9, 151.2), (-0.001, 179.99), (60.0, 0.5)):
        for dlat, dlon in rng.uniform(-0.04, 0.04, size=(100, 2)):
            lat, lon = round((lat0 + dlat) * 1e7), round((lon0 + dlon) * 1e7)
            ours = terrain_grid.grid_info(lat, lon, spacing)
            gx, gy, row, col, corner_lat, corner_lon = ap_grid_info(lat, lon, spacing)
            total += 1
            differ += (ours.block_north, ours.block_east, ours.row, ours.col) != (gx, gy, row, col)
            assert abs(ours.block_lat - corner_lat) <= 2 and abs(ours.block_lon - corner_lon) <= 2, (lat, lon)
    assert differ <= total // 100, (differ, total)


# ---------------------------------------------------------------------------- B3: the DEM round a clipped area


RIDGE_START, RIDGE_GOAL = (36.5000, -84.3600), (36.6300, -84.2100)  # ridge_nofly.toml's [route], 3 km inside its [area]


def nine_blocks(lat_deg: float, lon_deg: float, spacing: int) -> tuple[tuple[int, int], set[tuple[int, int]]]:
    """The degree corner and the blocks (north, east index) of AP_Terrain's nine points round a
    position: offsets of 0.7 x 28 and 0.7 x 32 grid spacings (update_surrounding_tiles), by hand."""
    lat, lon = round(lat_deg * 1e7), round(lon_deg * 1e7)
    ref = (math.floor(lat_deg) * 10_000_000, math.floor(lon_deg) * 10_000_000)
    blocks = set()
    for x in (-1, 0, 1):
        for y in (-1, 0, 1):
            p = ap_offset(lat, lon, x * 28 * 0.7 * spacing, y * 32 * 0.7 * spacing)
            blocks.add(block_of(ref, p[0] * 1e-7, p[1] * 1e-7, spacing))
    return ref, blocks


@pytest.fixture(scope="module")
def ridge():
    from gcs_planner.data import scenario_path

    return load_scenario(scenario_path("ridge_nofly"))


@pytest.mark.parametrize("where", [RIDGE_START, RIDGE_GOAL], ids=["start", "goal"])
def test_ridge_nofly_serves_the_whole_neighbourhood_at_start_and_goal(ridge, where):
    """The [area] clips the DEM; the vehicle's nine blocks round start and goal (100 m spacing)
    reach ~5 km beyond the position, 2 km past the area's edge: every piece of each is served
    (with the area's own clip 27 pieces round the start were not, and ArduPilot never armed)."""
    ref, blocks = nine_blocks(*where, 100)
    assert len(blocks) == 9
    link, told = FakeLink(), []
    server = TerrainServer(dem_heights(ridge), rate_hz=1e6, on_unserved=told.append)
    with server.attach(link):
        for gx, gy in sorted(blocks):
            corner = block_corner(ref, gx, gy, 100)
            link.vehicle_says("terrain_request", corner[0], corner[1], 100, FULL)
        serve_all(server, link)
    assert told == [] and server.pieces_sent == 56 * 9


def test_a_terrain_mission_at_ridge_nofly_uploads_to_pending_zero(ridge, tmp_path, capsys):
    """`upload --scenario ridge_nofly` of a terrain-frame mission from its start, to a vehicle asking
    as AP_Terrain does at 100 m: served until it reports nothing pending (exit 0), and the mock's
    own cache then holds no pending piece."""
    from gcs_planner import mission as m
    from gcs_planner.cli import main
    from gcs_planner.sim.terrain_client import TerrainConfig

    lat, lon = RIDGE_START
    ground = float(dem_heights(ridge)(np.array([lat]), np.array([lon]))[0])
    wp = (lat + 0.004, lon + 0.005)
    items = (home_item(lat, lon, ground), MissionItem.at(1, 22, lat, lon, 30.0, frame=10),
             MissionItem.at(2, CMD_NAV_WAYPOINT, *wp, 60.0, frame=10), MissionItem.at(3, 21, *wp, 0.0, frame=10))
    path = tmp_path / "ridge.waypoints"
    m.write_mission(path, m.Mission(items, (), ()))
    terrain = TerrainConfig(spacing_m=100, request_gap_s=0.1, report_every_s=0.05, update_every_s=0.05)
    with MockVehicle(config=VehicleConfig(autopilot="ardupilot", home=(lat, lon, ground), terrain=terrain)) as mock:
        code = main(["--quiet", "upload", str(path), "--connect", mock.url, "--scenario", "ridge_nofly", "--force",
                     "--terrain-timeout", str(DEADLINE_S)])
        pending, loaded = mock.terrain.statistics()
    err = capsys.readouterr().err
    assert code == 0, err
    assert "not sent" not in err and pending == 0 and loaded >= 56 * 9
