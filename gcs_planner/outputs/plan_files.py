"""A plan's files: path, mission files, report and pictures, staged and moved into place at once.

A reader of `out/` sees either the previous plan or the whole new one, never a mixture: every
file is written into a staging folder first (`fsutil.atomic_directory`), and moved in all
together or not at all. On any failure the picture workers are stopped before the staging
folder is removed, so none of them writes into it afterwards (that left it behind on a full disk).
"""

from __future__ import annotations

import json
from pathlib import Path

from ..fsutil import atomic_directory, atomic_write_text
from ..mission.build import ground_amsl, path_to_mission, threat_circles
from ..mission.energy import battery_profile
from ..mission.files import write_geojson, write_plan, write_waypoints
from ..mission.items import Mission
from ..mission.pathfile import save_path
from ..planning.pipeline import PlanOutcome
from ..values import finite_or_none
from ..view.plan_page import view_of_outcome, write_plan_view
from .picture_workers import PictureWorkers
from .report import plan_report_dict, plan_report_markdown


def write_outputs(outcome: PlanOutcome, out: Path, *, alt_frame: str, finish: str, mission: Mission | None = None,
                  mission_check: dict | None = None, pictures: PictureWorkers | None = None) -> dict:
    """Every output file into a staging folder, moved into `out` only once all are written.

    `mission` is the one the gate checked (built here if not given); `mission_check` its
    result (`checks.mission.MissionCheck.to_dict`), reported beside the path's checks; `pictures`: started workers that draw the PNGs in
    parallel (default: drawn here)."""
    scenario = outcome.scenario
    if mission is None:
        mission = path_to_mission(scenario, outcome.waypoints, alt_frame=alt_frame, finish=finish)
    report = plan_report_dict(outcome, alt_frame=alt_frame, finish=finish)
    if mission_check is not None:
        report["mission"]["gate"] = mission_check
    pictures = pictures or PictureWorkers(scenario)
    with atomic_directory(out) as stage:
        try:
            battery = battery_profile((mission_check or {}).get("energy"), len(outcome.waypoints))
            pictures.draw(outcome.algorithm, outcome.waypoints, outcome.result.history, outcome.violations, stage, battery)
            save_path(stage / "path.json", outcome.waypoints, scenario=str(scenario.source),
                      algorithm=outcome.algorithm, seed=outcome.seed, total=finite_or_none(float(outcome.cost.total)))
            write_waypoints(stage / "mission.waypoints", mission)
            write_plan(stage / "mission.plan", mission)
            write_geojson(stage / "mission.geojson", mission, ground=ground_amsl(scenario), threats=threat_circles(scenario))
            atomic_write_text(stage / "report.json", json.dumps(report, indent=1) + "\n")
            atomic_write_text(stage / "report.md", plan_report_markdown(report))
            # view3d, topview, convergence and profile are drawn by the workers meanwhile (picture_workers)
            write_plan_view(stage / "view.html", view_of_outcome(outcome, alt_frame=alt_frame, finish=finish, gate=mission_check))
            pictures.wait()
        except BaseException:
            pictures.close()  # joined before the staging folder goes: no worker writes into it afterwards
            raise
    return report
