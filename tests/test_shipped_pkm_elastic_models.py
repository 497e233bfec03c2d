"""Elastic models of the shipped parallel machines (urdf/), through the package.

Symmetry is the strongest check available without a reference code: the elastic model of a
machine with an n-fold axis (n >= 3) must have exactly degenerate pairs (the 2-D
representation E: x/y-type modes), one with mirror planes only (C2v) simple modes, each
symmetric or antisymmetric about each mirror. Any asymmetric inertia, section orientation or
dependence on the spanning tree / loop cut breaks that at round-off level.

- ``delta`` (C3) and the non-shipped 4-fold variant ``schoenflies_3t1r_pinwheel`` (C4, written
  by ``urdf/make_pkms.py --variants``): the x/y-type modes, identified by the tcp motion (no z,
  no rz), come in consecutive pairs equal to round-off (:data:`PAIR_RTOL`), whose tcp motions
  span a plane invariant under the symmetry rotation; both condensations.
- The pinwheel is singular on its central axis (tests/test_shipped_pkm_geometry.py): locked, its
  elastic model has exactly one zero mode at home, the kinematic screw about the axis.
- The shipped ``schoenflies_3t1r`` (legs 2 and 4 mirrored, C2v): no zero mode, simple modes,
  each symmetric or antisymmetric about both diagonal planes.
- ``cammarata`` (static condensation: a Rayleigh-Ritz reduction) never lowers a frequency of
  ``none``; both give the same static deflection; the tcp compliance is symmetric (Maxwell)
  and positive definite; elements 2, 4, 8 converge, the two condensations together.
"""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pkm_pin as pp
from pkm_pin.kinematics.residuals import closure_jacobian
from pkm_pin.kinematics.solver import actuated_indices
from pkm_pin.spec.resolve import resolve_spec

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
CONDENSATIONS = ("none", "cammarata")
N_MODES = 12
# consecutive frequencies of a degenerate pair, relative. Measured (both condensations):
# delta <= 9.0e-14; pinwheel 2.3e-11 on its lowest pair (1, 2), <= 6.6e-13 on the others.
# validation/report/cammarata_case_study.md says the pinwheel's pairs are equal to 1e-11:
# not reached by its lowest pair (2.3e-11).
PAIR_RTOL = {3: 5e-13, 4: 1e-10}  # by n-fold axis: delta (C3), pinwheel (C4)
PLANE_RTOL = 2e-9  # tcp plane of a pair invariant under the rotation (measured <= 3.6e-10)
STATIC_RTOL = 3e-11  # cammarata vs none statics; the report: 1.2e-11 (measured 1.17e-11)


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
    spec = resolve_spec(r)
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
    md.check(1e-8)
    return md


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


def xy_pairs(md, n_fold):
    """Indices of the x/y-type modes (tcp moves, without z and rz), checked to come in
    consecutive pairs of equal frequency spanning a tcp plane invariant under Rz(2 pi / n)."""
    f, S = md.frequencies_hz, md.frame_shape("tcp")
    big = np.linalg.norm(S, axis=1).max()
    E = [
        k
        for k in range(md.count)
        if np.linalg.norm(S[k]) > 1e-6 * big
        and np.linalg.norm(S[k, [2, 5]]) < 1e-6 * np.linalg.norm(S[k])
    ]
    if E and E[-1] == md.count - 1 and len(E) % 2:  # the partner of the last one is mode count + 1
        E = E[:-1]
    assert len(E) % 2 == 0, (E, f)
    pairs = list(zip(E[::2], E[1::2]))
    for a, b in pairs:
        assert b == a + 1, (a, b, f)
        assert abs(f[b] - f[a]) <= PAIR_RTOL[n_fold] * f[a], (a, f[a], f[b], (f[b] - f[a]) / f[a])
        Q, _ = np.linalg.qr(S[[a, b]].T)
        for k in (a, b):
            g = rot(2 * np.pi / n_fold) @ S[k]
            assert np.linalg.norm(g - Q @ (Q.T @ g)) < PLANE_RTOL * np.linalg.norm(S[k]), (k, f[k])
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
    md = modes("delta", condensation)
    pairs = xy_pairs(md, 3)
    assert len(pairs) >= 3 and pairs[0] == (0, 1), (
        pairs
    )  # the lowest two modes: the platform in x/y


@pytest.mark.parametrize("condensation", CONDENSATIONS)
def test_mirrored_schoenflies_modes_are_simple_and_c2v_symmetric(condensation):
    """C2v has 1-D representations only: no degenerate pairs, each mode's tcp motion symmetric
    or antisymmetric about both diagonal planes x = y and x = -y."""
    md = modes("schoenflies_3t1r", condensation)
    f, S = md.frequencies_hz, md.frame_shape("tcp")
    assert np.all(np.diff(f) > 1e-3 * f[1:]), f
    big = np.abs(S).max()
    for Mi in (mirror([1, -1]), mirror([1, 1])):
        for k in range(md.count):
            g = Mi @ S[k]
            assert min(np.abs(g - S[k]).max(), np.abs(g + S[k]).max()) < 1e-9 * big, (k, f[k], S[k])
    print(
        f"\nschoenflies_3t1r ({condensation}) home, Hz:",
        np.array2string(f, precision=4, max_line_width=200),
    )


@pytest.mark.parametrize("condensation", CONDENSATIONS)
def test_pinwheel_has_the_pairs_of_c4_and_one_zero_mode(pinwheel_urdf, condensation):
    md = modes(pinwheel_urdf, condensation)
    f, S = md.frequencies_hz, md.frame_shape("tcp")
    pairs = xy_pairs(md, 4)
    assert len(pairs) >= 2 and pairs[0] == (1, 2), (pairs, f)
    # the zero mode is the locked mechanism's screw about the central axis (kinematics)
    assert md.n_zero == 1 and f[0] == 0.0 and f[1] > 1.0, f
    r = robot(pinwheel_urdf)
    q = r.poses["home"]
    J = closure_jacobian(r, q)
    passive = np.setdiff1d(np.arange(r.model.nv), actuated_indices(r)[1])
    _, s, Vt = np.linalg.svd(J[:, passive])
    assert s[-1] < 1e-12 * s[0] and s[-2] > 1e-4 * s[0], s[-3:]
    v = np.zeros(r.model.nv)
    v[passive] = Vt[-1]
    data = r.model.createData()
    pin.computeJointJacobians(r.model, data, q)
    pin.updateFramePlacements(r.model, data)
    tw = pin.getFrameJacobian(r.model, data, r.model.getFrameId("tcp"), pin.LOCAL_WORLD_ALIGNED) @ v
    z = S[0] / S[0, 5]
    assert np.abs(z[[0, 1, 3, 4]]).max() < 3e-11, z  # measured 6.6e-12
    # pitch of the screw (measured 3.6e-13 from the kinematics)
    assert z[2] == pytest.approx(tw[2] / tw[5], rel=2e-12), (z[2], tw[2] / tw[5])
    print(
        f"\npinwheel ({condensation}) home, Hz:",
        np.array2string(f, precision=4, max_line_width=200),
        f"zero mode: screw of pitch {z[2]:.5f} m/rad",
    )


# ---------------------------------------------------------------------- condensation and statics
@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta", "pinwheel"])
def test_cammarata_frequencies_bound_none_from_above(name, pinwheel_urdf):
    name = pinwheel_urdf if name == "pinwheel" else name
    f0, f1 = modes(name, "none").frequencies_hz, modes(name, "cammarata").frequencies_hz
    assert np.all(f1 >= f0), f1 - f0
    assert np.all(f1 - f0 <= 1e-4 * np.maximum(f0, 1.0)), (f1 - f0) / f0  # and close to it


@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta"])
def test_both_condensations_give_the_same_static_deflection(name):
    load = [("tcp", [1000.0, 0, 0, 0, 0, 0])]
    d0, d1 = (pp.static_deflection(model(name, c), load).displacement("tcp") for c in CONDENSATIONS)
    assert np.linalg.norm(d1 - d0) <= STATIC_RTOL * np.linalg.norm(d0), (d0, d1)
    assert d0[0] > 0  # it gives way along the force


@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta"])
@pytest.mark.parametrize("condensation", CONDENSATIONS)
def test_platform_compliance_is_symmetric_positive_definite(name, condensation):
    m = model(name, condensation)
    C = pp.cartesian_compliance(m, "tcp")
    assert C.shape == (6, 6) and np.array_equal(C, C.T)
    w = np.linalg.eigvalsh(C)
    assert w[0] > 1e-9 * w[-1], w
    # Maxwell-Betti: the columns from six unit loads form a symmetric matrix before symmetrising
    D = np.column_stack(
        [pp.static_deflection(m, [("tcp", e)]).displacement("tcp") for e in np.eye(6)]
    )
    assert np.abs(D - D.T).max() <= 1e-12 * np.abs(D).max()  # measured 1.8e-15
    np.testing.assert_allclose(C, D, rtol=0, atol=1e-12 * np.abs(D).max())
    C0 = pp.cartesian_compliance(model(name, "none"), "tcp")
    # condensation is exact in statics (measured 9.9e-12 schoenflies_3t1r, 1.1e-14 delta)
    np.testing.assert_allclose(C, C0, rtol=0, atol=STATIC_RTOL * np.abs(C0).max())


# ------------------------------------------------------------------------------------ convergence
@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta"])
def test_convergence_with_elements_both_condensations_together(name):
    n = (2, 4, 8)
    F = {(e, c): modes(name, c, "home", e).frequencies_hz for e in n for c in CONDENSATIONS}
    lines = [
        f"{name}: lowest {N_MODES} frequencies (Hz) with 2, 4, 8 elements per flexible link",
        "mode " + " ".join(f"{f'{c[:4]} {e}':>13s}" for e in n for c in CONDENSATIONS),
    ]
    for k in range(N_MODES):
        lines.append(f"{k:4d} " + " ".join(f"{F[e, c][k]:13.6f}" for e in n for c in CONDENSATIONS))
    print("\n" + "\n".join(lines))
    for c in CONDENSATIONS:
        d24, d48 = np.abs(F[4, c] - F[2, c]), np.abs(F[8, c] - F[4, c])
        assert np.all(d48 < 0.25 * d24), (c, d48 / d24)  # the differences shrink
    gaps = [F[e, "cammarata"] - F[e, "none"] for e in n]
    assert all(np.all(g >= 0) for g in gaps), gaps
    assert np.all(gaps[1] < 0.25 * gaps[0]) and np.all(gaps[2] < 0.25 * gaps[1]), gaps  # together
    assert np.all(gaps[2] < np.abs(F[8, "none"] - F[4, "none"])), gaps[2]  # below the mesh error
