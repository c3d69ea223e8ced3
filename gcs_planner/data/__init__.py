"""Scenarios and terrain that ship inside the package, found with `importlib.resources`.

Why here and not beside the checkout: a wheel installs only the package, so `gcs-planner plan`
with no argument must find its default scenario and DEM in the installed package, from any
working directory. A scenario's relative paths resolve against its own file, so the shipped
ones point at `../dem/` inside this folder.
"""

from __future__ import annotations

import tomllib
from importlib.resources import files
from pathlib import Path

DEFAULT = "default"


def _folder() -> Path:
    # setuptools installs package data as plain files, so the resource is a real path
    return Path(str(files(__name__) / "scenarios"))


def shipped_scenarios() -> list[tuple[str, Path, str]]:
    """(name, path, description) of every shipped scenario, the default first."""
    out = []
    for path in sorted(_folder().glob("*.toml"), key=lambda p: (p.stem != DEFAULT, p.stem)):
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
        out.append((path.stem, path, str(doc.get("description", ""))))
    return out


def scenario_path(argument: str | Path | None) -> Path:
    """The scenario a command reads: the shipped default when none is given, a shipped scenario
    by name (`gcs-planner plan ridge_nofly`), else the file named (checked by the loader)."""
    if argument is None:
        return _folder() / f"{DEFAULT}.toml"
    path = Path(argument)
    if not path.exists() and path.suffix == "" and (_folder() / f"{path.name}.toml").is_file():
        return _folder() / f"{path.name}.toml"
    return path


def shipped_dem(name: str = "jacksboro_fault.asc") -> Path:
    return Path(str(files(__name__) / "dem" / name))
