"""The plan report: one dict (report.json) and its Markdown rendering (report.md)."""

from __future__ import annotations

import platform

import numpy as np

from ..version import __version__
from ..checks.profile import tightest_clearance
from ..mission.energy import energy_rows, energy_sentence
from ..mission.items import AltFrame
from ..planning.pipeline import PlanOutcome
from ..world.choices import Objective
from ..values import finite_or_none as _num


def plan_report_dict(outcome: PlanOutcome, *, alt_frame: str, finish: str) -> dict:
    s = outcome.scenario
    c = outcome.cost
    return {
        "scenario": {"name": s.name, "file": str(s.source), "terrain": s.terrain.source, "frame": s.terrain.frame,
                     "sampling": s.cost.terrain_sampling, "smoothness": s.cost.smoothness,
                     "georeference": s.georef.description if s.georef else None,
                     **({"vertical_datum": s.terrain.datum_note} if s.terrain.datum_note else {})},
        "algorithm": outcome.algorithm,
        "settings": {k: v for k, v in outcome.settings.items() if isinstance(v, (int, float, str, bool, type(None)))},
        "seed": outcome.seed,
        "cost": {"F1": _num(c.F1), "F2": _num(c.F2), "F3": _num(c.F3), "F4": _num(c.F4), "total": _num(c.total),
                 "feasible": bool(c.feasible), "weights": list(s.cost.weights),
                 # F1 is the energy objective's (docs/energy.md) only when asked for: else as it was
                 **({"objective": str(s.cost.objective)} if s.cost.objective is not Objective.LENGTH else {})},
        "checks": {"passed": not outcome.violations, "violations": [v.to_dict() for v in outcome.violations]},
        "evaluations": outcome.result.evaluations,
        "timings_s": {k: round(v, 4) for k, v in outcome.timings_s.items()},
        "waypoints": np.round(outcome.waypoints, 3).tolist(),
        # least height above terrain along the route, as flown in the mission's altitude frame
        "terrain_clearance": tightest_clearance(s, outcome.waypoints, follows_terrain=alt_frame == AltFrame.TERRAIN),
        "convergence": [_num(float(v)) for v in outcome.result.history],  # so `gcs-planner view` can redraw it
        "mission": {"alt_frame": alt_frame, "finish": finish},
        "software": {"gcs_planner": __version__, "python": platform.python_version(), "numpy": np.__version__},
    }


def plan_report_markdown(r: dict) -> str:
    c = r["cost"]
    fmt = lambda v: "inf" if v is None else f"{v:.3f}"  # noqa: E731
    lines = [
        f"# Plan report: {r['scenario']['name']}",
        "",
        f"- scenario: `{r['scenario']['file']}`, terrain `{r['scenario']['terrain']}` ({r['scenario']['frame']} frame, "
        f"{r['scenario']['sampling']} sampling, {r['scenario']['smoothness']} smoothness)",
        f"- algorithm: **{r['algorithm']}**, seed {r['seed']}, population {r['settings'].get('pop_size')}, "
        f"iterations {r['settings'].get('iters')}, {r['evaluations']} evaluations",
        f"- wall time: {r['timings_s']['total']:.2f} s (RRT* init {r['timings_s']['rrt_init']:.2f} s, "
        f"optimisation {r['timings_s']['optimise']:.2f} s, checks {r['timings_s']['check']:.3f} s)",
        f"- mission: altitudes {r['mission']['alt_frame']}, finish {r['mission']['finish']}; "
        f"georeference: {r['scenario']['georeference']}",
        "",
        "## Cost (paper §2)",
        "",
        f"| {Objective(c.get('objective', Objective.LENGTH)).f1_label} | F2 threat | F3 altitude | F4 smoothness | total | feasible |",
        "|---|---|---|---|---|---|",
        f"| {fmt(c['F1'])} | {fmt(c['F2'])} | {fmt(c['F3'])} | {fmt(c['F4'])} | {fmt(c['total'])} | {'yes' if c['feasible'] else 'no'} |",
        "",
        f"Weights b1..b4 = {c['weights']}.",
        "",
        "## Hard limits",
        "",
    ]
    if r["checks"]["passed"]:
        lines.append("All pass: turn and climb angles, altitude band, threat and terrain clearance.")
    else:
        lines += [f"- **{v['kind']}** at {v['where']}: {v['message']}" for v in r["checks"]["violations"]]
    t = r.get("terrain_clearance", {})
    if "dem_accuracy_m" in t:  # [terrain] vertical_accuracy_m or --dem-accuracy: the clearance with and without it
        lines += ["", f"Terrain clearance: tightest {t['min_m']:.1f} m above the DEM (leg {t['leg']}); limit "
                      f"{t['limit_m']:g} m = {t['limit_without_accuracy_m']:g} m clearance + {t['dem_accuracy_m']:g} m "
                      f"DEM vertical accuracy; {t['min_worst_case_m']:.1f} m above the ground if the DEM reads "
                      f"{t['dem_accuracy_m']:g} m high."]
    if "vertical_datum" in r["scenario"]:  # declared by the scenario or the raster: what the heights were converted from
        lines += ["", f"Vertical datum: {r['scenario']['vertical_datum']}."]
    gate = r["mission"].get("gate")
    if gate is not None:  # the mission gate: every leg the vehicle flies (checks.mission)
        lines += ["", "## Mission legs", "", "| leg | where | horizontal m | climb m | angle deg |", "|---|---|---|---|---|"]
        lines += [f"| {g['kind']} | {g['where']} | {g['horizontal_m']:.1f} | {g['climb_m']:.1f} | {_leg_angle(g)} |"
                  for g in gate["legs"]]
        lines += [f"- **{v['kind']}** at {v['where']}: {v['message']}" for v in gate["violations"]]
        lines += [f"- assumption: {a}" for a in gate["assumptions"]]
        if "energy" in gate:  # the scenario declares a battery or a wind (mission.energy)
            lines += ["", *energy_markdown(gate["energy"])]
    lines += ["", "## Waypoints (x, y, h above terrain)", "", "| # | x | y | h |", "|---|---|---|---|"]
    lines += [f"| {i} | {x:.2f} | {y:.2f} | {h:.2f} |" for i, (x, y, h) in enumerate(r["waypoints"])]
    lines += ["", "Interactive 3-D view and altitude profile: [view.html](view.html)", "",
              "![3-D view](view3d.png)", "", "![Altitude profile](profile.png)", "", "![Top view](topview.png)", "",
              "![Convergence](convergence.png)", ""]
    return "\n".join(lines)


def _leg_angle(g: dict) -> str:
    """A leg's angle as the table shows it: vertical, the straight leg's, or the steepest along a terrain-following one."""
    if g.get("follows_terrain"):
        return f"{g['steepest_deg']:.1f} steepest, following the terrain"
    return "vertical" if g["angle_deg"] is None else format(g["angle_deg"], ".1f")


def energy_markdown(e: dict) -> list[str]:
    """The "Time and energy" section: every leg's time, energy and battery left, then the totals."""
    rows = energy_rows(e)
    return ["## Time and energy", "", energy_sentence(e), "", "| " + " | ".join(rows[0]) + " |",
            "|" + "---|" * len(rows[0]), *("| " + " | ".join(r) + " |" for r in rows[1:])]
