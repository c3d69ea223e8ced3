"""What a flight leaves on disk: the flight report (flown against planned), the track, the
picture, and the plan folder's `view.html` with the flown track drawn over the plan.

`Vehicle.follow` fills a `FlightRecord`; `write_flight` turns it into files, as `fly` and
`monitor` do when the flight ends (or is interrupted: a partial record is still a record).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..mavlink.flight import FlightRecord
from ..world.scenario import Scenario


@dataclass(frozen=True)
class FlightFiles:
    """`report`: the flight report (flight.json's content); `files`: the names written into the
    record folder; `view`: the plan folder's view.html redrawn with the flight, or None, with
    `view_skipped` saying why when a plan folder's page could not be rebuilt."""

    report: dict
    files: list[str]
    view: Path | None = None
    view_skipped: str | None = None


def scenario_of_plan(folder: str | Path) -> Path | None:
    """The scenario file a plan folder was planned with (path.json's `scenario`, as written or
    relative to the folder), or None when there is none to be found."""
    folder = Path(folder)
    if not (folder / "path.json").is_file():
        return None
    try:
        named = json.loads((folder / "path.json").read_text()).get("scenario")
    except (json.JSONDecodeError, AttributeError):
        named = None
    for candidate in (Path(named), folder / named) if isinstance(named, str) else ():
        if candidate.is_file():
            return candidate
    return None


def _draw_over_plan(plan_dir: Path, out: Path, scenario_file: Path | None, dem: str | Path | None,
                    no_fly: tuple[str | Path, ...], kernel: str) -> tuple[Path | None, str | None]:
    """Rewrite the plan folder's view.html (rebuilt from path.json) with this flight drawn over the
    plan; the page, or why it could not be rebuilt (the flight record is what matters, so this
    never fails the flight)."""
    from ..view.flight_trace import read_flight
    from ..view.plan_dir import view_of_plan_dir
    from ..view.plan_page import write_plan_view

    try:
        view = view_of_plan_dir(plan_dir, str(scenario_file) if scenario_file else None, dem, kernel, tuple(no_fly))
        view.flights = [read_flight(out, view.scenario)]
    except InputError as exc:
        return None, f"{plan_dir / 'view.html'} not updated with the flight: {exc}"
    write_plan_view(plan_dir / "view.html", view)
    return plan_dir / "view.html", None


def write_flight(record: FlightRecord, scenario: Scenario | None, out: str | Path, *,
                 plan_dir: str | Path | None = None, scenario_file: str | Path | None = None,
                 dem: str | Path | None = None, no_fly: tuple[str | Path, ...] = (), kernel: str = "auto") -> FlightFiles:
    """Write the flight record folder `out` (report, track, .tlog beside them, flight.png) and,
    when `plan_dir` is a plan folder, its view.html with the flight over the plan (the scenario
    `scenario_file`, else path.json's; `dem`, `no_fly` and `kernel` as for the plan).

    A record of a flight that never started (nothing reached, no track) is still written:

    >>> import tempfile
    >>> import gcs_planner as gp
    >>> scenario = gp.load_scenario()
    >>> result = gp.plan(scenario, gp.PlanOptions(algorithm="rwoa", population=20, iterations=3, seed=7, force=True))
    >>> written = write_flight(gp.FlightRecord(result.mission.items), scenario, tempfile.mkdtemp())
    >>> written.files, str(written.report["outcome"]), written.report["waypoints_reached"]
    (['track.csv', 'track.geojson', 'flight.json', 'flight.md', 'flight.png', 'flight.tlog'], 'watching', '0/16')
    """
    from ..outputs.flight_report import flight_frame, flight_report, planned_points, write_flight_files
    from ..plots.flight import plot_flight

    out = Path(out)
    report = flight_report(record, scenario)
    names = write_flight_files(out, record, scenario, report)
    frame = flight_frame(record, scenario)
    planned = np.array(list(planned_points(record, frame).values())) if record.nav_seqs else np.zeros((0, 3))
    S = record.samples
    if S:
        x, y = frame.xy(np.array([s.lat for s in S]), np.array([s.lon for s in S]))
        flown = np.column_stack([x, y, [s.alt_m for s in S]])
    else:
        flown = np.zeros((0, 3))
    if len(planned):
        plot_flight(scenario, planned, flown, out / "flight.png")
        names.append("flight.png")
    names.append("flight.tlog")
    page = skipped = None
    if plan_dir is not None and (Path(plan_dir) / "path.json").is_file():
        named = Path(scenario_file) if scenario_file else scenario_of_plan(plan_dir)
        page, skipped = _draw_over_plan(Path(plan_dir), out, named, dem, no_fly, kernel)
    return FlightFiles(report, names, page, skipped)
