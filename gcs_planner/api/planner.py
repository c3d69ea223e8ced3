"""Plan a scenario and write the plan folder: `plan(scenario, PlanOptions(...)) -> PlanResult`.

As pymoo's `minimize`: the options are one typed object, the result another, and planning never
raises for a path that breaks a hard limit; the result says so (`violations`, `passed`). What
refuses is writing: `write_plan` writes no file for a path or mission that breaks a limit
unless the plan was asked for with `force=True`.

The mission gate is part of planning: a path that passes becomes the mission the vehicle will
fly (`result.mission`, its fence included), and that mission is checked leg by leg, the RTL
return included (`result.mission_check`). Imports that only planning and writing need (OMPL,
the optimisers, the writers) happen when called, so `gcs-planner plan` can fork its picture
processes first.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ..checks.budget import check_population_fits
from ..checks.mission import DEFAULT_RTL_ALT_M
from ..cost.choices import Kernel
from ..errors import InputError
from ..mission.build import Finish
from ..mission.items import AltFrame, parse_choice
from ..optim.choices import Algorithm
from ..values import checked_number, is_finite_number
from ..world.loader import MAX_ITERATIONS, MAX_POPULATION, MAX_SEED
from ..world.scenario import Scenario
from .checking import checked_rtl_alt
from .gate import refuse_unless_forced

if TYPE_CHECKING:
    from ..checks.mission import MissionCheck
    from ..checks.violation import Violation
    from ..cost.model import CostBreakdown
    from ..mission.items import Mission
    from ..outputs.picture_workers import PictureWorkers
    from ..planning.pipeline import PlanOutcome


@dataclass(frozen=True)
class PlanOptions:
    """How to plan. None takes the scenario's `[optimizer]` value.

    `algorithm`: hybrid (default), rwoa (the paper's R*WOA), woa, hho, ga. `population` and
    `iterations` set the evaluation budget; `time_budget_s` (hybrid only) plans for that wall
    time instead. `alt_frame` (relative, amsl, terrain) and `finish` (land, rtl) shape the
    mission; `rtl_alt_m` is the vehicle's RTL altitude the gate checks an RTL return at.
    `force` builds and writes the mission even when the path breaks a hard limit. `kernel`: the
    cost kernel (auto, numpy, numba). The choices are enums; their names as strings work too
    (`alt_frame="amsl"`), parsed here once (InputError naming the field otherwise). The numbers
    have the CLI's ranges (`--pop`, `--iters`, `--seed`, `--rtl-alt`: the loader's and
    `mission.route`'s bounds), checked here, so a NaN iteration count cannot hang `plan` and a
    population of 0 is refused rather than planned.
    """

    algorithm: Algorithm | None = None
    population: int | None = None
    iterations: int | None = None
    seed: int | None = None
    time_budget_s: float | None = None
    alt_frame: AltFrame = AltFrame.RELATIVE
    finish: Finish = Finish.LAND
    rtl_alt_m: float = DEFAULT_RTL_ALT_M
    force: bool = False
    kernel: Kernel = Kernel.AUTO

    def __post_init__(self) -> None:
        if self.algorithm is not None:
            object.__setattr__(self, "algorithm", parse_choice(Algorithm, self.algorithm, "algorithm"))
        object.__setattr__(self, "kernel", parse_choice(Kernel, self.kernel, "kernel"))
        object.__setattr__(self, "alt_frame", parse_choice(AltFrame, self.alt_frame, "alt_frame"))
        object.__setattr__(self, "finish", parse_choice(Finish, self.finish, "finish"))
        for name, low, high in (("population", 2, MAX_POPULATION), ("iterations", 1, MAX_ITERATIONS),
                                ("seed", 0, MAX_SEED)):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, checked_number(getattr(self, name), name, low, high, integer=True))
        if self.time_budget_s is not None and not (is_finite_number(self.time_budget_s) and self.time_budget_s > 0):
            raise InputError(None, "time_budget_s", f"must be a finite positive number, got {self.time_budget_s!r}")
        object.__setattr__(self, "rtl_alt_m", checked_rtl_alt(self.rtl_alt_m))
        if not isinstance(self.force, bool):
            raise InputError(None, "force", f"must be True or False, got {self.force!r}")


@dataclass(frozen=True)
class PlanResult:
    """A planned path and the mission it becomes.

    `path`: (N, 3) waypoints x, y, h in the scenario's planning frame (h above terrain), start
    and goal included; `cost`: its F1-F4 and total; `violations`: the path's broken hard limits.
    `mission` and `mission_check`: the mission and its gate result, or None when the path broke
    a limit and the plan was not forced (such a path never becomes a mission).
    """

    scenario: Scenario
    options: PlanOptions
    path: np.ndarray
    cost: CostBreakdown
    violations: list[Violation]
    mission: Mission | None
    mission_check: MissionCheck | None
    outcome: PlanOutcome  # the pipeline's own record: optimiser result, history, timings

    @property
    def all_violations(self) -> list[Violation]:
        """The path's violations, then the mission gate's."""
        return [*self.violations, *(self.mission_check.violations if self.mission_check else ())]

    @property
    def passed(self) -> bool:
        """True when the path and its mission pass every hard limit."""
        return not self.all_violations and self.mission is not None


def check_plan_options(scenario: Scenario, options: PlanOptions) -> None:
    """Refuse, before anything is allocated, a budget that would not fit in memory (InputError
    naming `population`); the options' own ranges are checked when they are made."""
    if options.population is not None:
        check_population_fits(scenario, options.population, field="population")
    else:
        check_population_fits(scenario, scenario.optimizer.population, file=scenario.source)


def plan(scenario: Scenario, options: PlanOptions = PlanOptions(), *,
         callback: Callable[[int, float], Any] | None = None) -> PlanResult:
    """Plan `scenario`: optimise a path, check it, and build and gate its mission.

    `callback(iteration, best_cost)` is called once per iteration (iteration 0 is the initial
    population). Reproducible: the same scenario, options and seed give the same path.

    >>> from gcs_planner import load_scenario
    >>> options = PlanOptions(algorithm="rwoa", population=20, iterations=3, seed=7, force=True)
    >>> result = plan(load_scenario(), options)
    >>> result.path.shape, result.outcome.seed  # start, 12 interior waypoints, goal
    ((14, 3), 7)
    >>> len(result.mission.items), str(result.options.alt_frame)  # home, takeoff, 14 waypoints, land
    (17, 'relative')
    >>> result.passed == (not result.all_violations)
    True
    """
    from ..planning.pipeline import plan_path

    check_plan_options(scenario, options)
    outcome = plan_path(scenario, algorithm=options.algorithm, pop_size=options.population,
                        iters=options.iterations, seed=options.seed, callback=callback, kernel=options.kernel,
                        time_budget_s=options.time_budget_s)
    mission = check = None
    if not outcome.violations or options.force:
        from ..checks.mission import check_mission
        from ..mission.build import path_to_mission

        # the mission gate: every leg the vehicle will fly, the RTL return and takeoff/landing included
        mission = path_to_mission(scenario, outcome.waypoints, alt_frame=options.alt_frame, finish=options.finish)
        check = check_mission(mission, scenario=scenario, rtl_alt_m=options.rtl_alt_m)
    return PlanResult(scenario, options, outcome.waypoints, outcome.cost, outcome.violations, mission, check, outcome)


def write_plan(result: PlanResult, out: str | Path, *, pictures: PictureWorkers | None = None) -> dict:
    """Write the plan folder `out` atomically (path.json, mission.waypoints, mission.plan,
    mission.geojson, report.md, report.json, view.html and the pictures); the report as a dict.

    Refuses (`HardLimitsBroken`, nothing written) a path or mission that breaks a hard limit,
    unless the plan was made with `force=True`. `pictures`: started `PictureWorkers` that drew
    while planning (default: drawn here).

    >>> import tempfile
    >>> from gcs_planner import load_scenario, read_mission
    >>> result = plan(load_scenario(), PlanOptions(algorithm="rwoa", population=20, iterations=3, seed=7, force=True))
    >>> out = Path(tempfile.mkdtemp()) / "plan"
    >>> report = write_plan(result, out)
    >>> read_mission(out).items == result.mission.items, report["seed"]
    (True, 7)
    """
    force = result.options.force
    # with a time budget the planner says why it has no flyable route (issue 25): in that time,
    # which limit its best route still breaks, whether RRT* found a way round the keep-outs
    no_route = result.outcome.no_route if result.options.time_budget_s is not None else None
    refuse_unless_forced(result.violations, force=force, subject="planned path", consequence="no files written",
                         action="writes them anyway", reason=None if no_route is None else no_route.message)
    assert result.mission is not None and result.mission_check is not None  # built for a passing or forced path
    refuse_unless_forced(result.mission_check.violations, force=force, subject="the mission",
                         consequence="no files written", action="writes them anyway")
    from ..outputs.plan_files import write_outputs

    return write_outputs(result.outcome, Path(out), alt_frame=result.options.alt_frame, finish=result.options.finish,
                         mission=result.mission, mission_check=result.mission_check.to_dict(), pictures=pictures)
