"""Headless Chromium (Debian's `chromium` + `chromium-driver`) driven by selenium, for page tests.

Shared by the browser tests and `benchmarks/bench_view.py`. Selenium is pointed at the system
chromedriver explicitly, so selenium-manager never tries to download a browser or driver (this
machine and CI reach no such host). Console messages and network requests are read from
Chromium's own logs (`goog:loggingPrefs`), so a page that fetches anything is caught even if
the fetch fails.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
DRIVER_NAMES = ("chromedriver",)


def find_chromium() -> tuple[str, str] | None:
    """(browser, driver) paths, or None when either is missing."""
    browser = os.environ.get("GCS_CHROMIUM") or next((p for n in CHROMIUM_NAMES if (p := shutil.which(n))), None)
    driver = os.environ.get("GCS_CHROMEDRIVER") or next((p for n in DRIVER_NAMES if (p := shutil.which(n))), None)
    return (browser, driver) if browser and driver else None


def start_browser(width: int = 1400, height: int = 1000, page_load_timeout_s: float = 60.0):
    """A headless Chromium session with software WebGL (no GPU here or in CI) and log capture."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    found = find_chromium()
    if found is None:
        raise RuntimeError("no chromium/chromedriver on PATH")
    browser, driver = found
    opts = webdriver.ChromeOptions()
    opts.binary_location = browser
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", f"--window-size={width},{height}",
                "--enable-unsafe-swiftshader", "--hide-scrollbars",
                "--no-first-run", "--no-default-browser-check", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--disable-extensions"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    d = webdriver.Chrome(service=Service(executable_path=driver), options=opts)
    d.set_page_load_timeout(page_load_timeout_s)
    d.set_script_timeout(page_load_timeout_s)
    return d


@dataclass
class Loaded:
    """What opening one page showed: its figures' data as drawn, its logs and the first-render time."""

    url: str
    render_ms: float  # performance.now() when every figure had been drawn (from navigation start)
    first_ms: float  # ... when the first figure had been drawn
    figures: dict  # div id -> list of traces as plotly holds them (gd.data)
    console: list[dict]  # browser log entries
    requests: list[str]  # every URL the page requested (the page itself included)


def open_page(d, path: Path, timeout_s: float = 60.0) -> Loaded:
    """Open a local file, wait until it says it has rendered (bounded), and collect what it did."""
    d.get_log("browser")  # drop entries of earlier pages
    d.get_log("performance")
    url = Path(path).resolve().as_uri()
    d.get(url)
    deadline = time.monotonic() + timeout_s
    while not d.execute_script("return !!(window.gcsView && window.gcsView.rendered);"):
        if time.monotonic() > deadline:
            raise TimeoutError(f"{url} did not render within {timeout_s:.0f} s")
        time.sleep(0.05)
    render_ms, first_ms = (float(v) for v in d.execute_script("return [window.gcsView.renderMs, window.gcsView.firstMs];"))
    figures = d.execute_script(
        "var out = {}; document.querySelectorAll('.js-plotly-plot').forEach(function (gd) {"
        " out[gd.id] = gd.data.map(function (t) { return {type: t.type, name: t.name, meta: t.meta || null,"
        " x: t.x, y: t.y, z: t.z, text: t.text || null, hovertext: t.hovertext || null}; }); });"
        " return out;")
    requests = []
    for entry in d.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.requestWillBeSent":
            requests.append(msg["params"]["request"]["url"])
    return Loaded(url, render_ms, first_ms, figures, d.get_log("browser"), requests)


def traces(loaded: Loaded, div: str, role: str) -> list[dict]:
    return [t for t in loaded.figures.get(div, []) if (t.get("meta") or {}).get("role") == role]


def screenshot_variance(png: bytes) -> float:
    """Pixel variance of a screenshot (grey levels): near 0 for a blank page."""
    import io

    import numpy as np
    from matplotlib import image

    img = image.imread(io.BytesIO(png), format="png")
    return float(np.var(img[..., :3].mean(axis=-1)))
