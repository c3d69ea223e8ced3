"""Zones far from the route (issue 21, "Scale"): what they cost to load and to plan, before and
after `world.zones` (prune by the search area, identical cylinders once, polygons simplified
without shrinking) and what the free-space check (`world.reachability`) costs.

    python -m benchmarks.bench_zones                 # after: the reductions on
    python -m benchmarks.bench_zones --before        # before: every zone as drawn
    python -m benchmarks.bench_zones --pop 500 --iters 200   # the default scenario's own budget

Each case is the shipped default scenario (a 14 km crossing, 4 threats) plus hostile zones,
written as files in a temporary folder and loaded through `load_scenario`, then planned with
the hybrid planner at a small budget (the default: pop 60, 10 iterations) so that the "before"
column ends in minutes, not hours. Printed: seconds to load, seconds to plan, the zones the
planner saw.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from gcs_planner.planning.pipeline import plan_path
from gcs_planner.world import loader
from gcs_planner.world.loader import load_scenario

from .machine import describe

REPO = Path(__file__).resolve().parents[1]
DEFAULT = REPO / "gcs_planner" / "data" / "scenarios" / "default.toml"


def _offset_point(s, km: float) -> np.ndarray:
    """A planning-frame point `km` from the route's midpoint, perpendicular to it."""
    a, b = s.start[:2], s.goal[:2]
    d = (b - a) / np.linalg.norm(b - a)
    return 0.5 * (a + b) + 1000.0 * km * np.array([-d[1], d[0]])


def _ring_wgs84(s, centre: np.ndarray, radius: float, n: int, seed: int) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = radius + rng.uniform(-0.2, 0.2, n)  # a GIS trace: dense, a little noisy
    lat, lon = s.georef.to_wgs84(centre[0] + r * np.cos(t), centre[1] + r * np.sin(t))
    return [[float(x), float(y)] for x, y in zip(lon, lat)]


def write_cases(folder: Path) -> dict[str, Path]:
    """The scenario files of every case, in `folder`."""
    base = load_scenario(DEFAULT)
    text = DEFAULT.read_text().replace('file = "../dem/', f'file = "{DEFAULT.parent.parent}/dem/')
    cases = {"default (4 threats)": text}
    ring = _ring_wgs84(base, _offset_point(base, 10.0), 1500.0, 100_000, 1)
    (folder / "dense.geojson").write_text(json.dumps({"type": "Feature", "properties": {},
                                                      "geometry": {"type": "Polygon", "coordinates": [ring + ring[:1]]}}))
    coords = " ".join(f"{lon!r},{lat!r},0" for lon, lat in ring + ring[:1])
    (folder / "dense.kml").write_text('<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon><outerBoundaryIs>'
                                      f"<LinearRing><coordinates>{coords}</coordinates></LinearRing></outerBoundaryIs>"
                                      "</Polygon></Placemark></kml>")
    for name, f in (("100,000-vertex polygon 10 km off (GeoJSON)", "dense.geojson"),
                    ("100,000-vertex polygon 10 km off (KML)", "dense.kml")):
        cases[name] = text.replace("[terrain]", f'no_fly = ["{folder / f}"]\n\n[terrain]', 1)
    rng = np.random.default_rng(2)
    centre = 0.5 * (base.start[:2] + base.goal[:2])
    angle, dist = rng.uniform(0, 2 * np.pi, 5000), rng.uniform(40e3, 100e3, 5000)
    far = centre + np.column_stack([dist * np.cos(angle), dist * np.sin(angle)])
    cases["5,000 cylinders outside the area"] = text + "".join(
        f"\n[[threats]]\ncenter = [{float(x)!r}, {float(y)!r}, 0.0]\nradius_m = 200.0\n" for x, y in far)
    x, y = _offset_point(base, 10.0)
    cases["2,000 identical cylinders 10 km off"] = text + f"\n[[threats]]\ncenter = [{float(x)!r}, {float(y)!r}, 0.0]\nradius_m = 300.0\n" * 2000
    x0, x1, y0, y1 = base.area
    pts = np.column_stack([rng.uniform(x0, x1, 40_000), rng.uniform(y0, y1, 40_000)])
    a, b = base.start[:2], base.goal[:2]
    t = np.clip(((pts - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
    off = np.hypot(*(pts - (a + t[:, None] * (b - a))).T)
    inside = pts[off > 5000][:5000]
    cases["5,000 cylinders inside the area, >5 km off"] = text + "".join(
        f"\n[[threats]]\ncenter = [{float(x)!r}, {float(y)!r}, 0.0]\nradius_m = 50.0\n" for x, y in inside)
    files = {}
    for k, (name, body) in enumerate(cases.items()):
        files[name] = folder / f"case{k}.toml"
        files[name].write_text(body)
    return files


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", action="store_true", help="every zone as drawn (the reductions off)")
    ap.add_argument("--pop", type=int, default=60)
    ap.add_argument("--iters", type=int, default=10)
    ap.add_argument("--only", help="run only the cases whose name holds this text")
    args = ap.parse_args()
    if args.before:
        loader._reachable_zones = lambda threats, keep_outs, *rest: (threats, keep_outs)
    print(describe())
    print(f"{'before' if args.before else 'after'}: hybrid, pop {args.pop}, {args.iters} iterations, seed 1")
    print(f"{'case':46s} {'load s':>7s} {'plan s':>7s} {'threats':>8s} {'polygon vertices':>17s}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, path in write_cases(Path(tmp)).items():
            if args.only and args.only not in name:
                continue
            t0 = time.perf_counter()
            s = load_scenario(path)
            t1 = time.perf_counter()
            plan_path(s, algorithm="hybrid", pop_size=args.pop, iters=args.iters, seed=1)
            t2 = time.perf_counter()
            vertices = sum(len(r) for r in s.keep_outs)
            print(f"{name:46s} {t1 - t0:7.2f} {t2 - t1:7.2f} {len(s.threats):8d} {vertices:17d}", flush=True)


if __name__ == "__main__":
    main()
