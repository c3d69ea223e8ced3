"""Rebuild a plan folder's `view.html` from the files the plan wrote (path.json, report.json).

So an operator can regenerate the page after an upgrade, or for a plan copied from another
machine, without planning again.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError
from ..mission.pathfile import load_path
from ..world.loader import load_scenario
from ..world.scenario import Scenario
from .plan_page import PlanView, view_of_path


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(path, None, f"not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(path, None, "must be a JSON object")
    return data


def view_of_plan_dir(folder: str | Path, scenario: str | Path | None = None, dem: str | None = None,
                     kernel: str = "auto", no_fly: tuple[str | Path, ...] = ()) -> PlanView:
    """The page of a plan folder. The scenario is path.json's `scenario` unless given; the terrain the
    report names is used when it still exists (a plan made with --dem shows that DEM). The plan's
    --no-fly files are not recorded: give them again as `no_fly`."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(folder, None, "no such plan folder")
    path_file = folder / "path.json"
    W = load_path(path_file)
    meta = _read_json(path_file)
    report = _read_json(folder / "report.json") if (folder / "report.json").is_file() else {}
    name = scenario or meta.get("scenario")
    if not isinstance(name, str) or not name:
        raise InputError(path_file, "scenario", "names no scenario: give one with --scenario")
    if not Path(name).is_file():
        raise InputError(path_file, "scenario", f"scenario {name!r} not found (relative to the current folder): "
                         "give it with --scenario")
    if dem is None:
        terrain = (report.get("scenario") or {}).get("terrain")
        dem = terrain if isinstance(terrain, str) and Path(terrain).is_file() else None
    s: Scenario = load_scenario(name, dem=dem, no_fly=no_fly)
    return view_of_path(s, W, report, kernel)
