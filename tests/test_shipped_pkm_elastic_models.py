"""Elastic models of the shipped parallel machines (urdf/), through the package.

Symmetry is the strongest check available without a reference code: the elastic model of a
machine with an n-fold axis (n >= 3) must have exactly degenerate pairs (the 2-D
representation E: x/y-type modes), one with mirror planes only (C2v) simple modes, each
symmetric or antisymmetric about each mirror. Any asymmetric inertia, section orientation or
dependence on the spanning tree / loop cut breaks that at round-off level.

- ``delta`` (C3) and the non-shipped 4-fold variant ``schoenflies_3t1r_pinwheel`` (C4, written
  by ``urdf/make_pkms.py --variants``): the x/y-type modes, identified by the tcp motion (no z,
  no rz), come in consecutive pairs equal to round-off (:func:`freq_roundoff`), whose tcp
  motions span a plane invariant under the symmetry rotation; both condensations.
- The pinwheel is singular on its central axis (tests/test_shipped_pkm_geometry.py): locked, its
  elastic model has exactly one zero mode at home, the kinematic screw about the axis.
- The shipped ``schoenflies_3t1r`` (legs 2 and 4 mirrored, C2v): no zero mode, simple modes,
  each symmetric or antisymmetric about both diagonal planes.
- ``cammarata`` (static condensation: a Rayleigh-Ritz reduction) never lowers a frequency of
  ``none``; both give the same static deflection; the tcp compliance is symmetric (Maxwell)
  and positive definite; elements 2, 4, 8 converge, the two condensations together.

Round-off (tests/tolerances.py): a frequency is within half of :func:`~tolerances.w2_roundoff`
(relative; up to 3e-8 on the 3T1R, whose ``cond(K_s)`` is 1.5e6; it includes the sparse
solver's stopping test, 1e-10) of the exact one of the stored matrices. A shape is within
``sin theta <= b / g`` of its exact eigenspace (first-order Davis-Kahan: that bound ``b`` on
the backward error over the relative gap ``g`` to the other modes), which the tcp map carries
as ``|d S| <= G sin theta``, ``G`` the largest tcp motion of an M-unit shape (:func:`tcp_gain`).
"""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sla
from tolerances import EPS, FACTOR, eig_roundoff, roundoff, w2_roundoff

import pkm_pin as pp
from pkm_pin.kinematics.residuals import closure_jacobian
from pkm_pin.kinematics.solver import actuated_indices
from pkm_pin.spec.resolve import resolve_spec, same_named_spec

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
CONDENSATIONS = ("none", "cammarata")
N_MODES = 12
# x/y-type modes: tcp components z and rz zero by symmetry. Classification thresholds far
# from both sides: the round-off components measure <= 4e-10 of the shape, the physical
# ones ~1 (z or rz modes); tcp motions of tcp-still modes <= 3e-11 of the largest, moving
# ones >= 3e-2
XY_FLOOR = 1e-6


@pytest.fixture(scope="module")
def pinwheel_urdf(tmp_path_factory):
    out = tmp_path_factory.mktemp("variants")
    subprocess.run(
        [sys.executable, str(URDF_DIR / "make_pkms.py"), "--variants", "--out", str(out)],
        check=True,
        capture_output=True,
        timeout=60,
    )
    return str(out / "schoenflies_3t1r_pinwheel.urdf")


@functools.cache
def robot(name):
    return pp.load_robot(name, geometry=False)


@functools.cache
def layout(name, elements=None):
    r = robot(name)
    # the shipped robots' own TOML; the generated pinwheel's, beside it, given explicitly (a
    # robot file that is not shipped takes no spec unasked)
    spec = resolve_spec(r, same_named_spec(r))
    return pp.build_layout(
        r, spec if elements is None else spec.replace_defaults(elements=elements)
    )


@functools.cache
def model(name, condensation, pose="home", elements=None):
    return pp.build_model(
        layout(name, elements), robot(name).poses[pose], condensation=condensation
    )


@functools.cache
def modes(name, condensation, pose="home", elements=None):
    md = pp.compute_modes(model(name, condensation, pose, elements), N_MODES)
    # the eigen residuals and M-orthonormality of a backward-stable solve are of the size of
    # its backward error w2_roundoff (<= 4e-8 here; measured <= 7e-3 of it)
    md.check(float(w2_roundoff(md).max()))
    return md


def freq_roundoff(md) -> np.ndarray:
    """(k,) relative round-off of the frequencies: half w2_roundoff (f ~ sqrt(w^2)); 0 for
    the zero modes (reported as exactly 0)."""
    return 0.5 * w2_roundoff(md)


@functools.cache
def spectrum(name, condensation, pose="home"):
    """w^2 of the lowest N_MODES + 1 modes: the gap of the last computed mode to the next."""
    return pp.compute_modes(model(name, condensation, pose), N_MODES + 1).eigenvalues


def shape_roundoff(md, name, condensation, k, partner=None) -> float:
    """First-order bound ``b / g`` on the angle between shape k (or the plane of k and its
    partner) and the exact eigenspace, ``g`` its relative gap to the other modes."""
    lam = spectrum(name, condensation)
    others = np.delete(lam, [k] if partner is None else [k, partner])
    gap = np.min(np.abs(others - lam[k])) / lam[k]
    return float(w2_roundoff(md)[k] / gap)


@functools.cache
def tcp_gain(name, condensation) -> float:
    """``G = |B M^-1/2|_2``: the largest tcp motion ``|[u; r]|`` of an M-unit shape (``B`` the
    tcp map of the coordinates)."""
    m = model(name, condensation)
    B = np.asarray(m.frame_map("tcp") @ m.expand(np.eye(m.n_dofs)))
    L = np.linalg.cholesky(np.asarray(m.M.toarray() if hasattr(m.M, "toarray") else m.M))
    return float(np.linalg.norm(np.linalg.solve(L, B.T), 2))


def clamped_condensed_eigenvalue(name, elements=None) -> float:
    """Lowest w^2 of the coordinates that cammarata condenses, the kept ones clamped: the
    (K_ss, M_ss) block of the uncondensed model (rad^2/s^2)."""
    z = model(name, "cammarata", elements=elements).condensation
    m0 = model(name, "none", elements=elements)
    assert z.n == m0.n_dofs  # "none" keeps the coordinates z in their order
    K, M = (np.asarray(A.toarray() if hasattr(A, "toarray") else A) for A in (m0.K, m0.M))
    s = np.ix_(z.cond, z.cond)
    return float(sla.eigh(K[s], M[s], eigvals_only=True, subset_by_index=[0, 0])[0])


def rot(angle):
    """Rotation about z acting on a tcp displacement [u; r]."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return np.kron(np.eye(2), R)


def mirror(normal):
    """Reflection in the vertical plane with horizontal normal n on [u; r] (r is axial: -det)."""
    n = np.array([*normal, 0.0]) / np.linalg.norm(normal)
    P = np.eye(3) - 2 * np.outer(n, n)
    return np.block([[P, np.zeros((3, 3))], [np.zeros((3, 3)), -P]])


def xy_pairs(name, condensation, n_fold):
    """Indices of the x/y-type modes (tcp moves, without z and rz), checked to come in
    consecutive pairs of equal frequency spanning a tcp plane invariant under Rz(2 pi / n)."""
    md = modes(name, condensation)
    f, S = md.frequencies_hz, md.frame_shape("tcp")
    big = np.linalg.norm(S, axis=1).max()
    E = [
        k
        for k in range(md.count)
        if np.linalg.norm(S[k]) > XY_FLOOR * big
        and np.linalg.norm(S[k, [2, 5]]) < XY_FLOOR * np.linalg.norm(S[k])
    ]
    if E and E[-1] == md.count - 1 and len(E) % 2:  # the partner of the last one is mode count + 1
        E = E[:-1]
    assert len(E) % 2 == 0, (E, f)
    pairs = list(zip(E[::2], E[1::2]))
    fb, G = freq_roundoff(md), tcp_gain(name, condensation)
    for a, b in pairs:
        assert b == a + 1, (a, b, f)
        # exactly degenerate: equal up to both frequencies' round-off (measured <= 4e-3 of it)
        tol = (fb[a] + fb[b]) * f[a]
        assert abs(f[b] - f[a]) <= tol, (a, f[a], f[b], (f[b] - f[a]) / tol)
        Q, sv, _ = np.linalg.svd(S[[a, b]].T, full_matrices=False)
        for k in (a, b):
            g = rot(2 * np.pi / n_fold) @ S[k]
            # each shape within G sin(theta) of the exact plane, which also tilts the plane of
            # the computed pair by that over its smallest singular value (measured <= 5e-4 of it)
            dS = G * shape_roundoff(md, name, condensation, a, b)
            tol = dS * (1 + np.linalg.norm(S[k]) / sv[-1])
            assert np.linalg.norm(g - Q @ (Q.T @ g)) <= tol, (k, f[k], tol)
    return pairs


# ----------------------------------------------------------------------------- spectra and pairs
@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta"])
@pytest.mark.parametrize("pose", ["home", "offset"])
@pytest.mark.parametrize("condensation", CONDENSATIONS)
def test_no_zero_modes_with_actuators_locked(name, pose, condensation):
    md = modes(name, condensation, pose)
    assert md.n_zero == 0 and md.frequencies_hz[0] > 1.0, md.frequencies_hz


@pytest.mark.parametrize("condensation", CONDENSATIONS)
def test_delta_has_the_degenerate_pairs_of_c3(condensation):
    pairs = xy_pairs("delta", condensation, 3)
    assert len(pairs) >= 3 and pairs[0] == (0, 1), (
        pairs
    )  # the lowest two modes: the platform in x/y


@pytest.mark.parametrize("condensation", CONDENSATIONS)
def test_mirrored_schoenflies_modes_are_simple_and_c2v_symmetric(condensation):
    """C2v has 1-D representations only: no degenerate pairs, each mode's tcp motion symmetric
    or antisymmetric about both diagonal planes x = y and x = -y."""
    md = modes("schoenflies_3t1r", condensation)
    f, S = md.frequencies_hz, md.frame_shape("tcp")
    # physics: distinct frequencies (the closest measured 1.2 % apart), far above round-off
    assert np.all(np.diff(f) > 1e-3 * f[1:]), f
    G = tcp_gain("schoenflies_3t1r", condensation)
    for Mi in (mirror([1, -1]), mirror([1, 1])):
        for k in range(md.count):
            g = Mi @ S[k]
            # (Mi -+ 1) of the tcp round-off of the shape (measured <= 3e-3 of the bound)
            tol = 2 * G * shape_roundoff(md, "schoenflies_3t1r", condensation, k)
            assert min(np.abs(g - S[k]).max(), np.abs(g + S[k]).max()) <= tol, (k, f[k], S[k])
    print(
        f"\nschoenflies_3t1r ({condensation}) home, Hz:",
        np.array2string(f, precision=4, max_line_width=200),
    )


@pytest.mark.parametrize("condensation", CONDENSATIONS)
def test_pinwheel_has_the_pairs_of_c4_and_one_zero_mode(pinwheel_urdf, condensation):
    md = modes(pinwheel_urdf, condensation)
    f, S = md.frequencies_hz, md.frame_shape("tcp")
    pairs = xy_pairs(pinwheel_urdf, condensation, 4)
    assert len(pairs) >= 2 and pairs[0] == (1, 2), (pairs, f)
    # the zero mode is the locked mechanism's screw about the central axis (kinematics)
    assert md.n_zero == 1 and f[0] == 0.0 and f[1] > 1.0, f
    r = robot(pinwheel_urdf)
    q = r.poses["home"]
    J = closure_jacobian(r, q)
    passive = np.setdiff1d(np.arange(r.model.nv), actuated_indices(r)[1])
    Jp = J[:, passive]
    _, s, Vt = np.linalg.svd(Jp)
    # exactly singular at home: s_min is the SVD's backward error c(n) eps |J|_2 (measured
    # 2e-17 relative); the next one is physics, 8e-3 relative (its kinematic gap)
    svd_err = FACTOR * EPS * max(Jp.shape) * s[0]
    assert s[-1] <= svd_err and s[-2] > 1e-4 * s[0], s[-3:]
    v = np.zeros(r.model.nv)
    v[passive] = Vt[-1]
    data = r.model.createData()
    pin.computeJointJacobians(r.model, data, q)
    pin.updateFramePlacements(r.model, data)
    Jt = pin.getFrameJacobian(r.model, data, r.model.getFrameId("tcp"), pin.LOCAL_WORLD_ALIGNED)
    tw = Jt @ v
    z = S[0] / S[0, 5]
    # the zero (null) shape is within sin(theta) <= eps(|K_s| / w_1^2 + |M_s|)|phi_s|^2 of the
    # exact one (the backward error over the gap w_1^2; plus the shift-invert's and the
    # solver's terms, those of mode 1), G sin(theta) at the tcp, over S_rz (measured <= 2e-5
    # of this bound: the worst-case backward error is not reached)
    m = md.model
    b0 = eig_roundoff(m.K, m.M, md.eigenvalues[1], md.shapes[:, 0])[0] + w2_roundoff(md)[1]
    dz = tcp_gain(pinwheel_urdf, condensation) * b0 * (1 + np.abs(z).max()) / abs(S[0, 5])
    assert np.abs(z[[0, 1, 3, 4]]).max() <= dz, (z, dz)
    # pitch of the screw against the kinematics: the null vector of J within svd_err / s[-2]
    # (the same first-order bound), carried to the tcp twist by |J_tcp|_2
    pitch = tw[2] / tw[5]
    dtw = np.linalg.norm(Jt, 2) * svd_err / s[-2]
    dpitch = dtw * (1 + abs(pitch)) / abs(tw[5])
    assert abs(z[2] - pitch) <= dz + dpitch, (z[2], pitch, dz + dpitch)
    print(
        f"\npinwheel ({condensation}) home, Hz:",
        np.array2string(f, precision=4, max_line_width=200),
        f"zero mode: screw of pitch {z[2]:.5f} m/rad",
    )


# ---------------------------------------------------------------------- condensation and statics
@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta", "pinwheel"])
def test_cammarata_frequencies_bound_none_from_above(name, pinwheel_urdf):
    name = pinwheel_urdf if name == "pinwheel" else name
    m0, m1 = modes(name, "none"), modes(name, "cammarata")
    f0, f1 = m0.frequencies_hz, m1.frequencies_hz
    # Rayleigh-Ritz up to both frequencies' round-off: the 3T1R's closest mode is 2.2e-8 apart,
    # inside its (worst-case) round-off bound 2.9e-8, so ">=" alone is not guaranteed
    slack = (freq_roundoff(m0) + freq_roundoff(m1)) * f0
    assert np.all(f1 >= f0 - slack), (f1 - f0) / slack
    # and close to it: the Guyan reduction's error (w~^2 - w^2) / w^2 <= w~^2 / (w_s^2 - w~^2),
    # w_s^2 the lowest eigenvalue of the condensed coordinates clamped (K_ss, M_ss): half
    # that in frequency (measured <= 0.11 of it)
    lam1, ws2 = m1.eigenvalues, clamped_condensed_eigenvalue(name)
    assert np.all(f1 - f0 <= 0.5 * lam1 / (ws2 - lam1) * f0 + slack), (f1 - f0) / f0


@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta"])
def test_both_condensations_give_the_same_static_deflection(name):
    load = [("tcp", [1000.0, 0, 0, 0, 0, 0])]
    d0, d1 = (pp.static_deflection(model(name, c), load).displacement("tcp") for c in CONDENSATIONS)
    # exact in statics: round-off only, both solves' 10 eps cond(K_s) (6e-9 on the 3T1R,
    # cond(K_s) 1.5e6 and 1.3e6; 6e-11 on the delta)
    tol = sum(roundoff(model(name, c).K) for c in CONDENSATIONS)
    assert np.linalg.norm(d1 - d0) <= tol * np.linalg.norm(d0), (d0, d1, tol)
    assert d0[0] > 0  # it gives way along the force


@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta"])
@pytest.mark.parametrize("condensation", CONDENSATIONS)
def test_platform_compliance_is_symmetric_positive_definite(name, condensation):
    m = model(name, condensation)
    C = pp.cartesian_compliance(m, "tcp")
    assert C.shape == (6, 6) and np.array_equal(C, C.T)
    w = np.linalg.eigvalsh(C)
    assert w[0] > 1e-9 * w[-1], w  # physics: measured 4e-3 (3T1R), 9e-3 (delta)
    # Maxwell-Betti: the columns from six unit loads form a symmetric matrix before symmetrising
    D = np.column_stack(
        [pp.static_deflection(m, [("tcp", e)]).displacement("tcp") for e in np.eye(6)]
    )
    # round-off: each column within the solve's 10 eps cond(K_s) (measured <= 1.1e-5 of it)
    tol = roundoff(m.K) * np.abs(D).max()
    assert np.abs(D - D.T).max() <= tol
    np.testing.assert_allclose(C, D, rtol=0, atol=tol)
    m0 = model(name, "none")
    C0 = pp.cartesian_compliance(m0, "tcp")
    # condensation is exact in statics: round-off of both solves
    tol0 = (roundoff(m.K) + roundoff(m0.K)) * np.abs(C0).max()
    np.testing.assert_allclose(C, C0, rtol=0, atol=tol0)


# ------------------------------------------------------------------------------------ convergence
@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta"])
def test_convergence_with_elements_both_condensations_together(name):
    n = (2, 4, 8)
    MD = {(e, c): modes(name, c, "home", e) for e in n for c in CONDENSATIONS}
    F = {k: md.frequencies_hz for k, md in MD.items()}
    # round-off of each frequency (Hz): on the 3T1R at 8 elements some differences below are
    # below it (the worst-case bound, not reached): they are compared up to it
    B = {k: freq_roundoff(md) * F[k] for k, md in MD.items()}
    lines = [
        f"{name}: lowest {N_MODES} frequencies (Hz) with 2, 4, 8 elements per flexible link",
        "mode " + " ".join(f"{f'{c[:4]} {e}':>13s}" for e in n for c in CONDENSATIONS),
    ]
    for k in range(N_MODES):
        lines.append(f"{k:4d} " + " ".join(f"{F[e, c][k]:13.6f}" for e in n for c in CONDENSATIONS))
    print("\n" + "\n".join(lines))
    # physics: cubic elements' frequency errors go as h^4 (1/16 per halving, measured <= 0.09);
    # 0.25 leaves room for the pre-asymptotic range. Each difference is known to its round-off
    for c in CONDENSATIONS:
        d24, d48 = np.abs(F[4, c] - F[2, c]), np.abs(F[8, c] - F[4, c])
        e24, e48 = B[4, c] + B[2, c], B[8, c] + B[4, c]
        assert np.all(d48 - e48 < 0.25 * (d24 + e24)), (c, d48 / d24)  # the differences shrink
    gaps = [F[e, "cammarata"] - F[e, "none"] for e in n]
    eg = [B[e, "cammarata"] + B[e, "none"] for e in n]
    assert all(np.all(g >= -e) for g, e in zip(gaps, eg)), gaps  # Rayleigh-Ritz
    # the Guyan error ~ w^2 / w_s^2 with w_s^2 of the condensed nodes' elements ~ h^-4: 1/16
    # per halving as well (measured <= 0.04), "together"; and below the mesh error
    assert np.all(gaps[1] - eg[1] < 0.25 * (gaps[0] + eg[0])), gaps
    assert np.all(gaps[2] - eg[2] < 0.25 * (gaps[1] + eg[1])), gaps
    mesh = np.abs(F[8, "none"] - F[4, "none"]) + B[8, "none"] + B[4, "none"]
    assert np.all(gaps[2] - eg[2] < mesh), gaps[2]
