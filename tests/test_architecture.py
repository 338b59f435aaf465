"""The layer order of docs/design.md §8, enforced with import-linter (issue 20).

The contract lives in pyproject.toml ([tool.importlinter]); import-linter builds
the import graph with grimp, which records function-local imports too (checked
below on a package made for the purpose), so a lazy upward import inside a
function breaks the contract like a top-level one.
"""

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("importlinter")

ROOT = Path(__file__).resolve().parents[1]


def _lint(cwd: Path, config: Path, pythonpath: Path) -> subprocess.CompletedProcess:
    code = (
        "import sys\nfrom importlinter.cli import lint_imports\n"
        f"sys.exit(lint_imports(config_filename={str(config)!r}, no_cache=True))"
    )
    env = {"PYTHONPATH": str(pythonpath), "PATH": "/usr/bin:/bin", "NO_COLOR": "1"}
    return subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, env=env, check=False
    )


def test_rideq_keeps_its_layer_contract():
    out = _lint(ROOT, ROOT / "pyproject.toml", ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "1 kept, 0 broken" in out.stdout


def test_a_function_local_upward_import_breaks_a_contract(tmp_path):
    """The same machinery on a two-layer package whose lower layer imports the upper
    one inside a function only: grimp sees it and the contract is broken."""
    pkg = tmp_path / "layered"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "high.py").write_text("from . import low\n")
    (pkg / "low.py").write_text("def lazy():\n    from . import high\n    return high\n")
    config = tmp_path / "contract.toml"
    config.write_text(
        textwrap.dedent(
            """
            [tool.importlinter]
            root_package = "layered"
            [[tool.importlinter.contracts]]
            name = "two layers"
            type = "layers"
            layers = ["layered.high", "layered.low"]
            """
        )
    )
    out = _lint(tmp_path, config, tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "layered.low -> layered.high" in out.stdout
    # and with the import at module level only in high, the contract is kept
    (pkg / "low.py").write_text("def lazy():\n    return 1\n")
    assert _lint(tmp_path, config, tmp_path).returncode == 0


def test_only_sweep_is_taken_from_speedsweep():
    """Issue 20 §1: speedsweep is validate → loop → Dataset; other modules import
    nothing else from it (import-linter checks modules, this checks the names)."""
    taken = {}
    for path in (ROOT / "rideq").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").endswith("speedsweep"):
                taken[path.relative_to(ROOT).as_posix()] = [a.name for a in node.names]
    assert taken, "nothing imports the sweep?"
    assert all(names == ["sweep"] for names in taken.values()), taken


#: functions still over 100 lines (docstring included), each owned by an open item
#: (issue 20 §6): none left
LONG_FUNCTIONS: set[str] = set()


def test_no_function_over_100_lines():
    """Issue 20 §6: no function over 100 lines (docstring included) anywhere in rideq/,
    but the listed ones (docs/design.md §8); a new long function fails here."""
    long = set()
    for path in (ROOT / "rideq").rglob("*.py"):
        name = path.relative_to(ROOT / "rideq").as_posix()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if node.end_lineno - node.lineno + 1 > 100:
                    long.add(f"{name}:{node.name}")
    assert long <= LONG_FUNCTIONS, sorted(long - LONG_FUNCTIONS)
