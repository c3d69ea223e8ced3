"""Hostile input, one test per class of input (issue 15): every value the review found crashing,
hanging or wrongly accepted gives its documented exit code and one line, and nothing else.

The verbs run in-process (`gcs_planner.cli.main`) so a class of twenty values costs a second,
not twenty interpreter start-ups; a traceback would escape `main` and fail the test.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from gcs_planner import mission as m
from gcs_planner.cli import main
from gcs_planner.errors import InputError

REPO = Path(__file__).resolve().parents[1]
DEFAULT = REPO / "gcs_planner" / "data" / "scenarios" / "default.toml"


def run(capsys, *argv: str) -> tuple[int, list[str]]:
    """Exit code and stderr lines of one in-process CLI call."""
    capsys.readouterr()
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse
        code = exc.code
    return code, capsys.readouterr().err.strip().splitlines()


def assert_refused(capsys, argv: list[str], code: int, *needles: str) -> None:
    got, lines = run(capsys, *argv)
    assert got == code and len(lines) == 1 and lines[0].startswith("gcs-planner: error: "), (argv, got, lines)
    assert all(n in lines[0] for n in needles), (argv, lines)


def good_mission(tmp_path: Path) -> Path:
    path = tmp_path / "ok.waypoints"
    items = [m.home_item(47.0, 8.0, 400.0), m.MissionItem.at(1, m.CMD_NAV_TAKEOFF, 47.0, 8.0, 30.0),
             m.MissionItem.at(2, m.CMD_NAV_WAYPOINT, 47.001, 8.0, 30.0),
             m.MissionItem.at(3, m.CMD_NAV_LAND, 47.001, 8.0, 0.0)]
    m.write_waypoints(path, m.Mission(tuple(items)))
    return path


def test_scenario_fields_out_of_range(make_scenario, tmp_path, capsys):
    """Huge, absurd or limit-disabling scenario values: exit 2 naming the field, before any allocation."""
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"waypoints": [[10, 10, 150], [210, 10, 150]]}))
    cases = [
        (("route", "interior_waypoints"), 1_000_000_000, "route.interior_waypoints", "must be at most 1000"),
        (("route", "interior_waypoints"), 10**30, "route.interior_waypoints", "must be at most 1000"),
        (("optimizer", "population"), 10**12, "optimizer.population", "must be at most"),
        (("optimizer", "iterations"), 10**12, "optimizer.iterations", "must be at most"),
        (("optimizer", "seed"), 2**64, "optimizer.seed", "must be at most"),
        (("limits", "turn_max_deg"), 720.0, "limits.turn_max_deg", "must be at most 90"),
        (("limits", "climb_max_deg"), 90.5, "limits.climb_max_deg", "must be at most 90"),
        (("terrain", "crs"), "garbage", "terrain.crs", "not a coordinate reference system"),
        (("route", "goal"), [10.0, 10.0, 150.0], "route.goal", "two distinct end points"),
        (("route", "start"), [1e308, 10.0, 150.0], "route.start", "finite numbers within"),
    ]
    for keys, value, field, reason in cases:
        def edit(d, keys=keys, value=value):
            d.setdefault(keys[0], {})[keys[1]] = value
        scenario = make_scenario(edit=edit)
        assert_refused(capsys, ["evaluate", str(scenario), str(path)], 2, field, reason)
    # a radius of 10**400 (400 zeros): not a finite number, where math.isfinite used to overflow
    scenario = make_scenario(edit=lambda d: d.update(threats=[{"center": [150.0, 250.0, 0.0], "radius_m": 10**400}]))
    assert_refused(capsys, ["evaluate", str(scenario), str(path)], 2, "threats[0].radius_m", "must be a finite number")
    # a 400-digit integer in a path file
    path.write_text('{"waypoints": [[10, 10, 150], [1' + "0" * 400 + ', 10, 150]]}')
    assert_refused(capsys, ["evaluate", str(make_scenario()), str(path)], 2, "waypoints[1]", "three finite numbers")
    path.write_text('{"waypoints": [[10, 10, 150], [1e308, 10, 150]]}')  # used to print numpy overflow warnings
    assert_refused(capsys, ["evaluate", str(make_scenario()), str(path)], 2, "waypoints[1]", "within ±1e+07")


def test_population_beyond_memory_is_refused_with_the_figure(capsys, monkeypatch):
    """Estimated before allocating: the figure and what is available, exit 2, whichever way it is asked."""
    from gcs_planner.checks import budget
    from gcs_planner.world.loader import load_scenario

    monkeypatch.setattr(budget, "available_bytes", lambda: 2**30)  # a 1 GiB machine, whatever this one has
    scenario = load_scenario(DEFAULT)
    need = budget.population_bytes(scenario, 100_000)
    # by hand: 12 interior waypoints, d = 36, 14 points, samples along twice the straight line
    # (14,427 m in the WGS84 default's local frame)
    samples = 2 * math.hypot(*(scenario.goal[:2] - scenario.start[:2])) / scenario.terrain.sample_step() + 14
    assert need == int(8 * (36 * 8 + 14 * 3 * 4 + samples * 12 + 13 * 4 * 6) * 100_000)
    assert_refused(capsys, ["plan", "--pop", "100000"], 2, "--pop: a population of 100000 needs about",
                   "GiB to evaluate", "of the 1.0 GiB available")
    assert budget.population_bytes(scenario, 500) < 0.8 * 2**30  # the default budget still fits


def test_mission_file_fields_beyond_mavlink_types(tmp_path, capsys):
    """Values MISSION_ITEM_INT cannot carry (uint16 command, int32 lat/lon x 1e7, float32 params):
    exit 2 naming the file, the line or item and the field (they were struct.error/OverflowError)."""
    ok = ["0", "1", "0", "16", "0", "0", "0", "0", "47.0", "8.0", "400.0", "1"]
    cases = [(8, "47.0", "1e308", "latitude"), (9, "8.0", "300", "longitude"), (3, "16", "70000", "command"),
             (4, "0", "1e39", "param1"), (2, "0", "300", "frame"), (10, "400.0", "inf", "altitude"),
             (8, "47.0", "95", "latitude")]
    for column, _, value, field in cases:
        fields = list(ok)
        fields[column] = value
        path = tmp_path / "bad.waypoints"
        path.write_text("QGC WPL 110\n" + "\t".join(fields) + "\n")
        assert_refused(capsys, ["upload", str(path), "--connect", "udpout:127.0.0.1:9"], 2,
                       f"{path}: line 2: {field}:")
    plan = {"fileType": "Plan", "geoFence": {}, "rallyPoints": {"points": []},
            "mission": {"plannedHomePosition": [47.0, 8.0, 400.0],
                        "items": [{"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, 0, 47.0, 8.0, 30.0]}]}}
    for edit, where in ((lambda d: d["mission"]["items"][0].update(frame=1e30), "mission.items[0]: frame"),
                        (lambda d: d["mission"].update(plannedHomePosition=[1e308, 8.0, 400.0]),
                         "mission.plannedHomePosition: latitude")):
        doc = json.loads(json.dumps(plan))
        edit(doc)
        path = tmp_path / "bad.plan"
        path.write_text(json.dumps(doc))
        assert_refused(capsys, ["upload", str(path), "--connect", "udpout:127.0.0.1:9"], 2, f"{path}: {where}")


def test_malformed_missions_never_leave(tmp_path, capsys):
    """Well-typed but unflyable: refused by the gate (exit 2) before a socket opens, even with --force."""
    header_only = tmp_path / "empty.waypoints"
    header_only.write_text("QGC WPL 110\n")
    nan_alt = tmp_path / "nan.waypoints"
    nan_alt.write_text(good_mission(tmp_path).read_text().replace("\t30.0\t1\n", "\tnan\t1\n", 1))
    plan = tmp_path / "fence.plan"
    mission = m.read_mission(good_mission(tmp_path))
    m.write_plan(plan, m.Mission(mission.items, (m.MissionItem.at(0, m.CMD_NAV_FENCE_CIRCLE_EXCLUSION, 47.0005, 8.001, 0.0,
                                                                  frame=m.FRAME_GLOBAL_INT, params=(-50.0,),
                                                                  mission_type=m.MISSION_TYPE_FENCE),)))
    nan_param = tmp_path / "nanparam.waypoints"
    lines = good_mission(tmp_path).read_text().splitlines()
    cells = lines[3].split("\t")
    cells[4] = "nan"  # param1 of the waypoint: ArduPilot refuses it (only param4 may be NaN)
    nan_param.write_text("\n".join([*lines[:3], "\t".join(cells), *lines[4:]]) + "\n")
    for path, reason in ((header_only, "no item to fly after home"), (nan_alt, "item 1: altitude nan is not finite"),
                         (plan, "fence item 0: circle radius -50.0 m must be a positive number"),
                         (nan_param, "item 2: param1 nan is not allowed")):
        # the port is closed: reaching the link would be exit 3, so exit 2 proves nothing was sent
        assert_refused(capsys, ["upload", str(path), "--connect", "udpout:127.0.0.1:9", "--force"], 2, str(path), reason)


def test_link_options_out_of_range(tmp_path, capsys):
    """Timeouts finite and positive, retries and counts bounded, rates in [0, 1]: exit 2 while
    parsing, so a silent vehicle can no longer hang an upload (inf, or 1e9 with --retries 0)."""
    mission = str(good_mission(tmp_path))
    up = ["upload", mission, "--connect", "udpout:127.0.0.1:9"]
    cases = [
        ([*up, "--item-timeout", "nan"], "argument --item-timeout"), ([*up, "--item-timeout", "inf"], "argument --item-timeout"),
        ([*up, "--item-timeout", "1e9", "--retries", "0"], "argument --item-timeout"),
        ([*up, "--item-timeout", "-1"], "argument --item-timeout"), ([*up, "--timeout", "-1"], "argument --timeout"),
        ([*up, "--timeout", "nan"], "argument --timeout"), ([*up, "--retries", "-1"], "argument --retries"),
        ([*up, "--rtl-alt", "-5"], "argument --rtl-alt"),
        (["mock-vehicle", "--loss", "2"], "argument --loss"), (["mock-vehicle", "--loss", "nan"], "argument --loss"),
        (["mock-vehicle", "--dup", "-0.1"], "argument --dup"), (["mock-vehicle", "--delay", "-1"], "argument --delay"),
        (["mock-vehicle", "--duration", "inf"], "argument --duration"),
        (["bench", "link", "--items", "-5"], "argument --items"), (["bench", "link", "--runs", "-1"], "argument --runs"),
        (["bench", "link", "--loss", "0", "1.5"], "argument --loss"),
        (["plan", "--pop", "1000000000"], "argument --pop"), (["plan", "--iters", "0"], "argument --iters"),
        (["plan", "--seed", "1" + "0" * 400], "argument --seed"), (["plan", "--bogus"], "unrecognized arguments"),
        (["bench", "functions", "--dim", "0"], "argument --dim"),
    ]
    for argv, needle in cases:
        assert_refused(capsys, argv, 2, needle)


def test_bad_connection_strings_are_input_errors(tmp_path, capsys):
    """A typo in --connect/--listen is exit 2 naming the flag, never a link failure (3) or a traceback."""
    mission = str(good_mission(tmp_path))
    for url, reason in (("udpout:127.0.0.1:0", "port 0 is outside 1-65535"), ("udpout::14550", "no host"),
                        ("udpout:127.0.0.1:99999", "port 99999 is outside 1-65535"),
                        ("tcp:127.0.0.1:http", "is not a number")):
        assert_refused(capsys, ["upload", mission, "--connect", url], 2, "--connect:", reason)
    # a host that does not resolve is a link failure (it may be transient), naming the host
    assert_refused(capsys, ["upload", mission, "--connect", "udpout:no-such-host.invalid:14550"], 3,
                   "cannot resolve host 'no-such-host.invalid'")
    for url, reason in (("garbage", "unsupported connection string 'garbage'"),
                        ("udpin:127.0.0.1:99999", "port 99999 is outside 1-65535"),
                        ("udpout:127.0.0.1:0", "port 0 is outside")):
        assert_refused(capsys, ["mock-vehicle", "--listen", url, "--duration", "1"], 2, "--listen:", reason)


def test_smaller_findings(tmp_path, capsys, monkeypatch):
    """Key length in hex characters; --out checked before planning and staged inside an existing folder."""
    key = tmp_path / "key"
    key.write_text("a" * 63 + "\n")
    assert_refused(capsys, ["upload", str(good_mission(tmp_path)), "--connect", "udpout:127.0.0.1:9",
                            "--signing-key", str(key)], 2, "got 63 hex characters")

    from gcs_planner import fsutil

    # a read-only file system (simulated: the tests run as root, for whom permissions do not bind)
    real_access = fsutil.os.access
    monkeypatch.setattr(fsutil.os, "access", lambda p, mode: Path(p) != tmp_path and real_access(p, mode))
    with pytest.raises(InputError, match=f"{tmp_path / 'out'}: cannot write the output folder here"):
        fsutil.check_output_folder(tmp_path / "out")
    monkeypatch.setattr(fsutil.os, "access", real_access)
    # an existing folder is staged inside itself: its parent is never written (it may be read-only)
    out = tmp_path / "existing"
    out.mkdir()
    before = sorted(tmp_path.iterdir())
    with fsutil.atomic_directory(out) as stage:
        assert stage.parent == out
        (stage / "a.txt").write_text("x")
        assert sorted(tmp_path.iterdir()) == before
    assert (out / "a.txt").read_text() == "x" and [p.name for p in out.iterdir()] == ["a.txt"]
