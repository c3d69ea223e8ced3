"""Mission files: round trips, pymavlink's own loader, and clear errors (MAVSDK's importers are
exercised in sitl_tests, where a MAVSDK System exists)."""

from __future__ import annotations

import json

import pytest

from gcs_planner import mission as m
from gcs_planner.errors import InputError


def sample_mission(n: int = 6) -> m.Mission:
    """Home, takeoff, n waypoints with awkward 7th decimals, RTL; plus a fence and a rally point."""
    items = [m.home_item(47.3977419, 8.5455938, 488.25)]
    items.append(m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, 47.3977419, 8.5455938, 30.0, params=(15.0,)))
    for k in range(n):
        items.append(m.MissionItem.at(len(items), m.CMD_NAV_WAYPOINT, 47.3980001 + k * 1.234567e-4,
                                      8.5460009 - k * 7.654321e-5, 40.0 + 0.37 * k, params=(0.0, 2.5)))
    items.append(m.MissionItem(len(items), m.FRAME_MISSION, m.CMD_NAV_RETURN_TO_LAUNCH))
    fence = (
        m.MissionItem.at(0, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, 47.3990001, 8.5470001, 0.0,
                         frame=m.FRAME_GLOBAL, params=(35.5,), mission_type=m.MISSION_TYPE_FENCE),
        m.MissionItem.at(1, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, 47.3960009, 8.5440009, 0.0,
                         frame=m.FRAME_GLOBAL, params=(80.0,), mission_type=m.MISSION_TYPE_FENCE),
    )
    rally = (m.MissionItem.at(0, m.CMD_NAV_RALLY_POINT, 47.3970001, 8.5450001, 25.0,
                              mission_type=m.MISSION_TYPE_RALLY),)
    return m.Mission(tuple(items), fence, rally)


def test_constants_match_pymavlink():
    from gcs_planner.mavlink.wire import mavlink

    assert m.CMD_NAV_FENCE_CIRCLE_EXCLUSION == mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
    assert m.CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION == mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    assert m.CMD_NAV_RALLY_POINT == mavlink.MAV_CMD_NAV_RALLY_POINT
    assert m.CMD_NAV_TAKEOFF == mavlink.MAV_CMD_NAV_TAKEOFF
    assert m.FRAME_GLOBAL_TERRAIN_ALT_INT == mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT
    assert m.MISSION_TYPE_FENCE == mavlink.MAV_MISSION_TYPE_FENCE


def test_waypoints_round_trip_is_exact(tmp_path):
    mission = sample_mission()
    path = tmp_path / "out.waypoints"
    m.write_mission(path, mission)
    assert m.read_mission(path).items == mission.items


def test_waypoints_text_is_mission_planner_shaped(tmp_path):
    path = tmp_path / "out.waypoints"
    m.write_waypoints(path, sample_mission())
    lines = path.read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    home = lines[1].split("\t")
    assert len(home) == 12 and home[:4] == ["0", "1", "0", "16"]
    assert home[8] == "47.3977419" and home[9] == "8.5455938"
    # relative-altitude INT frame 6 is written as 3, as Mission Planner does
    assert lines[2].split("\t")[2] == "3"


def test_pymavlink_loader_reads_our_waypoints_to_1e7(tmp_path):
    from gcs_planner.mavlink.wire import mavutil  # noqa: F401  (MAVLink 2 first)
    from pymavlink import mavwp

    mission = sample_mission()
    path = tmp_path / "out.waypoints"
    m.write_waypoints(path, mission)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(mission.items)
    for ours, theirs in zip(mission.items, (loader.wp(i) for i in range(loader.count()))):
        assert theirs.command == ours.command and theirs.seq == ours.seq
        assert m.plain_frame(theirs.frame) == ours.frame
        assert abs(theirs.x - ours.x / 1e7) < 1e-7 and abs(theirs.y - ours.y / 1e7) < 1e-7
        assert abs(theirs.z - ours.z) < 1e-4
        assert abs(theirs.param1 - ours.param1) < 1e-6 and abs(theirs.param2 - ours.param2) < 1e-6


def test_plan_round_trip_keeps_mission_fence_and_rally(tmp_path):
    mission = sample_mission()
    path = tmp_path / "mission.plan"
    m.write_mission(path, mission)
    back = m.read_mission(path)
    assert back.items == mission.items
    assert back.fence == mission.fence
    assert back.rally == mission.rally


def test_plan_document_fields(tmp_path):
    path = tmp_path / "mission.plan"
    m.write_plan(path, sample_mission())
    doc = json.loads(path.read_text())
    assert doc["fileType"] == "Plan" and doc["version"] == 1
    assert doc["mission"]["plannedHomePosition"] == [47.3977419, 8.5455938, 488.25]
    first = doc["mission"]["items"][0]
    assert first["type"] == "SimpleItem" and len(first["params"]) == 7
    assert first["command"] == m.CMD_NAV_TAKEOFF and first["AltitudeMode"] == 1
    assert {"AMSLAltAboveTerrain", "Altitude", "AltitudeMode", "doJumpId", "frame"} <= set(first)
    circle = doc["geoFence"]["circles"][0]
    assert circle["inclusion"] is False and circle["circle"]["radius"] == 35.5


def test_plan_polygon_fence_round_trips(tmp_path):
    ring = [(47.1, 8.1), (47.1, 8.2), (47.2, 8.2), (47.2, 8.1)]
    fence = tuple(m.MissionItem.at(i, m.CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, lat, lon, 0.0,
                                   frame=m.FRAME_GLOBAL, params=(4,), mission_type=m.MISSION_TYPE_FENCE)
                  for i, (lat, lon) in enumerate(ring))
    mission = m.Mission((m.home_item(47.15, 8.15, 400.0),), fence)
    path = tmp_path / "p.plan"
    m.write_plan(path, mission)
    assert m.read_mission(path).fence == fence


def test_geojson_has_route_points_and_fence(tmp_path):
    mission = sample_mission(3)
    path = tmp_path / "m.geojson"
    m.write_mission(path, mission)
    doc = json.loads(path.read_text())
    assert doc["type"] == "FeatureCollection"
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    route = doc["features"][0]
    assert route["geometry"]["type"] == "LineString"
    # home, takeoff, 3 waypoints have positions; RTL has none
    assert len(route["geometry"]["coordinates"]) == 5 and kinds.count("item") == 4 and kinds.count("home") == 1
    assert route["geometry"]["coordinates"][0][:2] == [8.5455938, 47.3977419]  # lon, lat order
    circles = [f for f in doc["features"] if f["properties"]["kind"] == "fence_circle"]
    assert [c["properties"]["radius_m"] for c in circles] == [35.5, 80.0]


def test_read_mission_from_plan_folder_prefers_plan(tmp_path):
    mission = sample_mission(2)
    m.write_waypoints(tmp_path / "mission.waypoints", m.Mission(mission.items[:2]))
    assert len(m.read_mission(tmp_path).items) == 2
    m.write_plan(tmp_path / "mission.plan", mission)
    assert m.read_mission(tmp_path).items == mission.items


def test_writes_are_atomic_and_leave_no_temporaries(tmp_path):
    m.write_mission(tmp_path / "a.waypoints", sample_mission(1))
    with pytest.raises(InputError):
        m.write_mission(tmp_path / "a.kml", sample_mission(1))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.waypoints"]


_HOME = '"plannedHomePosition": [1, 2, 3]'
_SIMPLE = '{"type": "SimpleItem", "frame": 3, "command": 16, "params": [0, 0, 0, null, 47, 8, 30]}'


@pytest.mark.parametrize("name, text, where, reason", [
    ("bad.waypoints", "hello\n", "line 1", "not a QGC WPL file (expected header 'QGC WPL 110')"),
    ("bad.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\n", "line 2", "expected 12 tab-separated fields, got 6"),
    ("bad.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\tabc\t8\t1\t1\n", "line 2",
     "not a number (could not convert string to float: 'abc')"),
    ("bad.waypoints", "QGC WPL 110\n1\t1\t0\t16\t0\t0\t0\t0\t47\t8\t1\t1\n", "item 0", "sequence number 1, expected 0"),
    ("bad.plan", "{not json", "line 1", "invalid JSON (Expecting property name enclosed in double quotes)"),
    ("bad.plan", '{"fileType": "Mission"}', "fileType", "not a QGroundControl plan (fileType must be 'Plan')"),
    ("bad.plan", '["Plan"]', "fileType", "not a QGroundControl plan (fileType must be 'Plan')"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": {}}}', "mission.items", "missing or not a list"),
    ("bad.plan", '{"fileType": "Plan"}', "mission.items", "missing or not a list"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [], "plannedHomePosition": [1, 2]}}',
     "mission.plannedHomePosition", "expected [lat, lon, alt]"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": []}}', "mission.plannedHomePosition",
     "expected [lat, lon, alt]"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [{"type": "ComplexItem"}], ' + _HOME + '}}',
     "mission.items[0]", "item type 'ComplexItem' is not supported (only SimpleItem; re-save the plan with "
     "complex items converted to waypoints)"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [' + _SIMPLE + ', 7], ' + _HOME + '}}',
     "mission.items[1]", "item type None is not supported (only SimpleItem; re-save the plan with "
     "complex items converted to waypoints)"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "frame": "x", '
     '"command": 16, "params": []}], ' + _HOME + '}}', "mission.items[0]",
     "expected integer frame and command and a params array"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "frame": 3, '
     '"params": []}], ' + _HOME + '}}', "mission.items[0]", "expected integer frame and command and a params array"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "frame": 3, '
     '"command": 16, "params": [0, 0]}], ' + _HOME + '}}', "mission.items[0].params", "expected 7 params, got 2"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [], ' + _HOME + '}, "geoFence": {"polygons": [{"polygon": '
     '[[1, 2], [1, 3]]}]}}', "geoFence.polygons[0]", "a polygon needs at least 3 vertices"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [], ' + _HOME + '}, "geoFence": {"polygons": [{}]}}',
     "geoFence.polygons[0]", "a polygon needs at least 3 vertices"),
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [], ' + _HOME + '}, "geoFence": {"circles": [{"circle": '
     '{"center": [1, 2]}}]}}', "geoFence.circles[0]", "expected circle.center [lat, lon] and circle.radius"),
    ("bad.txt", "", None, "unknown mission format (expected .waypoints, .plan or a plan folder)"),
])
def test_bad_files_name_file_field_and_reason(tmp_path, name, text, where, reason):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError) as err:
        m.read_mission(path)
    assert (err.value.file, err.value.field, err.value.reason) == (str(path), where, reason)


def test_plan_fence_defaults_and_inclusion_flags():
    """QGC omits `inclusion` (true) and empty lists; polygons go up before circles."""
    poly = [[47.0, 8.0], [47.0, 8.001], [47.001, 8.001]]
    doc = {"fileType": "Plan", "mission": {"items": [], "plannedHomePosition": [47, 8, 400]},
           "geoFence": {"polygons": [{"polygon": poly}, {"polygon": poly, "inclusion": False}],
                        "circles": [{"circle": {"center": [47.0, 8.0], "radius": 20}},
                                    {"circle": {"center": [47.0, 8.0], "radius": 30}, "inclusion": False}]}}
    fence = m.parse_plan(json.dumps(doc)).fence
    assert [(f.seq, f.command, f.param1, f.frame, f.mission_type) for f in fence] == [
        (0, 5001, 3.0, 0, 1), (1, 5001, 3.0, 0, 1), (2, 5001, 3.0, 0, 1),
        (3, 5002, 3.0, 0, 1), (4, 5002, 3.0, 0, 1), (5, 5002, 3.0, 0, 1),
        (6, 5003, 20.0, 0, 1), (7, 5004, 30.0, 0, 1)]
    assert [(f.x, f.y) for f in fence[:3]] == [(470000000, 80000000), (470000000, 80010000), (470010000, 80010000)]
    for only in ({"circles": []}, {"polygons": []}, {}):
        doc["geoFence"] = only
        assert m.parse_plan(json.dumps(doc)).fence == ()
    del doc["geoFence"]
    assert m.parse_plan(json.dumps(doc)).fence == ()


def test_write_to_an_unknown_format_names_the_path(tmp_path):
    with pytest.raises(InputError) as err:
        m.write_mission(tmp_path / "a.kml", sample_mission(1))
    assert (err.value.file, err.value.field, err.value.reason) == (
        str(tmp_path / "a.kml"), None, "unknown mission format (use one of .waypoints, .plan, .geojson)")


def test_missing_file_and_empty_folder(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        m.read_mission(tmp_path / "nope.plan")
    with pytest.raises(InputError, match="neither mission.plan nor mission.waypoints"):
        m.read_mission(tmp_path)


def test_mission_item_at_is_the_int_encoding():
    it = m.MissionItem.at(3, m.CMD_NAV_WAYPOINT, -33.8688197, 151.2092955, 12.5)
    assert (it.x, it.y, it.frame) == (-338688197, 1512092955, m.FRAME_GLOBAL_RELATIVE_ALT)
    assert it.lat == pytest.approx(-33.8688197, abs=1e-9)
    assert m.Mission((it,)).of_type(m.MISSION_TYPE_MISSION) == (it,)
    assert m.renumber([it, it], m.MISSION_TYPE_FENCE)[1].seq == 1


@pytest.mark.parametrize("mutate", [
    lambda d: d.__setitem__("geoFence", []),
    lambda d: d.__setitem__("rallyPoints", None),
    lambda d: d["rallyPoints"].__setitem__("points", [[1, 2]]),
    lambda d: d["mission"]["items"][-1]["params"].__setitem__(4, None),
], ids=["fence-list", "rally-null", "rally-short", "null-latitude"])
def test_malformed_plan_shapes_are_one_line_input_errors(tmp_path, mutate):
    import json

    from gcs_planner.errors import InputError
    from gcs_planner.mission.items import CMD_NAV_WAYPOINT, Mission, MissionItem, home_item
    from gcs_planner.mission.files import read_mission, write_plan

    f = tmp_path / "m.plan"
    write_plan(f, Mission((home_item(47.0, 8.0, 400.0), MissionItem.at(1, CMD_NAV_WAYPOINT, 47.001, 8.001, 50.0))))
    doc = json.loads(f.read_text())
    mutate(doc)
    f.write_text(json.dumps(doc))
    with pytest.raises(InputError) as err:
        read_mission(f)
    assert str(f) in str(err.value) and "\n" not in str(err.value)


def test_nan_in_waypoints_is_an_input_error(tmp_path):
    from gcs_planner.errors import InputError
    from gcs_planner.mission.files import read_mission

    f = tmp_path / "m.waypoints"
    f.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\tnan\t8.0\t400\t1\n")
    with pytest.raises(InputError, match="m.waypoints"):
        read_mission(f)
