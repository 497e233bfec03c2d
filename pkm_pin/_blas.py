"""BLAS threading for the per-pose pipeline.

The matrices of one pose are small (tens to a few thousand coordinates): multi-threaded BLAS
costs more in thread wake-ups than it gains, and OpenBLAS threads that spin after a call
steal the core the next step runs on. The pipeline therefore runs its BLAS calls on
:data:`BLAS_THREADS` thread(s); sweeps get their parallelism from processes instead.
The limit is set on entry of the outermost decorated call and restored on its exit.

A limit set at run time from a thread other than the main one is ignored by OpenBLAS (its
threads keep spinning: measured 2.5x the CPU of a row on a Dask-like worker thread), so worker
processes get their one BLAS thread from the environment, read when the library loads
(:func:`blas_thread_env`, :func:`blas_environment` around the spawn of a process pool).
"""

from __future__ import annotations

import contextlib
import functools
import os
import threading

from threadpoolctl import ThreadpoolController

#: BLAS threads used inside the pipeline (``None``: leave the library's setting)
BLAS_THREADS = 1
_LOCK = threading.Lock()
_STATE = {"depth": 0, "saved": None}  # process-wide: BLAS thread counts are process-wide
_THREAD = threading.local()  # .inside: this thread is within a decorated call
_BLAS = None
#: environment variables that fix the BLAS / OpenMP thread counts when the libraries load
BLAS_ENV_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_ENV = {"depth": 0, "saved": None}


def _blas_libs():
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController().select(user_api="blas").lib_controllers
    return _BLAS


def limited_blas(fn):
    """Decorator: run ``fn`` with BLAS limited to :data:`BLAS_THREADS` threads."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if BLAS_THREADS is None or getattr(_THREAD, "inside", False):
            return fn(*args, **kwargs)  # this thread holds the limit already: no lock
        with _LOCK:  # the first caller in (any thread) limits, the last one out restores
            if _STATE["depth"] == 0:
                libs = _blas_libs()
                _STATE["saved"] = [lib.num_threads for lib in libs]
                for lib in libs:
                    lib.set_num_threads(BLAS_THREADS)
            _STATE["depth"] += 1
        _THREAD.inside = True
        try:
            return fn(*args, **kwargs)
        finally:
            _THREAD.inside = False
            with _LOCK:
                _STATE["depth"] -= 1
                if _STATE["depth"] == 0:
                    for lib, n in zip(_blas_libs(), _STATE["saved"]):
                        lib.set_num_threads(n)

    return wrapper


def blas_thread_env() -> dict:
    """Environment of a worker process whose BLAS runs :data:`BLAS_THREADS` thread(s)
    (name -> value; empty when :data:`BLAS_THREADS` is None)."""
    return {} if BLAS_THREADS is None else {k: str(BLAS_THREADS) for k in BLAS_ENV_VARS}


@contextlib.contextmanager
def blas_environment():
    """While inside, ``os.environ`` carries :func:`blas_thread_env`: processes started in it
    load their BLAS with that many threads. The previous values are restored on exit of the
    outermost one (any thread)."""
    env = blas_thread_env()
    with _LOCK:
        if _ENV["depth"] == 0:
            _ENV["saved"] = {k: os.environ.get(k) for k in env}
            os.environ.update(env)
        _ENV["depth"] += 1
    try:
        yield env
    finally:
        with _LOCK:
            _ENV["depth"] -= 1
            if _ENV["depth"] == 0:
                for k, v in _ENV["saved"].items():
                    if v is None:
                        os.environ.pop(k, None)
                    else:
                        os.environ[k] = v
