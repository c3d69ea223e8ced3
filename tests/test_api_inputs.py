"""Bad input to the Python API is an InputError naming the argument and the reason, in the CLI's
ranges: never a bare TypeError/ValueError/IndexError/AttributeError, a hang, or a silent run.

The ranges are the CLI's `--pop` [2, 1e6], `--iters` [1, 1e6], `--seed` [0, 2**32 - 1] and
`--rtl-alt` [0, 10000]; the path rule is the path file's (at least start and goal, three
finite numbers a row).
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

import gcs_planner as gp
from gcs_planner import mission as m
from gcs_planner.cli import options as cli_options
from gcs_planner.sim.vehicle import MockVehicle

pytestmark = pytest.mark.timeout(300)
NAN, INF = float("nan"), float("inf")


@pytest.fixture(scope="module")
def default():
    return gp.load_scenario()


@pytest.mark.parametrize("field, value, reason", [
    ("iterations", NAN, "must be an integer in [1, 1000000], got nan"),  # used to hang gp.plan
    ("iterations", -1, "must be an integer in [1, 1000000], got -1"),
    ("iterations", 0, "must be an integer in [1, 1000000], got 0"),
    ("iterations", 1_000_001, "must be an integer in [1, 1000000], got 1000001"),
    ("population", 0, "must be an integer in [2, 1000000], got 0"),  # used to plan and return passed=False
    ("population", -1, "must be an integer in [2, 1000000], got -1"),
    ("population", 1, "must be an integer in [2, 1000000], got 1"),
    ("population", True, "must be an integer in [2, 1000000], got True"),  # a bool is not a count
    ("population", 2.5, "must be an integer in [2, 1000000], got 2.5"),  # used to be a TypeError
    ("seed", "x", "must be an integer in [0, 4294967295], got 'x'"),  # used to be a TypeError
    ("seed", -1, "must be an integer in [0, 4294967295], got -1"),
    ("seed", 2**32, "must be an integer in [0, 4294967295], got 4294967296"),
    ("kernel", "x", "unknown value 'x'; expected one of auto, numpy, numba"),  # used to be a bare ValueError
    ("rtl_alt_m", NAN, "must be a finite number in [0, 10000], got nan"),
    ("rtl_alt_m", -10, "must be a finite number in [0, 10000], got -10"),
    ("rtl_alt_m", 10_000.5, "must be a finite number in [0, 10000], got 10000.5"),
    ("rtl_alt_m", "15", "must be a finite number in [0, 10000], got '15'"),
    ("time_budget_s", INF, "must be a finite positive number, got inf"),  # would plan forever
    ("time_budget_s", NAN, "must be a finite positive number, got nan"),
    ("time_budget_s", 0, "must be a finite positive number, got 0"),
    ("time_budget_s", "1", "must be a finite positive number, got '1'"),
    ("force", "no", "must be True or False, got 'no'"),  # "no" is truthy: it would force
])
def test_plan_options_refuse_out_of_range_values(field, value, reason):
    with pytest.raises(gp.InputError) as err:
        gp.PlanOptions(**{field: value})
    assert (err.value.field, err.value.reason) == (field, reason)
    assert str(err.value) == f"{field}: {reason}"


@pytest.mark.parametrize("field, low, high, flag", [
    ("population", 2, 1_000_000, "pop"), ("iterations", 1, 1_000_000, "iters"), ("seed", 0, 2**32 - 1, "seed")])
def test_plan_options_take_the_cli_bounds_themselves(field, low, high, flag):
    for value, expected in ((low, low), (high, high), (np.int64(low), low)):  # numpy integers are integers
        taken = getattr(gp.PlanOptions(**{field: value}), field)
        assert taken == expected and type(taken) is int
    parse = cli_options.bounded_int(low, high) if flag != "seed" else cli_options.seed
    assert parse(str(high)) == high and parse(str(low)) == low
    with pytest.raises(argparse.ArgumentTypeError):
        parse(str(high + 1))


def test_rtl_alt_range_is_the_cli_one():
    assert gp.PlanOptions(rtl_alt_m=0).rtl_alt_m == 0.0 and gp.PlanOptions(rtl_alt_m=10_000).rtl_alt_m == 10_000.0
    assert cli_options.rtl_alt_m("10000") == 10_000.0
    with pytest.raises(argparse.ArgumentTypeError):
        cli_options.rtl_alt_m("10000.5")


def test_plan_refuses_a_nan_iteration_count_before_planning(default):
    """The call that used to loop for ever: now refused where the options are made."""
    with pytest.raises(gp.InputError, match=r"^iterations: must be an integer"):
        gp.plan(default, gp.PlanOptions(algorithm="rwoa", population=20, iterations=NAN, seed=7))


def test_a_numpy_population_plans_as_the_int_would(default):
    as_numpy = gp.plan(default, gp.PlanOptions(algorithm="rwoa", population=np.int64(20), iterations=np.int32(2), seed=7))
    as_int = gp.plan(default, gp.PlanOptions(algorithm="rwoa", population=20, iterations=2, seed=7))
    assert type(as_numpy.options.population) is int and np.array_equal(as_numpy.path, as_int.path)


# ----------------------------------------------------------------------------- paths

def _nan_cell(s):
    W = np.linspace(s.start, s.goal, 5)
    W[2, 1] = NAN
    return W


def _inf_cell(s):
    W = np.linspace(s.start, s.goal, 5)
    W[3, 2] = INF
    return W


AT_LEAST_2 = "must be a list of at least 2 [x, y, h] points (start and goal)"
ROW = "must be [x, y, h] with three finite numbers within ±1e+07, got "


@pytest.mark.parametrize("make, field, reason", [
    (_nan_cell, "path[2]", ROW),  # used to be an IndexError after RuntimeWarnings
    (_inf_cell, "path[3]", ROW),
    (lambda s: np.linspace(s.start, s.goal, 5)[:, 0], "path[0]", ROW),  # 1-D: IndexError
    (lambda s: None, "path", AT_LEAST_2),  # IndexError
    (lambda s: np.zeros((4, 2)), "path[0]", ROW + "[0.0, 0.0]"),  # ValueError
    (lambda s: np.zeros((0, 3)), "path", AT_LEAST_2),  # ValueError
    (lambda s: np.array([s.start]), "path", AT_LEAST_2),  # one waypoint used to pass
    (lambda s: [list(s.start), ["a", "b", "c"]], "path[1]", ROW + "['a', 'b', 'c']"),  # strings: ValueError
    (lambda s: np.array([["1", "2", "3"], ["4", "5", "6"]]), "path[0]", ROW + "['1', '2', '3']"),
    (lambda s: [[0.0, 0.0, 100.0], [1.0, 2.0, True]], "path[1]", ROW + "[1.0, 2.0, True]"),  # JSON refuses bools too
    (lambda s: [[0.0, 0.0, 100.0], [1.0, 2.0, 2e7]], "path[1]", ROW + "[1.0, 2.0, 20000000.0]"),
])
def test_check_path_refuses_a_malformed_array_by_the_path_file_rule(default, make, field, reason):
    with pytest.raises(gp.InputError) as err:
        gp.check_path(default, make(default))
    assert err.value.field == field and err.value.reason.startswith(reason)


def test_a_path_array_and_its_path_file_are_refused_alike(default, tmp_path):
    """The same malformed waypoints, as an array and as the path file `evaluate` reads: the same
    reason, field `path[i]` or `waypoints[i]`."""
    for rows, index in (([[0.0, 0.0, 100.0]], None), ([[0.0, 0.0, 100.0], [1.0, 2.0]], 1)):
        (tmp_path / "p.json").write_text(json.dumps({"waypoints": rows}))
        with pytest.raises(gp.InputError) as from_file:
            gp.check_path(default, tmp_path / "p.json")
        with pytest.raises(gp.InputError) as from_array:
            gp.check_path(default, rows)
        assert from_file.value.reason == from_array.value.reason
        assert (from_file.value.field, from_array.value.field) == (
            ("waypoints", "path") if index is None else (f"waypoints[{index}]", f"path[{index}]"))


def test_check_path_takes_lists_tuples_and_integer_arrays_as_the_float_array(default):
    W = np.rint(np.linspace(default.start, default.goal, default.n_waypoints + 2))
    expected = gp.check_path(default, W)
    for same in (W.astype(np.int64), W.tolist(), tuple(map(tuple, W.tolist()))):
        got = gp.check_path(default, same)
        assert got.cost.total == expected.cost.total and got.violations == expected.violations


# ----------------------------------------------------------------------------- missions

MISSION = "must be a Mission or a mission file or plan folder, got "


@pytest.mark.parametrize("bad, kind", [(None, "NoneType"), (5, "int"), (m.home_item(47.4, 8.5, 488.0), "MissionItem")])
def test_check_mission_and_the_upload_gate_refuse_a_non_mission(bad, kind):
    for call in (gp.check_mission, gp.gate_upload):
        with pytest.raises(gp.InputError) as err:
            call(bad)  # used to be an AttributeError
        assert (err.value.field, err.value.reason) == ("mission", MISSION + kind)


def _mission():
    lat, lon = 47.3977419, 8.5455938
    return m.Mission((m.home_item(lat, lon, 488.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, lat, lon, 30.0),
                      m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, lat + 1.2e-4, lon, 30.0),
                      m.MissionItem.at(3, m.CMD_NAV_RETURN_TO_LAUNCH, 0.0, 0.0, 0.0)))


@pytest.mark.parametrize("value", [NAN, -10, INF, 10_001])
def test_the_gate_refuses_an_rtl_altitude_out_of_range(value):
    assert gp.check_mission(_mission(), rtl_alt_m=10_000).passed  # the top of the range is taken
    for call in (gp.check_mission, gp.gate_upload):
        with pytest.raises(gp.InputError) as err:
            call(_mission(), rtl_alt_m=value)
        assert err.value.field == "rtl_alt_m" and err.value.reason.startswith("must be a finite number in [0, 10000]")


def test_upload_refuses_none_and_a_nan_rtl_altitude_and_sends_nothing():
    with MockVehicle() as mock, gp.connect(mock.url, item_timeout_s=0.2) as vehicle:
        with pytest.raises(gp.InputError, match=r"^mission: must be a Mission"):
            vehicle.upload(None)
        with pytest.raises(gp.InputError, match=r"^rtl_alt_m: must be a finite number"):
            vehicle.upload(_mission(), rtl_alt_m=NAN)
        assert mock.mission() == ()
