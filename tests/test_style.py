"""The repository stays linted and formatted (ruff, configuration in pyproject.toml) and keeps
its architecture rules: no import cycles, no private cross-module imports, no module over 400
lines in the package."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("args", [["check", "."], ["format", "--check", "."]])
def test_ruff(args):
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed (pip install -e '.[dev]')")
    run = subprocess.run([ruff, *args], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_package_modules_are_small_and_import_no_private_names():
    long, private = [], []
    for path in (ROOT / "pkm_pin").rglob("*.py"):
        text = path.read_text()
        if len(text.splitlines()) > 400:
            long.append(path.name)
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ImportFrom) and node.module and "pkm_pin" in node.module:
                private += [
                    f"{path.name}: {a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
    assert not long and not private, (long, private)


def test_no_import_cycles():
    run = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "import_graph.py"), "pkm_pin"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0 and "cycles 0, private imports 0, long 0" in run.stdout, run.stdout


def test_the_import_graph_sees_a_cycle_and_a_private_import(tmp_path):
    """tools/import_graph.py is no check that cannot fail: a function-level import cycle and a
    private name imported across modules are both reported."""
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import import_graph
    finally:
        sys.path.remove(str(ROOT / "tools"))
    pkg = tmp_path / "toy"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from toy.sub.b import f\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from toy.a import _g\n")
    findings, summary = import_graph.check(pkg)
    assert "cycles 1, private imports 1, long 0" in summary, findings
    assert "cycle: toy.a <-> toy.sub.b" in findings and "toy.sub.b imports toy.a._g" in findings
