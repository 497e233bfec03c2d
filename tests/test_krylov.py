"""The block shift-invert Krylov eigensolver (pkm_pin.linalg.krylov) against closed forms,
the dense LAPACK solve and ARPACK, and its fallbacks.

Tolerances follow from the solver's stopping rule, not from a run: it stops when every wanted
Ritz pair has ``|S phi - mu phi|_M <= KRYLOV_TOL mu`` (S = (K + sigma M)^-1 M), which bounds
the relative error of each eigenvalue by KRYLOV_TOL (Kato-Temple gives the square of it over
the relative gap; the first-order bound is used) and the angle of each shape with its exact
one by KRYLOV_TOL / gap (Davis-Kahan), so ``1 - MAC <= (KRYLOV_TOL / gap)^2 / 2`` (5e-15 at a
relative gap of 1e-3). The dense references (dsygvx) carry their own round-off,
``eig_roundoff`` of tests/tolerances.py, far below KRYLOV_TOL on these models.
"""

import numpy as np
import pytest
import scipy.sparse as sp

import pkm_pin as pp
from pkm_pin.analysis import modal
from pkm_pin.linalg import krylov
from pkm_pin.linalg.decisions import dense
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.sweep.workspace import home_target

#: the solver's relative residual at convergence: the bound of every eigenvalue check here
TOL = krylov.KRYLOV_TOL


def spring_chain(n, k=2.0e5, m=1.5, free=True):
    """n equal masses joined by n - 1 equal springs (free-free), or also tied to the ground
    at one end (fixed-free): tridiagonal sparse K, diagonal M."""
    main = np.full(n, 2 * k)
    main[-1] = k
    main[0] = k if free else 2 * k
    K = sp.diags([main, np.full(n - 1, -k), np.full(n - 1, -k)], [0, 1, -1], format="csc")
    return K, sp.identity(n, format="csc") * m


def chain_eigenvalues(n, k=2.0e5, m=1.5, free=True):
    j = np.arange(n)
    if free:  # free-free: 4 k/m sin^2(j pi / 2n), j = 0 .. n-1 (j = 0: the rigid motion)
        return 4 * k / m * np.sin(j * np.pi / (2 * n)) ** 2
    # fixed-free: 4 k/m sin^2((2j+1) pi / (2(2n+1)))
    return 4 * k / m * np.sin((2 * j + 1) * np.pi / (2 * (2 * n + 1))) ** 2


def sigma_of(K, M):
    return modal.SHIFT_RTOL * float(np.max(K.diagonal() / M.diagonal()))


@pytest.mark.parametrize("free", [True, False])
def test_spring_chain_closed_form(free):
    """Eigenvalues of a 300-mass chain against the closed form; the free chain's rigid motion
    comes out as a zero eigenvalue (K singular: the shift keeps A definite)."""
    K, M = spring_chain(300, free=free)
    lam, V = krylov.block_krylov_pairs(K, M, 6, sigma_of(K, M))
    ref = chain_eigenvalues(300, free=free)[:6]
    scale = ref[1]
    assert np.max(np.abs(lam - ref)) <= TOL * scale  # the zero mode to the scale of the first
    # Cholesky QR of the final shapes: M-orthonormal to round-off of a 6x6 Gram matrix (cond ~1)
    np.testing.assert_allclose(V.T @ (M @ V), np.eye(6), rtol=0, atol=1e-12)
    # |K phi - lam M phi| / |K phi| <= |r| / (mu lam) ~ TOL (lam_6 / lam_1): < 100 TOL here
    res = np.linalg.norm(K @ V - (M @ V) * lam, axis=0) / np.linalg.norm(K @ V + 1e-300, axis=0)
    assert np.all(res[1 if free else 0 :] < 100 * TOL)


@pytest.fixture(scope="module")
def models():
    """Sparse models (the 3T1R at home and two poses of its map, Talos) and a dense one (UR5)."""
    r = pp.load_robot("schoenflies_3t1r", geometry=False)
    lay = pp.build_layout(r, resolve_spec(r))
    out = {f"3t1r {p}": pp.build_model(lay, q) for p, q in r.poses.items()}
    out["3t1r none"] = pp.build_model(lay, condensation="none")
    ur5 = pp.load_robot("ur5")
    out["ur5"] = pp.build_model(pp.build_layout(ur5, pp.default_spec(ur5)), np.full(6, 0.4))
    return out


@pytest.mark.parametrize("k", [3, 10])
def test_against_dense_lapack(models, k):
    """Same eigenvalues as dsygvx on dense copies (KRYLOV_TOL relative), the same shapes (MAC
    to 1e-10 for modes separated by a relative gap > 1e-3: the bound is 5e-15), M-orthonormal,
    K-residuals 10x below the default of ``Modes.check`` (1e-8)."""
    for name, m in models.items():
        K, M = m.K, m.M
        s = sigma_of(K, M)
        lam, V = krylov.block_krylov_pairs(K, M, k, s)
        ref, Vr, _ = modal._dense_pairs(dense(K), dense(M), k, s)
        assert np.max(np.abs(lam - ref) / ref) < TOL, name
        Md = dense(M)
        # the final Cholesky QR: orthonormal to ~ eps cond(V^T M V) (~1): 1e-10 is a loose bound
        np.testing.assert_allclose(V.T @ Md @ V, np.eye(k), rtol=0, atol=1e-10, err_msg=name)
        gap = np.minimum(np.diff(ref, prepend=-np.inf), np.diff(ref, append=np.inf)) / ref
        mac = np.abs(np.sum(Vr * (Md @ V), axis=0))
        assert np.all(1 - mac[gap > 1e-3] < 1e-10), name
        Kd = dense(K)
        res = np.linalg.norm(Kd @ V - Md @ V * lam, axis=0) / np.linalg.norm(Kd @ V, axis=0)
        assert res.max() < 1e-9, name


def test_repeated_frequencies_span_the_same_subspace():
    """The Delta's symmetric pairs: the solver's cluster spans the dense solve's subspace."""
    r = pp.load_robot("delta", geometry=False)
    m = pp.build_model(pp.build_layout(r, resolve_spec(r)), condensation="none")
    K, M = sp.csc_matrix(m.K), sp.csc_matrix(m.M)
    s = sigma_of(K, M)
    lam, V = krylov.block_krylov_pairs(K, M, 6, s)
    ref, Vr, _ = modal._dense_pairs(dense(K), dense(M), 6, s)
    assert np.max(np.abs(lam - ref) / ref) < TOL
    pairs = np.flatnonzero(np.diff(ref) / ref[1:] < 1e-6)
    assert pairs.size, "the Delta at home should have repeated frequencies"
    # the M-projection of the reference shapes on the solver's: singular values 1 (same span)
    cos = np.linalg.svd(V.T @ dense(M) @ Vr, compute_uv=False)
    assert np.min(cos) > 1 - 1e-10  # cos of the largest angle: 1 - (TOL / gap)^2 / 2


def test_same_matrices_same_modes_bitwise(models):
    m = models["3t1r home"]
    a = krylov.block_krylov_pairs(m.K, m.M, 3, sigma_of(m.K, m.M))
    b = krylov.block_krylov_pairs(m.K.copy(), m.M.copy(), 3, sigma_of(m.K, m.M))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_superlu_path_agrees_with_banded(models, monkeypatch):
    """Two factorisations, the same modes: both runs meet the stopping rule, so they agree to
    2 KRYLOV_TOL (the dense solve and ARPACK differ from each other by ~2e-11 here)."""
    m = models["3t1r home"]
    s = sigma_of(m.K, m.M)
    banded = krylov.block_krylov_pairs(m.K, m.M, 3, s)
    monkeypatch.setattr(krylov, "BANDED_LIMIT", -1)
    lu = krylov.block_krylov_pairs(m.K, m.M, 3, s)
    assert np.max(np.abs(lu[0] - banded[0]) / banded[0]) < 2 * TOL


def test_not_positive_definite_is_reported():
    K, M = spring_chain(100, free=False)
    K = K - 3 * chain_eigenvalues(100, free=False)[0] * M  # one negative eigenvalue
    with pytest.raises(np.linalg.LinAlgError):
        krylov.block_krylov_pairs(K.tocsc(), M, 3, 1e-3)


def test_modes_fall_back_on_arpack(models, monkeypatch):
    """No convergence (one cycle allowed) or an indefinite K + sigma M: compute_modes takes
    ARPACK and gets the same frequencies; a basis as large as the model too."""
    m = models["3t1r home"]
    ref = pp.compute_modes(m, 3).frequencies_hz
    calls = []
    arpack = modal._arpack_pairs
    monkeypatch.setattr(modal, "_arpack_pairs", lambda *a: calls.append(1) or arpack(*a))
    monkeypatch.setattr(krylov, "KRYLOV_MAXIT", 1)
    f = pp.compute_modes(m, 3).frequencies_hz
    # ARPACK's eigsh converges to machine precision (tol=0), ours to TOL: < 2 TOL
    assert calls and np.max(np.abs(f - ref) / ref) < 2 * TOL
    K, M = spring_chain(40, free=False)
    w, _, used, _ = modal.lowest_eigenpairs(K, M, 36, "sparse")  # basis 74 > 40 coordinates
    assert len(calls) == 2 and used == "sparse"
    np.testing.assert_allclose(w, chain_eigenvalues(40, free=False)[:36], rtol=TOL, atol=0)


def test_shape_signs_break_ties_by_position():
    """Mirror-equal components tie: the first decides, whatever round-off says is larger."""
    from pkm_pin.linalg.decisions import shape_signs

    flat = np.array([[0.3, -0.5, 0.5 * (1 - 1e-12)], [0.3, 0.5 * (1 - 1e-12), -0.5], [0, 0, 0]])
    np.testing.assert_array_equal(shape_signs(flat), [-1.0, 1.0, 1.0])
    np.testing.assert_array_equal(shape_signs(-flat[:2]), [1.0, -1.0])
    np.testing.assert_array_equal(shape_signs(np.array([[0.1, -0.2, 0.19]])), [-1.0])


def test_dense_and_krylov_modes_have_the_same_signs():
    """The same modes from two solvers (round-off apart) come out with the same sign on the
    3T1R, whose mirrored legs give shapes with equal components."""
    r = pp.load_robot("schoenflies_3t1r", geometry=False)
    lay = pp.build_layout(r, resolve_spec(r))
    for q in r.poses.values():
        m = pp.build_model(lay, q)
        a = pp.compute_modes(m, 6, solver="dense")
        b = pp.compute_modes(m, 6, solver="sparse")
        scale = np.abs(a.nodal).max(axis=(1, 2))
        err = np.abs(a.nodal - b.nodal).max(axis=(1, 2)) / scale
        # the shapes of two solvers agree to TOL / gap (relative gaps >= 1e-4 on these poses):
        # 1e-6; a sign flip would give an error of 2
        assert err.max() < 1e-6, err


def test_a_start_from_a_neighbouring_pose_converges_to_the_same_pairs_in_fewer_solves(
    monkeypatch,
):
    """The 3T1R at two poses 2 mm apart (a map's neighbours at a fine step): started from the
    first pose's shapes, the second's 3 lowest pairs are those of a cold start to the solver's
    tolerance, after one cycle (``depth`` = 2 solves) fewer; a start of the wrong size is
    ignored (another pose's coordinates).

    A solve count is a discrete outcome of a residual test: the case is chosen far from its
    edge. Measured under the Haswell, SandyBridge and Nehalem kernels: the warm start's residual
    ratio (residual / threshold) is 0.10-0.11 at the cycle it stops and ~600 one cycle before
    (a 9x margin; each cycle divides it by ~5000); the cold start's 0.05 and ~135. At 2 cm the
    warm start stopped at a ratio 0.98-1.06: one more cycle on some kernels."""
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    lay = pp.build_layout(robot, resolve_spec(robot))
    t = home_target(robot)
    a = pp.build_model(lay, pp.solve_ik(robot, t).q)
    t[0] += 0.002
    b = pp.build_model(lay, pp.solve_ik(robot, t).q)
    assert a.n_dofs == b.n_dofs and a.layout.n_raw > 400  # the sparse path
    va = pp.compute_modes(a, 3).vectors
    counts = []
    real = krylov.factorise

    def counting(K, M, sigma):
        solve, n = real(K, M, sigma), [0]
        counts.append(n)

        def counted(x):
            n[0] += 1
            return solve(x)

        return counted

    monkeypatch.setattr(krylov, "factorise", counting)
    cold = pp.compute_modes(b, 3)
    warm = pp.compute_modes(b, 3, start=va)
    other = pp.compute_modes(b, 3, start=va[:-1])  # wrong size: a cold start
    assert warm.solver == cold.solver == "sparse"
    # both meet the stopping rule: eigenvalues within 2 TOL, frequencies within TOL
    np.testing.assert_allclose(warm.frequencies_hz, cold.frequencies_hz, rtol=TOL, atol=0)
    overlap = np.abs(np.sum(warm.vectors * (b.M @ cold.vectors), axis=0))
    np.testing.assert_allclose(overlap, 1.0, rtol=0, atol=1e-9)  # 1 - (TOL / gap)^2 / 2
    assert counts[1][0] == counts[0][0] - 2  # one cycle of depth 2 fewer
    assert counts[2][0] == counts[0][0]
    assert np.array_equal(other.frequencies_hz, cold.frequencies_hz)


@pytest.mark.parametrize("k", [3, 6])
def test_a_start_on_the_exact_modes_still_converges(k):
    """A start that spans the wanted invariant subspace to the last bit (two identical poses
    in a row) converges: a seeded column stays in the start block, and Krylov columns that
    the basis already holds (round-off once projected) are dropped, not normalised."""
    import scipy.linalg as sla

    K, M = spring_chain(300, free=False)
    V = sla.eigh(K.toarray(), M.toarray())[1]
    lam, _ = krylov.block_krylov_pairs(K, M, k, sigma_of(K, M), start=V[:, :k])
    ref = chain_eigenvalues(300, free=False)[:k]
    assert np.max(np.abs(lam - ref)) <= TOL * ref[1]
