"""Where each value of a pose goes in ``K_raw`` and ``M_raw``: one ``bincount`` for both.

A pose produces a vector of values: the rotated element blocks of K and M in the layout of
:func:`~pkm_pin.elastic.beam.rotate_stacked`, then the joint springs (K), the rigid-body dyads
and the point-mass blocks (M). Which entry of which matrix each value adds to is topology: the
:class:`ScatterPlan` (once per layout and DOF numbering) gives every value a slot, so that a
pose assembles both matrices with one ``np.bincount``: K's slots, a spare one, M's slots, a
spare one; values on dropped DOFs (clamped nodes) go to the spares. Dense matrices take the
slot ``r n + c``, sparse ones the place of ``(r, c)`` in their CSR pattern (duplicates share a
slot). Values reach each slot in the order of the elements, then the springs, dyads and point
masses: the sums are those of assembling element after element.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.linalg.sparse_kernels import csr

__all__ = ["ScatterPlan", "scatter", "scatter_plan"]

#: values of one element block (12 x 12)
_BLOCK = 144


@dataclass(frozen=True)
class ScatterPlan:
    """The slots of every value of a pose (per layout and DOF numbering).

    Attributes:
        slots: (n_values,) slot of each value.
        n: rows (and columns) of K and M.
        size_K, size_M: slots of K and of M (``n n`` dense, their non-zeros sparse).
        pattern_K, pattern_M: CSR ``(indices, indptr)`` of each, or None (dense).
        springs: the joint spring stiffnesses (constant values, after the element blocks).
    """

    slots: np.ndarray
    n: int
    size_K: int
    size_M: int
    pattern_K: tuple | None
    pattern_M: tuple | None
    springs: np.ndarray


def _pairs(dofs):
    """Row and column indices of the entries of (k, m, m) blocks on (k, m) DOF rows."""
    dofs = np.asarray(dofs, dtype=int)
    if dofs.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    dofs = dofs.reshape(len(dofs), -1)
    m = dofs.shape[1]
    return np.repeat(dofs, m, axis=1).ravel(), np.tile(dofs, (1, m)).ravel()


def _element_dofs(elements):
    """(n_el, 12) raw DOF indices of the two nodes of each element."""
    base = 6 * np.asarray(elements)
    off = np.arange(6)
    return np.concatenate([base[:, :1] + off, base[:, 1:] + off], axis=1)


def _entries(lay, n_point_masses, order):
    """(rows, cols) of every K and M value, element blocks row-major in element order first,
    renumbered by ``order`` (-1: dropped)."""
    ren = (lambda d: d) if order is None else (lambda d: order[d])
    el = _pairs(ren(_element_dofs(lay.elements)))
    kd = [d for c in lay.connections if c.stiffness is not None for d in c.theta]
    K = [el, _pairs(ren(np.array(kd, dtype=int)[:, None]))]
    M = [el]
    if len(lay.rigid_nodes):
        M.append(_pairs(ren(6 * lay.rigid_nodes[:, None] + np.arange(6))))
    if n_point_masses:
        nodes = [k for k, *_ in lay.point_masses]
        M.append(_pairs(ren(np.array([6 * k + np.arange(6) for k in nodes]))))
    return [tuple(np.concatenate(a) for a in zip(*parts)) for parts in (K, M)]


def _slots(rows, cols, n, dense):
    """(slot of each value, size, CSR pattern or None); dropped values get the slot ``size``."""
    kept = (rows >= 0) & (cols >= 0)
    r, c = rows[kept].astype(np.int64), cols[kept].astype(np.int64)
    if dense:
        size, pattern, s = n * n, None, r * n + c
    else:  # duplicates share a slot
        keys, s = np.unique(r * n + c, return_inverse=True)
        kr = keys // n
        pattern = ((keys - kr * n).astype(np.int32), np.searchsorted(kr, np.arange(n + 1)))
        pattern = (pattern[0], pattern[1].astype(np.int32))
        size = keys.size
    out = np.full(rows.size, size, dtype=np.intp)
    out[kept] = s.ravel()
    return out, size, pattern


def scatter_plan(lay, n_point_masses: int, order=None, dense: bool = True) -> ScatterPlan:
    """The :class:`ScatterPlan` of a layout.

    Args:
        lay: the layout.
        n_point_masses: number of point-mass blocks a pose adds to M.
        order: optional (n_raw,) renumbering of the raw DOFs (``new = order[old]``, -1 drops).
        dense: slots of dense (n, n) arrays, else of CSR patterns.
    """
    n = lay.n_raw if order is None else int(order.max()) + 1
    (rK, cK), (rM, cM) = _entries(lay, n_point_masses, order)
    sK, size_K, pK = _slots(rK, cK, n, dense)
    sM, size_M, pM = _slots(rM, cM, n, dense)
    sM += size_K + 1
    m = _BLOCK * len(lay.elements)
    # position, in the rotated blocks (element, i, j, matrix, a, b), of entry (3a + i, 3b + j)
    # of each element's K (matrix 0) and M (matrix 1)
    pos = np.arange(2 * m).reshape(-1, 3, 3, 2, 4, 4).transpose(3, 0, 4, 1, 5, 2).reshape(2, m)
    slots = np.empty(sK.size + sM.size, dtype=np.intp)
    slots[pos[0]], slots[pos[1]] = sK[:m], sM[:m]
    slots[2 * m :] = np.concatenate([sK[m:], sM[m:]])
    springs = np.array(
        [k for c in lay.connections if c.stiffness is not None for k in c.stiffness], float
    )
    for a in (slots, springs, *(pK or ()), *(pM or ())):
        a.setflags(write=False)
    return ScatterPlan(slots, n, size_K, size_M, pK, pM, springs)


def scatter(plan: ScatterPlan, values: np.ndarray):
    """(K, M) from a pose's values: dense (n, n) arrays (views of one buffer) or CSR."""
    out = np.bincount(plan.slots, weights=values, minlength=plan.size_K + plan.size_M + 2)
    n, a = plan.n, plan.size_K + 1
    K, M = out[: plan.size_K], out[a : a + plan.size_M]
    if plan.pattern_K is None:
        return K.reshape(n, n), M.reshape(n, n)
    return csr(K, *plan.pattern_K, (n, n)), csr(M, *plan.pattern_M, (n, n))
