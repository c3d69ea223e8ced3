"""The page's plain panels: convergence curves, the cost breakdown table, the list of violations."""

from __future__ import annotations

import html
from typing import TYPE_CHECKING

import numpy as np

from ..checks.path import Violation
from ..mission.energy import energy_rows, energy_sentence
from . import scene3d
from .page import Figure, table_html

if TYPE_CHECKING:
    from .plan_page import PlanView


def convergence_figure(histories: dict[str, np.ndarray], div: str = "convergence", title: str = "convergence",
                       ylabel: str = "best cost (penalised while infeasible)") -> Figure:
    """Best cost per iteration (index 0 = initial population), a log/linear switch, log when it spans > 2 decades."""
    values = np.concatenate([np.asarray(h, dtype=float).ravel() for h in histories.values()]) if histories else np.ones(1)
    positive = values[np.isfinite(values) & (values > 0)]
    log = positive.size > 0 and np.log10(positive.max()) - np.log10(positive.min()) > 2.0
    data = [{"type": "scatter", "mode": "lines", "name": name, "meta": {"role": "convergence", "label": name},
             "x": list(range(len(h))), "y": [float(v) if np.isfinite(v) else None for v in np.asarray(h, dtype=float)],
             "line": {"width": 2, "color": scene3d.PATH_COLORS[k % len(scene3d.PATH_COLORS)]}}
            for k, (name, h) in enumerate(histories.items())]
    buttons = [{"label": "linear", "method": "relayout", "args": [{"yaxis.type": "linear"}]},
               {"label": "log", "method": "relayout", "args": [{"yaxis.type": "log"}]}]
    layout = {"margin": {"l": 70, "r": 20, "t": 40, "b": 45}, "title": {"text": title, "font": {"size": 13}},
              "xaxis": {"title": {"text": "iteration"}}, "yaxis": {"title": {"text": ylabel}, "type": "log" if log else "linear"},
              "updatemenus": [{"type": "buttons", "direction": "right", "x": 1.0, "xanchor": "right", "y": 1.15,
                               "buttons": buttons, "active": 1 if log else 0}]}
    return Figure(div, data, layout, height_px=340)


def cost_table(view: "PlanView") -> str:
    """The cost breakdown of report.md: each term, its weight and its weighted share of the total."""
    c, w = view.cost, view.scenario.cost.weights
    fmt = lambda v: "inf" if not np.isfinite(v) else f"{v:,.2f}"  # noqa: E731
    rows = [["term", "value", "weight", "weighted"]]
    for k, label in enumerate((view.scenario.cost.objective.f1_label, "F2 threat", "F3 altitude", "F4 smoothness")):
        value = float(getattr(c, f"F{k + 1}"))
        rows.append([label, fmt(value), f"{w[k]:g}", fmt(w[k] * value)])
    rows.append(["total", "", "", fmt(float(c.total))])
    state = '<span class="ok">feasible</span>' if bool(c.feasible) else '<span class="bad">infeasible (inf)</span>'
    return table_html(rows) + f"<p>{state} in the paper's cost model ({html.escape(view.scenario.cost.smoothness)} smoothness).</p>"


def violations_html(violations: list[Violation]) -> str:
    if not violations:
        return '<p class="ok" id="violations">All hard limits pass: turn and climb angles, altitude band, threat and terrain clearance.</p>'
    items = "".join(f"<li><b>{html.escape(v.kind)}</b> at {html.escape(v.where)}: {html.escape(v.message)}</li>"
                    for v in violations)
    return (f'<p class="bad">This path breaks {len(violations)} hard limit(s); the plan was written only because it was forced.</p>'
            f'<ul class="viol" id="violations">{items}</ul>')


def energy_html(gate: dict | None) -> str:
    """The mission's time, energy and battery left leg by leg (report.md's table), when the
    scenario declares a battery or a wind; "" otherwise."""
    if not gate or "energy" not in gate:
        return ""
    rows = energy_rows(gate["energy"])
    rows[-1][0] = "total"
    return (f'<h2>Time and energy</h2><p class="meta" id="energy">{html.escape(energy_sentence(gate["energy"]))}</p>'
            + table_html(rows))


def gate_html(gate: dict | None) -> str:
    """The mission gate's verdict (`checks.mission.MissionCheck.to_dict`): the items as uploaded,
    takeoff, landing and RTL legs included, which the path's own checks do not see."""
    if not gate:
        return ""
    legs = len(gate.get("legs", []))
    found = gate.get("violations") or []
    if not found:
        return f'<p class="ok" id="mission-gate">Mission gate: all {legs} legs of the mission as uploaded pass.</p>'
    items = "".join(f"<li><b>{html.escape(str(v.get('kind')))}</b> at {html.escape(str(v.get('where')))}: "
                    f"{html.escape(str(v.get('message')))}</li>" for v in found)
    return (f'<p class="bad">Mission gate: {len(found)} of the mission\'s legs break a limit (takeoff, landing and '
            f'return legs included).</p><ul class="viol" id="mission-gate">{items}</ul>')
