"""Analytic design sensitivities: natural frequencies, static deflections, Cartesian compliance.

Parameters are spec keys named by their TOML paths (:mod:`pkm_pin.spec.params`), the element
count held fixed. The raw derivatives ``dK_raw/dp``, ``dM_raw/dp`` come element by element
(:mod:`pkm_pin.elastic.derivatives`) and go through the same maps as K and M: the elimination
``x = T z`` (linear, pose-only: ``dK_z = T^T dK_raw T``) and the static condensation
``z = T_s y`` with ``T_s = [I; X]``, ``X = -K_ss^-1 K_sm``, which depends on K:

    dK_c = T_s^T dK_z T_s                                  (exact: K_c is stationary in X)
    dM_c = T_s^T dM_z T_s + dT_s^T M_z T_s + T_s^T M_z dT_s,   dX = -K_ss^-1 [dK_z T_s]_s

For M-normalised modes ``phi`` (``psi = T_s phi``, raw ``x = T psi``) this gives, without
forming a derivative matrix (an adjoint for the condensation, one solve per mode,
``a = K_ss^-1 [M_z psi]_s`` and its raw image ``b = T [0; a]``)::

    d(w^2)/dp = x^T dK x - w^2 (x^T dM x - 2 b^T dK x)

Repeated eigenvalues (a cluster within :data:`CLUSTER_RTOL`): the derivatives of the cluster
are the eigenvalues, ascending, of ``D_ij = x_i^T dK x_j - w^2 (x_i^T dM x_j - b_i^T dK x_j
- b_j^T dK x_i)``: the one-sided derivatives for an increasing p of the sorted eigenvalues
(each parameter on its own). Frequencies: ``df/dp = d(w^2)/dp / (8 pi^2 f)``; zero modes get 0.

Statics (the condensation is exact there): ``dx/dp = K^-1 (df/dp - dK/dp x)`` (``df/dp`` the
self-weight's, ``dM/dp g``; wrenches are held) and the compliance ``dC/dp = -U^T dK/dp U``
with ``U`` the raw displacements of the six unit wrenches.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla

from pkm_pin._blas import limited_blas
from pkm_pin.analysis.modal import Modes, compute_modes
from pkm_pin.analysis.statics import Deflection, factor_stiffness, static_deflection
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.elastic.derivative_forms import (
    element_bases,
    element_forms,
    mass_action,
    mass_point_form,
    spring_form,
    stiffness_action,
    to_local,
)
from pkm_pin.elastic.derivatives import RawDerivative, raw_derivative
from pkm_pin.elastic.model import ElasticModel
from pkm_pin.errors import OptionError
from pkm_pin.linalg.decisions import lu_solve
from pkm_pin.options import check_count

#: relative gap ``|w_i^2 - w_j^2| / w_j^2`` below which eigenvalues form a cluster
CLUSTER_RTOL = 1e-8
#: modes solved beyond the requested ones, so that a cluster cut by ``count`` is seen whole
CLUSTER_EXTRA = 3


def _whole_clusters(model, k: int, modes, rtol: float):
    """Modes of ``model`` that hold the ``k`` requested ones and the whole cluster of the
    ``k``-th (more are solved while that cluster reaches the last mode solved)."""
    n = model.n_dofs
    if modes is None:
        modes = compute_modes(model, min(n, k + CLUSTER_EXTRA))
    while modes.count < n:
        last = [g for g in clusters_of(modes.eigenvalues, modes.n_zero, rtol) if k - 1 in g]
        if modes.count > k and not (last and last[0][-1] == modes.count - 1):
            break
        modes = compute_modes(model, min(n, modes.count + CLUSTER_EXTRA))
    return modes


def _derivatives(model: ElasticModel, parameters) -> list[RawDerivative]:
    given = parameters
    if isinstance(parameters, str):
        parameters = [parameters]
    try:
        parameters = list(parameters)
    except TypeError:
        parameters = [None]
    if not all(isinstance(p, str) for p in parameters):
        raise OptionError(
            f"parameters are TOML key paths (e.g. links.X.section.outer_diameter), got {given!r}"
        )
    if not parameters:
        raise OptionError("give at least one parameter path (e.g. links.X.section.outer_diameter)")
    if len(set(parameters)) != len(parameters):
        raise OptionError(f"parameter paths given twice: {parameters}")
    return [raw_derivative(model.layout, p) for p in parameters]


@dataclass(frozen=True)
class FrequencySensitivity:
    """Derivatives of the lowest natural frequencies w.r.t. spec parameters.

    Attributes:
        parameters: the parameter paths; values: (P,) their values (SI).
        frequencies_hz: (k,) the frequencies (Hz); eigenvalues: (k,) ``w^2`` (rad^2/s^2).
        d_eigenvalues: (k, P) ``d(w^2)/dp`` (rad^2/s^2 per unit of p).
        d_frequencies_hz: (k, P) ``df/dp`` (Hz per unit of p: per m, Pa, kg, N m/rad ...).
        clusters: groups of mode indices (0-based) with a repeated eigenvalue (module doc),
            among the ``count`` modes (a cluster cut by the count is differentiated whole,
            and listed when two of its modes are within the count).
        modes: the ``count`` modes they were computed from.
    """

    parameters: tuple
    values: np.ndarray
    frequencies_hz: np.ndarray
    eigenvalues: np.ndarray
    d_eigenvalues: np.ndarray
    d_frequencies_hz: np.ndarray
    clusters: tuple
    modes: Modes

    def relative(self) -> np.ndarray:
        """(k, P) logarithmic sensitivities ``(p / f) df/dp`` (dimensionless; 0 for zero
        modes): the per cent change of f per per cent of p."""
        f = self.frequencies_hz[:, None]
        return np.where(f > 0, self.d_frequencies_hz * self.values / np.where(f > 0, f, 1), 0.0)

    def to_dict(self) -> dict:
        """JSON-ready fields: parameters, values, frequencies_hz, d_frequencies_hz (count x
        parameters, Hz per unit), relative, d_eigenvalues, clusters (1-based modes)."""
        return {
            "parameters": list(self.parameters),
            "values": self.values.tolist(),
            "frequencies_hz": self.frequencies_hz.tolist(),
            "d_frequencies_hz": self.d_frequencies_hz.tolist(),
            "relative": self.relative().tolist(),
            "d_eigenvalues": self.d_eigenvalues.tolist(),
            "clusters": [[i + 1 for i in c] for c in self.clusters],
        }


def clusters_of(w2: np.ndarray, n_zero: int, rtol: float = CLUSTER_RTOL) -> list[list[int]]:
    """Groups of consecutive non-zero eigenvalues closer than ``rtol`` (relative); singletons
    included."""
    groups: list[list[int]] = []
    for i in range(n_zero, w2.size):
        if groups and abs(w2[i] - w2[groups[-1][-1]]) <= rtol * abs(w2[i]):
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def _condensation_adjoint(model: ElasticModel, X: np.ndarray) -> np.ndarray | None:
    """Raw ``b = T [0; K_ss^-1 (M_z psi)_s]`` per mode (n_raw, k), None without condensation."""
    c, el = model.condensation, model.elimination
    if c.lu is None:
        return None
    Mr = raw_matrices(model.structure, model.mass)[1]
    g = el.restrict(Mr @ X)
    az = np.zeros((c.n, X.shape[1]))
    az[c.cond] = lu_solve(c.lu, g[c.cond])
    return el.apply(az)


def parameter_forms(model: ElasticModel, derivs, X, Y, mass: bool):
    """Per parameter the forms ``X^T dK_raw/dp Y`` (P, k, m) and, with ``mass``,
    ``X^T dM_raw/dp X`` (P, k, k) (else None), of raw displacements X (n_raw, k), Y (n_raw, m).
    """
    st = model.structure
    P, k, m = len(derivs), X.shape[1], Y.shape[1]
    SK, SM = np.zeros((P, k, m)), np.zeros((P, k, k)) if mass else None
    if len(st.el_L):
        BK, BM = element_bases(st, model.mass)
        Xl = to_local(st, X)
        Yl = Xl if Y is X else to_local(st, Y)
        dk = np.stack([d.dk for d in derivs])
        used = np.flatnonzero(np.any(dk, axis=(0, 2)))
        if used.size:
            FK = element_forms(Xl[used], BK[:, used], Yl[used])
            SK += np.einsum("pec,ecij->pij", dk[:, used], FK)
        if mass:
            dm = np.stack([d.dm for d in derivs])
            used = np.flatnonzero(np.any(dm, axis=(0, 2)))
            if used.size:
                FM = element_forms(Xl[used], BM[:, used], Xl[used])
                SM += np.einsum("pec,ecij->pij", dm[:, used], FM)
    for i, d in enumerate(derivs):
        if d.springs.size:
            SK[i] += spring_form(d, X, Y)
        if mass and d.masses:
            SM[i] += mass_point_form(st, d, X, X)
    return SK, SM


@limited_blas
def frequency_sensitivity(
    model: ElasticModel,
    parameters,
    count: int = 10,
    *,
    modes: Modes | None = None,
    cluster_rtol: float = CLUSTER_RTOL,
) -> FrequencySensitivity:
    """Analytic derivatives of the ``count`` lowest frequencies w.r.t. spec parameters.

    Args:
        model: the elastic model at a pose (Euler-Bernoulli links, either mass model and
            condensation).
        parameters: parameter paths (:mod:`pkm_pin.spec.params`), or one path.
        count: number of modes (ignored when ``modes`` is given: their count).
        modes: modes already computed on ``model`` (default: computed here). A few more modes
            than requested are solved when needed, so that a cluster of repeated frequencies
            cut by the count is differentiated whole (a pair split by ``count`` would give the
            last mode the derivative along an arbitrary vector of the pair).
        cluster_rtol: relative gap of repeated eigenvalues (:data:`CLUSTER_RTOL`).

    Returns:
        The :class:`FrequencySensitivity` (``df/dp`` in Hz per unit of each parameter).

    Raises:
        UnknownNameError: For a path naming no flexible link or elastic joint (valid paths
            listed). SpecError, OptionError: For a malformed or unsupported parameter.
    """
    derivs = _derivatives(model, parameters)
    k_out = modes.count if modes is not None else min(check_count("count", count), model.n_dofs)
    modes = _whole_clusters(model, k_out, modes, cluster_rtol)
    w2 = np.asarray(modes.eigenvalues, float)
    X = model.expand(modes.shapes)
    if X.ndim == 1:
        X = X[:, None]
    Bv = _condensation_adjoint(model, X) if any(d.has_stiffness for d in derivs) else None
    Y = X if Bv is None else np.hstack([X, Bv])
    SKY, SM = parameter_forms(model, derivs, X, Y, mass=True)
    k = w2.size
    SK = SKY[:, :, :k]
    SKB = SKY[:, :, k:] if Bv is not None else np.zeros_like(SK)
    groups = clusters_of(w2, modes.n_zero, cluster_rtol)
    dw2 = np.zeros((k, len(derivs)))
    for g in groups:
        lam = float(np.mean(w2[g]))
        ix = np.ix_(range(len(derivs)), g, g)
        D = SK[ix] - lam * (SM[ix] - SKB[ix] - SKB[ix].transpose(0, 2, 1))
        if len(g) == 1:
            dw2[g[0]] = D[:, 0, 0]
        else:
            dw2[g] = np.linalg.eigvalsh(0.5 * (D + D.transpose(0, 2, 1))).T
    f = np.asarray(modes.frequencies_hz, float)
    df = np.where(f[:, None] > 0, dw2 / (8 * np.pi**2 * np.where(f > 0, f, 1.0)[:, None]), 0.0)
    dw2[f == 0] = 0.0
    out = (
        np.array([d.value for d in derivs]),
        f[:k_out].copy(),
        w2[:k_out].copy(),
        dw2[:k_out].copy(),
        df[:k_out].copy(),
    )
    for a in out:
        a.setflags(write=False)
    cut = (tuple(i for i in g if i < k_out) for g in groups)
    multiple = tuple(g for g in cut if len(g) > 1)
    return FrequencySensitivity(tuple(d.path for d in derivs), *out, multiple, _first(modes, k_out))


def _first(modes: Modes, k: int) -> Modes:
    """The first ``k`` of ``modes`` (those solved beyond, to see a cluster whole, dropped)."""
    if modes.count == k:
        return modes
    cut = [a[:k] for a in (modes.frequencies_hz, modes.eigenvalues)]
    return replace(  # each shape's sign is its own: the first k keep theirs
        modes,
        frequencies_hz=cut[0],
        eigenvalues=cut[1],
        n_zero=min(modes.n_zero, k),
        vectors=modes.vectors[:, :k],
    )


def _solve_z(model: ElasticModel, Fz: np.ndarray) -> np.ndarray:
    """``z`` of generalized loads (n_z, m) through the condensed Cholesky factors."""
    c = model.condensation
    cf = factor_stiffness(model)
    return c.recover(sla.cho_solve(cf, c.reduce_load(Fz)), Fz)


@dataclass(frozen=True)
class ComplianceSensitivity:
    """Derivatives of the 6x6 Cartesian compliance at a frame.

    Attributes:
        frame: the frame; parameters, values: as :class:`FrequencySensitivity`.
        compliance: (6, 6) ``C`` (m/N, rad/N, rad/(N m)).
        d_compliance: (P, 6, 6) ``dC/dp`` (units of C per unit of p).
    """

    frame: str
    parameters: tuple
    values: np.ndarray
    compliance: np.ndarray
    d_compliance: np.ndarray


@limited_blas
def compliance_sensitivity(model: ElasticModel, frame: str, parameters) -> ComplianceSensitivity:
    """Analytic ``dC/dp = -U^T dK/dp U`` of the compliance at a frame's origin (world axes).

    Raises:
        MechanismError: The structure is a mechanism (no compliance). Others as
            :func:`frequency_sensitivity`.
    """
    derivs = _derivatives(model, parameters)
    B = model.frame_map(frame)
    el = model.elimination
    U = el.apply(_solve_z(model, el.restrict(B.T.toarray())))
    C = np.asarray(B @ U)
    SK, _ = parameter_forms(model, derivs, U, U, mass=False)
    dC = -0.5 * (SK + SK.transpose(0, 2, 1))
    vals = np.array([d.value for d in derivs])
    return ComplianceSensitivity(frame, tuple(d.path for d in derivs), vals, 0.5 * (C + C.T), dC)


@dataclass(frozen=True)
class DeflectionSensitivity:
    """Derivatives of a static deflection under fixed wrenches.

    Attributes:
        deflection: the deflection. parameters, values: as :class:`FrequencySensitivity`.
        dx: (P, n_raw) ``dx/dp`` of every raw DOF (m, rad per unit of p).
    """

    deflection: Deflection
    parameters: tuple
    values: np.ndarray
    dx: np.ndarray

    def displacement(self, frame: str) -> np.ndarray:
        """(P, 6) derivatives of a frame's ``[ux uy uz rx ry rz]`` (m, rad per unit of p)."""
        return np.asarray(self.deflection.model.frame_map(frame) @ self.dx.T).T


@limited_blas
def deflection_sensitivity(
    model: ElasticModel, loads=(), parameters=(), *, gravity=False
) -> DeflectionSensitivity:
    """Analytic ``dx/dp = K^-1 (df/dp - dK/dp x)`` of the deflection under wrenches at frames
    and, optionally, the self-weight.

    Args:
        model: the elastic model.
        loads: ``[(frame, [Fx Fy Fz Cx Cy Cz]), ...]`` or a dict (N, N m, world axes), held
            fixed.
        parameters: parameter paths.
        gravity: False, True (the robot model's gravity) or a (3,) vector (m/s^2, world): the
            self-weight ``f_g = M_raw g_nodes`` (every node translating by ``g``, no rotation:
            what :func:`~pkm_pin.elastic.loads.gravity_loads` puts on beams, bodies and point
            masses at rest) follows the masses, ``df_g/dp = dM_raw/dp g_nodes``.
    """
    derivs = _derivatives(model, parameters)
    d = static_deflection(model, loads, gravity=gravity)
    st, el = model.structure, model.elimination
    BK = element_bases(st, model.mass)[0] if len(st.el_L) else None
    R = np.hstack([stiffness_action(st, p, d.x[:, None], BK) for p in derivs])
    if gravity is not False and gravity is not None:
        g = model.layout.robot.model.gravity.linear if gravity is True else gravity
        gn = np.zeros((model.layout.n_raw, 1))
        gn[: 6 * model.layout.n_nodes] = np.tile(
            np.r_[np.asarray(g, float), 0, 0, 0], model.layout.n_nodes
        )[:, None]
        R -= np.hstack([mass_action(st, p, gn, model.mass) for p in derivs])
    dx = el.apply(_solve_z(model, -el.restrict(R))).T
    dx.setflags(write=False)
    vals = np.array([p.value for p in derivs])
    return DeflectionSensitivity(d, tuple(p.path for p in derivs), vals, dx)
