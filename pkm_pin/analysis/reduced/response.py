"""Elastic response along a motion on a pose-dependent reduced basis (``reduction="modal"``).

The equations are those of :mod:`pkm_pin.analysis.dynamics`, ``M u'' + C u' + K u = f``,
sought in a basis of ~20 Ritz vectors (:mod:`pkm_pin.analysis.reduced.run`): the lowest
modes (exact at the first pose, then one step of subspace iteration from the last window
end's, carried with the bodies) and the static corrections of the motion's principal load
directions. The basis is rebuilt at window ends (:func:`_ends`): a window spans at most
``basis_rotation`` of the geometric path and ``basis_samples`` samples, and is halved when
its basis turns by more than :data:`ALIGN_COS`. Each end continues the last end's basis,
carried, in its fresh span (:func:`~pkm_pin.analysis.reduced.basis.transported`), so the
reduced coordinates keep their meaning and the state passes from window to window unchanged
(a complete basis moves it exactly as the full model does). Within a window the operators
are the cubic in the path through the neighbouring ends
(:mod:`pkm_pin.analysis.reduced.windows`); the loads are ``f_r = (X^T B) p(t)``
(:mod:`pkm_pin.elastic.load_matrix`): the field parameters ``p`` of every sample exact, the
pose's ``X^T B`` interpolated as the rest. The steps are the full model's Newmark update;
damping is modal over the lowest ``damping_modes`` Ritz pairs, or Rayleigh on the reduced
matrices.

Error estimate (``Response.reduction``): at every window end the full model's residual
``r = f - K y - C y' - M y''`` of the reduced state turned into its static correction
``K^-1 r`` (its largest frame translation, ``residual_m``), plus :data:`RICHARDSON` times the
difference from the same run on every other end (``interpolation_m``). f1 along the motion:
the lowest Ritz value at each end (an upper bound), linear in the path between.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from pkm_pin.analysis.newmark import NewmarkState, carry, warn_resolution
from pkm_pin.analysis.reduced.basis import ritz_basis, transported
from pkm_pin.analysis.reduced.run import ReducedRun
from pkm_pin.analysis.reduced.windows import (
    coarse_deviation,
    integrate_window,
    record_window,
    static_start,
)

__all__ = ["ALIGN_COS", "RICHARDSON", "reduced_response"]


@dataclass(eq=False)
class _End:
    """One window end: its sample, basis, maps and Ritz values (``pose`` kept until the
    integration has passed it, for the residual)."""

    k: int
    Phi: np.ndarray
    maps: object
    w2: np.ndarray
    pose: object


#: the error of the run on every window end is at most this times its difference from the run
#: on every other end when the error falls at least as (window length)^0.58 (1 / (2^p - 1) <= 2);
#: an estimate, not a bound: the error need not fall monotonically (docs/architecture.md §11)
RICHARDSON = 2.0

#: a window end whose basis turns by more than this (the cosine of the largest principal
#: angle between its basis and the last one's, carried) halves its window
ALIGN_COS = 0.998
#: the next window is sized for this fraction of the turn the last one allows (fewer halvings)
GROW = 0.6


def _ends(run):
    """The :class:`_End` records in order (a generator: each end built from the last).

    A window spans at most ``basis_samples`` samples and ``basis_rotation`` of the path
    ``s``, and a motion has at least two; its length follows how fast the basis turns: a
    window whose span turns by more than :data:`ALIGN_COS` allows is halved, and the next
    one is sized for :data:`GROW` of that turn (``1 - cos`` grows as the square of the path).
    """
    o, s, n = run.o, run.s, run.tr.t.size
    a = run.first
    ritz_a = Phi = run.ritz(a)[1]
    w2, maps = run.maps(a, Phi)
    run.track(w2)
    yield _End(0, Phi, maps, w2, a)
    # at least two windows: the estimate compares the run with one on every other end
    longest = max(min(o.basis_samples, (n - 1) // 2), 1)
    k0, span, most = 0, o.basis_rotation, longest
    while k0 < n - 1:
        within = int(np.searchsorted(s, s[k0] + span, "right")) - 1  # the last within span
        k1 = max(min(k0 + most, n - 1, within), k0 + 1)
        b = run.pose(k1)
        Ra, Rb = run.R[k0], run.R[k1]
        m = min(run.basis_modes, ritz_a.shape[1])  # both carried in one pass
        both = carry(a.model, Ra, np.column_stack([ritz_a[:, :m], Phi]), b.model, Rb)
        ritz = run.ritz(b, both[:, :m])[1]  # its Ritz values: the maps' below
        carried = both[:, m:]
        if ritz.shape[1] < Phi.shape[1]:  # a direction fell out: its smoothed carried one
            ritz = ritz_basis(b.K, b.M, np.column_stack([ritz, b.solve(b.M @ carried)]))[1]
        # the r lowest Ritz vectors: the basis keeps its size and its lowest modes
        moved, cos = transported(ritz[:, : Phi.shape[1]], b.M, carried)
        moved_by = s[k1] - s[k0]
        if cos < ALIGN_COS and k1 - k0 > 1:  # halved, in samples and in path
            span, most = 0.5 * moved_by, max((k1 - k0) // 2, 1)
            continue
        most = longest
        if moved_by > 0:
            grow = np.sqrt((1.0 - ALIGN_COS) / max(1.0 - cos, 1e-16))
            span = min(o.basis_rotation, GROW * grow * moved_by)
        Phi = moved
        w2a, maps = run.maps(b, Phi)
        run.track(w2a)
        yield _End(k1, Phi, maps, w2a, b)
        a, k0, ritz_a = b, k1, ritz


def reduced_response(layout, trajectory, *, frame, options, recorder, progress=None):
    """The :class:`~pkm_pin.analysis.response.Response` of the module doc.

    Args:
        layout, trajectory, frame, options: as
            :func:`~pkm_pin.analysis.dynamics.elastic_response`.
        recorder: the :class:`~pkm_pin.analysis.recorder.ResponseRecorder` of the response.
        progress: optional ``progress(k, n)`` after each window (``k`` samples done).

    Raises:
        MechanismError: The stiffness is singular at a window end.
    """
    o, tr, timing = options, trajectory, recorder.timing
    t0 = time.perf_counter()
    run = ReducedRun(layout, tr, frame, o, recorder)
    n = tr.t.size
    timing["loads"] += time.perf_counter() - t0
    records, state = [], None
    built = _ends(run)

    def integrate(w):  # window w, once its cubic's last end exists
        nonlocal state
        t1 = time.perf_counter()
        state, nodes, c, eta, etadd = integrate_window(run, records, w, state)
        t2 = time.perf_counter()
        start, end = records[w], records[w + 1]
        ks = slice(start.k + 1, end.k + 1)
        record_window(run, nodes, c, eta, etadd, ks)
        run.estimate(end.pose, end.Phi, state, end.maps)
        path = run.s if run.s[end.k] > run.s[start.k] else tr.t  # along the path, or in time
        recorder.f1_hz[ks] = np.interp(
            path[ks], path[[start.k, end.k]], [_hz(start.w2[0]), _hz(end.w2[0])]
        )
        start.pose = None
        if w:  # no window's cubic reads it any more
            records[w - 1].maps = replace(records[w - 1].maps, N=None)
        timing["integration"] += t2 - t1
        timing["outputs"] += time.perf_counter() - t2
        if progress is not None:
            progress(end.k + 1, n)

    t1 = time.perf_counter()
    for j, end in enumerate(built):  # the generator builds the end: the model stage
        records.append(end)
        if j == 0:
            state = static_start(run, end)
            record_window(run, [end], np.ones((1, 1)), state[0][None], state[2][None], slice(0, 1))
            recorder.f1_hz[0] = _hz(end.w2[0])
        timing["model"] += time.perf_counter() - t1
        if j >= 2:
            integrate(j - 2)
        t1 = time.perf_counter()
    for w in range(max(len(records) - 2, 0), len(records) - 1):
        integrate(w)
    if len(records) == 1 and progress is not None:  # a single sample: no window
        progress(n, n)
    if not o.quasi_static:
        warn_resolution(run.highest, tr.dt, stacklevel=6)  # the caller of elastic_response
    last = records[-1]
    final = NewmarkState(
        *(last.Phi @ s for s in state), last.pose.model, last.pose.model.structure.joint_R
    )
    resp = recorder.response(final)
    t1 = time.perf_counter()
    coarse = coarse_deviation(run, records)
    timing["integration"] += time.perf_counter() - t1
    peak = resp.peak_deviation_m
    interp = RICHARDSON * float(np.linalg.norm(coarse[:, :3] - resp.deviation[:, :3], axis=1).max())
    est = max(run.errors, default=0.0) + interp
    return resp.with_reduction(
        {
            "method": "modal",
            "basis_poses": len(records),
            "basis_size": int(last.Phi.shape[1]),
            "error_estimate_m": est,
            "residual_m": max(run.errors, default=0.0),
            "interpolation_m": interp,
            "error_estimate_relative": est / peak if peak > 0 else 0.0,
        }
    )


def _hz(w2) -> float:
    return float(np.sqrt(max(w2, 0.0)) / (2 * np.pi))
