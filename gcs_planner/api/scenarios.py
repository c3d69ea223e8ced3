"""Scenarios for the API: a shipped one by name, a TOML file, or (`Scenario.from_dict`) a dict."""

from __future__ import annotations

from pathlib import Path

from ..data import scenario_path
from ..world.loader import load_scenario as _load_file
from ..world.scenario import Scenario


def load_scenario(source: str | Path | None = None, *, dem: str | Path | None = None,
                  no_fly: tuple[str | Path, ...] = ()) -> Scenario:
    """A validated scenario: `source` is a scenario TOML file, the name of a shipped scenario
    (`gcs-planner scenarios`), or None for the shipped default. `dem` replaces its terrain file,
    `no_fly` adds zone files (.plan geofence, GeoJSON, KML). Bad input is an `InputError`
    naming the file, the field and the reason.

    >>> scenario = load_scenario()  # the shipped default, over real USGS terrain
    >>> scenario.name, scenario.n_waypoints, len(scenario.threats)
    ('Jacksboro fault survey', 12, 4)
    >>> load_scenario("ridge_nofly").source.name
    'ridge_nofly.toml'
    """
    return _load_file(scenario_path(source), dem=dem, no_fly=tuple(no_fly))
