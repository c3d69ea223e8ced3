"""Scenarios for the API: a shipped one by name, a TOML file, or (`Scenario.from_dict`) a dict."""

from __future__ import annotations

from pathlib import Path

from dataclasses import replace

from ..data import scenario_path
from ..values import checked_number
from ..world.loader import MAX_HEIGHT_M
from ..world.loader import load_scenario as _load_file
from ..world.loader import load_vehicle_file
from ..world.scenario import Scenario, VehicleSettings, Weather


def load_scenario(source: str | Path | None = None, *, dem: str | Path | None = None,
                  no_fly: tuple[str | Path, ...] = (), vehicle: VehicleSettings | str | Path | None = None,
                  wind: Weather | None = None, dem_accuracy_m: float | None = None) -> Scenario:
    """A validated scenario: `source` is a scenario TOML file, the name of a shipped scenario
    (`gcs-planner scenarios`), or None for the shipped default. `dem` replaces its terrain file,
    `no_fly` adds zone files (.plan geofence, GeoJSON, KML). `vehicle` replaces its [vehicle]
    (one airframe reused across scenarios: a `VehicleSettings`, or a TOML file with a [vehicle]
    table) and `wind` its [weather] (docs/energy.md; the CLI's --vehicle, --wind); `dem_accuracy_m`
    its [terrain] vertical_accuracy_m (the CLI's --dem-accuracy, docs/scenario.md). Bad input is
    an `InputError` naming the file, the field and the reason.

    >>> scenario = load_scenario()  # the shipped default, over real USGS terrain
    >>> scenario.name, scenario.n_waypoints, len(scenario.threats)
    ('Jacksboro fault survey', 12, 4)
    >>> load_scenario("ridge_nofly").source.name
    'ridge_nofly.toml'
    >>> windy = load_scenario(vehicle=VehicleSettings(battery_wh=120.0), wind=Weather(8.0, 270.0))
    >>> windy.vehicle.battery_wh, windy.weather.wind_from_deg
    (120.0, 270.0)
    """
    scenario = _load_file(scenario_path(source), dem=dem, no_fly=tuple(no_fly))
    if vehicle is not None:
        scenario = replace(scenario, vehicle=vehicle if isinstance(vehicle, VehicleSettings) else load_vehicle_file(vehicle))
    if wind is not None:
        scenario = replace(scenario, weather=wind)
    if dem_accuracy_m is not None:
        accuracy = float(checked_number(dem_accuracy_m, "dem_accuracy_m", 0.0, MAX_HEIGHT_M))
        scenario = replace(scenario, limits=scenario.limits.with_dem_accuracy(accuracy))
    return scenario
