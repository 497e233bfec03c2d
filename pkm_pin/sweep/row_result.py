"""The result of one row of a frequency map: what its cells give, as named arrays."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

__all__ = ["RowResult"]


@dataclass(frozen=True)
class RowResult:
    """What the cells of one row of a map give (filled in place while the row is solved).

    Attributes:
        reachable: (n,) the IKP converged.
        frequencies: (n, count) lowest natural frequencies (Hz), NaN where unreachable.
        platform_mode: (n, 6) the task frame's ``[u; r]`` in mode 1 (M-normalised).
        loop_residual, task_residual: (n,) the IKP's residuals (m, rad), NaN where unreachable.
    """

    reachable: np.ndarray
    frequencies: np.ndarray
    platform_mode: np.ndarray
    loop_residual: np.ndarray
    task_residual: np.ndarray

    @classmethod
    def empty(cls, n: int, count: int) -> RowResult:
        """``n`` cells not reached yet (False, NaN)."""
        return cls(
            np.zeros(n, bool),
            np.full((n, count), np.nan),
            np.full((n, 6), np.nan),
            np.full(n, np.nan),
            np.full(n, np.nan),
        )

    def values(self) -> tuple[np.ndarray, ...]:
        """The arrays, in field order (what a Dask chunk sizes, ``dask_cluster.ChunkRows``)."""
        return tuple(getattr(self, f.name) for f in fields(self))
