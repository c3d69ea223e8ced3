"""One self-contained HTML page: plotly.js inlined, figures as JSON, plain HTML around them.

Why not `plotly.io.to_html`: it writes one figure per call (each with its own script block),
validates every trace in Python (slow for a terrain grid) and has no place for our controls.
Here the page is a template with the library once, the figures' JSON and a small script that
draws them and records when the first figure and when all of them were drawn
(`window.gcsView.firstMs`, `.renderMs`, from navigation start), which the browser tests and
`benchmarks/bench_view.py` read.
"""

from __future__ import annotations

import functools
import html
import importlib.resources
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..fsutil import atomic_write_text


PLOTLY_JS_VERSION = "4.1.1"  # of the vendored bundle (vendor/README.md says how to update it)


@functools.lru_cache(maxsize=1)
def plotly_js() -> str:
    """plotly.js's gl3d partial bundle (minified, 1.75 MB: every trace type the pages draw), as
    vendored in `view/vendor/` (vendor/README.md): no CDN, works offline.

    Not the full 4.8 MB bundle of the `plotly` wheel: a fresh browser spent most of a first open
    parsing and compiling it (docs/performance.md)."""
    return (importlib.resources.files(__package__) / "vendor" / "plotly-gl3d.min.js").read_text(encoding="utf-8")


def _clean(value):
    """JSON-able copy: numpy to lists, non-finite floats to null (JSON has no NaN or inf)."""
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        # a terrain grid's rows are plain finite floats: kept as they are, not copied one by one
        # (the page's ~57,000 numbers took 0.07 s through the general case)
        if value and all(type(v) is float for v in value) and math.isfinite(sum(value)):
            return list(value)
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def to_json(value) -> str:
    """Compact JSON that is safe inside a <script> element (no `</script>` can close it early)."""
    text = json.dumps(_clean(value), separators=(",", ":"), allow_nan=False)
    return text.replace("</", "<\\/")


def rounded(a: np.ndarray, decimals: int = 2) -> list:
    """A float array as a list rounded for the page: centimetres are plenty on screen and keep files small."""
    return np.round(np.asarray(a, dtype=float), decimals).tolist()


@dataclass
class Figure:
    """One plotly figure on the page: `div` is its element id, `data`/`layout` plotly's own dicts."""

    div: str
    data: list[dict]
    layout: dict
    height_px: int = 520
    config: dict = field(default_factory=lambda: {"displaylogo": False, "responsive": True})


@dataclass
class Page:
    """HTML blocks in order; a figure block is a `Figure`, anything else a trusted HTML string."""

    title: str
    blocks: list = field(default_factory=list)
    script: str = ""  # page-specific JavaScript run after every figure is drawn

    def add(self, block) -> None:
        self.blocks.append(block)

    def render(self) -> str:
        figures = [b for b in self.blocks if isinstance(b, Figure)]
        body = "\n".join(
            f'<div id="{b.div}" class="fig" style="height:{b.height_px}px"></div>' if isinstance(b, Figure) else b
            for b in self.blocks
        )
        specs = to_json([{"div": f.div, "data": f.data, "layout": f.layout, "config": f.config} for f in figures])
        return _TEMPLATE.format(title=html.escape(self.title), css=_CSS, plotly=plotly_js(), body=body,
                                figures=specs, script=self.script)

    def write(self, path: str | Path) -> int:
        """Write atomically; returns the size in bytes."""
        text = self.render()
        atomic_write_text(path, text)
        return len(text.encode("utf-8"))


def table_html(rows: list[list[str]], header: bool = True, cls: str = "tbl") -> str:
    """An HTML table from rows of cell strings (the first row as header)."""
    out = [f'<table class="{cls}">']
    for i, row in enumerate(rows):
        tag = "th" if header and i == 0 else "td"
        out.append("<tr>" + "".join(f"<{tag}>{html.escape(str(c))}</{tag}>" for c in row) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def markdown_table_rows(text: str) -> list[list[str]]:
    """The cells of the first pipe table in Markdown text (the |---| rule dropped), for table_html.

    The campaign pages show the very table that `table5.md`/`table2.md` hold, not a second rendering.
    """
    rows = []
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith("|"):
            if rows:
                break
            continue
        cells = [c.strip().replace("**", "") for c in line.strip("|").split("|")]
        if all(set(c) <= set("-: ") for c in cells):
            continue
        rows.append(cells)
    return rows


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0 1.2em 2em;color:#222;max-width:1400px}
h1{font-size:1.4em;margin:.6em 0 .2em} h2{font-size:1.15em;margin:1.2em 0 .3em;border-bottom:1px solid #ddd}
.meta{color:#555;font-size:.9em} .fig{width:100%;min-height:200px}
.tbl{border-collapse:collapse;font-size:.85em;margin:.4em 0} .tbl td,.tbl th{border:1px solid #ccc;padding:2px 7px;text-align:right}
.tbl th{background:#f2f2f2} .tbl td:first-child,.tbl th:first-child{text-align:left}
.ok{color:#17702a;font-weight:600} .bad{color:#c00;font-weight:600} ul.viol li{color:#c00}
.ctl{margin:.3em 0;font-size:.9em} .ctl input{vertical-align:middle}
"""

_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style>
<script>{plotly}</script>
</head><body>
{body}
<script>
(function () {{
  var figures = {figures};
  window.gcsView = {{figures: figures, rendered: false, renderMs: null, firstMs: null}};
  // One figure at a time, each shown before the next is started, the 2-D panels first: a 3-D
  // scene keeps the page busy for a second or more in software WebGL, and drawn together
  // nothing showed until every figure was done.
  var order = figures.filter(function (f) {{ return !f.layout.scene; }})
    .concat(figures.filter(function (f) {{ return !!f.layout.scene; }}));
  var drawn = order.reduce(function (previous, f) {{
    return previous.then(function () {{
      return new Promise(function (shown) {{ setTimeout(shown, 0); }});  // let the browser paint
    }}).then(function () {{
      return Plotly.newPlot(f.div, f.data, f.layout, f.config);
    }}).then(function () {{
      if (window.gcsView.firstMs === null) window.gcsView.firstMs = performance.now();
    }});
  }}, Promise.resolve());
  drawn.then(function () {{
    window.gcsView.renderMs = performance.now();
    window.gcsView.rendered = true;
    {script}
  }});
}})();
</script>
</body></html>
"""
