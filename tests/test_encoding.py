"""Decision vectors <-> waypoints, for both encodings."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.cost.encoding import WaypointEncoding
from gcs_planner.world.loader import load_scenario


def _scenario(make_scenario, n=3):
    def edit(d):
        d["route"]["interior_waypoints"] = n

    return load_scenario(make_scenario(edit=edit))


def test_line_offset_origin_is_the_direct_path_at_mid_band(make_scenario):
    enc = WaypointEncoding.from_scenario(_scenario(make_scenario))
    W = enc.decode(np.zeros(enc.dim))
    np.testing.assert_allclose(W[:, 0], [10, 60, 110, 160, 210])
    np.testing.assert_allclose(W[:, 1], 10.0)
    np.testing.assert_allclose(W[1:-1, 2], 150.0)


@pytest.mark.parametrize("kind", ["line-offset", "absolute"])
def test_round_trip_and_bounds(make_scenario, kind):
    s = _scenario(make_scenario)
    enc = WaypointEncoding.from_scenario(s, kind)
    rng = np.random.default_rng(0)
    X = enc.lower + rng.random((7, 5, enc.dim)) * (enc.upper - enc.lower)
    W = enc.decode(X)
    assert W.shape == (7, 5, 5, 3)
    np.testing.assert_allclose(enc.encode(W), X)
    x_min, x_max, y_min, y_max = s.area
    inner = W[..., 1:-1, :]
    assert (inner[..., 0] >= x_min - 1e-9).all() and (inner[..., 0] <= x_max + 1e-9).all()
    assert (inner[..., 1] >= y_min - 1e-9).all() and (inner[..., 1] <= y_max + 1e-9).all()
    assert (inner[..., 2] >= 100 - 1e-9).all() and (inner[..., 2] <= 200 + 1e-9).all()
    assert (W[..., 0, :] == s.start).all() and (W[..., -1, :] == s.goal).all()


def test_absolute_vector_holds_the_waypoints(make_scenario):
    enc = WaypointEncoding.from_scenario(_scenario(make_scenario, n=1), "absolute")
    np.testing.assert_array_equal(enc.decode(np.array([50.0, 60.0, 170.0]))[1], [50.0, 60.0, 170.0])
