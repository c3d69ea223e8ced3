"""Hostile input, round four: the reviewer's findings on merged main, each built in tmp_path and
run through the real CLI (in-process) or the core function: exit 2, one line naming the file,
field and reason."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from gcs_planner.data import scenario_path
from test_hostile_inputs import assert_refused

DEFAULT = str(scenario_path("default"))
DEM = Path(DEFAULT).parent.parent / "dem" / "jacksboro_fault.asc"
HEADER_LINES = 6  # ncols, nrows, xllcorner, yllcorner, cellsize, NODATA_value


def _asc_with(tmp_path: Path, name: str, edit) -> Path:
    """A copy of the shipped integer DEM (and its .prj) with `edit(row, line)` applied to each data row."""
    lines = DEM.read_text().splitlines()
    rows = [edit(r, line) for r, line in enumerate(lines[HEADER_LINES:])]
    out = tmp_path / f"{name}.asc"
    out.write_text("\n".join(lines[:HEADER_LINES] + rows) + "\n")
    shutil.copy(DEM.with_suffix(".prj"), out.with_suffix(".prj"))
    return out


def _nan_row(line: str) -> str:
    return re.sub(r"\S+", "nan", line)


def _third_cell(token: str):
    def edit(r: int, line: str) -> str:
        if r != 120:
            return line
        cells = line.split()
        cells[3] = token
        return " ".join(cells)
    return edit


ASCII_CASES = {  # GDAL reads each of these as 0 m in an integer grid: (edit, where, token)
    "every cell nan": (lambda r, line: _nan_row(line), "row 0, column 0", "'nan'"),
    "rows 100-109 nan": (lambda r, line: _nan_row(line) if 100 <= r < 110 else line, "row 100, column 0", "'nan'"),
    "one cell 1.2.3": (_third_cell("1.2.3"), "row 120, column 3", "'1.2.3'"),
    "one cell a word": (_third_cell("abc"), "row 120, column 3", "'abc'"),
}


@pytest.mark.parametrize("case", ASCII_CASES)
def test_an_ascii_grid_cell_that_holds_no_number_is_refused_naming_it(tmp_path, capsys, case):
    edit, where, token = ASCII_CASES[case]
    dem = _asc_with(tmp_path, "holes", edit)
    assert_refused(capsys, ["plan", DEFAULT, "--dem", str(dem), "--out", str(tmp_path / "o")], 2,
                   f"{dem}: terrain.file", where, token, "not a number")
    assert not (tmp_path / "o").exists()


def test_an_ascii_grid_of_numbers_in_every_spelling_loads(tmp_path):
    """Signs, exponents and CRLF line ends are numbers: the scan refuses only what is not."""
    from gcs_planner.world.raster import check_ascii_numbers

    def spell(r: int, line: str) -> str:
        cells = line.split()
        cells[0], cells[1] = f"+{cells[0]}", f"{cells[1]}.0e0"
        return " ".join(cells) + "\r"
    check_ascii_numbers(_asc_with(tmp_path, "spelled", spell), allow_nan=False)


HUGE_INT = "9" * 5000  # past Python's 4300-digit limit for int(): a ValueError traceback before


def test_a_5000_digit_integer_in_a_zone_scenario_or_path_file_is_refused_naming_the_file(tmp_path, capsys):
    zone = tmp_path / "zone.geojson"
    zone.write_text('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"radius_m": '
                    + HUGE_INT + '}, "geometry": {"type": "Point", "coordinates": [-84.3, 36.55]}}]}')
    assert_refused(capsys, ["plan", DEFAULT, "--no-fly", str(zone), "--out", str(tmp_path / "o")], 2,
                   f"{zone}:", "more than 4300 digits")
    text = Path(DEFAULT).read_text().replace("h_max_m = 200.0", f"h_max_m = {HUGE_INT}")
    scenario = tmp_path / "s.toml"
    scenario.write_text(text)
    assert_refused(capsys, ["plan", str(scenario), "--out", str(tmp_path / "o")], 2,
                   f"{scenario}:", "more than 4300 digits")
    path = tmp_path / "p.json"
    path.write_text('{"waypoints": [[' + HUGE_INT + ', 0, 100]]}')
    assert_refused(capsys, ["check", DEFAULT, str(path)], 2, f"{path}:", "more than 4300 digits")
    assert not (tmp_path / "o").exists()


def test_a_terrain_file_that_is_a_device_is_called_not_a_regular_file():
    from gcs_planner.errors import InputError
    from gcs_planner.world.raster import expand_tiles

    with pytest.raises(InputError, match="/dev/zero: terrain.file: not a regular file"):
        expand_tiles("/dev/zero")
    import tomllib

    import gcs_planner

    data = tomllib.loads(Path(DEFAULT).read_text())
    data["terrain"]["file"] = "/dev/zero"
    with pytest.raises(InputError, match="/dev/zero: terrain.file: not a regular file"):
        gcs_planner.Scenario.from_dict(data)
