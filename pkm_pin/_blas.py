"""BLAS threading for the per-pose pipeline.

The matrices of one pose are small (tens to a few thousand coordinates): multi-threaded BLAS
costs more in thread wake-ups than it gains, and OpenBLAS threads that spin after a call
steal the core the next step runs on. The pipeline therefore runs its BLAS calls on
:data:`BLAS_THREADS` thread(s); sweeps get their parallelism from processes instead.
The limit is set on entry of the outermost decorated call and restored on its exit.
"""

from __future__ import annotations

import functools
import threading

from threadpoolctl import ThreadpoolController

#: BLAS threads used inside the pipeline (``None``: leave the library's setting)
BLAS_THREADS = 1
_LOCK = threading.Lock()
_STATE = {"depth": 0, "saved": None}  # process-wide: BLAS thread counts are process-wide
_BLAS = None


def _blas_libs():
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController().select(user_api="blas").lib_controllers
    return _BLAS


def limited_blas(fn):
    """Decorator: run ``fn`` with BLAS limited to :data:`BLAS_THREADS` threads."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if BLAS_THREADS is None:
            return fn(*args, **kwargs)
        with _LOCK:  # the first caller in (any thread) limits, the last one out restores
            if _STATE["depth"] == 0:
                libs = _blas_libs()
                _STATE["saved"] = [lib.num_threads for lib in libs]
                for lib in libs:
                    lib.set_num_threads(BLAS_THREADS)
            _STATE["depth"] += 1
        try:
            return fn(*args, **kwargs)
        finally:
            with _LOCK:
                _STATE["depth"] -= 1
                if _STATE["depth"] == 0:
                    for lib, n in zip(_blas_libs(), _STATE["saved"]):
                        lib.set_num_threads(n)

    return wrapper
