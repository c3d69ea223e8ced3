"""The `.plan` and `.geojson` documents of one small mission, written out by hand in full, so
every key, value, default and the files' exact text are pinned (QGC and GIS tools read keys by
name: a misspelt `firmwareType` or `inclusion` is silently ignored by them)."""

from __future__ import annotations

import json
import math

import pytest
from pyproj import Geod

from gcs_planner import mission as m
from gcs_planner.errors import InputError
from gcs_planner.mission.build import ThreatCircle
from gcs_planner.mission.files import exterior_ring, geodesic_circle, ring_area

NAN = math.nan
FENCE = m.MISSION_TYPE_FENCE


def small() -> m.Mission:
    at = m.MissionItem.at
    items = (m.home_item(47.0, 8.0, 400.0),
             at(1, 22, 47.0, 8.0, 30.1234, params=(0, 0, 0, NAN)),
             at(2, 16, 47.001, 8.002, 50.0, params=(1.5, 2.0, 0, NAN), frame=m.FRAME_GLOBAL),
             at(3, 16, 47.002, 8.002, 25.0, params=(0, 0, 0, NAN), frame=m.FRAME_GLOBAL_TERRAIN_ALT),
             m.MissionItem(4, m.FRAME_MISSION, 20))
    fence = (*(at(i, 5001, lat, lon, 0.0, frame=0, params=(3,), mission_type=FENCE)
               for i, (lat, lon) in enumerate([(47.0, 8.0), (47.001, 8.0), (47.001, 8.001)])),
             *(at(3 + i, 5002, lat, lon, 0.0, frame=0, params=(3,), mission_type=FENCE)
               for i, (lat, lon) in enumerate([(47.0, 8.0), (47.0, 8.001), (47.001, 8.001)])),
             at(6, 5004, 47.002, 8.0, 0.0, frame=0, params=(25.0,), mission_type=FENCE))
    rally = (at(0, 5100, 47.0005, 8.0005, 20.0, mission_type=m.MISSION_TYPE_RALLY),)
    return m.Mission(items, fence, rally)


def simple(seq, command, frame, mode, alt, params):
    return {"AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": mode, "autoContinue": True,
            "command": command, "doJumpId": seq, "frame": frame, "params": params, "type": "SimpleItem"}


PLAN = {
    "fileType": "Plan",
    "geoFence": {
        "circles": [{"circle": {"center": [47.002, 8.0], "radius": 25.0}, "inclusion": False, "version": 1}],
        "polygons": [{"inclusion": True, "polygon": [[47.0, 8.0], [47.001, 8.0], [47.001, 8.001]], "version": 1},
                     {"inclusion": False, "polygon": [[47.0, 8.0], [47.0, 8.001], [47.001, 8.001]], "version": 1}],
        "version": 2},
    "groundStation": "gcs-planner",
    "mission": {
        "cruiseSpeed": 15.0, "firmwareType": 3, "hoverSpeed": 5.0,
        "items": [simple(1, 22, 3, 1, 30.1234, [0.0, 0.0, 0.0, None, 47.0, 8.0, 30.1234]),
                  simple(2, 16, 0, 2, 50.0, [1.5, 2.0, 0.0, None, 47.001, 8.002, 50.0]),
                  simple(3, 16, 10, 4, 25.0, [0.0, 0.0, 0.0, None, 47.002, 8.002, 25.0]),
                  simple(4, 20, 2, 1, 0.0, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])],
        "plannedHomePosition": [47.0, 8.0, 400.0], "vehicleType": 2, "version": 2},
    "rallyPoints": {"points": [[47.0005, 8.0005, 20.0]], "version": 2},
    "version": 1,
}


def test_plan_document_in_full(tmp_path):
    assert m.plan_dict(small()) == PLAN
    m.write_plan(tmp_path / "a.plan", small())
    assert (tmp_path / "a.plan").read_text() == json.dumps(PLAN, indent=4) + "\n"
    assert m.read_mission(tmp_path / "a.plan").fence == small().fence


def test_empty_plan():
    doc = m.plan_dict(m.Mission(()))
    assert doc["mission"]["plannedHomePosition"] == [0.0, 0.0, 0.0] and doc["mission"]["items"] == []
    assert doc["geoFence"] == {"circles": [], "polygons": [], "version": 2}


def test_a_nan_coordinate_is_refused_and_nothing_is_written(tmp_path):
    bad = m.Mission((m.home_item(47.0, 8.0, NAN),))
    for name in ("a.plan", "a.geojson"):
        with pytest.raises(ValueError):
            m.write_mission(tmp_path / name, bad)
    assert list(tmp_path.iterdir()) == []


def point(coords, **props):
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": coords}, "properties": props}


def nav(kind, seq, command, frame, params, alt, name, amsl):
    return dict(kind=kind, seq=seq, command=command, frame=frame, params=params, altitude_m=alt,
                altitude_frame=name, altitude_amsl_m=amsl)


def test_geojson_document_in_full(tmp_path):
    ground = lambda lat, lon: 300.0 if (lat, lon) == (47.002, 8.002) else math.nan  # noqa: E731
    threat = ThreatCircle(47.0, 8.0, 10.0, 11.0)
    doc = m.geojson_dict(small(), ground=ground, threats=[threat])
    features = doc.pop("features")
    assert doc == {"type": "FeatureCollection"}
    circle, threat_feature = features[5], features[8]  # route, 4 points, circles, polygons, threats, rally
    assert features[:5] + features[6:8] == [
        {"type": "Feature", "geometry": {"type": "LineString", "coordinates": [
            [8.0, 47.0, 400.0], [8.0, 47.0, 430.123], [8.002, 47.001, 50.0], [8.002, 47.002, 325.0]]},
         "properties": {"kind": "route", "items": 5, "z": "metres AMSL"}},
        point([8.0, 47.0, 400.0], **nav("home", 0, 16, 0, [0.0, 0.0, 0.0, 0.0], 400.0, "amsl", 400.0)),
        point([8.0, 47.0, 430.123], **nav("item", 1, 22, 3, [0.0, 0.0, 0.0, None], 30.1234, "relative",
                                          pytest.approx(430.1234))),
        point([8.002, 47.001, 50.0], **nav("item", 2, 16, 0, [1.5, 2.0, 0.0, None], 50.0, "amsl", 50.0)),
        point([8.002, 47.002, 325.0], **nav("item", 3, 16, 10, [0.0, 0.0, 0.0, None], 25.0, "terrain", 325.0)),
        # the items were handed over clockwise; exteriors go counter-clockwise
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [
            [[8.001, 47.001], [8.0, 47.001], [8.0, 47.0], [8.001, 47.001]]]},
         "properties": {"kind": "fence_polygon", "inclusion": True}},
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [
            [[8.0, 47.0], [8.001, 47.0], [8.001, 47.001], [8.0, 47.0]]]},
         "properties": {"kind": "fence_polygon", "inclusion": False}},
    ]
    assert circle["properties"] == {"kind": "fence_circle", "radius_m": 25.0, "inclusion": False}
    assert circle["geometry"]["coordinates"] == [geodesic_circle(47.002, 8.0, 25.0)]
    assert threat_feature["properties"] == {"kind": "threat", "index": 0, "radius_m": 10.0, "keep_out_m": 11.0}
    assert threat_feature["geometry"]["coordinates"] == [geodesic_circle(47.0, 8.0, 10.0)]
    assert features[9:] == [
        point([8.0005, 47.0005, 420.0], **nav("rally", 0, 5100, 3, [0.0, 0.0, 0.0, 0.0], 20.0, "relative", 420.0))]
    m.write_geojson(tmp_path / "a.geojson", small(), ground=ground, threats=[threat])
    text = (tmp_path / "a.geojson").read_text()
    assert text == json.dumps(m.geojson_dict(small(), ground=ground, threats=[threat]), indent=2) + "\n"


def test_geojson_edge_cases():
    """No home: relative items stay 2-D; an item on the equator or meridian is still drawn;
    a local-frame item is not; an unknown frame is named "other"."""
    at = m.MissionItem.at
    doc = m.geojson_dict(m.Mission((at(0, 16, 0.0, 8.0, 30.0), at(1, 16, 1.0, 0.0, 30.0),
                                    m.MissionItem(2, 1, 16, x=5, y=5),
                                    at(3, 16, 1.0, 1.0, 9.0, frame=m.FRAME_MISSION))))
    kinds = [(f["properties"]["kind"], f["geometry"]["coordinates"]) for f in doc["features"]]
    assert kinds == [("route", [[8.0, 0.0], [0.0, 1.0]]), ("home", [8.0, 0.0]), ("item", [0.0, 1.0])]


def test_ring_helpers_by_hand():
    assert ring_area([[0, 0], [1, 0], [1, 1], [0, 1]]) == 1.0
    assert ring_area([[0, 0], [0, 1], [1, 1], [1, 0]]) == -1.0
    ccw = [[0, 0], [1, 0], [1, 1], [0, 0]]
    assert exterior_ring(ccw) == ccw  # closed and counter-clockwise: unchanged, not closed twice
    assert exterior_ring([[0, 0], [1, 1], [2, 2]]) == [[0, 0], [1, 1], [2, 2], [0, 0]]  # flat: order kept
    assert exterior_ring([[5, 5]]) == [[5, 5], [5, 5]]
    ring = geodesic_circle(47.0, 8.0, 100.0)
    assert all(round(c, 7) == c for p in ring for c in p)  # 1e-7 deg, as the mission items
    _, _, steps = Geod(ellps="WGS84").inv(*zip(*[(a[0], a[1], b[0], b[1]) for a, b in zip(ring, ring[1:])]))
    assert max(steps) < 1.01 * min(steps)  # evenly spaced all the way round (72 steps of 8.72 m, to 1 cm)
    assert len(ring) == 73


@pytest.mark.parametrize("speeds, expected", [
    ([], (15.0, 5.0)), ([(1, 7.5)], (7.5, 7.5)), ([(0, 0.5)], (0.5, 0.5)), ([(1, 0.0)], (15.0, 5.0)),
    ([(2, 3.0)], (15.0, 5.0)), ([(2, 3.0), (1, 6.0)], (6.0, 6.0))])
def test_plan_speed_is_the_first_horizontal_speed(speeds, expected):
    items = [m.home_item(47.0, 8.0, 400.0), m.MissionItem.at(1, 16, 47.0, 8.0, 30.0, params=(0.0, 3.0))]
    items += [m.MissionItem(2 + k, m.FRAME_MISSION, 178, param1=kind, param2=v, param3=-1)
              for k, (kind, v) in enumerate(speeds)]
    doc = m.plan_dict(m.Mission(tuple(items)))["mission"]
    assert (doc["cruiseSpeed"], doc["hoverSpeed"]) == expected


def test_waypoints_text_of_local_and_mission_frame_items():
    text = m.waypoints_text([m.MissionItem(0, 1, 16, x=12345, y=-6789, z=1.5),
                             m.MissionItem(1, m.FRAME_MISSION, 178, param1=1.0, param2=8.0, x=3, y=4)])
    assert text.splitlines()[1:] == ["0\t0\t1\t16\t0.0\t0.0\t0.0\t0.0\t1.2345\t-0.6789\t1.5\t1",
                                     "1\t0\t2\t178\t1.0\t8.0\t0.0\t0.0\t3.0\t4.0\t0.0\t1"]


def test_waypoints_text_in_full():
    mission = m.Mission((m.home_item(47.0, 8.0, 400.0), m.MissionItem.at(1, 22, 47.0, -8.5, 30.0, params=(0, 0, 0, NAN))))
    assert m.waypoints_text(mission.items) == ("QGC WPL 110\n"
                                               "0\t1\t0\t16\t0.0\t0.0\t0.0\t0.0\t47.0000000\t8.0000000\t400.0\t1\n"
                                               "1\t0\t3\t22\t0.0\t0.0\t0.0\tNaN\t47.0000000\t-8.5000000\t30.0\t1\n")


def test_waypoints_reader_layouts_and_defaults():
    tabs = "0\t1\t0\t16\t0\t0\t0\t0\t47.0\t8.0\t400.0\t1"
    spaces = "1  0  3  16  0 0 0 nan  47.1  8.1  30.0  1"
    back = m.parse_waypoints(f"QGC WPL 120\n{tabs}\n\n{spaces}\n").items  # a blank line in between
    assert [(it.seq, it.frame, it.x, it.z) for it in back] == [(0, 0, 470000000, 400.0), (1, 3, 471000000, 30.0)]
    with pytest.raises(InputError) as err:
        m.parse_waypoints("QGC WPL 110\n0\t1\t0\t16\t\t0\t0\t0\t47\t8\t1\t1\n")  # an empty field
    assert (err.value.file, err.value.field, err.value.reason) == (
        "<text>", "line 2", "not a number (could not convert string to float: '')")
    with pytest.raises(InputError) as err:
        m.parse_plan("[]")
    assert err.value.file == "<text>"


def test_plan_autocontinue_is_read_and_defaults_to_true():
    doc = {"fileType": "Plan", "mission": {"plannedHomePosition": [47, 8, 400], "items": [
        {"type": "SimpleItem", "frame": 3, "command": 16, "params": [0, 0, 0, 0, 47, 8, 30], "autoContinue": False},
        {"type": "SimpleItem", "frame": 3, "command": 16, "params": [0, 0, 0, 0, 47, 8, 30]}]}}
    assert [it.autocontinue for it in m.parse_plan(json.dumps(doc)).items[1:]] == [0, 1]


def test_geojson_rally_and_2d_route_properties():
    at = m.MissionItem.at
    mission = m.Mission((m.home_item(47.0, 8.0, 400.0), at(1, 16, 47.001, 8.0, 20.0, frame=m.FRAME_GLOBAL_TERRAIN_ALT)),
                        rally=(at(0, 5100, 47.0, 8.001, 5.0, frame=m.FRAME_GLOBAL_TERRAIN_ALT, mission_type=2),
                               at(1, 5100, 47.0, 8.002, 5.0, frame=m.FRAME_MISSION, mission_type=2)))
    route = m.geojson_dict(mission)["features"][0]
    assert route["properties"] == {"kind": "route", "items": 2, "z": None}
    rally = [f for f in m.geojson_dict(mission, ground=lambda lat, lon: 100.0)["features"]
             if f["properties"]["kind"] == "rally"]
    assert [(f["geometry"]["coordinates"], f["properties"]["altitude_frame"]) for f in rally] == [
        ([8.001, 47.0, 105.0], "terrain"), ([8.002, 47.0], "other")]
    assert exterior_ring([[1, 1], [1, 1]]) == [[1, 1], [1, 1]]


def test_read_errors_are_exact(tmp_path):
    with pytest.raises(InputError) as err:
        m.read_mission(tmp_path / "nope.plan")
    assert (err.value.file, err.value.field, err.value.reason) == (
        str(tmp_path / "nope.plan"), None, "cannot read (FileNotFoundError: No such file or directory)")
    with pytest.raises(InputError) as err:
        m.read_mission(tmp_path)
    assert (err.value.file, err.value.field, err.value.reason) == (
        str(tmp_path), None, "folder holds neither mission.plan nor mission.waypoints")
    (tmp_path / "u.plan").write_bytes(b"\xff\xfe")
    with pytest.raises(InputError) as err:
        m.read_mission(tmp_path / "u.plan")
    assert err.value.reason.startswith("cannot read (UnicodeDecodeError: 'utf-8' codec can't decode byte 0xff")
