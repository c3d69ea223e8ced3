"""`gcs-planner init FILE`: write a commented WGS84 scenario for the operator to edit.

The file is checked by loading it before it appears (start and goal on the DEM, the DEM
readable and georeferenced), so a scenario `init` writes always plans.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from ..errors import InputError

TEMPLATE = '''\
# gcs-planner scenario (docs/scenario.md). Positions are WGS84 degrees; heights are metres
# above the terrain. The planner works in a local metric frame chosen for the area.
name = {name}
description = "written by gcs-planner init; edit me"
no_fly = {no_fly}   # QGroundControl .plan geofences, GeoJSON or KML: polygons are hard keep-outs

[terrain]
file = {dem}   # any raster GDAL reads (GeoTIFF, .hgt, .asc, .vrt), or a list of tiles / a folder
frame = "metric"

# [area]                # the search box; default: the whole DEM
# lat = [{lat_lo:.4f}, {lat_hi:.4f}]
# lon = [{lon_lo:.4f}, {lon_hi:.4f}]

[route]
start = {{ lat = {start[0]!r}, lon = {start[1]!r}, agl = 100.0 }}
goal = {{ lat = {goal[0]!r}, lon = {goal[1]!r}, agl = 100.0 }}
interior_waypoints = "auto"   # or a count: "auto" chooses from the route's length and the keep-outs on it

[limits]
h_min_m = 60.0              # altitude band above terrain at every waypoint
h_max_m = 200.0
turn_max_deg = 45.0
climb_max_deg = 45.0
terrain_clearance_m = 30.0  # least height above terrain along every leg
drone_size_m = 2.0          # D: kept from every threat cylinder and no-fly polygon
danger_distance_m = 150.0   # S: legs within R + D + S of a threat pay threat cost

# [[threats]]               # threat cylinders (infinitely tall), as many as needed
# lat = {mid[0]:.6f}
# lon = {mid[1]:.6f}
# radius_m = 500.0

[optimizer]
algorithm = "rwoa"          # rwoa, woa, hho, ga
population = 300
iterations = 150
seed = 1
'''


def register(sub: argparse._SubParsersAction, bench_sub: argparse._SubParsersAction) -> None:
    text = "write a commented WGS84 scenario file to edit (start, goal, DEM)"
    p = sub.add_parser("init", help=text, description=text)
    p.add_argument("file", help="scenario TOML to write")
    p.add_argument("--start", required=True, metavar="LAT,LON", help="start, WGS84 degrees")
    p.add_argument("--goal", required=True, metavar="LAT,LON", help="goal, WGS84 degrees")
    p.add_argument("--dem", required=True, metavar="PATH", help="terrain raster (or a folder of tiles)")
    p.add_argument("--no-fly", action="append", default=[], metavar="FILE", help="no-fly zone file (repeatable)")
    p.add_argument("--force", action="store_true", help="overwrite FILE")
    p.set_defaults(func=run_init)


def _lat_lon(flag: str, text: str) -> tuple[float, float]:
    try:
        lat, lon = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(None, flag, f"must be LAT,LON in degrees, got {text!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise InputError(None, flag, f"latitude must be within [-90, 90] and longitude [-180, 180], got {text!r}")
    return lat, lon


def _relative(path: str, folder: Path) -> str:
    """A path as the scenario should hold it: relative to the scenario's folder when it can be."""
    target = Path(path).resolve()
    try:
        rel = os.path.relpath(target, folder.resolve())
    except ValueError:  # another drive on Windows
        return str(target)
    return str(target) if rel.startswith(os.pardir + os.sep + os.pardir) else rel


def run_init(args: argparse.Namespace) -> int:
    from ..fsutil import atomic_write_text, scratch_beside
    from ..world.loader import load_scenario

    toml_string = json.dumps  # a JSON string is a valid TOML basic string

    out = Path(args.file)
    if out.exists() and not args.force:
        raise InputError(out, None, "exists already (--force overwrites it)")
    start, goal = _lat_lon("--start", args.start), _lat_lon("--goal", args.goal)
    for flag, f in [("--dem", args.dem)] + [("--no-fly", f) for f in args.no_fly]:
        if not Path(f).exists():
            raise InputError(f, flag, "no such file")
    folder = out.parent
    pad = 0.01
    text = TEMPLATE.format(
        name=toml_string(out.stem), dem=toml_string(_relative(args.dem, folder)), start=start, goal=goal,
        no_fly="[" + ", ".join(toml_string(_relative(f, folder)) for f in args.no_fly) + "]",
        mid=((start[0] + goal[0]) / 2, (start[1] + goal[1]) / 2),
        lat_lo=min(start[0], goal[0]) - pad, lat_hi=max(start[0], goal[0]) + pad,
        lon_lo=min(start[1], goal[1]) - pad, lon_hi=max(start[1], goal[1]) + pad,
    )
    with scratch_beside(out, text) as probe:  # same folder: relative paths resolve as they will
        try:
            load_scenario(probe)
        except InputError as exc:  # a refusal about the scenario itself names the file the user asked for
            raise InputError(out if exc.file == str(probe) else exc.file, exc.field, exc.reason) from None
    atomic_write_text(out, text)
    print(f"wrote {out}: edit it, then `gcs-planner plan {out}`")
    return 0
