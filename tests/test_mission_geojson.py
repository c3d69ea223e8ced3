"""GeoJSON as RFC 7946 and GIS tools expect it: valid for 0, 1 and many items (checked with the
`geojson` package), every z metres AMSL, counter-clockwise exterior rings, threats as geodesic
circle Polygons with R and R + D as separate properties."""

from __future__ import annotations

import json

import geojson
import numpy as np
import pytest
from pyproj import Geod

from gcs_planner import mission as m
from gcs_planner.mission.files import exterior_ring
from gcs_planner.mission.build import ground_amsl, path_to_mission, threat_circles

from test_mission_oracle import HOME, W, ramp_scenario  # noqa: F401  (fixture)

HOME_ITEM = m.home_item(47.0, 8.0, 488.0)


def valid(doc: dict) -> geojson.FeatureCollection:
    """Through a JSON text (no NaN allowed), then the geojson package's validator."""
    obj = geojson.loads(json.dumps(doc, allow_nan=False))
    assert obj.is_valid, obj.errors()
    return obj


def by_kind(doc: dict, kind: str) -> list[dict]:
    return [f for f in doc["features"] if f["properties"]["kind"] == kind]


@pytest.mark.parametrize("items", [(), (HOME_ITEM,), (HOME_ITEM, m.MissionItem.at(1, 22, 47.0, 8.0, 30.0))],
                         ids=["0 items", "1 item", "2 items"])
def test_small_missions_are_valid(items):
    doc = m.geojson_dict(m.Mission(items))
    valid(doc)
    assert len(by_kind(doc, "route")) == (1 if len(items) >= 2 else 0)  # a LineString needs 2 positions


def test_plan_output_is_valid_and_every_z_is_amsl(ramp_scenario):
    s = ramp_scenario()
    for alt_frame in ("relative", "amsl", "terrain"):
        mission = path_to_mission(s, W, alt_frame=alt_frame)
        doc = m.geojson_dict(mission, ground=ground_amsl(s), threats=threat_circles(s))
        valid(doc)
        # home 407.5, takeoff and waypoints terrain + 150, land on the goal ground: by hand (to 1 cm:
        # the terrain frame looks the ground up at positions rounded to 1e-7 deg, on a 0.5 m/m ramp)
        route = by_kind(doc, "route")[0]["geometry"]["coordinates"]
        assert [p[2] for p in route] == pytest.approx([HOME, 557.5, 557.5, 612.5, 657.5, 507.5], abs=0.01)
        items = by_kind(doc, "item")
        assert [f["properties"]["altitude_m"] for f in items] == [it.z for it in mission.items[1:]]
        assert {f["properties"]["altitude_frame"] for f in items} == {alt_frame}
        assert all(f["properties"]["params"][3] is None for f in items)  # NaN yaw as null


def test_terrain_frame_without_a_dem_stays_2d():
    items = (HOME_ITEM, m.MissionItem.at(1, 16, 47.001, 8.0, 50.0, frame=m.FRAME_GLOBAL_TERRAIN_ALT),
             m.MissionItem.at(2, 16, 47.002, 8.0, 60.0, frame=m.FRAME_GLOBAL_RELATIVE_ALT))
    doc = m.geojson_dict(m.Mission(items))
    valid(doc)
    points = [f["geometry"]["coordinates"] for f in by_kind(doc, "item")]
    assert points == [[8.0, 47.001], [8.0, 47.002, 548.0]]  # relative: + home AMSL
    assert all(len(p) == 2 for p in by_kind(doc, "route")[0]["geometry"]["coordinates"])


def test_threats_are_geodesic_polygons_with_r_and_keep_out(ramp_scenario):
    s = ramp_scenario()
    doc = m.geojson_dict(path_to_mission(s, W), threats=threat_circles(s))
    (threat,) = by_kind(doc, "threat")
    assert (threat["properties"]["radius_m"], threat["properties"]["keep_out_m"]) == (12.0, 14.5)
    ring = threat["geometry"]["coordinates"][0]
    assert len(ring) >= 65 and ring[0] == ring[-1]
    lat0, lon0 = s.georef.to_wgs84(np.array([150.0]), np.array([250.0]))
    _, _, dist = Geod(ellps="WGS84").inv([lon0[0]] * len(ring), [lat0[0]] * len(ring),
                                        [p[0] for p in ring], [p[1] for p in ring])
    assert np.allclose(dist, 12.0, atol=0.02)
    (fence,) = by_kind(doc, "fence_circle")
    assert fence["geometry"]["type"] == "Polygon" and fence["properties"]["radius_m"] == 14.5


def shoelace(ring):
    """Twice the signed area, by hand: positive for counter-clockwise."""
    return sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:]))


def test_rings_are_counter_clockwise():
    clockwise = [[8.0, 47.0], [8.0, 47.001], [8.001, 47.001], [8.001, 47.0]]  # N, E, S: clockwise
    fence = tuple(m.MissionItem.at(i, m.CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, lat, lon, 0.0, frame=m.FRAME_GLOBAL,
                                   params=(4,), mission_type=m.MISSION_TYPE_FENCE)
                  for i, (lon, lat) in enumerate(clockwise))
    circle = (m.MissionItem.at(4, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, 47.0, 8.0, 0.0, frame=m.FRAME_GLOBAL,
                               params=(50.0,), mission_type=m.MISSION_TYPE_FENCE),)
    doc = m.geojson_dict(m.Mission((HOME_ITEM,), fence + circle))
    valid(doc)
    (polygon,) = by_kind(doc, "fence_polygon")
    ring = polygon["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and shoelace(ring) > 0
    assert sorted(map(tuple, ring[:-1])) == sorted(map(tuple, clockwise))
    assert shoelace(by_kind(doc, "fence_circle")[0]["geometry"]["coordinates"][0]) > 0
    assert exterior_ring(list(reversed(clockwise)))[:-1] == list(reversed(clockwise))  # already CCW: kept
