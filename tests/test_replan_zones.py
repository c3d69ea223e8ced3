"""Zones added to a scenario in flight (issue 22 item 2's input): read by the `--no-fly` reader
into the planning frame (`world.loader.load_zone_files`) and joined to the scenario's own
(`world.zones.with_zones`). Flat scenario of tests/replan_case.py (area x 0-2000, y 0-1000, origin
47 N 8 E, drone size 2 m, danger distance 20 m)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gcs_planner.errors import InputError
from gcs_planner.world.loader import load_zone_files
from gcs_planner.world.scenario import Threats
from gcs_planner.world.zones import with_zones
from replan_case import cylinder, flat, square  # noqa: F401 (the fixture)


def lon_lat(scenario, x, y) -> list[float]:
    lat, lon = scenario.georef.to_wgs84(np.array([x]), np.array([y]))
    return [float(lon[0]), float(lat[0])]


def test_a_geojson_cylinder_and_polygon_land_where_they_were_drawn(flat, tmp_path):
    ring = [lon_lat(flat, x, y) for x, y in ((900, 200), (1100, 200), (1100, 400), (900, 400), (900, 200))]
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"radius_m": 150.0}, "geometry": {"type": "Point", "coordinates": lon_lat(flat, 1200, 500)}},
        {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [ring]}}]}
    path = tmp_path / "tfr.geojson"
    path.write_text(json.dumps(doc))
    threats, keep_outs = load_zone_files(flat, [path])
    assert threats.centers == pytest.approx(np.array([[1200.0, 500.0]]), abs=1e-6)
    assert threats.radii.tolist() == [150.0]
    assert len(keep_outs) == 1
    assert keep_outs[0] == pytest.approx(np.array([[900, 200], [1100, 200], [1100, 400], [900, 400]], dtype=float), abs=1e-6)


def test_an_inclusion_fence_cannot_be_added_in_flight(flat, tmp_path):
    ring = [lon_lat(flat, x, y) for x, y in ((0, 0), (2000, 0), (2000, 1000), (0, 0))]
    path = tmp_path / "fence.geojson"
    path.write_text(json.dumps({"type": "Feature", "properties": {"inclusion": True},
                                "geometry": {"type": "Polygon", "coordinates": [ring]}}))
    with pytest.raises(InputError, match="fence.geojson: no_fly: an inclusion fence cannot be added in flight"):
        load_zone_files(flat, [path])


def test_a_malformed_zone_file_is_the_readers_error(flat, tmp_path):
    path = tmp_path / "bad.geojson"
    path.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [8.0, 47.0]}}))
    with pytest.raises(InputError, match="a Point no-fly zone needs a radius_m property"):
        load_zone_files(flat, [path])


def test_with_zones_adds_to_the_scenarios_own_and_drops_what_no_leg_can_meet(flat):
    """A cylinder 100 m off the area's edge with radius 50 reaches 50 + D 2 + S 20 = 72 m: short of
    the area, dropped; one inside kept, after the scenario's own (none here)."""
    far = Threats(centers=np.array([[1000.0, 1100.0], [1200.0, 500.0]]), z=np.zeros(2), radii=np.array([50.0, 50.0]))
    s = with_zones(flat, far, (square(500.0, 500.0, 50.0), square(1000.0, 1200.0, 50.0)))
    assert s.threats.centers.tolist() == [[1200.0, 500.0]]
    assert len(s.keep_outs) == 1 and s.keep_outs[0] == pytest.approx(square(500.0, 500.0, 50.0))
    again = with_zones(s, cylinder(300.0, 300.0, 10.0))
    assert again.threats.centers.tolist() == [[1200.0, 500.0], [300.0, 300.0]] and len(again.keep_outs) == 1
    assert flat.threats.centers.shape == (0, 2)  # the scenario itself is unchanged
