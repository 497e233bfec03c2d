"""Per-pose products of the raw derivatives (:mod:`pkm_pin.elastic.derivatives`) with raw
displacements: bilinear forms ``X^T dK Y``, ``X^T dM Y`` element by element in element axes,
and the actions ``dK X``, ``dM X``.

The local bases of the element matrices (``K_e = sum_c EA_c B_c``, module doc of
:mod:`~pkm_pin.elastic.derivatives`) depend on the element lengths only: they are computed
once per layout and mass model.
"""

from __future__ import annotations

import numpy as np

from pkm_pin.elastic.assembly import point_mass_dyads as assembly_point_mass_dyads
from pkm_pin.elastic.beam import consistent_mass_local, lumped_mass_local, stiffness_local
from pkm_pin.elastic.derivatives import RawDerivative
from pkm_pin.elastic.layout import Layout
from pkm_pin.elastic.structure import Structure


def element_bases(st: Structure, mass: str):
    """Local bases ``(BK, BM)``, each (4, n_el, 12, 12), of the element matrices (module doc),
    computed once per layout and mass model."""
    return st.layout.plans.once_keyed("bases", mass, lambda: _bases(st, mass))


def _bases(st: Structure, mass: str):
    L = st.el_L
    n = L.size
    z, o = np.zeros(n), np.ones(n)
    BK = np.stack(
        [
            stiffness_local(o, z, o, z, z, z, L),
            stiffness_local(z, o, z, z, z, o, L),
            stiffness_local(o, z, z, o, z, z, L),
            stiffness_local(o, z, z, z, o, z, L),
        ]
    )
    fn = consistent_mass_local if mass == "consistent" else lumped_mass_local
    rot = np.asarray(st.layout.el_props.rotary, bool)[:, None, None]
    BM = np.stack(
        [
            fn(o, o, z, z, z, L),
            fn(o, z, z, z, o, L),
            np.where(rot, fn(o, z, o, z, z, L, rotary_inertia=True), 0.0),
            np.where(rot, fn(o, z, z, o, z, L, rotary_inertia=True), 0.0),
        ]
    )
    BK.setflags(write=False)
    BM.setflags(write=False)
    return BK, BM


def _element_rows(layout: Layout) -> np.ndarray:
    return (6 * layout.elements[:, :, None] + np.arange(6)).reshape(-1, 12)


def to_local(st: Structure, X) -> np.ndarray:
    """(n_el, 12, k) element end displacements in element axes from raw (n_raw, k)."""
    X = np.asarray(X, float).reshape(st.layout.n_raw, -1)
    n = len(st.el_L)
    Xe = X[_element_rows(st.layout)].reshape(n, 4, 3, -1)
    return np.einsum("eab,ecak->ecbk", st.el_R, Xe).reshape(n, 12, -1)


def element_forms(Xl, B, Yl) -> np.ndarray:
    """(n_el, 4, k, m) bilinear forms ``Xl_e^T B_c,e Yl_e`` of (4, n_el, 12, 12) bases."""
    BY = B @ Yl[None]  # (4, n_el, 12, m)
    return np.einsum("eai,ceaj->ecij", Xl, BY, optimize=True)


def spring_form(d: RawDerivative, X, Y) -> np.ndarray:
    """``X^T dK_springs Y`` (k, m)."""
    return X[d.springs].T @ Y[d.springs]


def point_mass_dyads(st: Structure, d: RawDerivative) -> list:
    """(node, 6x6 ``G^T dM_P G``) of the derivative's point masses at the pose (the placement
    of :func:`pkm_pin.elastic.assembly.point_mass_dyads`, on ``dm``, ``dI``)."""
    return assembly_point_mass_dyads(st, d.masses)


def mass_point_form(st: Structure, d: RawDerivative, X, Y) -> np.ndarray:
    """``X^T dM_points Y`` (k, m)."""
    out = np.zeros((X.shape[1], Y.shape[1]))
    for node, D in point_mass_dyads(st, d):
        s = slice(6 * node, 6 * node + 6)
        out += X[s].T @ D @ Y[s]
    return out


def stiffness_action(st: Structure, d: RawDerivative, X, BK=None) -> np.ndarray:
    """``dK_raw/dp X`` (n_raw, k) of raw displacements (n_raw, k)."""
    X = np.asarray(X, float).reshape(st.layout.n_raw, -1)
    out = np.zeros_like(X)
    e = np.flatnonzero(np.any(d.dk, axis=1))
    if e.size:
        BK = element_bases(st, "consistent")[0] if BK is None else BK
        Ke = np.einsum("ec,ceab->eab", d.dk[e], BK[:, e])
        Yl = Ke @ to_local(st, X)[e]  # local forces
        n = e.size
        Yw = np.einsum("eab,ecbk->ecak", st.el_R[e], Yl.reshape(n, 4, 3, -1)).reshape(n, 12, -1)
        np.add.at(out, _element_rows(st.layout)[e], Yw)
    out[d.springs] += X[d.springs]
    return out


def mass_action(st: Structure, d: RawDerivative, X, mass: str = "consistent") -> np.ndarray:
    """``dM_raw/dp X`` (n_raw, k) of raw accelerations or displacements (n_raw, k)."""
    X = np.asarray(X, float).reshape(st.layout.n_raw, -1)
    out = np.zeros_like(X)
    e = np.flatnonzero(np.any(d.dm, axis=1))
    if e.size:
        BM = element_bases(st, mass)[1]
        Me = np.einsum("ec,ceab->eab", d.dm[e], BM[:, e])
        Yl = Me @ to_local(st, X)[e]
        n = e.size
        Yw = np.einsum("eab,ecbk->ecak", st.el_R[e], Yl.reshape(n, 4, 3, -1)).reshape(n, 12, -1)
        np.add.at(out, _element_rows(st.layout)[e], Yw)
    for node, D in point_mass_dyads(st, d):
        s = slice(6 * node, 6 * node + 6)
        out[s] += D @ X[s]
    return out
