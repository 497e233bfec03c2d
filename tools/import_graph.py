"""The import graph of a package and its architecture rules: no import cycle (imports inside
functions count), no module importing another module's ``_private`` names, no module over
400 lines.

Run: ``python tools/import_graph.py [pkm_pin]`` (from the repository root). Prints the
findings and a summary line ``modules N; cycles C, private imports P, long L``; exits 1 when
any rule is broken. ``tests/test_style.py`` runs it.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

#: the longest module the package keeps (lines)
MAX_LINES = 400


def module_files(package: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` under ``package`` (a package's
    ``__init__.py`` is the package itself)."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _owner(name: str, modules: dict) -> str | None:
    """The longest known module that ``name`` is or lies in."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def imports(name: str, path: Path, modules: dict) -> list[tuple[str, str | None]]:
    """(imported module of the package, imported name or None) of every import statement in
    the module, at any depth (function-level imports included)."""
    is_package = path.name == "__init__.py"
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(a.name, None) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module != "__future__":
            base = node.module or ""
            if node.level:  # relative: from the module's package, `level - 1` packages up
                here = name.split(".") if is_package else name.split(".")[:-1]
                here = here[: len(here) - node.level + 1]
                base = ".".join([*here, base] if base else here)
            for a in node.names:  # `from pkg import submodule` imports the submodule
                full = f"{base}.{a.name}"
                found.append((full if full in modules else base, a.name))
    top = name.split(".")[0]  # the package root re-exports lazily: it is no layer
    owned = ((_owner(t, modules), n) for t, n in found)
    return [(t, n) for t, n in owned if t and t not in (name, top)]


def cycles(edges: dict[str, set]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges.get(root, ()))))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        x = stack.pop()
                        on.discard(x)
                        comp.append(x)
                        if x == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
            elif w not in index:
                index[w] = low[w] = counter[0]
                counter[0] += 1
                stack.append(w)
                on.add(w)
                work.append((w, iter(sorted(edges.get(w, ())))))
            elif w in on:
                low[v] = min(low[v], index[w])
    return out


def check(package: Path) -> tuple[list[str], str]:
    """(findings, summary line) of the package's rules."""
    modules = module_files(package)
    edges, private, long = {}, [], []
    for name, path in modules.items():
        for target, imported in imports(name, path, modules):
            edges.setdefault(name, set()).add(target)
            if imported and imported.startswith("_") and not imported.startswith("__"):
                private.append(f"{name} imports {target}.{imported}")
        n_lines = len(path.read_text(encoding="utf-8").splitlines())
        if n_lines > MAX_LINES:
            long.append(f"{name}: {n_lines} lines")
    loops = cycles(edges)
    findings = [f"cycle: {' <-> '.join(c)}" for c in loops] + private + long
    summary = (
        f"modules {len(modules)}; cycles {len(loops)}, private imports {len(private)}, "
        f"long {len(long)}"
    )
    return findings, summary


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    package = Path(args[0] if args else "pkm_pin").resolve()
    findings, summary = check(package)
    print("\n".join([*findings, summary]))
    return 1 if findings else 0


if __name__ == "__main__":
    raise SystemExit(main())
