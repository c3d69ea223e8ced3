"""MAVLink's terrain protocol, served from the DEM (`mavlink.terrain`) to a vehicle that asks as
ArduPilot's AP_Terrain does (`sim.terrain_client`).

Every expected height is worked out here from a ramp DEM (ground = A + B x + C y metres AMSL in
the planning frame, 10 m cells, bilinear sampling of a plane exact) at the points ArduPilot's grid
puts them, re-derived below from its formulas (AP_Common/Location.cpp `get_distance_NE` and
`offset_latlng`, AP_Terrain/TerrainUtil.cpp `calculate_grid_info`, TerrainGCS.cpp
`handle_terrain_data`), with pyproj's azimuthal-equidistant frame of the scenario's [geo] origin:
never with the code under test.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from pyproj import Transformer

from gcs_planner.api.vehicle import FlightRecord, connect
from gcs_planner.errors import VehicleRejected
from gcs_planner.mavlink.terrain import TerrainServer, dem_heights, mission_area, serve_until
from gcs_planner.mavlink.wire import mavlink
from gcs_planner.mission.items import CMD_NAV_LAND, CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT, Mission, MissionItem, home_item
from gcs_planner.mission.route import ground_amsl
from gcs_planner.sim.flight_sim import FlightModel
from gcs_planner.sim.terrain_client import TerrainConfig
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig
from gcs_planner.world.loader import load_scenario

A, B, C = 300.0, 0.1, 0.2  # ground = A + B x + C y
CELL, N = 10.0, 701  # a 7 km square DEM
ORIGIN = (36.47, -84.23)  # planning (0, 0): the DEM's south-west corner
SPACING = 30  # the mock's TERRAIN_SPACING: blocks of 840 x 960 m, so the nine around home fit the DEM
DEADLINE_S = 60.0  # generous: the machine is loaded; the tests wait on what the vehicle says
FAST = 1000.0  # TERRAIN_DATA a second on loopback (the default 50 paces a radio)

# ArduPilot's constants, float32 as in AP_Common/Location.h
LSF = float(np.float32(0.011131884502145034))
LSF_INV = float(np.float32(89.83204953368922))
AEQD = Transformer.from_crs("EPSG:4326", f"+proj=aeqd +lat_0={ORIGIN[0]!r} +lon_0={ORIGIN[1]!r} +x_0=0 +y_0=0 "
                            "+ellps=WGS84 +units=m +no_defs", always_xy=True)


def ramp_at(lat, lon):
    x, y = AEQD.transform(np.asarray(lon, dtype=float), np.asarray(lat, dtype=float))
    return A + B * np.asarray(x) + C * np.asarray(y)


def lon_scale(lat_e7: float) -> float:
    return max(math.cos(math.radians(lat_e7 * 1e-7)), 0.01)


def ap_offset(lat: int, lon: int, north: float, east: float) -> tuple[int, int]:
    """Location::offset_latlng, as the C++ truncates."""
    dlat = int(north * LSF_INV)
    dlon = int(east * LSF_INV / lon_scale(lat + int(dlat / 2)))
    return lat + dlat, lon + dlon


def block_corner(ref: tuple[int, int], gx: int, gy: int, spacing: int) -> tuple[int, int]:
    """The south-west corner of block (gx north, gy east) of a whole-degree square, as
    calculate_grid_info makes it: 24 x 28 grid points per block stride."""
    return ap_offset(ref[0], ref[1], gx * 24 * float(spacing), gy * 28 * float(spacing))


def piece_points(ref: tuple[int, int], gx: int, gy: int, spacing: int, bit: int) -> tuple[np.ndarray, np.ndarray]:
    """The 16 points of piece `bit` (row bit // 8, column bit % 8 of the block's 7 x 8 pieces),
    data[4 i + j] i north, j east: each the point whose get_distance_NE from the degree corner
    is (row spacing, column spacing), the east scaled at the mean latitude."""
    lats, lons = [], []
    for k in range(16):
        i, j = divmod(k, 4)
        row, col = gx * 24 + (bit // 8) * 4 + i, gy * 28 + (bit % 8) * 4 + j
        lat_e7 = ref[0] + row * spacing / LSF
        lons.append((ref[1] + col * spacing / (LSF * lon_scale(int((ref[0] + int(lat_e7)) / 2)))) * 1e-7)
        lats.append(lat_e7 * 1e-7)
    return np.array(lats), np.array(lons)


def piece_expected(ref: tuple[int, int], gx: int, gy: int, spacing: int, bit: int) -> list[int]:
    """The ramp at those points, in whole metres."""
    return [int(v) for v in np.rint(ramp_at(*piece_points(ref, gx, gy, spacing, bit)))]


def piece_inside(ref: tuple[int, int], gx: int, gy: int, spacing: int, bit: int) -> bool:
    """All 16 points between the DEM's outermost cell centres (5 .. 6995 m east and north)."""
    lat, lon = piece_points(ref, gx, gy, spacing, bit)
    x, y = AEQD.transform(lon, lat)
    lo, hi = CELL / 2, N * CELL - CELL / 2
    return bool(((x >= lo) & (x <= hi) & (y >= lo) & (y <= hi)).all())


def ramp_dem() -> np.ndarray:
    r, c = np.mgrid[0:N, 0:N].astype(float)
    return A + B * (c + 0.5) * CELL + C * (N - r - 0.5) * CELL


@pytest.fixture
def scenario(make_scenario):
    def edit(d):
        d["geo"] = {"origin_lat": ORIGIN[0], "origin_lon": ORIGIN[1]}
        d["terrain"]["cell_size_m"] = CELL
        d["route"] = {"start": [3000.0, 3000.0, 100.0], "goal": [4000.0, 3500.0, 100.0], "interior_waypoints": 1}
        d["threats"] = [{"center": [500.0, 6500.0, 0.0], "radius_m": 10.0}]

    return load_scenario(make_scenario(terrain=ramp_dem(), edit=edit))


def home_of(scenario) -> tuple[float, float, float]:
    lat, lon = scenario.georef.to_wgs84(np.array(3500.0), np.array(3500.0))
    lat, lon = float(lat), float(lon)
    return lat, lon, float(ramp_at(lat, lon))


# ---------------------------------------------------------------------------- the server alone


class FakeLink:
    """The transport only: what the server sends is recorded; messages come from `vehicle`."""

    target_system, target_component = 1, 1

    def __init__(self) -> None:
        self.taps = []
        self.sent: list[tuple[str, tuple]] = []
        link = self

        class Mav:
            def __getattr__(self, name):
                return lambda *args: link.sent.append((name, args))

        self.mav = Mav()
        self._vehicle = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self._decoder = mavlink.MAVLink(None)

    def vehicle_says(self, kind: str, *fields) -> None:
        msg = getattr(self._vehicle, f"{kind}_encode")(*fields)
        for tap in list(self.taps):
            tap(self._decoder.decode(bytearray(msg.pack(self._vehicle))))

    def data(self) -> dict[int, list[int]]:
        return {args[3]: list(args[4]) for name, args in self.sent if name == "terrain_data_send"}


def serve_all(server: TerrainServer, link: FakeLink) -> None:
    """Let the pace send everything queued (time moves on between pumps)."""
    start = time.monotonic()
    for k in range(100):
        server.pump(now=start + k)


def home_block(scenario, spacing: int) -> tuple[tuple[int, int], int, int]:
    """The degree corner of home and the (north, east) index of the block holding it, by hand."""
    lat, lon, _ = home_of(scenario)
    ref = (math.floor(lat) * 10_000_000, math.floor(lon) * 10_000_000)
    north = (round(lat * 1e7) - ref[0]) * LSF
    east = (round(lon * 1e7) - ref[1]) * LSF * lon_scale((ref[0] + round(lat * 1e7)) // 2)
    return ref, int(north / spacing) // 24, int(east / spacing) // 28


@pytest.mark.parametrize("spacing, north, east", [(30, 0, 0), (100, 0, 0), (100, 1, 1), (30, -5, -4), (100, 2, 0)])
def test_every_piece_is_the_ramp_where_ardupilot_reads_it_and_none_outside(scenario, spacing, north, east):
    """Home's block, blocks reaching over the DEM's edge (32, 10 of 56 pieces inside) and one beyond it (0)."""
    ref, gx, gy = home_block(scenario, spacing)
    gx, gy = gx + north, gy + east
    corner = block_corner(ref, gx, gy, spacing)
    link, told = FakeLink(), []
    server = TerrainServer(dem_heights(scenario), on_unserved=told.append)
    with server.attach(link):
        link.vehicle_says("terrain_request", corner[0], corner[1], spacing, (1 << 56) - 1)
        serve_all(server, link)
    sent = link.data()
    assert {name for name, _ in link.sent} <= {"request_data_stream_send", "terrain_data_send"}
    assert all(args[:3] == (corner[0], corner[1], spacing) for name, args in link.sent if name == "terrain_data_send")
    inside = [bit for bit in range(56) if piece_inside(ref, gx, gy, spacing, bit)]
    assert sorted(sent) == inside
    for bit, data in sent.items():
        assert data == piece_expected(ref, gx, gy, spacing, bit), f"piece {bit}"
    if len(inside) == 56:
        assert not told
    else:
        assert len(told) == 1 and told[0].pieces == 56 - len(inside)


def test_a_grid_shifted_by_one_row_or_one_piece_is_caught(scenario):
    """The hand-worked expectation is sharp enough to see a server off by one grid row north or one
    4 x 4 piece east: the heights a broken server sends differ from it."""
    lat = home_of(scenario)[0]
    ref, gx, gy = home_block(scenario, SPACING)
    corner = block_corner(ref, gx, gy, SPACING)
    true = dem_heights(scenario)
    to_m = 1.0 / (LSF * 1e7)

    def one_row_north(la, lo):
        return true(la + SPACING * to_m, lo)

    def one_piece_east(la, lo):
        return true(la, lo + 4 * SPACING * to_m / math.cos(math.radians(lat)))

    for heights, broken in ((true, False), (one_row_north, True), (one_piece_east, True)):
        link = FakeLink()
        server = TerrainServer(heights)
        with server.attach(link):
            link.vehicle_says("terrain_request", corner[0], corner[1], SPACING, (1 << 56) - 1)
            serve_all(server, link)
        worst = max(abs(a - b) for bit, data in link.data().items()
                    for a, b in zip(data, piece_expected(ref, gx, gy, SPACING, bit)))
        assert (worst >= 5) if broken else (worst == 0), (heights, worst)


def test_outside_the_dem_nothing_is_sent_and_the_area_is_named(scenario):
    link, told = FakeLink(), []
    server = TerrainServer(dem_heights(scenario), on_unserved=told.append)
    far = block_corner((370_000_000, -850_000_000), 5, 5, 100)  # 37.108 N, 84.965 W: 70 km from the DEM
    with server.attach(link):
        for _ in range(3):  # the vehicle asks again every 2 s: told once
            link.vehicle_says("terrain_request", far[0], far[1], 100, (1 << 56) - 1)
            serve_all(server, link)
    assert link.data() == {}
    assert len(told) == 1 and server.status().unserved == tuple(told)
    block = told[0]
    assert (block.pieces, block.asked, block.spacing_m) == (56, 56, 100)
    assert (block.block_lat, block.block_lon) == (far[0] / 1e7, far[1] / 1e7)
    # the 28 x 32 points from the corner: 27 and 31 grid spacings north and east of it
    assert block.south == pytest.approx(far[0] / 1e7, abs=1e-6) and block.west == pytest.approx(far[1] / 1e7, abs=1e-6)
    assert block.north == pytest.approx(far[0] / 1e7 + 2700 / (LSF * 1e7), abs=1e-6)
    assert block.east == pytest.approx(far[1] / 1e7 + 3100 / (LSF * 1e7 * math.cos(math.radians(37.12))), abs=2e-5)
    text = block.text()
    assert "outside the DEM" in text and f"lat {block.south:.5f}..{block.north:.5f}" in text and "not sent" in text


# ---------------------------------------------------------------------------- with the mocked vehicle


def fast_terrain() -> TerrainConfig:
    """AP_Terrain's behaviour on a faster clock (the mock without a flight model runs in wall time)."""
    return TerrainConfig(spacing_m=SPACING, request_gap_s=0.1, report_every_s=0.05, update_every_s=0.05)


def test_the_mock_loads_everything_around_home_and_its_heights_are_the_dem(scenario):
    home = home_of(scenario)
    reports = []
    config = VehicleConfig(autopilot="ardupilot", home=home, terrain=fast_terrain())
    with MockVehicle(config=config) as mock, connect(mock.url, item_timeout_s=0.2) as vehicle:
        server = TerrainServer(dem_heights(scenario), rate_hz=FAST, on_report=reports.append)
        with server.attach(vehicle.link):
            assert not serve_until(vehicle.link, server, deadline=time.monotonic() + 0.3).loaded  # nothing yet
            status = serve_until(vehicle.link, server, deadline=time.monotonic() + DEADLINE_S)
            # then ask for its height at home and at points between grid points
            points = [(home[0] + dlat, home[1] + dlon) for dlat in (0.0, 0.0011, -0.0017) for dlon in (0.0, 0.0023, -0.0009)]
            server.check(points)
            checked = serve_until(vehicle.link, server, deadline=time.monotonic() + DEADLINE_S)
        assert mock.received["TERRAIN_DATA"] == status.pieces_sent > 0
    # every piece of the blocks holding home and the nine points 0.7 of a block around it
    # (AP_Terrain::update_surrounding_tiles: offsets of 0.7 x 28 and 0.7 x 32 grid spacings)
    assert status.loaded and status.report.pending == 0 and status.report.loaded == 56 * len(blocks_around(home))
    assert not status.unserved
    assert checked.loaded and checked.points_missing == 0
    at = {(round(r.lat * 1e7), round(r.lon * 1e7)): r for r in reports if r.has_data}
    for lat, lon in points:
        r = at[(round(lat * 1e7), round(lon * 1e7))]
        # whole metres on the wire: a plane interpolated between rounded corners is within 0.5 m
        assert r.terrain_height_m == pytest.approx(float(ramp_at(lat, lon)), abs=0.5 + 1e-3)
        assert r.spacing_m == SPACING


def blocks_around(home: tuple[float, float, float]) -> set[tuple[int, int]]:
    """The distinct blocks (north, east index) of home's nine surrounding points, by hand."""
    lat, lon = round(home[0] * 1e7), round(home[1] * 1e7)
    ref = (math.floor(home[0]) * 10_000_000, math.floor(home[1]) * 10_000_000)
    blocks = set()
    for x in (-1, 0, 1):
        for y in (-1, 0, 1):
            p = ap_offset(lat, lon, x * 28 * 0.7 * SPACING, y * 32 * 0.7 * SPACING)
            north = (p[0] - ref[0]) * LSF
            east = (p[1] - ref[1]) * LSF * lon_scale(int((ref[0] + p[0]) / 2))
            blocks.add((int(north / SPACING) // 24, int(east / SPACING) // 28))
    return blocks


def terrain_mission(home: tuple[float, float, float]) -> tuple[MissionItem, ...]:
    """Home, takeoff to 20 m above terrain, a waypoint 300 m north-east at 40 m above terrain, land."""
    lat, lon, alt = home
    wp = (lat + 0.0019, lon + 0.0024)
    return (home_item(lat, lon, alt),
            MissionItem.at(1, CMD_NAV_TAKEOFF, lat, lon, 20.0, frame=10),
            MissionItem.at(2, CMD_NAV_WAYPOINT, *wp, 40.0, frame=10),
            MissionItem.at(3, CMD_NAV_LAND, *wp, 0.0, frame=10))


def flying_mock(scenario, *, terrain: bool = True) -> MockVehicle:
    home = home_of(scenario)
    sim = FlightModel(speedup=20.0, home=home, ground=ground_amsl(scenario))
    terrain_config = TerrainConfig(spacing_m=SPACING, request_gap_s=0.5) if terrain else None
    return MockVehicle(config=VehicleConfig(terrain=terrain_config), sim=sim)


def test_arming_a_terrain_mission_is_refused_until_its_terrain_is_served(scenario):
    home = home_of(scenario)
    items = terrain_mission(home)
    with flying_mock(scenario) as mock, connect(mock.url, item_timeout_s=0.2) as vehicle:
        vehicle.upload(Mission(items, (), ()), force=True)
        vehicle.link.set_mode("GUIDED")
        with pytest.raises(VehicleRejected, match="PreArm: waiting for terrain data"):
            vehicle.link.arm()
        assert not mock.sim.armed
        server = TerrainServer(dem_heights(scenario), rate_hz=FAST)
        with server.attach(vehicle.link):
            server.check(mission_area(items))
            status = serve_until(vehicle.link, server, deadline=time.monotonic() + DEADLINE_S)
            assert status.loaded
            deadline = time.monotonic() + DEADLINE_S
            while True:  # the mission's waypoint check runs at the vehicle's 1 Hz: retry until it passes
                try:
                    vehicle.link.arm()
                    break
                except VehicleRejected:
                    assert time.monotonic() < deadline, "never armed"
                    serve_until(vehicle.link, server, deadline=time.monotonic() + 0.5)
        assert mock.sim.armed


def test_a_mission_without_terrain_frames_arms_without_terrain(scenario):
    home = home_of(scenario)
    items = tuple(MissionItem.at(it.seq, it.command, it.lat, it.lon, it.z, frame=3) if it.seq else it
                  for it in terrain_mission(home))
    with flying_mock(scenario) as mock, connect(mock.url, item_timeout_s=0.2) as vehicle:
        vehicle.upload(Mission(items, (), ()), force=True)
        vehicle.link.set_mode("GUIDED")
        vehicle.link.arm()
        assert mock.sim.armed


def test_terrain_frame_altitudes_are_held_above_what_was_served(scenario):
    """Served 50 m above the real ground (a DEM with a datum error), the vehicle holds its 40 m
    above what it was served: 90 m above the real ground at the waypoint."""
    home = home_of(scenario)
    items = terrain_mission(home)
    true = dem_heights(scenario)
    with flying_mock(scenario) as mock, connect(mock.url, item_timeout_s=0.2) as vehicle:
        vehicle.upload(Mission(items, (), ()), force=True)
        server = TerrainServer(lambda la, lo: true(la, lo) + 50.0, rate_hz=FAST)
        with server.attach(vehicle.link):
            server.check(mission_area(items))
            assert serve_until(vehicle.link, server, deadline=time.monotonic() + DEADLINE_S).loaded
            deadline = time.monotonic() + DEADLINE_S
            while True:
                try:
                    vehicle.start_mission()
                    break
                except VehicleRejected:
                    assert time.monotonic() < deadline, "never armed"
                    serve_until(vehicle.link, server, deadline=time.monotonic() + 0.5)
            flight = FlightRecord(items)
            for event in vehicle.follow(flight, deadline=time.monotonic() + DEADLINE_S):
                if event.kind == "reached" and 2 in flight.reached:
                    break
        at_wp = flight.samples[-1]
    wp = items[2]
    assert 2 in flight.reached
    assert at_wp.alt_m == pytest.approx(float(ramp_at(wp.lat, wp.lon)) + 50.0 + 40.0, abs=3.0)


def test_a_block_pending_after_the_mission_check_still_refuses_arming(scenario):
    """AP_Terrain::pre_arm_checks counts pending pieces apart from the mission check: once the
    mission's terrain is loaded and checked, a TERRAIN_CHECK 1.5 km away (a block the vehicle then
    lacks) makes it refuse again until that block is served too."""
    home = home_of(scenario)
    items = terrain_mission(home)
    with flying_mock(scenario) as mock, connect(mock.url, item_timeout_s=0.2) as vehicle:
        vehicle.upload(Mission(items, (), ()), force=True)
        vehicle.link.set_mode("GUIDED")
        server = TerrainServer(dem_heights(scenario), rate_hz=FAST)
        with server.attach(vehicle.link):
            server.check(mission_area(items))
            assert serve_until(vehicle.link, server, deadline=time.monotonic() + DEADLINE_S).loaded
            deadline = time.monotonic() + DEADLINE_S
            while mock.terrain.prearm_failure() is not None:  # the vehicle's 1 Hz mission check finishing
                assert time.monotonic() < deadline
                serve_until(vehicle.link, server, deadline=time.monotonic() + 0.5, done=lambda: False)
        far = (home[0] + 0.0135, home[1])  # 1.5 km north: beyond the blocks around home at 30 m spacing
        reports = []
        vehicle.link.taps.append(lambda msg: reports.append(msg) if msg.get_type() == "TERRAIN_REPORT" else None)
        deadline = time.monotonic() + DEADLINE_S
        while not any((r.lat, r.lon) == (round(far[0] * 1e7), round(far[1] * 1e7)) and r.pending for r in reports):
            assert time.monotonic() < deadline
            vehicle.link.mav.terrain_check_send(round(far[0] * 1e7), round(far[1] * 1e7))
            vehicle.link._recv(time.monotonic() + 0.2)
        with pytest.raises(VehicleRejected, match="PreArm: waiting for terrain data"):
            vehicle.link.arm()
        with server.attach(vehicle.link):
            assert serve_until(vehicle.link, server, deadline=time.monotonic() + DEADLINE_S).loaded
            vehicle.link.arm()
        assert mock.sim.armed
