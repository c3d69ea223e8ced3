"""view.html of the default plan (issue 12): file size, time to write it, and load time in headless Chromium.

    python -m benchmarks.bench_view            # from the repo root; needs chromium + chromedriver

One default plan at its own budget (pop 500, 200 iterations), then:
- the time to write each picture and the page (median of --repeats, in one process, warm);
- view.html's size, split into plotly.js and the page's own data;
- the time to first render in headless Chromium: `performance.now()` when every figure of the
  page has been drawn (from navigation start), read from the page (`window.gcsView.renderMs`).
  also when the first figure (the 3-D scene or the profile, whichever finishes first) was drawn.
  "cold" is the first load in a fresh browser (no compiled-code cache for plotly.js), "warm"
  the median of reloads. Software WebGL (SwiftShader): no GPU here; a laptop with one is faster.
  On a shared machine the wall times grow with the load average (printed before and after);
  the page's main-thread CPU time (Chromium's `ThreadTime` metric) much less so.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
from pathlib import Path

from gcs_planner.outputs.plan_files import write_outputs
from gcs_planner.planning.pipeline import plan_path
from gcs_planner.plots.convergence import plot_convergence
from gcs_planner.plots.profile import plot_profile
from gcs_planner.plots.scene import plot_3d, plot_top
from gcs_planner.view.page import plotly_js
from gcs_planner.view.plan_page import view_of_outcome, write_plan_view
from gcs_planner.data import scenario_path
from gcs_planner.world.loader import load_scenario

from .machine import describe, median_seconds, repeats_and_seed_main

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
import browser  # noqa: E402  (tests/browser.py: the same Chromium set-up as the browser tests)


def report(repeats: int, seed: int) -> None:
    print(describe())
    s = load_scenario(scenario_path(None))
    outcome = plan_path(s, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "default"
        write_outputs(outcome, out, alt_frame="relative", finish="land")  # untimed warm-up, and the page to load
        W, label = outcome.waypoints, {outcome.algorithm: outcome.waypoints}
        view = view_of_outcome(outcome, alt_frame="relative", finish="land")
        stages = {
            "view.html": lambda: write_plan_view(Path(tmp) / "v.html", view),
            "profile.png": lambda: plot_profile(s, W, Path(tmp) / "p.png", violations=outcome.violations),
            "view3d.png": lambda: plot_3d(s, label, Path(tmp) / "a.png"),
            "topview.png": lambda: plot_top(s, label, Path(tmp) / "b.png"),
            "convergence.png": lambda: plot_convergence({outcome.algorithm: outcome.result.history}, Path(tmp) / "c.png"),
            "all outputs": lambda: write_outputs(outcome, Path(tmp) / "again", alt_frame="relative", finish="land"),
        }
        print(f"\nwriting (median of {repeats} after a warm-up, s): " + ", ".join(f"{k} {median_seconds(f, repeats):.3f}" for k, f in stages.items()))
        page = out / "view.html"
        size, js = page.stat().st_size, len(plotly_js().encode())
        print(f"view.html: {size / 1e6:.2f} MB ({js / 1e6:.2f} MB plotly.js, {(size - js) / 1e6:.2f} MB page and data)")

        if browser.find_chromium() is None:
            print("no chromium/chromedriver: load time not measured")
            return
        d = browser.start_browser(width=1400, height=1000)
        d.execute_cdp_cmd("Performance.enable", {})

        def load() -> dict[str, float]:
            loaded = browser.open_page(d, page, timeout_s=120)
            m = {x["name"]: x["value"] for x in d.execute_cdp_cmd("Performance.getMetrics", {})["metrics"]}
            return {"first_ms": loaded.first_ms, "render_ms": loaded.render_ms, "cpu_ms": 1000 * m["ThreadTime"],
                    "script_ms": 1000 * m["ScriptDuration"], "compile_ms": 1000 * m["V8CompileDuration"]}

        try:
            cold = load()
            warm = [load() for _ in range(repeats)]
        finally:
            d.quit()
        print(f"headless Chromium, ms (cold: first load in a fresh browser; warm: median of {repeats} reloads):")
        for what, label in (("first_ms", "first figure drawn (wall, from navigation start)"),
                            ("render_ms", "every figure drawn (wall, from navigation start)"),
                            ("cpu_ms", "page main-thread CPU time (less load-dependent)"),
                            ("script_ms", "of which JavaScript (wall)"), ("compile_ms", "V8 compile (wall)")):
            w = [x[what] for x in warm]
            print(f"  {label:50s} cold {cold[what]:6.0f}, warm {statistics.median(w):6.0f} (min {min(w):.0f}, max {max(w):.0f})")
    print(describe().split("; ")[-1])


def main(argv: list[str] | None = None) -> None:
    repeats_and_seed_main(__doc__, report, 5, argv)


if __name__ == "__main__":
    main()
