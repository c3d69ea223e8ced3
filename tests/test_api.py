"""The public Python API (gcs_planner.*): scenarios from a dict with the file's defaults, plans
and their refusal to be written when broken, the mission gate before an upload, the pair upload
with its restore, and the typed choices. Expected values come from the scenario files, the
documented defaults (docs/scenario.md) and missions built here by hand."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

import gcs_planner as gp
from gcs_planner import mission as m
from gcs_planner.checks.violation import Kind, Ref, Scope, Violation
from gcs_planner.cli import user_message
from gcs_planner.data import scenario_path, shipped_dem
from gcs_planner.errors import VehicleRejected
from gcs_planner.sim.vehicle import MockVehicle, VehicleConfig
from gcs_planner.world.scenario import CostSettings, Limits, OptimizerSettings

pytestmark = pytest.mark.timeout(300)
TINY = gp.PlanOptions(algorithm="rwoa", population=20, iterations=3, seed=7)
LAT0, LON0 = 47.3977419, 8.5455938
ROUTE = {"start": {"lat": 36.5183, "lon": -84.1903, "agl": 100.0}, "goal": {"lat": 36.5904, "lon": -84.3244, "agl": 100.0}}


@pytest.fixture(scope="module")
def default():
    return gp.load_scenario()


@pytest.fixture(scope="module")
def tiny_plan(default):
    return gp.plan(default, replace(TINY, force=True))


def route(waypoints: int, climb_to: float | None = None) -> tuple[m.MissionItem, ...]:
    """Home, takeoff to 30 m, `waypoints` waypoints ~13.7 m apart northward at 30 m, land; with
    `climb_to`, the last waypoint is 10 m north of the one before at that altitude instead."""
    items = [m.home_item(LAT0, LON0, 488.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, LAT0, LON0, 30.0)]
    for k in range(waypoints):
        items.append(m.MissionItem.at(len(items), m.CMD_NAV_WAYPOINT, LAT0 + 1.234567e-4 * (k + 1), LON0, 30.0))
    if climb_to is not None:
        lat = LAT0 + 1.234567e-4 * waypoints + 10.0 / 111_200.0
        items.append(m.MissionItem.at(len(items), m.CMD_NAV_WAYPOINT, lat, LON0, climb_to))
    items.append(m.MissionItem.at(len(items), m.CMD_NAV_LAND, items[-1].lat, items[-1].lon, 0.0))
    return tuple(items)


def fence(count: int) -> tuple[m.MissionItem, ...]:
    return tuple(m.MissionItem.at(i, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, LAT0 + 0.001 * i, LON0 + 0.002, 0.0,
                                  frame=m.FRAME_GLOBAL_INT, params=(20.0,), mission_type=m.MISSION_TYPE_FENCE)
                 for i in range(count))


# ----------------------------------------------------------------------------- scenarios


def test_from_dict_is_the_file_it_would_be(default):
    """The shipped default's own tables, as a dict, make the same scenario as the file."""
    path = scenario_path(None)
    data = tomllib.loads(path.read_text())
    s = gp.Scenario.from_dict(data, base_dir=path.parent)
    assert s.name == "Jacksboro fault survey" and s.n_waypoints == 12
    assert s.limits == Limits(h_min_m=60.0, h_max_m=200.0, terrain_clearance_m=30.0, drone_size_m=2.0,
                              danger_distance_m=150.0)  # the file's [limits]
    assert (s.cost, s.optimizer) == (default.cost, default.optimizer)
    for field in ("start", "goal", "area"):
        np.testing.assert_array_equal(getattr(s, field), getattr(default, field))
    np.testing.assert_array_equal(s.threats.radii, [900.0, 700.0, 500.0, 600.0])
    np.testing.assert_array_equal(s.threats.centers, default.threats.centers)


def test_from_dict_fills_in_the_documented_defaults():
    s = gp.Scenario.from_dict({"terrain": {"file": shipped_dem()}, "route": ROUTE,
                               "limits": {"h_min_m": 60.0, "h_max_m": 200.0}, "cost": {"weights": (5, 1, 10, 2)}})
    # docs/scenario.md: turn and climb 45 deg, no terrain clearance, D = 1, S = 10; hybrid, 500 x 200, seed 1
    assert s.limits == Limits(60.0, 200.0, 45.0, 45.0, 0.0, 1.0, 10.0)
    assert s.cost.weights == (5.0, 1.0, 10.0, 2.0) and s.cost.smoothness == "spso" and s.cost.terrain_sampling == "bilinear"
    assert s.optimizer == OptimizerSettings("hybrid", 500, 200, 1, "line-offset") and s.n_waypoints == 10
    assert len(s.threats) == 0 and s.name == "<dict>"
    assert CostSettings() == replace(s.cost, weights=(5.0, 1.0, 10.0, 1.0))


@pytest.mark.parametrize("change, message", [
    ({"limits": {"h_min_m": 60.0, "h_max_m": 200.0, "radius_m": 5.0}}, "<dict>: limits.radius_m: unknown key (check its spelling in docs/scenario.md)"),
    ({"limits": {"h_min_m": 200.0, "h_max_m": 60.0}}, "<dict>: limits.h_max_m: must exceed h_min_m (200.0), got 60.0"),
    ({"route": {"start": ROUTE["start"]}}, "<dict>: route.goal: missing required key"),
])
def test_from_dict_refuses_as_the_file_would(change, message):
    data = {"terrain": {"file": str(shipped_dem())}, "route": ROUTE, "limits": {"h_min_m": 60.0, "h_max_m": 200.0}, **change}
    with pytest.raises(gp.InputError) as err:
        gp.Scenario.from_dict(data)
    assert str(err.value) == message


# ----------------------------------------------------------------------------- planning


def test_plan_is_reproducible_and_its_mission_is_the_gated_one(default, tiny_plan):
    again = gp.plan(default, replace(TINY, force=True))
    np.testing.assert_array_equal(again.path, tiny_plan.path)
    assert tiny_plan.path.shape == (default.n_waypoints + 2, 3)
    np.testing.assert_allclose(tiny_plan.path[0], default.start)  # start and goal are the scenario's
    np.testing.assert_allclose(tiny_plan.path[-1], default.goal)
    assert [it.command for it in tiny_plan.mission.items[:2]] == [m.CMD_NAV_WAYPOINT, m.CMD_NAV_TAKEOFF]
    assert tiny_plan.mission.items[-1].command == m.CMD_NAV_LAND
    assert len(tiny_plan.mission.fence) == 4  # the scenario's threats go up as its fence
    assert tiny_plan.mission_check.legs[0].kind == "takeoff"


def test_an_unforced_broken_path_gets_no_mission(default, monkeypatch):
    """A path that breaks a limit is never made a mission unless forced (here the pipeline's
    real outcome with a violation added)."""
    import gcs_planner.planning.pipeline as pipeline

    real = pipeline.plan_path
    broken = Violation(Kind.TURN, Ref(Scope.PATH, waypoint=3), 61.0, 45.0)
    monkeypatch.setattr(pipeline, "plan_path", lambda *a, **kw: replace(real(*a, **kw), violations=[broken]))
    result = gp.plan(default, TINY)
    assert result.mission is None and result.mission_check is None and not result.passed
    forced = gp.plan(default, replace(TINY, force=True))
    assert forced.mission is not None and forced.all_violations[0] is broken


def test_write_plan_refuses_a_broken_plan_and_writes_nothing(tiny_plan, tmp_path):
    turn = Violation(Kind.TURN, Ref(Scope.PATH, waypoint=3), 61.0, 45.0)
    cases = [(replace(tiny_plan, violations=[turn], options=TINY), "planned path breaks 1 hard limit(s), no files written"),
             (replace(tiny_plan, violations=[], options=TINY,
                      mission_check=replace(tiny_plan.mission_check, violations=[turn, turn])),
              "the mission breaks 2 hard limit(s), no files written")]
    for result, start in cases:
        with pytest.raises(gp.HardLimitsBroken) as err:
            gp.write_plan(result, tmp_path / "out")
        assert str(err.value).startswith(start + " (force=True writes them anyway): turn of 61.0 deg")
        assert user_message(err.value).startswith(start + " (--force writes them anyway): turn of 61.0 deg")
        assert err.value.exit_code == 1 and not (tmp_path / "out").exists()


def test_check_path_reads_a_path_file_as_the_array(default, tiny_plan, tmp_path):
    from gcs_planner.mission.pathfile import save_path

    save_path(tmp_path / "p.json", tiny_plan.path)
    from_file, from_array = gp.check_path(default, tmp_path / "p.json"), gp.check_path(default, tiny_plan.path)
    assert from_file.violations == from_array.violations  # the file keeps 6 decimals of each coordinate
    assert from_file.to_dict()["total"] == pytest.approx(float(tiny_plan.cost.total), rel=1e-6)


# ----------------------------------------------------------------------------- the gate and the vehicle


def test_the_gate_refuses_a_steep_climb_unless_forced(tmp_path):
    steep = m.Mission(route(3, climb_to=100.0))  # 70 m up over 10 m: ~82 deg
    with pytest.raises(gp.HardLimitsBroken) as err:
        gp.gate_upload(steep)
    assert str(err.value).startswith("mission breaks 1 hard limit(s), nothing sent (force=True sends it anyway): ")
    assert err.value.violations[0].kind == "climb"
    assert math.degrees(math.atan2(70.0, 10.0)) == pytest.approx(err.value.violations[0].value, abs=0.5)
    m.write_plan(tmp_path / "steep.plan", steep)
    with pytest.raises(gp.HardLimitsBroken, match=r"^.*steep\.plan: mission breaks 1 hard limit"):
        gp.gate_upload(tmp_path / "steep.plan")
    forced = gp.gate_upload(steep, force=True)
    assert [v.kind for v in forced.check.violations] == ["climb"]
    assert forced.lists == {m.MISSION_TYPE_MISSION: steep.items}


def test_upload_verify_and_home_per_autopilot():
    mission = m.Mission(route(4), fence(2))
    with MockVehicle(config=VehicleConfig(autopilot="px4")) as mock, gp.connect(mock.url, item_timeout_s=0.2) as vehicle:
        sent = vehicle.upload(mission, verify=True)
        assert vehicle.autopilot == gp.Autopilot.PX4 == "px4"
        assert not sent.home_sent and sent.counts == {"mission": 6, "fence": 2}  # PX4 would fly seq 0: not sent
        assert [it.command for it in mock.mission()] == [it.command for it in mission.items[1:]]
        record = gp.flight_record(sent)
        assert not record.home_at_seq0 and record.items[0].command == m.CMD_NAV_TAKEOFF and record.items[0].seq == 0
        assert vehicle.verify(mission) == [] and vehicle.verify(mission, gp.MissionType.FENCE) == []
        assert vehicle.verify(m.Mission(route(5)))[0] == "vehicle holds 6 items, 7 were sent"
    with MockVehicle(config=VehicleConfig(autopilot="ardupilot")) as mock, gp.connect(mock.url, item_timeout_s=0.2) as vehicle:
        sent = vehicle.upload(mission, verify=True)  # ArduPilot keeps home at seq 0 (and overwrites it): sent
        assert sent.home_sent and len(mock.mission()) == 7 and gp.flight_record(sent).home_at_seq0
        held = vehicle.download([gp.MissionType.MISSION])
        assert held.counts == {"mission": 7} and held.home_known
        assert [it.x for it in held.mission.items[1:]] == [it.x for it in mission.items[1:]]


def test_a_failed_fence_upload_puts_the_previous_pair_back():
    previous, old_fence = route(2), fence(1)
    with MockVehicle(config=VehicleConfig(capacity=10, uptime_at_start_s=600)) as mock:  # room for the 9-item mission, not the 12-item fence
        mock.load(previous)
        mock.load(old_fence, m.MISSION_TYPE_FENCE)
        with gp.connect(mock.url, item_timeout_s=0.2) as vehicle, pytest.raises(VehicleRejected) as err:
            vehicle.upload(m.Mission(route(6), fence(12)))
        assert err.value.result_name.startswith("MAV_MISSION_NO_SPACE")
        assert err.value.__notes__ == ["the fence upload failed after the mission; restored the vehicle's previous "
                                       "mission, so it holds its previous mission and fence as before"]
        assert [it.x for it in mock.mission()] == [it.x for it in previous]
        assert mock.mission(m.MISSION_TYPE_FENCE) == old_fence


def test_mission_types_by_name():
    assert gp.MissionType.parse("fence") is gp.MissionType.FENCE == m.MISSION_TYPE_FENCE
    assert gp.MissionType.parse(255) is gp.MissionType.ALL and gp.MissionType.ALL.label == "all"
    with pytest.raises(gp.InputError, match="mission_type: unknown value 'fences'; expected one of mission, fence, rally, all"):
        gp.MissionType.parse("fences")


def test_check_of_a_mission_takes_a_shipped_name_and_the_no_fly_zones(tiny_plan, tmp_path, capsys):
    """`check SCENARIO MISSION` reads SCENARIO as `plan` does (a shipped name too) and adds --no-fly."""
    import json

    from gcs_planner.cli import main

    mission = replace(tiny_plan.mission, fence=())
    m.write_plan(tmp_path / "m.plan", mission)
    mid = mission.items[len(mission.items) // 2]
    lat, lon = mid.lat, mid.lon
    square = [[lon - 0.002, lat - 0.002], [lon + 0.002, lat - 0.002], [lon + 0.002, lat + 0.002],
              [lon - 0.002, lat + 0.002], [lon - 0.002, lat - 0.002]]
    zone = {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
                                                       "geometry": {"type": "Polygon", "coordinates": [square]}}]}
    (tmp_path / "zone.geojson").write_text(json.dumps(zone))
    capsys.readouterr()
    plain = main(["check", "default", str(tmp_path / "m.plan"), "--json"])
    kinds = {v["kind"] for v in json.loads(capsys.readouterr().out)["violations"]}
    zoned = main(["check", "default", str(tmp_path / "m.plan"), "--json", "--no-fly", str(tmp_path / "zone.geojson")])
    zoned_kinds = {v["kind"] for v in json.loads(capsys.readouterr().out)["violations"]}
    assert "no-fly" not in kinds and "no-fly" in zoned_kinds and zoned == 1, (plain, kinds, zoned_kinds)


def test_plan_options_take_the_enums_or_their_names():
    assert gp.PlanOptions(alt_frame="amsl", finish="rtl") == gp.PlanOptions(alt_frame=gp.AltFrame.AMSL,
                                                                             finish=gp.Finish.RTL)
    assert gp.PlanOptions().alt_frame is gp.AltFrame.RELATIVE and gp.PlanOptions().finish is gp.Finish.LAND
    with pytest.raises(gp.InputError, match=r"^alt_frame: unknown value 'agl'; expected one of amsl, relative, terrain$"):
        gp.PlanOptions(alt_frame="agl")
    from gcs_planner.cost.choices import Kernel
    from gcs_planner.optim.choices import Algorithm

    options = gp.PlanOptions(algorithm="rwoa", kernel="numpy")
    assert options.algorithm is Algorithm.RWOA and options.kernel is Kernel.NUMPY and gp.PlanOptions().algorithm is None
    with pytest.raises(gp.InputError, match=r"^algorithm: unknown value 'pso'; expected one of rwoa, woa, "):
        gp.PlanOptions(algorithm="pso")


def test_the_namespace_loads_on_first_use():
    """`import gcs_planner` imports none of the API (a CLI verb loads only what it calls); each
    public name resolves to its one definition, an unknown one is an AttributeError."""
    import subprocess
    import sys

    code = ("import sys, gcs_planner; print(sorted(m for m in sys.modules if m.startswith('gcs_planner.')));"
            "gcs_planner.connect; print('gcs_planner.api.vehicle' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120).stdout.splitlines()
    assert out == ["['gcs_planner.version']", "True"]
    from gcs_planner.api.vehicle import connect

    assert gp.connect is connect and set(gp.__all__) <= set(dir(gp))
    with pytest.raises(AttributeError, match="no attribute 'plot'"):
        gp.plot
