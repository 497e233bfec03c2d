"""The IKP's fast paths against independent references: loop-frame Jacobians from the world
joint Jacobians against pinocchio's ``getFrameJacobian``, the split residual / Jacobian of the
closure rows against the rows written from the module table and against finite differences
(every joint type, free-flyer too), the damped step by Cholesky against the SVD formula and the
pseudo-inverse, and the continuation damping against the closed-form five-bar IK."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from test_kinematics import (
    FD_H,
    LOOPS,
    ROWS,
    assert_same_root,
    bench,
    fd_atol,
    fd_jacobian,
    five_bar_ik,
    fk_floor,
    random_q,
)
from tolerances import EPS, FACTOR, ik_floor, roundoff

from pkm_pin import kinematics as kin
from pkm_pin.errors import OptionError
from pkm_pin.kinematics import damped_step, residuals, solver
from pkm_pin.kinematics.closure import SERIES_SINE, ClosurePlan
from pkm_pin.kinematics.ik_problem import IKProblem
from pkm_pin.robot.loading import load_robot

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def schoenflies():
    return load_robot("schoenflies_3t1r", geometry=False)


@pytest.mark.parametrize("free_flyer", [False, True])
@pytest.mark.parametrize("type", sorted(ROWS))
def test_loop_frame_jacobians_equal_pinocchio(tmp_path, type, free_flyer):
    """[J_v - [p]x J_w; J_w] on the frame's support = getFrameJacobian(LWA) (pinocchio's own)."""
    rob = bench(tmp_path, type, free_flyer)
    frames = [rob.model.getFrameId(f"lj__{s}") for s in "ab"]
    for seed in range(3):
        data_q = random_q(rob.model, seed)
        data = residuals.evaluate(rob, data_q)
        p = np.array([data.oMf[f].translation for f in frames])
        got = residuals._loops_of(rob).jacobians(data, p)
        for k, f in enumerate(frames):
            ref = pin.getFrameJacobian(rob.model, data, f, LWA)
            # the same products in another order: round-off of lever arms x rotations
            np.testing.assert_allclose(got[k], ref, rtol=0, atol=fk_floor(rob, data_q))


def test_loop_frame_jacobians_equal_pinocchio_schoenflies(schoenflies):
    rob = schoenflies
    frames = [rob.model.getFrameId(lj.frame_names[0]) for lj in rob.loops]
    frames += [rob.model.getFrameId(lj.frame_names[1]) for lj in rob.loops]  # A frames, then B
    q = pin.integrate(rob.model, rob.q0, np.full(rob.model.nv, 0.05))
    data = residuals.evaluate(rob, q)
    p = np.array([data.oMf[f].translation for f in frames])
    got = residuals._loops_of(rob).jacobians(data, p)
    ref = np.array([pin.getFrameJacobian(rob.model, data, f, LWA) for f in frames])
    np.testing.assert_allclose(got, ref, rtol=0, atol=fk_floor(rob, q))


def _revolute_reference(Ma, Mb, axis):
    """Rows of a revolute loop joint from the module table, in plain numpy: p_B - p_A and
    u_i . t, t = phi (e_A x e_B) / |e_A x e_B|, phi = atan2(|e_A x e_B|, e_A . e_B)."""
    e = np.asarray(axis, float) / np.linalg.norm(axis)
    n1 = np.cross(e, (1.0, 0.0, 0.0) if abs(e[0]) < 0.9 else (0.0, 1.0, 0.0))
    n1 /= np.linalg.norm(n1)
    n2 = np.cross(e, n1)
    ea, eb = Ma.rotation @ e, Mb.rotation @ e
    x = np.cross(ea, eb)
    s = np.linalg.norm(x)
    t = np.arctan2(s, ea @ eb) * x / s if s > 0 else np.zeros(3)
    return np.r_[Mb.translation - Ma.translation, (Ma.rotation @ n1) @ t, (Ma.rotation @ n2) @ t]


@pytest.mark.parametrize("tilt", [0.0, 1e-9, 0.5 * SERIES_SINE, 2 * SERIES_SINE, 0.3, 2.0, 3.1])
def test_revolute_rows_equal_the_table_and_differences(tilt):
    """Swing rows at tilts across the series switch (|e_A x e_B| = sin(tilt)), against the
    table's formula and a central difference of the reference rows along each frame twist."""
    rng = np.random.default_rng(7)
    axis = np.array([0.3, 0.5, 0.8])
    e = axis / np.linalg.norm(axis)
    Ma = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    perp = np.cross(e, rng.normal(size=3))
    spin = pin.exp3(e * 1.3) @ pin.exp3(perp / np.linalg.norm(perp) * tilt)
    Mb = pin.SE3(Ma.rotation @ spin, rng.normal(size=3))

    class Joint:
        name, type = "lj", "revolute"

    Joint.axis = axis
    plan = ClosurePlan([Joint()])
    # Ja, Jb: identity blocks on separate columns: J = [dr/d(twist A), dr/d(twist B)]
    Ja, Jb = np.zeros((1, 6, 12)), np.zeros((1, 6, 12))
    Ja[0, :, :6], Jb[0, :, 6:] = np.eye(6), np.eye(6)
    args = (Ma.rotation[None], Ma.translation[None], Mb.rotation[None], Mb.translation[None])
    r, state = plan.residual(*args)
    J = plan.jacobian(state, Ja, Jb)
    # round-off: eps per entry of the lever arms (translation rows, <= size), and for the swing
    # rows phi x / |x| with |x| = sin(phi): relative eps / sin(phi), i.e. eps (1 + g) absolute,
    # g = phi / sin(phi) (75 at 3.1 rad)
    g = tilt / np.sin(tilt) if tilt > 0 else 1.0
    size = np.abs(Ma.translation).max() + np.abs(Mb.translation).max()
    tol = FACTOR * EPS * max(1.0 + g, size)
    np.testing.assert_allclose(r, _revolute_reference(Ma, Mb, axis), rtol=0, atol=tol)
    h, fd = FD_H, np.zeros((5, 12))
    for i in range(12):  # LWA twist: translation in world, rotation about the frame origin
        dv = np.zeros(6)
        dv[i % 6] = h
        step = [pin.SE3(pin.exp3(d[3:]), d[:3]) for d in (dv, -dv)]
        moved = [
            (pin.SE3(st.rotation @ Ma.rotation, Ma.translation + st.translation), Mb)
            if i < 6
            else (Ma, pin.SE3(st.rotation @ Mb.rotation, Mb.translation + st.translation))
            for st in step
        ]
        fd[:, i] = (_revolute_reference(*moved[0], axis) - _revolute_reference(*moved[1], axis)) / (
            2 * h
        )
    # central differences: the round-off tol of the rows over h, plus the truncation
    # h^2 |r'''| / 6: the swing rows' derivatives carry 1 / sin(phi), each one more factor
    # ~ g: |r'''| <= g^3 (measured 1.4e-8 at 3.1 rad, where the bound is 2.4e-7)
    np.testing.assert_allclose(J, fd, rtol=0, atol=tol / h + h**2 * g**3 / 6)
    np.testing.assert_allclose(plan.rows(*args, Ja, Jb)[1], J, atol=0, rtol=0)


@pytest.mark.parametrize("free_flyer", [False, True])
@pytest.mark.parametrize("type", sorted(ROWS))
def test_split_evaluation_equals_rows_and_differences(tmp_path, type, free_flyer):
    """The IKP's residual (frame placements only) then Jacobian (joint Jacobians then) equal
    closure_rows on a fully evaluated Data, and the Jacobian equals central differences."""
    rob = bench(tmp_path, type, free_flyer)
    problem = IKProblem(rob, np.zeros(6), None)
    nc = ROWS[type]
    for seed in range(3):
        q = random_q(rob.model, seed)
        r = problem.residual(q)
        problem.residual(random_q(rob.model, 99))  # a rejected trial in between ...
        r = problem.residual(q)  # ... then the kept one: the Jacobian is at the last q
        J = problem.jacobian()
        rc, Jc = residuals.closure_rows(rob, residuals.evaluate(rob, q))
        # residuals: the same rows on the same placements (bitwise); Jacobians: the same rows
        # on joint Jacobians evaluated once more, to their round-off floor
        np.testing.assert_allclose(r[:nc], rc, atol=0, rtol=0)
        np.testing.assert_allclose(J[:nc], Jc, rtol=0, atol=fk_floor(rob, q))
        np.testing.assert_allclose(r[nc:], kin.task_residual(rob, q, np.zeros(6)), atol=0, rtol=0)
        np.testing.assert_allclose(J[nc:], kin.task_jacobian(rob, q), rtol=0, atol=fk_floor(rob, q))
        Jfd = fd_jacobian(lambda x: kin.closure_residual(rob, x), rob.model, q)
        np.testing.assert_allclose(J[:nc], Jfd, rtol=0, atol=fd_atol(rob, q))


def _svd_step(J, r, mu):
    """The SVD formula of the damped step (singular values below 1e-12 s_max dropped)."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    gain = np.where(s > 1e-12 * s[0], s / (s**2 + mu * s[0] ** 2), 0.0)
    return -Vt.T @ (gain * (U.T @ r))


@pytest.mark.parametrize("cond", [1e1, 1e3, 1e4])
def test_cholesky_step_equals_the_svd_step(cond):
    rng = np.random.default_rng(3)
    U = np.linalg.qr(rng.normal(size=(39, 25)))[0]
    V = np.linalg.qr(rng.normal(size=(25, 25)))[0]
    # s_2 / s_1 = 0.53 as on the 3T1R (a gap: the power steps of s_max^2 converge)
    J = U @ np.diag(np.r_[4.0, np.geomspace(2.1, 4.0 / cond, 24)]) @ V.T
    r = rng.normal(size=39)
    step = damped_step.DampedStep(J, r)
    # the Cholesky path: the 1-norm estimate of rcond(J^T J) is within a factor 25 of
    # 1 / cond^2 >= 1e-8, above CHOLESKY_RCOND = 1e-10
    assert step.svd is None
    # J = U S V^T and J^T J formed in floating point: |dA| <= (2 25 + 39) eps |A| (the
    # products' gamma_n), Weyl moves s_max^2 by at most that; syevr adds FACTOR eps |A|
    assert step.smax2 == pytest.approx(16.0, rel=(2 * 25 + 39 + FACTOR) * EPS, abs=0)
    for mu in (1e-4, 1e-8, 1e-14):
        ref = _svd_step(J, r, mu)
        # Cholesky of A = J^T J + lam I: relative error FACTOR eps cond(A) (<= eps cond^2)
        A = J.T @ J + mu * 16.0 * np.eye(25)
        np.testing.assert_allclose(step(mu), ref, rtol=0, atol=roundoff(A) * np.linalg.norm(ref))
    # the next iterate of the same solve: s_max^2 by power steps from the previous vector, a
    # Rayleigh quotient below s_max^2 by <= (s_2 / s_1)^(4 POWER_STEPS) sin^2 of the start
    # vector's angle to the top singular vector (damped_step), plus the round-off above
    J2 = J + 1e-3 * rng.normal(size=J.shape)
    warm = damped_step.DampedStep(J2, r, step.v)
    _, s, Vt = np.linalg.svd(J2)
    sin2 = 1.0 - (Vt[0] @ step.v) ** 2
    rel = (s[1] / s[0]) ** (4 * damped_step.POWER_STEPS) * sin2 + (2 * 25 + 39 + FACTOR) * EPS
    assert warm.smax2 == pytest.approx(s[0] ** 2, rel=rel, abs=0)


def test_rank_deficient_jacobian_takes_the_minimum_norm_svd_step():
    """A null space (a redundant task): the SVD path, the step orthogonal to the null space
    and, undamped, the pseudo-inverse step."""
    rng = np.random.default_rng(4)
    J = rng.normal(size=(20, 6)) @ rng.normal(size=(6, 9))  # rank 6 of 9 columns
    r = rng.normal(size=20)
    step = damped_step.DampedStep(J, r)
    assert step.svd is not None  # J^T J singular: rcond ~ eps, far below CHOLESKY_RCOND
    _, s, Vt = np.linalg.svd(J)
    cond, null, mu = s[0] / s[5], Vt[6:], 1e-14
    dq = step(mu)
    # two SVDs of J: their rank-6 row spaces agree to FACTOR eps cond (gap s_6 to the zeros)
    atol = FACTOR * EPS * cond * np.linalg.norm(dq)
    np.testing.assert_allclose(null @ dq, 0.0, rtol=0, atol=atol)
    # the damping mu s_1^2 changes each kept 1 / s_i by mu (s_1 / s_i)^2 <= mu cond^2 relative,
    # plus the pseudo-inverse's round-off FACTOR eps cond
    ref = -np.linalg.pinv(J, rcond=1e-12) @ r
    atol = (mu * cond**2 + FACTOR * EPS * cond) * np.linalg.norm(ref)
    np.testing.assert_allclose(dq, ref, rtol=0, atol=atol)


@pytest.mark.parametrize("mu0", [solver.MU_START, solver.MU_NEIGHBOUR])
def test_continuation_damping_reaches_the_closed_form(mu0):
    """Five-bar continuation from each converged neighbour with either initial damping: the
    closed-form IK of the same working mode (elbows out)."""
    rob = load_robot(LOOPS / "five_bar.urdf", geometry=False)
    q, its = rob.q0, []
    for x in np.linspace(0.0, 0.12, 7):
        target = np.array([x, 0.35 - 0.3 * x])
        res = kin.solve_ik(rob, target, q0=q, mu0=mu0)
        assert_same_root(rob, res.q, five_bar_ik(target), target)
        q = res.q
        its.append(res.iterations)
    assert max(its) <= 12  # measured <= 4: far from the edge


@pytest.mark.parametrize("mu0", [0.0, -1e-5, float("nan")])
def test_initial_damping_is_checked(mu0):
    rob = load_robot(LOOPS / "five_bar.urdf", geometry=False)
    with pytest.raises(OptionError, match="mu0"):
        kin.solve_ik(rob, np.array([0.0, 0.35]), mu0=mu0)


# ------------------------------------------- double roots: the lengthened step (reach boundary)
# The five-bar's reach boundary on its axis of symmetry: both arms stretched at the target
# (0, Y_FOLD), |target - pivot| = L1 + L2; Newton converges linearly there (a double root).
L1, L2 = 0.2, 0.3
TOL = 1e-12  # solve_ik's default tol
Y_FOLD = float(np.sqrt((L1 + L2) ** 2 - 0.1**2))


def _from_neighbour(rob, target, start=0.05):
    """solve_ik at target from the converged neighbour ``start`` m below it (a map's row)."""
    q = kin.solve_ik(rob, np.array([0.0, Y_FOLD - start])).q
    return kin.solve_ik(rob, target, q0=q, mu0=solver.MU_NEIGHBOUR)


@pytest.mark.parametrize("start", [0.05, 0.01])
@pytest.mark.parametrize("inside", [1e-9, 1e-8, 1e-7, 1e-6, 1e-5])
def test_lengthened_step_keeps_the_working_mode_near_the_fold(start, inside):
    """Just inside the reach the two working modes are 2 elbow angles apart (2.6e-4 rad at
    1e-9 m): the closed-form elbows-out solution, not its mirror (a step of twice Newton's,
    the geometric series' sum, lands on the mirror: measured 3e-4 .. 8e-3 rad off)."""
    rob = load_robot(LOOPS / "five_bar.urdf", geometry=False)
    target = np.array([0.0, Y_FOLD - inside])
    res = _from_neighbour(rob, target, start)
    # simple roots here, conditioned ~ 1 / elbow angle (q_tol 1e-9 .. 5e-12)
    assert_same_root(rob, res.q, five_bar_ik(target), target)


def test_lengthened_step_converges_faster_on_a_double_root(monkeypatch):
    """On the fold itself (a double root, q known to ~ sqrt(tol)): the closed form to the same
    accuracy as plain Newton, in fewer iterations (measured 12 against 19)."""
    rob = load_robot(LOOPS / "five_bar.urdf", geometry=False)
    target = np.array([0.0, Y_FOLD])
    fast = _from_neighbour(rob, target)
    monkeypatch.setattr(solver, "LINEAR_RATIOS", (1.0, 0.0))  # never lengthened
    plain = _from_neighbour(rob, target)
    # |r| ~ dq^2 at a double root: a stretched arm of elbow angle e falls short of its reach
    # L1 + L2 by d = L1 L2 e^2 / (2 (L1 + L2)); both shortfalls are at most the 2-norms of the
    # task and closure residuals (planar: 2 rows each, <= sqrt(2) TOL): d <= 2 sqrt(2) TOL, and
    # the shoulders move by L2 e / (L1 + L2) < e. The closed form's arccos(1 - u) at u ~ FACTOR
    # eps adds sqrt(2 FACTOR eps)
    e_max = np.sqrt(2 * (L1 + L2) * 2 * np.sqrt(2) * TOL / (L1 * L2))
    atol = e_max + np.sqrt(2 * FACTOR * EPS)
    for res in (fast, plain):
        # the solver's stopping test (the polishing step is kept only if it lowers |r|)
        assert res.closure_residual <= TOL and res.task_residual <= TOL
        np.testing.assert_allclose(res.q, five_bar_ik(target), rtol=0, atol=atol)
    # plain Newton quarters |r| per step: ~18 steps over the 11 decades from the neighbour's
    # 5e-2 to TOL; a lengthened step (u -> 0.1 u, |r| x 0.01) and a plain one gain 2.6 decades in
    # 2 iterations against 1.2: ~7 fewer. The |r|^2 ratios (1/16) sit well inside LINEAR_RATIOS
    # (0.04, 0.1) and far above round-off: the counts do not depend on the BLAS kernel
    assert fast.iterations <= plain.iterations - 5


def test_no_polishing_step_at_round_off(monkeypatch):
    """A start already closed to round-off returns at once (no polishing step, no Jacobian);
    one just within tol still takes its polishing step and ends at round-off."""
    rob = load_robot(LOOPS / "five_bar.urdf", geometry=False)
    target = np.array([0.03, 0.35 - 0.3 * 0.03])
    exact = five_bar_ik(target)
    calls = []
    jacobian = IKProblem.jacobian
    monkeypatch.setattr(IKProblem, "jacobian", lambda self: calls.append(1) or jacobian(self))
    res = kin.solve_ik(rob, target, q0=exact)
    # the early return is decided by |r| <= ROUND_OFF: a case far from that edge (measured
    # 1.1e-16), and the returned residual is the start's
    assert max(res.closure_residual, res.task_residual) <= 0.25 * solver.ROUND_OFF
    assert res.iterations == 0 and not calls
    near_q = exact + 1e-13  # residual ~ 1e-13: within tol, far above ROUND_OFF
    r0 = max(
        np.abs(kin.closure_residual(rob, near_q)).max(),
        np.abs(kin.task_residual(rob, near_q, target)).max(),
    )
    assert 10 * solver.ROUND_OFF <= r0 <= 0.5 * TOL
    near = kin.solve_ik(rob, target, q0=near_q)
    assert near.iterations == 1 and len(calls) == 1  # one polishing step, kept or not: returned
    assert max(near.closure_residual, near.task_residual) <= ik_floor(rob, near.q)


@pytest.mark.parametrize("cond", [1e3, 1e7])
def test_chord_step_equals_the_svd_step_of_its_residual(cond):
    """The polishing step on the last Jacobian (Cholesky path at cond 1e3, SVD path at 1e7):
    the SVD formula for the new residual."""
    rng = np.random.default_rng(5)
    U = np.linalg.qr(rng.normal(size=(39, 25)))[0]
    V = np.linalg.qr(rng.normal(size=(25, 25)))[0]
    J = U @ np.diag(np.r_[4.0, np.geomspace(2.1, 4.0 / cond, 24)]) @ V.T
    step = damped_step.DampedStep(J, rng.normal(size=39))
    # rcond(J^T J) ~ 1e-6 or 1e-14 (within a factor 25): decades from CHOLESKY_RCOND = 1e-10
    assert (step.svd is None) == (cond < 1e5)
    r2 = rng.normal(size=39)
    chord = step.with_residual(r2)
    for mu in (1e-4, 1e-10):
        ref = _svd_step(J, r2, mu)
        # Cholesky of J^T J + lam I: FACTOR eps cond(A); the SVD path: FACTOR eps cond(J)
        A = J.T @ J + mu * 16.0 * np.eye(25)
        rel = roundoff(A) if step.svd is None else FACTOR * EPS * cond
        np.testing.assert_allclose(chord(mu), ref, rtol=0, atol=rel * np.linalg.norm(ref))
