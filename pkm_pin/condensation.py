"""Static condensation of the seed's joint coordinates and joint nodes (seed §4.1-4.3).

With ``z = [m; s]``, minimising the strain energy over ``s`` gives ``s = -K_ss^-1 K_sm m`` and
``K_c = K_mm - K_ms K_ss^-1 K_sm``; the same map carries the mass (Guyan reduction,
``M_c = T_s^T M T_s`` with ``T_s = [I; -K_ss^-1 K_sm]``). Cases a), b), c) of the seed are
this condensation applied to one joint: exact in statics, an upper bound on frequencies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .errors import MechanismError

CONDENSATIONS = ("cammarata", "none")


@dataclass(frozen=True)
class Condensation:
    """Static condensation of the dense system ``K z = f`` onto the kept coordinates.

    Attributes:
        keep: indices of ``z`` kept (``m``); cond: indices condensed (``s``).
        Ts: (n_z, n_keep) map ``z = Ts m``.
        lu: LU factors of ``K_ss`` (for load recovery), or None when nothing is condensed.
        Ksm: (n_s, n_keep) coupling block.
    """

    keep: np.ndarray
    cond: np.ndarray
    Ts: np.ndarray
    lu: tuple | None
    Ksm: np.ndarray | None

    def reduce_load(self, f):
        """Condensed load ``f_m - K_ms K_ss^-1 f_s`` of (n_z, ...) loads."""
        f = np.asarray(f, float)
        if self.lu is None:
            return f[self.keep]
        return f[self.keep] - self.Ksm.T @ sla.lu_solve(self.lu, f[self.cond])

    def recover(self, um, f):
        """Full ``z`` from the kept solution and the load: ``s = K_ss^-1 (f_s - K_sm m)``."""
        z = self.Ts @ um if self.lu is None else np.zeros((self.Ts.shape[0],) + np.shape(um)[1:])
        if self.lu is not None:
            z[self.keep] = um
            z[self.cond] = sla.lu_solve(self.lu, np.asarray(f, float)[self.cond] - self.Ksm @ um)
        return z


def condense(K: np.ndarray, M: np.ndarray, cond: np.ndarray, names=None):
    """Condense the coordinates ``cond`` of the dense pair (K, M).

    Args:
        K, M: (n, n) symmetric stiffness and mass in the independent coordinates.
        cond: indices to condense (joint coordinates and joint nodes).
        names: optional labels of the coordinates, for error messages.

    Returns:
        (K_c, M_c, Condensation).

    Raises:
        MechanismError: ``K_ss`` is singular (a condensed coordinate has no stiffness).
    """
    n = K.shape[0]
    cond = np.asarray(sorted(set(int(c) for c in cond)), dtype=int)
    keep = np.setdiff1d(np.arange(n), cond)
    if cond.size == 0:
        return K, M, Condensation(keep, cond, np.eye(n), None, None)
    Kss = K[np.ix_(cond, cond)]
    Ksm = K[np.ix_(cond, keep)]
    w, V = np.linalg.eigh(Kss)
    if w[0] <= 1e-12 * max(abs(w[-1]), 1e-300):
        bad = cond[np.argmax(np.abs(V[:, 0]))]
        label = names[bad] if names is not None else str(bad)
        raise MechanismError(f"cannot condense: the condensed coordinates have a zero-stiffness "
                             f"direction (largest in {label}); use condensation='none'", V[:, :1])
    lu = sla.lu_factor(Kss)
    X = -sla.lu_solve(lu, Ksm)
    Ts = np.zeros((n, keep.size))
    Ts[keep, np.arange(keep.size)] = 1.0
    Ts[cond] = X
    Kc = K[np.ix_(keep, keep)] + Ksm.T @ X
    Kc = 0.5 * (Kc + Kc.T)
    Mc = Ts.T @ M @ Ts
    Mc = 0.5 * (Mc + Mc.T)
    return Kc, Mc, Condensation(keep, cond, Ts, lu, Ksm)
