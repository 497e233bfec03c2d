"""BLAS threading for the per-pose pipeline.

The matrices of one pose are small (tens to a few thousand coordinates): multi-threaded BLAS
costs more in thread wake-ups than it gains, and OpenBLAS threads that spin after a call
steal the core the next step runs on. The pipeline therefore runs its BLAS calls on
:data:`BLAS_THREADS` thread(s); sweeps get their parallelism from processes instead.
"""

from __future__ import annotations

import functools

from threadpoolctl import ThreadpoolController

#: BLAS threads used inside the pipeline (``None``: leave the library's setting)
BLAS_THREADS = 1
_POOL = ThreadpoolController()


def limited_blas(fn):
    """Decorator: run ``fn`` with BLAS limited to :data:`BLAS_THREADS` threads."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if BLAS_THREADS is None:
            return fn(*args, **kwargs)
        with _POOL.limit(limits=BLAS_THREADS, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper
