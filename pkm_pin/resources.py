"""Bounds on the work a request may start: refuse up front, with the estimate, what the machine
cannot hold (instead of an out-of-memory error, a hang or a crash deep inside a solver)."""

from __future__ import annotations

import os

from pkm_pin.errors import OptionError

__all__ = ["DOF_BYTES", "check_memory", "machine_memory"]

#: bytes per coordinate^2 of an elastic model: K, M, their projections and a factorisation,
#: as dense float64 matrices
DOF_BYTES = 6 * 8
#: fraction of the machine's memory a single request may plan to use
MEMORY_SHARE = 0.5


def machine_memory() -> int:
    """Physical memory of this machine (bytes); 16 GiB when the OS does not say."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return 16 * 2**30


def check_memory(what: str, need: float, advice: str) -> None:
    """Refuse a request whose estimated memory ``need`` (bytes) exceeds the allowed share.

    Raises:
        OptionError: Saying what, the estimate and the machine's memory, and ``advice``.
    """
    have = machine_memory()
    if need > MEMORY_SHARE * have:
        raise OptionError(
            f"{what} would need about {need / 2**30:.3g} GiB, more than "
            f"{MEMORY_SHARE:.0%} of this machine's {have / 2**30:.3g} GiB: {advice}"
        )
