"""What a scenario's fields accept when they enter: the optimizer's algorithm is refused at load
(not at plan time) when it names no registered optimiser, and `Scenario.from_dict` takes numpy's
real scalars, which integrators pass, as the numbers they hold (reviewer bug 2)."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import gcs_planner as gp
from gcs_planner.choices import Algorithm
from gcs_planner.optim import ALGORITHMS
from gcs_planner.optim import choices as optim_choices

from conftest import BASE
from test_hostile_inputs import assert_refused

# the names docs/scenario.md lists for [optimizer] algorithm, in the enum's order
ALLOWED = "rwoa, woa, hho, ga, woa+rrt, woa+cos, woa+w_rising, woa+w_falling, rwoa_falling, hybrid"


def test_the_algorithm_enum_has_one_home_and_names_every_registered_optimiser():
    assert optim_choices.Algorithm is Algorithm  # re-exported, not a twin
    assert set(ALGORITHMS) == set(Algorithm)
    assert ", ".join(Algorithm) == ALLOWED


@pytest.mark.parametrize("verb", ["plan", "evaluate", "check"])
def test_an_unknown_algorithm_in_a_scenario_file_is_refused_when_it_is_read(make_scenario, tmp_path, capsys, verb):
    scenario = make_scenario(edit=lambda d: d.update(optimizer={"algorithm": "nope"}))
    path = tmp_path / "p.json"
    path.write_text('{"waypoints": [[10, 10, 150], [110, 10, 150], [210, 10, 150]]}')
    argv = [verb, str(scenario)] + ([] if verb == "plan" else [str(path)])
    assert_refused(capsys, argv, 2, f"{scenario}: optimizer.algorithm: unknown value 'nope'; expected one of {ALLOWED}")
    assert not (tmp_path / "plans").exists()  # nothing half-written


@pytest.mark.parametrize("name", ["RWOA", "rwoa ", "", "ompl"])
def test_from_dict_refuses_a_misspelt_algorithm_naming_the_field(tmp_path, name):
    with pytest.raises(gp.InputError) as err:
        gp.Scenario.from_dict(_tables(tmp_path, optimizer={"algorithm": name}), base_dir=tmp_path)
    assert str(err.value) == f"{tmp_path / '<dict>'}: optimizer.algorithm: unknown value {name!r}; expected one of {ALLOWED}"


def test_every_listed_algorithm_loads_as_the_enum(tmp_path):
    for name in ALLOWED.split(", "):
        s = gp.Scenario.from_dict(_tables(tmp_path, optimizer={"algorithm": name}), base_dir=tmp_path)
        assert s.optimizer.algorithm is Algorithm(name)
    assert gp.Scenario.from_dict(_tables(tmp_path), base_dir=tmp_path).optimizer.algorithm is Algorithm.HYBRID


def _tables(tmp_path, **changes) -> dict:
    np.save(tmp_path / "flat.npy", np.zeros((301, 301)))
    data = copy.deepcopy(BASE)
    data.update(changes)
    return data


def test_from_dict_takes_numpy_real_scalars_as_the_numbers_they_hold(tmp_path):
    plain = gp.Scenario.from_dict(_tables(tmp_path, optimizer={"population": 40, "seed": 3}), base_dir=tmp_path)
    data = _tables(tmp_path, optimizer={"population": np.int64(40), "seed": np.uint8(3)})
    data["limits"] = {"h_min_m": np.float32(100.0), "h_max_m": np.float64(200.0), "drone_size_m": np.int32(1),
                      "danger_distance_m": np.float16(10.0)}
    data["route"] = {"start": [np.float32(10.0), 10.0, np.int64(150)], "goal": (210.0, np.float64(10.0), 150.0),
                     "interior_waypoints": np.int16(1)}
    numpy = gp.Scenario.from_dict(data, base_dir=tmp_path)
    assert numpy.limits == plain.limits and numpy.n_waypoints == 1
    assert (numpy.optimizer.population, numpy.optimizer.seed) == (40, 3) and type(numpy.optimizer.seed) is int
    np.testing.assert_array_equal(numpy.start, [10.0, 10.0, 150.0])
    np.testing.assert_array_equal(numpy.goal, plain.goal)


@pytest.mark.parametrize("value, shown", [
    (np.float32("nan"), "nan"), (np.float64("inf"), "inf"), (np.bool_(True), "True"), ("100", "'100'"),
    (np.str_("100"), "'100'"), (np.complex64(100), "(100+0j)"),
])
def test_from_dict_still_refuses_numpy_nan_inf_bools_and_strings_as_numbers(tmp_path, value, shown):
    data = _tables(tmp_path)
    data["limits"] = {**data["limits"], "h_min_m": value}
    with pytest.raises(gp.InputError) as err:
        gp.Scenario.from_dict(data, base_dir=tmp_path)
    assert str(err.value).startswith(f"{tmp_path / '<dict>'}: limits.h_min_m: ") and shown in str(err.value), str(err.value)


def test_from_dict_refuses_a_numpy_bool_where_an_integer_goes(tmp_path):
    data = _tables(tmp_path, optimizer={"seed": np.bool_(False)})
    with pytest.raises(gp.InputError, match=r"<dict>: optimizer\.seed: "):
        gp.Scenario.from_dict(data, base_dir=tmp_path)
