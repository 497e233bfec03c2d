"""Deprecated names, written once: the warning they give and a module ``__getattr__`` that
serves a module's old names (each an alias of a new one) with that warning.

A deprecated name keeps working, with the same object or value as its new name, and a
:class:`DeprecationWarning` at the caller's line that names the replacement.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable

__all__ = ["module_aliases", "warn_deprecated"]


def warn_deprecated(old: str, new: str, stacklevel: int = 3) -> None:
    """A DeprecationWarning: ``old`` is deprecated, use ``new``.

    Args:
        old, new: the names as a user writes them (``pkm_pin.spec.materials.PRESETS``).
        stacklevel: the frame the warning points at (3: the caller of the function that
            calls this one).
    """
    warnings.warn(f"{old} is deprecated: use {new}", DeprecationWarning, stacklevel=stacklevel)


def module_aliases(module: str, aliases: dict[str, str], fallback=None) -> Callable:
    """A module ``__getattr__`` (PEP 562) serving each old name of ``aliases`` (old -> new,
    a name of the module) as the new one, with a DeprecationWarning.

    Args:
        module: the module's ``__name__``.
        aliases: old name -> the module's new name for it.
        fallback: the module's own ``__getattr__`` for the other names (None: AttributeError).
    """

    def __getattr__(name: str):
        if name in aliases:
            new = aliases[name]
            warn_deprecated(f"{module}.{name}", f"{module}.{new}")
            return getattr(sys.modules[module], new)
        if fallback is not None:
            return fallback(name)
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__
