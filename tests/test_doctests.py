"""The ``>>>`` examples of the package's docstrings run (stdlib :mod:`doctest`).

Every module whose source has a line starting with ``>>>`` is collected (found by reading the
files, so a new example is picked up without a list to keep). A module that needs an optional
dependency which is not installed (its import, or an example, raises ``ImportError``, e.g.
:class:`~pkm_pin.errors.MissingDependency`) is skipped, naming what is missing.
"""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest

import pkm_pin

PACKAGE = Path(pkm_pin.__file__).parent
#: a doctest prompt: ``>>>`` first on its line (not, say, JavaScript's ``>>>`` operator)
PROMPT = re.compile(r"^\s*>>> ", re.MULTILINE)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _modules_with_examples() -> list[str]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if PROMPT.search(path.read_text(encoding="utf-8")):
            parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out.append(".".join(parts))
    return out


MODULES = _modules_with_examples()


def test_the_one_call_api_has_examples():
    assert "pkm_pin" in MODULES
    for name in ("modes", "deflection", "compliance", "elastic_model"):
        assert PROMPT.search(getattr(pkm_pin, name).__doc__), name


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    try:
        module = importlib.import_module(name)
    except ImportError as e:  # an optional dependency (MissingDependency is an ImportError)
        pytest.skip(f"{name}: {e}")
    tests = [t for t in doctest.DocTestFinder().find(module) if t.examples]
    assert tests, f"{name} has a '>>>' line but no example doctest finds"
    runner = doctest.DebugRunner(optionflags=FLAGS)  # raises at the first problem
    for test in tests:
        try:
            runner.run(test, clear_globs=True)
        except doctest.UnexpectedException as e:
            error = e.exc_info[1]
            if isinstance(error, ImportError):
                pytest.skip(f"{test.name}: {error}")
            raise AssertionError(
                f"{test.name}, line {e.example.lineno + (test.lineno or 0) + 1}: "
                f"{e.example.source.strip()!r} raised {error!r}"
            ) from error
        except doctest.DocTestFailure as e:
            raise AssertionError(
                f"{test.name}, line {e.example.lineno + (test.lineno or 0) + 1}: "
                f"{e.example.source.strip()!r}\nexpected: {e.example.want!r}\ngot: {e.got!r}"
            ) from None
