"""xacro run on an untrusted file: expressions, substitutions and file reads restricted.

While :func:`sandboxed` is active, xacro's own hooks are replaced:

* ``safe_eval`` (every ``${...}``) by :func:`pkm_pin.robot.safe_expr.evaluate`: arithmetic on
  data, never Python's ``eval``;
* ``eval_extension`` (every ``$(...)``): ``$(arg NAME)`` and ``$(find PKG)`` (a folder ``PKG``
  of the package folders) only; ``$(env)``, ``$(optenv)``, ``$(cwd)``, ``$(eval)`` and the
  rest are refused (they read the environment or run code);
* ``get_include_files`` and ``load_yaml``: a file must resolve (symlinks followed) inside the
  robot's folder or a package folder, be a regular file (no FIFO or device) and hold at most
  :data:`~pkm_pin.files.MAX_INPUT_BYTES`;
* ``handle_macro_call``: at most :data:`MAX_MACRO_CALLS` macro expansions per file (a macro
  that calls itself twice doubles the work at every level), and at most :data:`MAX_TEXT`
  characters made by its expressions in all.

xacro keeps module-level state, so one expansion runs at a time (a lock). No refusal echoes
the content of a file.
"""

from __future__ import annotations

import contextlib
import re
import threading
from pathlib import Path

from pkm_pin.errors import UrdfError
from pkm_pin.files import input_problem
from pkm_pin.robot.safe_expr import evaluate

__all__ = ["MAX_MACRO_CALLS", "sandboxed"]

#: most macro expansions of one file
MAX_MACRO_CALLS = 100_000
#: most characters the expressions of one file may produce in all
MAX_TEXT = 64 * 2**20

_LOCK = threading.Lock()
_TRUST = (
    "expand it only if you trust the file: trust_xacro=True (on the command line --trust-xacro)"
)


def _inside(path: Path, folders) -> bool:
    path = path.resolve()
    return any(path.is_relative_to(Path(f).resolve()) for f in folders)


def _checked_file(name, folders, what: str) -> str:
    """``name`` if it may be read: inside ``folders``, a regular file within the size bound."""
    path = Path(str(name))
    if not _inside(path, folders):
        raise UrdfError(
            f"{what} {str(name)!r}: outside the robot's folder and the package folders; {_TRUST}"
        )
    problem = input_problem(path)
    if problem:
        raise UrdfError(f"{what} {str(name)!r}: {problem}")
    return str(path.resolve())


@contextlib.contextmanager
def sandboxed(xacro, folders):
    """Run xacro with the restricted hooks of the module doc while inside the block.

    Args:
        xacro: the imported ``xacro`` module.
        folders: the folders files may be read from (the robot's and the package folders).
    """
    folders = [Path(f).resolve() for f in folders]
    original = {
        name: getattr(xacro, name)
        for name in ("safe_eval", "eval_extension", "get_include_files", "handle_macro_call")
    }
    calls, text = [0], [0]

    def load_yaml(filename):
        path = xacro.abs_filename_spec(str(filename))
        return original_load_yaml(_checked_file(path, folders, "load_yaml of"))

    original_load_yaml = xacro.load_yaml
    functions = {"load_yaml": load_yaml, "xacro.load_yaml": load_yaml}

    def safe_eval(expr, globals, locals=None):
        table = locals if locals is not None else globals

        def lookup(name):
            if name in functions or "." in name:
                raise KeyError(name)
            return table[name]

        value = evaluate(str(expr), lookup, functions)
        text[0] += len(value) if isinstance(value, (str, list, tuple, dict)) else 1
        if text[0] > MAX_TEXT:
            raise UrdfError(f"the expressions make more than {MAX_TEXT} characters: refused")
        return value

    def eval_extension(s):
        inner = s[2:-1].strip()
        m = re.fullmatch(r"(arg|find|dirname)(?:\s+(\S+))?", inner)
        if m is None:
            word = inner.split()[0] if inner.split() else inner
            raise UrdfError(f"the xacro substitution $({word} ...) is refused; {_TRUST}")
        kind, arg = m.groups()
        if kind == "find":
            for f in folders:
                if arg and (f / arg).is_dir():
                    return str(f / arg)
            raise UrdfError(f"$(find {arg}): no folder {arg!r} in the package folders")
        return original["eval_extension"](s)

    def get_include_files(filename_spec, symbols):
        for name in original["get_include_files"](filename_spec, symbols):
            yield _checked_file(name, folders, "include of")

    def handle_macro_call(node, macros, symbols):
        calls[0] += 1
        if calls[0] > MAX_MACRO_CALLS:
            raise UrdfError(f"more than {MAX_MACRO_CALLS} macro expansions: refused")
        return original["handle_macro_call"](node, macros, symbols)

    with _LOCK:
        for name, fn in (
            ("safe_eval", safe_eval),
            ("eval_extension", eval_extension),
            ("get_include_files", get_include_files),
            ("handle_macro_call", handle_macro_call),
        ):
            setattr(xacro, name, fn)
        try:
            yield
        finally:
            for name, fn in original.items():
                setattr(xacro, name, fn)
