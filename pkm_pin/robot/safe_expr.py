"""A restricted evaluator for the expressions of an untrusted xacro file.

:func:`evaluate` walks the parsed expression itself instead of handing it to Python's
``eval``: numbers, strings, booleans, None, lists, tuples and dicts (and xacro's YAML
wrappers) are the only values; names resolve to the file's properties or to the functions of
:data:`FUNCTIONS` (xacro's math and the few builtins a robot needs, found by name or by
identity, so rebinding a name to another object does not help); calls go to those functions
only; attributes are read only on dictionaries (``${cfg.arm.length}`` of a YAML file) and the
``math`` namespace; no comprehension, lambda, assignment, import or double underscore. Work is
bounded: expressions up to :data:`MAX_EXPRESSION` characters, strings and lists up to
:data:`MAX_ITEMS`, integer powers up to :data:`MAX_POWER_BITS` bits, and a nesting depth.
"""

from __future__ import annotations

import ast
import builtins
import math
import operator

from pkm_pin.errors import UrdfError

__all__ = ["FUNCTIONS", "MAX_EXPRESSION", "MAX_ITEMS", "ExpressionError", "evaluate"]

#: longest expression text evaluated (characters)
MAX_EXPRESSION = 10_000
#: longest string, list or dict an expression may build
MAX_ITEMS = 1_000_000
#: largest integer a power may make (bits)
MAX_POWER_BITS = 4096
#: deepest nesting of an expression
MAX_DEPTH = 100

#: math functions whose work grows with their integer arguments: left out
_UNBOUNDED = {"factorial", "comb", "perm", "prod"}
_MATH = {k: v for k, v in vars(math).items() if not k.startswith("_") and k not in _UNBOUNDED}
#: the functions an expression may call, by name (xacro's math namespace and builtins)
FUNCTIONS = {
    **{k: v for k, v in _MATH.items() if callable(v)},
    **{k: getattr(builtins, k) for k in "abs min max round int float str bool len".split()},
}
#: constants by name
CONSTANTS = {
    **{k: v for k, v in _MATH.items() if not callable(v)},
    "True": True,
    "False": False,
    "None": None,
}

_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg, ast.Not: operator.not_}
_COMPARE = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
    ast.In: lambda a, b: a in b,
    ast.NotIn: lambda a, b: a not in b,
}


class ExpressionError(UrdfError):
    """An expression of an untrusted xacro file that the restricted evaluator refuses."""


def _refuse(text: str, why: str):
    raise ExpressionError(
        f"the xacro expression {text.strip()[:60]!r} is refused ({why}); expand the file "
        "only if you trust it: trust_xacro=True (on the command line --trust-xacro)"
    )


def _plain(v) -> bool:
    """Plain data: what an expression may hold besides the allowed functions."""
    return v is None or isinstance(v, (bool, int, float, str, list, tuple, dict))


def _size(v) -> int:
    return len(v) if isinstance(v, (str, list, tuple, dict)) else 0


class _Evaluator:
    def __init__(self, text, lookup, functions):
        self.text, self.lookup = text, lookup
        self.functions = {**FUNCTIONS, **functions}
        self.allowed = {id(f) for f in self.functions.values()}  # alive while self is

    def refuse(self, why):
        _refuse(self.text, why)

    def value(self, v):
        if not (_plain(v) or (callable(v) and id(v) in self.allowed)):
            self.refuse(f"a value of type {type(v).__name__}")
        if _size(v) > MAX_ITEMS:
            self.refuse(f"more than {MAX_ITEMS} items")
        if isinstance(v, int) and v.bit_length() > 4 * MAX_POWER_BITS:
            self.refuse(f"an integer of more than {4 * MAX_POWER_BITS} bits")
        return v

    def name(self, ident):
        if ident.startswith("_"):
            self.refuse("a name starting with an underscore")
        try:
            v = self.lookup(ident)
        except KeyError:
            v = CONSTANTS.get(ident, self.functions.get(ident, _MISSING))
            if v is _MISSING:
                raise ExpressionError(f"name {ident!r} is not defined") from None
        return self.value(v)

    def ev(self, node, depth=0):  # noqa: C901 (one branch per kind of node)
        if depth > MAX_DEPTH:
            self.refuse(f"nested deeper than {MAX_DEPTH}")
        ev = lambda n: self.ev(n, depth + 1)  # noqa: E731
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant):
            if not isinstance(node.value, (int, float, str, bool, type(None))):
                self.refuse(f"a {type(node.value).__name__} constant")
            return self.value(node.value)
        if isinstance(node, ast.Name):
            return self.name(node.id)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return self.binary(node.op, ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return self.value(_UNARY[type(node.op)](ev(node.operand)))
        if isinstance(node, ast.BoolOp):
            v = ev(node.values[0])
            for nxt in node.values[1:]:
                if isinstance(node.op, ast.And) and not v or isinstance(node.op, ast.Or) and v:
                    return v
                v = ev(nxt)
            return v
        if isinstance(node, ast.Compare):
            left = ev(node.left)
            for op, comp in zip(node.ops, node.comparators):
                if type(op) not in _COMPARE:
                    self.refuse(type(op).__name__)
                right = ev(comp)
                if not _COMPARE[type(op)](left, right):
                    return False
                left = right
            return True
        if isinstance(node, ast.IfExp):
            return ev(node.body) if ev(node.test) else ev(node.orelse)
        if isinstance(node, (ast.List, ast.Tuple)):
            items = [ev(e) for e in node.elts]
            return self.value(items if isinstance(node, ast.List) else tuple(items))
        if isinstance(node, ast.Dict):
            if any(k is None for k in node.keys):
                self.refuse("a dict unpacking")
            return self.value({ev(k): ev(v) for k, v in zip(node.keys, node.values)})
        if isinstance(node, ast.Subscript):
            base, idx = ev(node.value), ev(node.slice)
            if not isinstance(base, (str, list, tuple, dict)):
                self.refuse(f"an index into a {type(base).__name__}")
            return self.value(base[idx])
        if isinstance(node, ast.Slice):
            parts = [None if p is None else ev(p) for p in (node.lower, node.upper, node.step)]
            if not all(p is None or isinstance(p, int) for p in parts):
                self.refuse("a slice of non-integers")
            return slice(*parts)
        if isinstance(node, ast.Attribute):
            return self.attribute(node, ev)
        if isinstance(node, ast.Call):
            return self.call(node, ev)
        self.refuse(type(node).__name__)

    def attribute(self, node, ev):
        if node.attr.startswith("_"):
            self.refuse("an attribute starting with an underscore")
        if isinstance(node.value, ast.Name) and node.value.id == "math":
            if node.attr in _MATH:
                return self.value(_MATH[node.attr])
            self.refuse(f"math.{node.attr}")
        base = ev(node.value)
        if isinstance(base, dict) and node.attr in base:  # a YAML mapping, dotted
            return self.value(base[node.attr])
        self.refuse(f"the attribute {node.attr!r} of a {type(base).__name__}")

    def call(self, node, ev):
        f, fn = node.func, None
        if isinstance(f, ast.Name):  # by name: a property of that name cannot stand in
            fn = self.functions.get(f.id)
        elif isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
            owner = "" if f.value.id in ("math", "python") else f.value.id + "."
            fn = self.functions.get(owner + f.attr)
        if fn is None:
            self.refuse("a call of a function that is not arithmetic")
        args = [ev(a) for a in node.args]
        kwargs = {k.arg: ev(k.value) for k in node.keywords if k.arg is not None}
        if len(kwargs) != len(node.keywords):
            self.refuse("a keyword unpacking")
        try:
            return self.value(fn(*args, **kwargs))
        except (OverflowError, ValueError, TypeError, ZeroDivisionError) as exc:
            raise ExpressionError(f"{self.text.strip()[:60]!r}: {exc}") from None

    def binary(self, op, a, b):
        if isinstance(op, ast.Pow) and isinstance(a, int) and isinstance(b, int):
            if b > 0 and abs(a) > 1 and b * math.log2(abs(a)) > MAX_POWER_BITS:
                self.refuse(f"a power of more than {MAX_POWER_BITS} bits")
        if isinstance(op, ast.Mult) and (_size(a) or _size(b)):
            n = b if _size(a) else a
            if isinstance(n, int) and n * max(_size(a), _size(b), 1) > MAX_ITEMS:
                self.refuse(f"a repetition of more than {MAX_ITEMS} items")
        if isinstance(op, ast.Mod) and isinstance(a, str):
            self.refuse("string formatting")
        try:
            return self.value(_BINARY[type(op)](a, b))
        except (OverflowError, ValueError, TypeError, ZeroDivisionError) as exc:
            raise ExpressionError(f"{self.text.strip()[:60]!r}: {exc}") from None


_MISSING = object()


def evaluate(text: str, lookup, functions=None) -> object:
    """Evaluate one expression of an untrusted xacro file.

    Args:
        text: the expression (the inside of ``${...}``).
        lookup: ``lookup(name)`` gives a property's value (raises KeyError for none); its
            values must be plain data (checked).
        functions: further functions by name (``{"load_yaml": ..., "xacro.load_yaml": ...}``:
            the sandbox's file readers), besides :data:`FUNCTIONS`.

    Returns:
        The value (a number, string, bool, None, list, tuple or dict).

    Raises:
        ExpressionError: The expression does more than arithmetic on data, or more work than
            the bounds allow (the message names it, never a file's content).
    """
    if len(text) > MAX_EXPRESSION:
        _refuse(text, f"longer than {MAX_EXPRESSION} characters")
    if "__" in text:
        _refuse(text, "a double underscore")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"{text.strip()[:60]!r} is not an expression: {exc.msg}") from None
    except (RecursionError, MemoryError):
        _refuse(text, "nested too deep")
    try:
        return _Evaluator(text, lookup, dict(functions or {})).ev(tree)
    except RecursionError:
        _refuse(text, "nested too deep")
