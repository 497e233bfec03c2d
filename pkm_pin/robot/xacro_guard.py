"""A xacro file is a program: before xacro expands it, every ``${...}`` and ``$(eval ...)``
expression must be plain arithmetic on names (no imports, no attributes, no calls but a few
math functions), and every file it includes or ``load_yaml`` reads must lie in the robot's own
folder or a package folder. ``trust_xacro=True`` (``--trust-xacro``) skips the check: then the
file runs with your privileges, as xacro itself does.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from pkm_pin.errors import UrdfError

__all__ = ["SAFE_CALLS", "check_xacro", "expressions"]

#: functions an expression may call (xacro's math namespace and a few builtins)
SAFE_CALLS = frozenset(
    "radians degrees sin cos tan asin acos atan atan2 sinh cosh tanh exp log log10 sqrt pow "
    "fabs floor ceil abs min max float int round str bool len".split()
)
_NODES = (
    ast.Expression, ast.BinOp, ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp, ast.Call,
    ast.Name, ast.Load, ast.Constant, ast.Tuple, ast.List, ast.Subscript, ast.Slice,
    ast.operator, ast.unaryop, ast.boolop, ast.cmpop, ast.keyword,
)  # fmt: skip
_OPENERS = (("${", "{", "}"), ("$(eval ", "(", ")"))
_XACRO = "{http://www.ros.org/wiki/xacro}"


def expressions(text: str):
    """The ``${...}`` and ``$(eval ...)`` expressions of a text, brackets balanced."""
    for opener, left, right in _OPENERS:
        start = text.find(opener)
        while start >= 0:
            i, depth = start + len(opener), 1
            while i < len(text) and depth:
                depth += (text[i] == left) - (text[i] == right)
                i += 1
            yield text[start + len(opener) : i - 1]
            start = text.find(opener, i)


def _refuse(text: str, where: str, why: str):
    raise UrdfError(
        f"{where}: the xacro expression {text.strip()[:60]!r} does more than arithmetic "
        f"({why}); expand it only if you trust the file: trust_xacro=True (on the command "
        "line --trust-xacro)"
    )


def _check_expression(text: str, where: str) -> None:
    if "__" in text:
        _refuse(text, where, "a double underscore")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        if re.search(r"[(\[.]", text):  # not Python, yet calls, indexes or attributes
            _refuse(text, where, "not an expression that can be checked")
        return  # a property name xacro substitutes as text: nothing to run
    for node in ast.walk(tree):
        bad = not isinstance(node, _NODES)
        if isinstance(node, ast.Name) and node.id.startswith("_"):
            bad = True
        if isinstance(node, ast.Call) and not (
            isinstance(node.func, ast.Name) and node.func.id in SAFE_CALLS
        ):
            bad = not (isinstance(node.func, ast.Name) and node.func.id == "load_yaml")
        if bad:
            _refuse(text, where, type(node).__name__)


def _inside(path: Path, folders) -> bool:
    path = path.resolve()
    return any(path.is_relative_to(Path(f).resolve()) for f in folders)


def check_xacro(path: Path, folders) -> None:
    """Refuse a xacro file (and what it includes) that would run code or read outside
    ``folders`` (its own folder and the package folders).

    Raises:
        UrdfError: Naming the file and the expression or file that is refused (never the
            content of a file it would read).
    """
    from lxml import etree

    folders = [path.resolve().parent, *folders]
    seen, todo = set(), [path.resolve()]
    parser = etree.XMLParser(resolve_entities=False, no_network=True)
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        root = etree.parse(str(f), parser).getroot()
        texts = [v for el in root.iter() for v in el.attrib.values()]
        texts += [t for el in root.iter() for t in (el.text, el.tail) if t]
        for t in texts:
            for expr in expressions(t):
                _check_expression(expr, str(f))
                for call in re.findall(r"load_yaml\(\s*['\"]([^'\"]+)['\"]\s*\)", expr):
                    target = (f.parent / call) if not Path(call).is_absolute() else Path(call)
                    if not _inside(target, folders):
                        raise UrdfError(
                            f"{f}: load_yaml reads {call!r}, outside the robot's folder and "
                            "the package folders (trust_xacro=True allows it)"
                        )
                if "load_yaml" in expr and not re.search(r"load_yaml\(\s*['\"]", expr):
                    raise UrdfError(
                        f"{f}: load_yaml of a computed path (trust_xacro=True allows it)"
                    )
        for inc in root.iter(f"{_XACRO}include"):
            name = inc.get("filename", "")
            if "$" in name or name.startswith(("package://", "file://")):
                continue  # resolved by xacro itself (package:// needs ROS: not supported)
            target = (f.parent / name).resolve()
            if not _inside(target, folders):
                raise UrdfError(
                    f"{f}: includes {name!r}, outside the robot's folder and the package "
                    "folders (trust_xacro=True allows it)"
                )
            if target.is_file():
                todo.append(target)
