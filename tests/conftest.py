"""Shared fixtures: small scenarios on synthetic terrain, written as real files."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER_DEM = REPO.parent / "shared" / "dem" / "ChrismasTerrain.tif"


def to_toml(data: dict, prefix: str = "") -> str:
    """Enough TOML for test scenarios: scalars, lists, nested tables, arrays of tables."""
    lines, tables = [], []
    for key, value in data.items():
        if isinstance(value, dict):
            tables.append((key, value))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            tables.append((key, value))
        else:
            lines.append(f"{key} = {_value(value)}")
    out = "\n".join(lines) + "\n"
    for key, value in tables:
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out += f"\n[{name}]\n" + to_toml(value, f"{name}.")
        else:
            for item in value:
                out += f"\n[[{name}]]\n" + to_toml(item, f"{name}.")
    return out


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(v)


BASE = {
    "name": "unit",
    "terrain": {"file": "flat.npy", "frame": "metric", "cell_size_m": 1.0, "sampling": "bilinear"},
    "route": {"start": [10.0, 10.0, 150.0], "goal": [210.0, 10.0, 150.0], "interior_waypoints": 1},
    "limits": {"h_min_m": 100.0, "h_max_m": 200.0, "drone_size_m": 1.0, "danger_distance_m": 10.0},
    "threats": [{"center": [150.0, 250.0, 150.0], "radius_m": 10.0}],
    "cost": {"weights": [5.0, 1.0, 10.0, 1.0], "smoothness": "paper"},
}


@pytest.fixture
def make_scenario(tmp_path):
    """Write terrain + scenario files; returns the scenario path. `edit(dict)` mutates the TOML data."""

    def _make(terrain: np.ndarray | None = None, edit=None, name: str = "scenario.toml") -> Path:
        data = copy.deepcopy(BASE)
        np.save(tmp_path / "flat.npy", np.zeros((301, 301)) if terrain is None else terrain)
        if edit is not None:
            edit(data)
        path = tmp_path / name
        path.write_text(to_toml(data))
        return path

    return _make


@pytest.fixture
def paper_dem() -> Path:
    if not PAPER_DEM.is_file():
        pytest.skip(f"the paper's DEM is not at {PAPER_DEM}")
    return PAPER_DEM
