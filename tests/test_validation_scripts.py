"""Every validation script imports (its names resolve against today's package) without
running: a report that can no longer be regenerated must fail here, not when someone reruns it
(validation/update_3t1r.py imported an exception that had moved to pkm_pin.errors)."""

import runpy
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[1] / "validation").glob("[!_]*.py"))


def test_the_validation_scripts_are_found():
    assert {p.name for p in SCRIPTS} >= {"cammarata_case_study.py", "update_3t1r.py"}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_validation_script_imports(script):
    names = runpy.run_path(str(script), run_name="validation_import_check")
    assert callable(names.get("main")), f"{script.name} has no main()"
