"""The benchmark suite (issue 25, item 1): realistic WGS84 scenarios, by name.

    from benchmarks.scenarios import SUITE, load
    scenario = load("jb_wall_gap")

The files are this folder's `*.toml` (written by `generate.py`); scenarios on the synthetic
DEM need `dem/synthetic_ridges.tif`, which `ensure_dem` writes (seeded, identical everywhere)
the first time it is needed, since it is too large to commit.
"""

from __future__ import annotations

from pathlib import Path

from gcs_planner.world.loader import load_scenario
from gcs_planner.world.scenario import Scenario

HERE = Path(__file__).resolve().parent
SYNTHETIC_DEM = "dem/synthetic_ridges.tif"  # relative to HERE
SUITE: dict[str, Path] = {p.stem: p for p in sorted(HERE.glob("*.toml"))}


def ensure_dem() -> Path:
    """The synthetic DEM's path, written first if absent."""
    path = HERE / SYNTHETIC_DEM
    if not path.is_file():
        from .generate import write_dem

        write_dem(path)
    return path


def load(name: str) -> Scenario:
    """The suite scenario `name`, through the loader every user goes through."""
    if name not in SUITE:
        raise KeyError(f"no suite scenario {name!r}; expected one of {', '.join(SUITE)}")
    if SYNTHETIC_DEM in SUITE[name].read_text(encoding="utf-8"):
        ensure_dem()
    return load_scenario(SUITE[name])
