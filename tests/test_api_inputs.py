"""Bad input to the Python API is an InputError naming the argument and the reason, in the CLI's
ranges: never a bare TypeError/ValueError/IndexError/AttributeError, a hang, or a silent run.

The ranges are the CLI's `--pop` [2, 1e6], `--iters` [1, 1e6], `--seed` [0, 2**32 - 1] and
`--rtl-alt` [0, 10000]; the path rule is the path file's (at least start and goal, three
finite numbers a row).
"""

from __future__ import annotations

import argparse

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


# ----------------------------------------------------------------------------- the gate's RTL altitude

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



def test_upload_refuses_a_nan_rtl_altitude_and_sends_nothing():
    with MockVehicle() as mock, gp.connect(mock.url, item_timeout_s=0.2) as vehicle:
        with pytest.raises(gp.InputError, match=r"^rtl_alt_m: must be a finite number"):
            vehicle.upload(_mission(), rtl_alt_m=NAN)
        assert mock.mission() == ()
