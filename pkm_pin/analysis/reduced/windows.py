"""Integrating a reduced response window by window (:mod:`pkm_pin.analysis.reduced.response`).

Within a window the reduced operators of its ends
(:class:`~pkm_pin.analysis.reduced.basis.PoseMaps`) are mixed by the Lagrange weights of the
cubic through the window's ends and their neighbours in the geometric path ``s``
(:func:`window_weights`); the samples are stepped by Newmark's update
(:func:`integrate_window`) and recorded through the same weights (:func:`record_window`).
:func:`coarse_deviation` runs the same on every other end, for the interpolation part of the
error estimate.
"""

from __future__ import annotations

import numpy as np

from pkm_pin.analysis.newmark import newmark_update

__all__ = [
    "coarse_deviation",
    "integrate_window",
    "lagrange_weights",
    "record_window",
    "static_start",
    "window_weights",
]


def lagrange_weights(x, nodes) -> np.ndarray:
    """(len(x), len(nodes)) Lagrange weights of the polynomial through ``nodes`` at ``x``."""
    x, nodes = np.asarray(x, float)[:, None], np.asarray(nodes, float)
    w = np.ones((x.shape[0], nodes.size))
    for i in range(nodes.size):
        for j in range(nodes.size):
            if i != j:
                w[:, i] *= (x[:, 0] - nodes[j]) / (nodes[i] - nodes[j])
    return w


def window_weights(run, records, w):
    """The window's interpolation nodes (records) and the weights of its samples: the cubic
    in the path parameter ``s`` through the window's ends and the neighbours that lie apart
    from them (by at least a tenth of the window's span); linear in time where the window
    does not move."""
    k0, k1 = records[w].k, records[w + 1].k
    s, ks = run.s, np.arange(k0 + 1, k1 + 1)
    span = s[k1] - s[k0]
    if not span > 1e-12 * (1.0 + abs(s[k1])):
        lam = (run.tr.t[ks] - run.tr.t[k0]) / (run.tr.t[k1] - run.tr.t[k0])
        return records[w : w + 2], np.column_stack([1.0 - lam, lam])
    nodes = [records[w], records[w + 1]]
    if w > 0 and s[k0] - s[records[w - 1].k] > 0.1 * span:
        nodes.insert(0, records[w - 1])
    if w + 2 < len(records) and s[records[w + 2].k] - s[k1] > 0.1 * span:
        nodes.append(records[w + 2])
    return nodes, lagrange_weights(s[ks], [s[r.k] for r in nodes])


def integrate_window(run, records, w, state):
    """Integrate the samples of window ``w`` (records ``w`` to ``w + 1``), the operators
    interpolated by the cubic of :func:`window_weights`. Returns the state at its end, the
    window's nodes and weights, and the (m, r) reduced displacements and accelerations of
    its samples."""
    o, dt = run.o, run.tr.dt
    nodes, c = window_weights(run, records, w)
    stack = lambda name: np.stack([getattr(r.maps, name) for r in nodes])  # noqa: E731
    K, M, C, P = (stack(nm) for nm in ("K", "M", "C", "P"))
    k0, k1 = records[w].k, records[w + 1].k
    mix = lambda A: np.einsum("kn,nab->kab", c, A)  # noqa: E731 (the sample's operators)
    f = np.einsum("kn,nrj,kj->kr", c, P, run.p[k0 + 1 : k1 + 1])
    if o.quasi_static:
        eta = np.linalg.solve(mix(K), f[:, :, None])[:, :, 0]
        return (eta[-1], np.zeros_like(eta[-1]), np.zeros_like(eta[-1])), nodes, c, eta, 0 * eta
    Ms, Cs = mix(M), mix(C)
    inverse = np.linalg.inv(mix(K) + (4.0 / dt**2) * Ms + (2.0 / dt) * Cs)
    eta, etadd = np.empty_like(f), np.empty_like(f)
    for i in range(f.shape[0]):
        state = newmark_update(None, Ms[i], Cs[i], f[i], state, dt, np.dot, inverse[i])
        eta[i], etadd[i] = state[0], state[2]
    return state, nodes, c, eta, etadd


def record_window(run, nodes, c, eta, etadd, ks) -> None:
    """Record the samples ``ks`` of a window from their reduced states through the window's
    interpolated maps (deviation, actuator torques, nodal displacements)."""
    out = lambda name, x: np.einsum(  # noqa: E731
        "kn,nar,kr->ka", c, np.stack([getattr(r.maps, name) for r in nodes]), x
    )
    torque = run.mask * run.rec.rigid.torque[ks] + out("Td", eta) + out("Ta", etadd)
    nodal = out("N", eta) if run.nodal_rows is not None else None
    run.rec.store(ks, out("D", eta), run.rigid_position[ks], torque, nodal)


def static_start(run, end):
    """The reduced state at rest under the first sample's loads (``K_r eta = P p``)."""
    eta = np.linalg.solve(end.maps.K, end.maps.P @ run.p[0])
    return eta, np.zeros_like(eta), np.zeros_like(eta)


def coarse_deviation(run, records) -> np.ndarray:
    """(n, 6) the frame deviation of the same reduced run on every other window end (the
    last kept): its difference from the run on every end bounds the interpolation's error
    while that error falls as the windows shrink."""
    picked = records[::2] if (len(records) - 1) % 2 == 0 else records[::2] + [records[-1]]
    state = static_start(run, picked[0])
    out = np.empty((run.tr.t.size, 6))
    out[0] = picked[0].maps.D @ state[0]
    for w in range(len(picked) - 1):
        state, nodes, c, eta, _ = integrate_window(run, picked, w, state)
        D = np.stack([r.maps.D for r in nodes])
        out[picked[w].k + 1 : picked[w + 1].k + 1] = np.einsum("kn,nar,kr->ka", c, D, eta)
    return out
