"""The package's layers are enforced: import-linter's contracts (pyproject.toml) pass, and a
forbidden import added to a copy of the package makes them fail."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
pytest.importorskip("importlinter")


def lint_imports(root: Path, *contracts: str) -> subprocess.CompletedProcess:
    """`lint-imports` on the package and pyproject.toml in `root` (first on the path), optionally
    only the contracts with these ids."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    args = [arg for c in contracts for arg in ("--contract", c)]
    return subprocess.run([sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command; "
                           "sys.exit(lint_imports_command())", *args], cwd=root, env=env, capture_output=True,
                          text=True, timeout=120)


def test_the_layer_contracts_hold():
    proc = lint_imports(REPO)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "7 kept, 0 broken" in proc.stdout


@pytest.mark.parametrize("module, line, contract", [
    ("mission/items.py", "import gcs_planner.optim", "mission-and-link"),
    ("world/terrain.py", "from gcs_planner.planning import pipeline", "layers"),
    ("optim/woa.py", "from gcs_planner.world import scenario", "optim"),
    ("errors.py", "from gcs_planner.cli import main", "foundation"),
    ("outputs/flight_report.py", "from gcs_planner.sim import vehicle", "sim"),
    ("fsutil.py", "from gcs_planner.api import gate", "api"),
    ("outputs/report.py", "import gcs_planner", "api"),  # the namespace re-exports the API: the same import
    ("api/planner.py", "from gcs_planner.cli import options", "cli"),
])
def test_a_forbidden_import_breaks_a_contract(tmp_path, module, line, contract):
    shutil.copytree(REPO / "gcs_planner", tmp_path / "gcs_planner", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    target = tmp_path / "gcs_planner" / module
    target.write_text(target.read_text() + f"\n{line}  # a violation planted by the test\n")
    assert lint_imports(tmp_path).returncode != 0
    only = lint_imports(tmp_path, contract)  # and it is this contract that breaks
    assert only.returncode != 0 and "0 kept, 1 broken" in only.stdout, only.stdout


def test_the_cli_modules_import_no_circle():
    """No verb module of the CLI imports another that imports it back (fly and upload once did):
    shared flag helpers live in one module the others import."""
    grimp = pytest.importorskip("grimp")
    graph = grimp.build_graph("gcs_planner")
    cli = sorted(m for m in graph.modules if m.startswith("gcs_planner.cli."))
    circles = [(a, b) for i, a in enumerate(cli) for b in cli[i + 1:]
               if graph.find_shortest_chain(importer=a, imported=b) and graph.find_shortest_chain(importer=b, imported=a)]
    assert circles == []


def test_only_the_cli_knows_argparse():
    """The core never knows the command line: no module outside gcs_planner/cli imports argparse
    (so none takes or builds a Namespace)."""
    import ast

    package = REPO / "gcs_planner"
    knowing = []
    for path in sorted(package.rglob("*.py")):
        if path.is_relative_to(package / "cli"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(n.split(".")[0] == "argparse" for n in names):
                knowing.append(str(path.relative_to(REPO)))
    assert knowing == []
