"""How local worker processes start: forks of a fork server, or spawned.

A worker process of a map (a process pool's, a local Dask cluster's) needs the pipeline
imported (numpy, scipy, pinocchio, pkm_pin: ~0.4 s CPU) and one BLAS thread. On Linux, a fork
server started by this module imports the pipeline once, with one BLAS thread in its
environment (:func:`pkm_pin._blas.blas_environment`), and every worker is a fork of it: a
pool's start costs ~0.5 s CPU instead of ~1.2 s on two workers, and a second map in the same
process starts its workers in ~0.05 s. Elsewhere (macOS, Windows), or when other code started
a fork server first (its environment is not known: its workers could run several BLAS threads,
which a Dask worker cannot limit from its task thread), workers are spawned afresh with the
environment set around their start.
"""

from __future__ import annotations

import sys
import threading

from pkm_pin._blas import blas_environment

__all__ = ["PRELOAD", "START_METHOD", "mp_context"]

#: how local worker processes start: forks of a fork server that imported :data:`PRELOAD` once
#: (:func:`mp_context`) on Linux, spawned afresh elsewhere (macOS, Windows)
START_METHOD = "forkserver" if sys.platform.startswith("linux") else "spawn"
#: modules a fork server imports for its workers (the row function's and the executors')
PRELOAD = ("pkm_pin.sweep.executors", "pkm_pin.sweep.workspace")

_LOCK = threading.Lock()
_SERVER: dict = {}  # "pid": the fork server this module started


def mp_context(extra=()):
    """The multiprocessing context of local worker processes (pools and a local Dask
    cluster's nannies). With :data:`START_METHOD` ``forkserver``, a fork server is started
    here (not waited for), once per process, with one BLAS thread in its environment and
    :data:`PRELOAD` (and ``extra``) imported: each worker is then a fork of it, without ~0.4 s
    CPU of imports of its own. A fork server that other code started before (its environment
    unknown: its workers could run several BLAS threads) is not used: workers are spawned."""
    import multiprocessing as mp

    if START_METHOD != "forkserver":
        return mp.get_context(START_METHOD)
    from multiprocessing import forkserver

    server = getattr(forkserver, "_forkserver", None)
    pid = getattr(server, "_forkserver_pid", 0)  # 0: a Python without that attribute
    with _LOCK:
        if pid is not None and pid != _SERVER.get("pid"):
            return mp.get_context("spawn")  # someone else's server (or an unknown Python)
        ctx = mp.get_context("forkserver")
        with blas_environment():  # the server's environment is every worker's
            if pid is None:
                ctx.set_forkserver_preload([*PRELOAD, *extra])
            forkserver.ensure_running()  # ours restarted here, in this environment, if it died
        _SERVER["pid"] = server._forkserver_pid
    return ctx
