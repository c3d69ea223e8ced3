"""Check a path or a mission against the hard limits, as `gcs-planner evaluate`/`check` do.

`check_path` scores a path (F1-F4, total) and lists its broken hard limits, a path that does not
run from the scenario's start to its goal among them; `check_mission` is the mission gate `plan`
and every upload run: the mission as the vehicle will fly it, leg by leg, the RTL return included.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..checks.mission import DEFAULT_RTL_ALT_M, MissionCheck
from ..checks.mission import check_mission as _gate
from ..checks.path import check_path as _path_limits
from ..checks.path import start_goal_violations
from ..checks.violation import Kind, Violation
from ..cost.model import CostBreakdown, CostModel
from ..errors import InputError
from ..mission.files import read_mission
from ..mission.items import Mission
from ..mission.pathfile import load_path
from ..mission.route import MAX_RTL_ALT_M
from ..values import checked_number, finite_or_none, waypoint_rows
from ..world.scenario import Scenario

COST_TERMS = ("F1", "F2", "F3", "F4", "total")


@dataclass(frozen=True)
class PathCheck:
    """A path's cost breakdown and its broken hard limits.

    `violations` answers "may this path be flown for this scenario?": a path whose first point
    is not the start or last not the goal (`Kind.ENDPOINT`, listed first) fails it like a broken
    limit along the path, since the legs from the start and to the goal were never checked.
    Research scoring (`evaluate`) reads `along_path` and `endpoints` apart: it scores any path.
    `feasible` is the cost model's finite total and the path on the DEM: off the DEM the
    terrain is unknown, so no clearance there is proven, whatever the model extrapolated.
    """

    cost: CostBreakdown
    violations: list[Violation]

    @property
    def endpoints(self) -> list[Violation]:
        """The ends that are not the scenario's start and goal (empty when the path runs start to goal)."""
        return [v for v in self.violations if v.kind is Kind.ENDPOINT]

    @property
    def along_path(self) -> list[Violation]:
        """The limits broken along the path itself, whatever its ends."""
        return [v for v in self.violations if v.kind is not Kind.ENDPOINT]

    @property
    def feasible(self) -> bool:
        return bool(self.cost.feasible) and not any(v.kind == "area" for v in self.violations)

    @property
    def passed(self) -> bool:
        """True when no hard limit is broken."""
        return not self.violations

    def to_dict(self) -> dict:
        """As `gcs-planner check --json` prints it: F1-F4, total (None for inf), feasible, violations."""
        body = {key: finite_or_none(getattr(self.cost, key)) for key in COST_TERMS}
        body["feasible"] = self.feasible
        body["violations"] = [v.to_dict() for v in self.violations]
        return body

    def scored_dict(self) -> dict:
        """As `gcs-planner evaluate --json` prints it: `to_dict` with the violations along the path,
        and the ends that are not start and goal as "endpoints" (only when there are any)."""
        body = {**self.to_dict(), "violations": [v.to_dict() for v in self.along_path]}
        if self.endpoints:
            body["endpoints"] = [v.to_dict() for v in self.endpoints]
        return body


def check_path(scenario: Scenario, path: np.ndarray | str | Path, *, kernel: str = "auto") -> PathCheck:
    """Score `path` ((N, 3) waypoints x, y, h, start and goal included; or a path JSON file) and
    check its hard limits: that it runs from the start to the goal (within
    `checks.violation.ENDPOINT_TOLERANCE_M`), turn, climb, altitude band, threat, terrain and
    no-fly clearance.

    >>> import numpy as np
    >>> from gcs_planner import load_scenario
    >>> s = load_scenario()
    >>> straight = np.linspace(s.start, s.goal, s.n_waypoints + 2)  # 100 m up, through threats and ridges
    >>> check = check_path(s, straight)
    >>> check.passed, sorted({str(v.kind) for v in check.violations})
    (False, ['terrain', 'threat'])
    """
    W = load_path(path) if isinstance(path, (str, Path)) else path_array(path)
    cost = CostModel.from_scenario(scenario, kernel).evaluate(W)
    return PathCheck(cost, start_goal_violations(scenario, W) + _path_limits(scenario, W))


def check_mission(mission: Mission | str | Path, *, scenario: Scenario | None = None,
                  rtl_alt_m: float = DEFAULT_RTL_ALT_M) -> MissionCheck:
    """The mission gate: `mission` (a `Mission`, or a .waypoints/.plan file or plan folder) as the
    vehicle will fly it. A malformed mission is an `InputError`; broken hard limits are the
    result's `violations`. With a scenario, positions, terrain and threats are the scenario's;
    without one, altitudes resolve against home and only turn and climb are checked.

    >>> from gcs_planner import load_scenario, plan, PlanOptions
    >>> s = load_scenario()
    >>> result = plan(s, PlanOptions(algorithm="rwoa", population=20, iterations=3, seed=7, force=True))
    >>> gate = check_mission(result.mission, scenario=s)
    >>> [str(leg.kind) for leg in gate.legs][:2], str(gate.legs[-1].kind)
    (['takeoff', 'cruise'], 'landing')
    """
    items, source = mission_of(mission)
    return _gate(items, scenario=scenario, rtl_alt_m=checked_rtl_alt(rtl_alt_m), source=source)


def path_array(path: object) -> np.ndarray:
    """A caller's path as an (N, 3) float array, checked by the path file's rule
    (`values.waypoint_rows`): at least start and goal, three finite numbers a row; InputError
    naming `path` (and the row) otherwise, before a NaN reaches the cost model."""
    rows = path.tolist() if isinstance(path, np.ndarray) else path
    return np.array(waypoint_rows(rows, None, "path"), dtype=float)


def mission_of(mission: object) -> tuple[Mission, str | None]:
    """`mission` as a `Mission` and the file it came from (None for a `Mission`): a mission
    file or plan folder is read; anything else is an InputError naming `mission`."""
    if isinstance(mission, (str, os.PathLike)):
        return read_mission(mission), os.fspath(mission)
    if not isinstance(mission, Mission):
        raise InputError(None, "mission", f"must be a Mission or a mission file or plan folder, got {type(mission).__name__}")
    return mission, None


def checked_rtl_alt(rtl_alt_m: object) -> float:
    """The vehicle's RTL altitude above home, in the CLI's --rtl-alt range [0, MAX_RTL_ALT_M]
    (InputError naming `rtl_alt_m` otherwise): a NaN would make every RTL leg unprovable."""
    return float(checked_number(rtl_alt_m, "rtl_alt_m", 0.0, MAX_RTL_ALT_M))
