"""One sample at a time: Newmark's step of the elastic coordinates, and each sample's damping.

The stepper (:class:`NewmarkStepper`) holds the state ``(u, u', u'')`` in the coordinates of
the last sample's model and advances it with the next sample's matrices and loads,

    (K + 4/dt^2 M + 2/dt C) u1 = f1 + M (4/dt^2 u0 + 4/dt u0' + u0'') + C (2/dt u0 + u0'),

Newmark's average acceleration (``beta = 1/4``, ``gamma = 1/2``, unconditionally stable, no
numerical damping). Its first step is the static equilibrium ``K u = f`` (at rest); with
``quasi_static`` every step is. Between samples the state rides with the bodies
(:func:`carry`). The damping of a sample (:class:`SampleDamping`) is modal,
``C = M Phi diag(2 zeta w) Phi^T M`` over the lowest modes (solved every ``modes_every``
samples, carried with the bodies in between), or Rayleigh ``C = alpha M + beta K``; it keeps
the highest frequencies met, mode by mode, for the time-step warning.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from pkm_pin.analysis.modal import lowest_eigenpairs
from pkm_pin.errors import MechanismError
from pkm_pin.linalg.decisions import m_normalise

__all__ = [
    "STEPS_PER_PERIOD",
    "NewmarkState",
    "NewmarkStepper",
    "SampleDamping",
    "carry",
    "newmark_update",
    "warn_resolution",
]

#: a mode is resolved by the time step when its period spans at least this many steps
STEPS_PER_PERIOD = 10


@dataclass(frozen=True, eq=False)
class NewmarkState:
    """Newmark state in one sample's coordinates.

    Attributes:
        u, ud, udd: elastic coordinates of ``model`` and their first two time derivatives.
        model: the :class:`~pkm_pin.elastic.model.ElasticModel` of the sample.
        R: (njoints, 3, 3) the joint rotations of that sample (``model.structure.joint_R``).
    """

    u: np.ndarray
    ud: np.ndarray
    udd: np.ndarray
    model: object
    R: np.ndarray


def carry(old_model, R_old, Y, model, R_new) -> np.ndarray:
    """Columns ``Y`` (n_old, c) of ``old_model``'s coordinates, their nodal arrays turned with
    their bodies (``R_new R_old^T`` of each node's joint), read in ``model``'s coordinates."""
    X = old_model.expand(Y)
    lay = old_model.layout
    nn = lay.n_nodes
    Rn = (R_new @ R_old.transpose(0, 2, 1))[lay.node_joint]  # (nn, 3, 3)
    nodal = X[: 6 * nn].reshape(nn, 2, 3, -1)  # node, (u | r), xyz, column
    X[: 6 * nn] = np.einsum("nij,nkjc->nkic", Rn, nodal).reshape(6 * nn, -1)
    return X[model.coordinate_dofs]


def static_solve(K, f, t, symmetric: bool = True) -> np.ndarray:
    """``K^-1 f`` (Cholesky; LU when ``K`` is not ``symmetric``); a singular ``K`` (a
    mechanism at time ``t``) is refused.

    Raises:
        MechanismError: ``K`` is not positive definite (not invertible when unsymmetric).
    """
    try:
        return _solve(K, f, symmetric)
    except (np.linalg.LinAlgError, sla.LinAlgWarning):
        raise MechanismError(
            f"the structure is a mechanism at t = {t:.6g} s: no static "
            "equilibrium to start from (lock or stiffen a joint)"
        ) from None


def _solve(A, b, symmetric: bool) -> np.ndarray:
    """``A^-1 b``: Cholesky, or LU (singular: LinAlgError) when ``A`` is not symmetric."""
    if symmetric:
        return sla.cho_solve(sla.cho_factor(A, check_finite=False), b, check_finite=False)
    lu, piv = sla.lu_factor(A, check_finite=False)
    if not np.all(np.abs(np.diag(lu)) > 0):
        raise np.linalg.LinAlgError("singular")
    return sla.lu_solve((lu, piv), b, check_finite=False)


class NewmarkStepper:
    """Newmark's average acceleration, one sample at a time (see the module doc).

    Args:
        dt: time step (s).
        quasi_static: drop the elastic inertia: every step is ``K u = f`` (``u' = u'' = 0``).

    Attributes:
        state: the :class:`NewmarkState` of the last step (None before the first).
    """

    def __init__(self, dt: float, *, quasi_static: bool = False):
        self.dt, self.quasi_static = dt, bool(quasi_static)
        self.state: NewmarkState | None = None

    def step(self, model, K, M, f, C, t: float, symmetric: bool = True) -> NewmarkState:
        """Advance to the sample of ``model``: its dense ``K``, ``M``, damping ``C`` (unused by
        the static start and when quasi-static), loads ``f`` (its coordinates), time ``t``;
        ``symmetric=False`` when ``K`` or ``C`` is not (gyroscopic terms): LU, not Cholesky.

        Raises:
            MechanismError: ``K`` is singular where a static solution is asked (the start).
        """
        R = model.structure.joint_R
        s = self.state
        if s is None or self.quasi_static:
            u = static_solve(K, f, t, symmetric)
            ud = udd = np.zeros_like(u)
        else:
            start = carry(s.model, s.R, np.column_stack([s.u, s.ud, s.udd]), model, R).T
            u, ud, udd = newmark_update(
                K, M, C, f, start, self.dt, lambda A, b: _solve(A, b, symmetric)
            )
        self.state = NewmarkState(u, ud, udd, model, R)
        return self.state


def newmark_update(K, M, C, f, start, dt: float, solve=np.linalg.solve, effective=None):
    """One step of Newmark's average acceleration (module doc) from ``start = (u0, u0',
    u0'')`` under the new sample's ``K``, ``M``, ``C``, ``f``; ``solve(A, b)`` solves the
    effective system ``A = K + 4/dt^2 M + 2/dt C``, or ``effective`` stands for ``A`` (what
    ``solve`` needs of it, e.g. its inverse) when the caller has it. Returns
    ``(u1, u1', u1'')``."""
    u0, ud0, udd0 = start
    c2, c1 = 4.0 / dt**2, 2.0 / dt
    Keff = K + c2 * M + c1 * C if effective is None else effective
    rhs = f + M @ (c2 * u0 + 2.0 * c1 * ud0 + udd0) + C @ (c1 * u0 + ud0)
    u = solve(Keff, rhs)
    udd = c2 * (u - u0) - 2.0 * c1 * ud0 - udd0
    ud = ud0 + 0.5 * dt * (udd0 + udd)
    return u, ud, udd


class SampleDamping:
    """The damping matrix of each sample, and the modes it rests on (see the module doc).

    Args:
        options: the :class:`~pkm_pin.analysis.dynamics.DynamicsOptions` (``damping``,
            ``rayleigh``, ``damping_modes``, ``modes_every``).

    Attributes:
        w2, V: the last sample's modes (squared circular frequencies, M-normalised shapes);
            solved every ``modes_every`` samples, the shapes carried in between.
        lowest_w2: the last sample's lowest ``w2`` (rad^2/s^2): the solved one, or between
            solves the lowest Ritz value of ``(K, M)`` on one step of subspace iteration
            ``K^-1 M V`` from the carried shapes ``V`` (an upper bound of the exact one; the
            step divides the carried shapes' error by ``w2_1 / w2_k`` of the k shapes, so
            it stays at round-off where the carried shapes alone are off by percent, see
            :func:`_lowest_ritz_value`); NaN without modes.
        highest_w2: the highest ``w2`` met along the samples, mode by mode (None before any).
    """

    def __init__(self, options):
        self.options = options
        self.w2 = self.V = self.highest_w2 = None
        self.lowest_w2 = float("nan")
        self._count, self._last = 0, None

    def matrix(self, model, K, M) -> np.ndarray:
        """The damping ``C`` of the next sample (its model and dense ``K``, ``M``)."""
        o = self.options
        R = model.structure.joint_R
        if self._count % o.modes_every == 0:
            self.w2, self.V, _, _ = lowest_eigenpairs(K, M, min(o.damping_modes, K.shape[0]))
            self.lowest_w2 = float(self.w2[0]) if self.w2.size else float("nan")
        else:
            old_model, R_old = self._last
            self.V = m_normalise(carry(old_model, R_old, self.V, model, R), M)
            self.lowest_w2 = _lowest_ritz_value(K, M, self.V)
        self._count, self._last = self._count + 1, (model, R)
        w2, top = self.w2, self.highest_w2
        self.highest_w2 = w2 if top is None else np.maximum(top[: w2.size], w2[: top.size])
        if o.rayleigh is not None:
            a, b = o.rayleigh
            return a * M + b * K
        MV = M @ self.V
        return (MV * (2.0 * o.damping * np.sqrt(np.maximum(w2, 0.0)))) @ MV.T

    def lowest_hz(self) -> float:
        """The last sample's lowest elastic frequency ``sqrt(lowest_w2) / (2 pi)`` (Hz)."""
        return float(np.sqrt(max(self.lowest_w2, 0.0)) / (2 * np.pi))

    def warn_resolution(self, dt: float) -> None:
        """Warn when ``dt`` does not resolve the modes met (:func:`warn_resolution`)."""
        warn_resolution(self.highest_w2, dt, stacklevel=6)  # the caller of elastic_response


def warn_resolution(highest_w2, dt: float, stacklevel: int = 4) -> None:
    """Warn when ``dt`` does not resolve the modes met, ``highest_w2`` (rad^2/s^2, mode by
    mode; None: no mode): a period shorter than STEPS_PER_PERIOD steps."""
    w2 = highest_w2
    if w2 is None or not np.size(w2):
        return
    f = np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)
    ok = f * dt * STEPS_PER_PERIOD <= 1.0
    if not ok.all():
        last = int(np.argmin(ok))  # the first unresolved mode
        which = f"the first {last} mode(s) only" if last else "none of the modes"
        warnings.warn(
            f"dt = {dt:g} s resolves {which} (f <= "
            f"{1.0 / (STEPS_PER_PERIOD * dt):.4g} Hz, {STEPS_PER_PERIOD} steps per "
            f"period); mode {last + 1} is at {f[last]:.4g} Hz: use dt <= "
            f"{1.0 / (STEPS_PER_PERIOD * f[last]):.3g} s to resolve it",
            stacklevel=stacklevel,
        )


def _lowest_ritz_value(K, M, V) -> float:
    """The lowest Ritz value (rad^2/s^2) of ``(K, M)`` on ``W = K^-1 M V``; NaN for no columns.

    The carried shapes ``V`` of a serial chain are not the new pose's: each body's shapes turn
    with it while the lever arms of its parent's rotations change, which strains the carried
    field (a 0.006 rad step of a UR5 puts its Ritz value 2.6 % above f1^2). One step of
    subspace iteration damps every component beyond the k shapes by ``w2_1 / w2_k``.
    """
    if not V.shape[1]:
        return float("nan")
    try:
        V = sla.cho_solve(sla.cho_factor(K, check_finite=False), M @ V, check_finite=False)
    except np.linalg.LinAlgError:  # a mechanism: no static step; the carried shapes alone
        pass
    Kr, Mr = V.T @ K @ V, V.T @ M @ V
    return float(sla.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T), eigvals_only=True)[0])
