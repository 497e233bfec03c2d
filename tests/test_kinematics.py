"""Tests of pkm_pin.kinematics: closure residuals, Jacobians, IK/DK, continuation, mobility."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fourbar import fourbar_urdf
from tolerances import EPS, FACTOR, ik_floor

from pkm_pin import kinematics as kin
from pkm_pin.errors import KinematicsError, OptionError, PkmPinError, UrdfError
from pkm_pin.kinematics import residuals
from pkm_pin.kinematics.task import Task
from pkm_pin.robot.loading import load_robot
from pkm_pin.robot.loops import LoopJoint, add_loop_frames

LOOPS = Path(__file__).resolve().parent / "data" / "loops"
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: central-difference step of :func:`fd_jacobian` (rad or m)
FD_H = 1e-6


def size(rob, q) -> float:
    """The robot's size at q (m): the largest distance of one of its frames from the origin."""
    data = rob.model.createData()
    pin.framesForwardKinematics(rob.model, data, np.asarray(q, float))
    return max(float(np.linalg.norm(M.translation)) for M in data.oMf)


def fk_floor(rob, q) -> float:
    """Round-off (max abs, m or rad) of evaluating a closure or task residual, a placement or a
    Jacobian entry at a given q: FACTOR eps max(1 rad, size); a placement is a product of a few
    joint transforms, each rounding to ~eps of the lever arms (<= size).

    The residuals of IK and DK solutions are bounded by ``tolerances.ik_floor`` instead: the
    solver stops below tol = 1e-12, then takes one polishing step (unless already at its
    ROUND_OFF = 1e-15), and a Newton step from |r| <= 1e-12 leaves O(|r|^2) plus the round-off
    of the residual and of the update q + dq. (Asserting <= 1e-12 would only repeat the
    solver's own stopping test.)
    """
    return FACTOR * EPS * max(1.0, size(rob, q))


def fd_atol(rob, q) -> float:
    """Error bound of :func:`fd_jacobian` at q: the round-off floor of the two residuals over h,
    plus the truncation h^2 |f'''| / 6, |f'''| <= max(1, size) (lever arms times unit rotation
    rates; the angle rows are O(1))."""
    return fk_floor(rob, q) / FD_H + FD_H**2 * max(1.0, size(rob, q)) / 6


def q_tol(J, r) -> float:
    """Distance bound (max abs, rad or m) between two configurations that solve the equations
    with Jacobian J (rows, n; full column rank) to within r (max abs) per row: to first order
    |J dq|_2 <= 2 sqrt(rows) r, so |dq| <= 2 sqrt(rows) r / s_min(J)."""
    s = np.linalg.svd(J, compute_uv=False)
    return 2.0 * np.sqrt(J.shape[0]) * r / s[J.shape[1] - 1]


def assert_same_root(rob, q, q_ref, target=None, task=None, cols=None):
    """q and q_ref solve the same closure (and task) equations for the columns ``cols`` (default
    all), both to the IKP's round-off floor (``ik_floor``; q_ref, a closed form or the point a
    residual was built at, is checked to it): they are within :func:`q_tol` of each other."""
    r = ik_floor(rob, q_ref)
    assert np.abs(kin.closure_residual(rob, q_ref)).max(initial=0.0) <= r
    J = kin.closure_jacobian(rob, q_ref)
    if target is not None:
        assert np.abs(kin.task_residual(rob, q_ref, target, task=task)).max() <= r
        J = np.vstack([J, kin.task_jacobian(rob, q_ref, task=task)])
    J = J if cols is None else J[:, cols]
    dq = pin.difference(rob.model, q_ref, q)
    np.testing.assert_allclose(dq, 0.0, rtol=0, atol=q_tol(J, r))


def passive(rob) -> np.ndarray:
    """v indices of the joints that DK solves for (the actuated ones are held)."""
    return np.setdiff1d(np.arange(rob.model.nv), kin.actuated_indices(rob)[1])


def dk_task_atol(rob, q_ik) -> float:
    """Task residual bound at the DK solution for the IK's actuated values: the IK's floor plus
    the task Jacobian times the passive joints' distance (:func:`q_tol` of the closure)."""
    cols, r = passive(rob), ik_floor(rob, q_ik)
    Jt = kin.task_jacobian(rob, q_ik)[:, cols]
    return r + np.linalg.norm(Jt, 2) * q_tol(kin.closure_jacobian(rob, q_ik)[:, cols], r)


def assert_mobility(rob, q, expected, tol=1e-9):
    """kin.mobility(rob, q) == expected, decided far from its rank threshold tol max(1, s_max):
    the kept singular values of the closure Jacobian >= 1e3 times it, the dropped ones (the
    round-off zeros of redundant rows, ~ eps s_max) <= 1e-3 times it."""
    assert kin.mobility(rob, q, tol=tol) == expected
    J = kin.closure_jacobian(rob, q)
    if J.shape[0]:
        s = np.linalg.svd(J, compute_uv=False)
        rank, th = rob.model.nv - expected, tol * max(1.0, s[0])
        assert s[:rank].min(initial=np.inf) >= 1e3 * th, s
        assert s[rank:].max(initial=0.0) <= 1e-3 * th, s


def twist_atol(rob, q) -> float:
    """Round-off of a structurally zero row of platform_twist_basis: the SVD of T = J_frame N
    (N the closure Jacobian's null space) is backward stable, so such a row of its orthonormal
    columns gets at most ~ FACTOR eps cond(T)."""
    data = residuals.evaluate(rob, q)
    N = np.linalg.svd(kin.closure_jacobian(rob, q))[2][rob.model.nv - kin.mobility(rob, q) :].T
    J6 = pin.getFrameJacobian(rob.model, data, rob.model.getFrameId(rob.task.frame), LWA)
    s = np.linalg.svd(J6 @ N, compute_uv=False)
    return FACTOR * EPS * s[0] / s[-1]


L1, L2, PIVOTS = 0.2, 0.3, (np.array([-0.1, 0.0]), np.array([0.1, 0.0]))


@pytest.fixture(scope="module")
def five_bar():
    return load_robot(LOOPS / "five_bar.urdf", geometry=False)


@pytest.fixture(scope="module")
def four_bar():
    return load_robot(LOOPS / "four_bar.urdf", geometry=False)


def five_bar_ik(target):
    """Closed-form IK, elbows out: q = [left_base left_elbow right_base right_elbow] (rad)."""
    q = []
    for pivot, mode in zip(PIVOTS, (-1.0, 1.0)):
        d = target - pivot
        elbow = mode * np.arccos((d @ d - L1**2 - L2**2) / (2 * L1 * L2))
        q += [
            np.arctan2(d[1], d[0]) - np.arctan2(L2 * np.sin(elbow), L1 + L2 * np.cos(elbow)),
            elbow,
        ]
    return np.array(q)


# ---------------------------------------------------------------- a spatial test bench

SPATIAL = """<?xml version="1.0"?>
<robot name="bench" xmlns:pkm="urn:pkm_pin">
  <link name="base"/><link name="a1"/><link name="a2"/><link name="a3"/>
  <link name="b1"/><link name="b2"/><link name="b3"/><link name="tool"/>
  <joint name="ja1" type="revolute"><parent link="base"/><child link="a1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="ja2" type="continuous"><parent link="a1"/><child link="a2"/>
    <origin xyz="0.2 0 0" rpy="0.1 0.2 0.3"/><axis xyz="0 1 1"/></joint>
  <joint name="ja3" type="prismatic"><parent link="a2"/><child link="a3"/>
    <origin xyz="0.2 0 0"/><axis xyz="1 0 0"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jb1" type="revolute"><parent link="base"/><child link="b1"/>
    <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jb2" type="revolute"><parent link="b1"/><child link="b2"/>
    <origin xyz="0 0.2 0" rpy="0 0.3 0"/><axis xyz="1 1 0"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jb3" type="revolute"><parent link="b2"/><child link="b3"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tool_fix" type="fixed"><parent link="a3"/><child link="tool"/>
    <origin xyz="0.05 0.02 0.03" rpy="0.4 -0.3 0.2"/></joint>
  <pkm:loop_joint name="lj" type="{type}">
    <pkm:link_a link="a3"><origin xyz="0.1 0.05 0" rpy="0.3 -0.2 0.5"/></pkm:link_a>
    <pkm:link_b link="b3"><origin xyz="0 0.1 0.05" rpy="-0.4 0.1 0.2"/></pkm:link_b>{axes}
  </pkm:loop_joint>
  <pkm:task frame="tool" dofs="x y z rx ry rz"/>
</robot>
"""
AXES = {
    "revolute": '<axis xyz="0.3 0.5 0.8"/>',
    "prismatic": '<axis xyz="-0.2 0.9 0.4"/>',
    "spherical": "",
    "fixed": "",
    "universal": '<axis xyz="1 0 0"/><axis xyz="0 1 0.2"/>',
}
ROWS = {"revolute": 5, "prismatic": 5, "spherical": 3, "universal": 4, "fixed": 6}


def bench(tmp_path, type, free_flyer=False):
    path = tmp_path / f"bench_{type}.urdf"
    path.write_text(SPATIAL.format(type=type, axes=AXES[type]))
    return load_robot(path, geometry=False, free_flyer=free_flyer)


def fd_jacobian(f, model, q, h=FD_H):
    cols = []
    for i in range(model.nv):
        dq = np.zeros(model.nv)
        dq[i] = h
        cols.append((f(pin.integrate(model, q, dq)) - f(pin.integrate(model, q, -dq))) / (2 * h))
    return np.array(cols).T


def random_q(model, seed):
    """A reproducible configuration (pin.randomConfiguration ignores numpy's seed)."""
    dq = np.random.default_rng(seed).uniform(-1.0, 1.0, model.nv)
    return pin.integrate(model, pin.neutral(model), dq)


@pytest.mark.parametrize("free_flyer", [False, True])
@pytest.mark.parametrize("type", sorted(ROWS))
def test_closure_rows_and_jacobian_match_finite_differences(tmp_path, type, free_flyer):
    rob = bench(tmp_path, type, free_flyer)
    for seed in range(3):
        q = random_q(rob.model, seed)
        r = kin.closure_residual(rob, q)
        J = kin.closure_jacobian(rob, q)
        assert r.shape == (ROWS[type],) and J.shape == (ROWS[type], rob.model.nv)
        Jfd = fd_jacobian(lambda x: kin.closure_residual(rob, x), rob.model, q)
        np.testing.assert_allclose(J, Jfd, atol=fd_atol(rob, q), rtol=0)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("type", sorted(set(ROWS) - {"fixed"}))  # fixed: mobility 0, below
def test_closed_means_a_valid_joint(tmp_path, type, seed):
    """Close a bench loop from far away: the joint frames then differ by the joint's own
    motion only (no flipped revolute axis), and mobility = nv - rows."""
    rob = bench(tmp_path, type)
    res = kin.solve_ik(rob, None, q0=random_q(rob.model, 10 + seed))
    r = ik_floor(rob, res.q)
    assert res.closure_residual <= r
    data = rob.model.createData()
    pin.framesForwardKinematics(rob.model, data, res.q)
    oMa, oMb = data.oMf[rob.model.getFrameId("lj__a")], data.oMf[rob.model.getFrameId("lj__b")]
    d, e = oMb.translation - oMa.translation, oMa.rotation @ np.array([-0.2, 0.9, 0.4])
    # the joint frames from pinocchio's FK, not from the residual: the residual's rows (<= r,
    # position rows and rotation angles) plus the frames' own round-off (fk_floor)
    r += fk_floor(rob, res.q)
    if type == "prismatic":  # slides along its axis, no rotation
        np.testing.assert_allclose(np.cross(d, e), 0.0, rtol=0, atol=r)
    else:
        np.testing.assert_allclose(d, 0.0, rtol=0, atol=r)
    if type in ("prismatic", "fixed"):
        np.testing.assert_allclose(oMa.rotation, oMb.rotation, rtol=0, atol=r)
    if type == "revolute":  # the axis is common
        e = np.array([0.3, 0.5, 0.8])
        np.testing.assert_allclose(oMa.rotation @ e, oMb.rotation @ e, rtol=0, atol=r)
    if type == "universal":  # the two axes stay at their angle
        e1, e2 = np.array([1, 0, 0]), np.array([0, 1, 0.2]) / np.sqrt(1.04)
        assert (oMa.rotation @ e1) @ (oMb.rotation @ e2) == pytest.approx(e1 @ e2, abs=r)
    assert_mobility(rob, res.q, rob.model.nv - ROWS[type])  # generic: rows independent


def test_fixed_loop_built_in_code(tmp_path):
    """A weld between the two bench legs, placed so that it is closed at q_star (mobility 0):
    closed again from a perturbed start, back to q_star."""
    rob = bench(tmp_path, "spherical")
    bare = pin.buildModelFromUrdf(str(rob.urdf_path))
    q_star = random_q(bare, 3)
    data = bare.createData()
    pin.framesForwardKinematics(bare, data, q_star)
    oM = {n: data.oMf[bare.getFrameId(n, pin.FrameType.BODY)] for n in ("a3", "b3")}
    Ma = pin.SE3(pin.rpy.rpyToMatrix(0.2, 0.1, -0.3), np.array([0.05, 0.0, 0.02]))
    weld = LoopJoint("weld", "a3", "b3", Ma, oM["b3"].actInv(oM["a3"] * Ma), "fixed")
    welded = dataclasses.replace(rob, loops=(weld,), model=add_loop_frames(bare, [weld]))
    r = fk_floor(welded, q_star)
    assert np.abs(kin.closure_residual(welded, q_star)).max() <= r  # closed by construction
    assert_mobility(welded, q_star, 0)
    q0 = pin.integrate(bare, q_star, np.full(bare.nv, 0.1))
    res = kin.solve_ik(welded, None, q0=q0)
    assert res.closure_residual <= ik_floor(welded, res.q)
    assert_same_root(welded, res.q, q_star)  # back to q_star (6 rows, 6 unknowns)


def test_task_jacobian_matches_finite_differences(tmp_path):
    rob = bench(tmp_path, "revolute")
    for seed in range(4):
        q = random_q(rob.model, seed)
        r0 = kin.task_residual(rob, q, np.zeros(6))
        # difference quotient of the wrapped residual, re-centred away from the +-pi cut
        f = lambda x, r0=r0: kin.task_residual(rob, x, np.r_[0, 0, 0, r0[3:]])  # noqa: E731
        np.testing.assert_allclose(
            kin.task_jacobian(rob, q), fd_jacobian(f, rob.model, q), atol=fd_atol(rob, q), rtol=0
        )


def test_task_residual_wraps_angles(five_bar):
    task = Task("tcp", ("rz",))
    rz = kin.task_residual(five_bar, five_bar.q0, [0.0], task=task)[0]
    for k in (-2, 1, 3):
        r = kin.task_residual(five_bar, five_bar.q0, [-2 * np.pi * k], task=task)[0]
        # rz - target and the wrap round to ~eps of |target| + pi (each of a few operations)
        tol = FACTOR * EPS * (2 * np.pi * abs(k) + np.pi)
        assert r == pytest.approx(rz, abs=tol) and -np.pi < r <= np.pi
    se3 = pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.7), np.array([0.1, 0.2, 0.0]))
    np.testing.assert_array_equal(  # the same target values (x, y of the SE3): bitwise
        kin.task_residual(five_bar, five_bar.q0, se3),
        kin.task_residual(five_bar, five_bar.q0, {"y": 0.2, "x": 0.1}),
    )
    with pytest.raises(OptionError, match="dofs"):
        kin.task_residual(five_bar, five_bar.q0, [1.0, 2.0, 3.0])


# ---------------------------------------------------------------- five-bar and four-bar


def test_five_bar_home_is_closed(five_bar):
    # closed on load (urdf/README.md: to ~1e-16): the closed-form IK of its task target
    assert_same_root(five_bar, five_bar.q0, five_bar_ik(np.array([0.0, 0.35])), [0.0, 0.35])
    r = ik_floor(five_bar, five_bar.q0)
    assert np.abs(kin.closure_residual(five_bar, five_bar.q0)).max() <= r
    left = five_bar.poses["left"]  # q only: closed by DK at its actuated values
    assert np.abs(kin.closure_residual(five_bar, left)).max() <= ik_floor(five_bar, left)
    np.testing.assert_array_equal(kin.actuated_values(five_bar, left), [2.5, 1.2])


TARGETS = [
    np.array(t)
    for t in ((0.0, 0.35), (0.05, 0.3), (-0.12, 0.28), (0.15, 0.4), (0.0, 0.2), (-0.05, 0.45))
]


@pytest.mark.parametrize("target", TARGETS, ids=str)
def test_five_bar_ik_matches_closed_form(five_bar, target):
    res = kin.solve_ik(five_bar, target)
    assert isinstance(res, kin.IKResult) and not res.q.flags.writeable
    r = ik_floor(five_bar, res.q)
    assert res.closure_residual <= r and res.task_residual <= r
    assert res.iterations < 30  # measured <= 6: far from the edge
    assert_same_root(five_bar, res.q, five_bar_ik(target), target)
    # the reported residuals are those of the returned q (the same rows on the same FK: bitwise)
    rc = np.abs(kin.closure_residual(five_bar, res.q)).max()
    rt = np.abs(kin.task_residual(five_bar, res.q, target)).max()
    assert rc == res.closure_residual and rt == res.task_residual
    # direct kinematics at the IK's actuated values gives the same q and tcp back
    dk = kin.solve_dk(five_bar, kin.actuated_values(five_bar, res.q))
    assert dk.closure_residual <= ik_floor(five_bar, dk.q) and dk.task_residual == 0.0
    assert_same_root(five_bar, dk.q, res.q, cols=passive(five_bar))
    np.testing.assert_allclose(
        kin.task_residual(five_bar, dk.q, target), 0.0, rtol=0, atol=dk_task_atol(five_bar, res.q)
    )
    dk2 = kin.solve_dk(five_bar, dict(zip(five_bar.actuated, kin.actuated_values(five_bar, res.q))))
    np.testing.assert_array_equal(dk2.q, dk.q)  # the same values by name: the same solve


def test_out_of_reach_raises(five_bar):
    with pytest.raises(KinematicsError) as info:
        kin.solve_ik(five_bar, [0.0, 0.6])
    msg = str(info.value)
    assert "out of reach or singular" in msg and "residual" in msg and "iterations" in msg
    assert isinstance(info.value, PkmPinError)


def test_continuation_over_a_line(five_bar):
    xs = np.linspace(-0.15, 0.15, 13)
    targets = [np.array([x, 0.3]) for x in xs]
    targets.insert(6, np.array([0.0, 0.7]))  # out of reach: yielded, not raised
    out = list(kin.continuation(five_bar, targets, five_bar.q0))
    assert len(out) == 14 and isinstance(out[6], KinematicsError)
    good = [o for o in out if isinstance(o, kin.IKResult)]
    for res, t in zip(good, [t for i, t in enumerate(targets) if i != 6]):
        r = ik_floor(five_bar, res.q)
        assert res.closure_residual <= r and res.task_residual <= r
        assert_same_root(five_bar, res.q, five_bar_ik(t), t)
    assert max(r.iterations for r in good) <= 10  # measured <= 5: far from the edge


def test_mobility_and_twists(five_bar, four_bar):
    assert_mobility(five_bar, five_bar.q0, 2)
    assert_mobility(four_bar, four_bar.q0, 1)
    T = kin.platform_twist_basis(five_bar, five_bar.q0)
    assert T.shape == (6, 2)
    atol = twist_atol(five_bar, five_bar.q0)
    np.testing.assert_allclose(T[2:5], 0.0, rtol=0, atol=atol)  # planar: no z, rx, ry
    # both tcp translations (singular values 1 and 0.29: far from the 1e-9 threshold)
    assert np.linalg.matrix_rank(T[:2], tol=1e-9) == 2
    assert kin.platform_twist_basis(four_bar, four_bar.q0).shape == (6, 1)


def test_four_bar_home_and_ik(four_bar, tmp_path):
    q = four_bar.q0
    r = ik_floor(four_bar, q)
    assert q[0] == 1.0 and np.abs(kin.closure_residual(four_bar, q)).max() <= r
    # the closed-form assembly (circle intersection, upper branch) of the same four-bar
    # (data/loops/four_bar.urdf: crank 0.3, coupler 0.8, rocker 0.6, pivots 0.7 apart)
    assert_same_root(four_bar, q, fourbar_urdf(tmp_path / "fb.urdf")[1], cols=passive(four_bar))
    rz = kin.task_residual(four_bar, q, [0.0])[0]
    e = fk_floor(four_bar, q)  # the angle from the placement vs the sum q0 + q1
    assert rz == pytest.approx(q[0] + q[1], abs=e)  # task: the coupler's absolute angle
    res = kin.solve_ik(four_bar, [rz + 0.05], q0=q)
    r = ik_floor(four_bar, res.q)
    assert res.closure_residual <= r and res.task_residual <= r
    # the task residual (<= r) and the angle's own round-off (<= e)
    assert res.q[0] + res.q[1] == pytest.approx(rz + 0.05, abs=r + e)
    assert abs(res.q[0] - 1.0) < 0.5
    # still on the upper branch: the closed form at the IK's crank angle
    q_ref = fourbar_urdf(tmp_path / "fb.urdf", crank_angle=res.q[0])[1]
    assert_same_root(four_bar, res.q, q_ref, cols=passive(four_bar))


def test_serial_robot_ik_with_task_override():
    ur5 = load_robot("ur5", geometry=False)
    task = Task("tool0", ("x", "y", "z", "rx", "ry", "rz"))
    q_goal = np.array([0.3, -1.2, 1.4, -0.5, 1.1, 0.4])
    data = ur5.model.createData()
    pin.framesForwardKinematics(ur5.model, data, q_goal)
    target = data.oMf[ur5.model.getFrameId("tool0")]
    res = kin.solve_ik(ur5, target, q0=q_goal + 0.2, task=task)
    assert res.task_residual <= ik_floor(ur5, res.q) and res.closure_residual == 0.0
    assert_same_root(ur5, res.q, q_goal, target, task)  # the same elbow-up solution
    assert kin.mobility(ur5, res.q) == 6  # no loops: no rank decision
    assert kin.platform_twist_basis(ur5, res.q, frame="tool0").shape == (6, 6)


def test_errors(five_bar):
    with pytest.raises(OptionError, match="no task"):
        kin.solve_ik(dataclasses.replace(five_bar, task=None), [0.0, 0.3])
    with pytest.raises(OptionError, match="actuated values"):
        kin.solve_dk(five_bar, [1.0])
    bare = dataclasses.replace(five_bar, model=pin.buildModelFromUrdf(str(LOOPS / "five_bar.urdf")))
    with pytest.raises(UrdfError, match="add_loop_frames"):
        kin.closure_residual(bare, five_bar.q0)


def test_free_flyer_five_bar(tmp_path):
    rob = load_robot(LOOPS / "five_bar.urdf", geometry=False, free_flyer=True)
    r = ik_floor(rob, rob.q0)
    assert rob.model.nq == 11 and np.abs(kin.closure_residual(rob, rob.q0)).max() <= r
    assert_mobility(rob, rob.q0, 8)  # 6 of the floating base + 2
    res = kin.solve_ik(rob, [0.05, 0.3])  # redundant: minimum-norm steps
    assert max(res.closure_residual, res.task_residual) <= ik_floor(rob, res.q)


def test_schoenflies_pair_has_x_y_z_rz_only():
    """Two SCARA legs welded to one platform (fixed loop, redundant rows): 3T1R."""
    rob = load_robot(LOOPS / "scara_pair.urdf", geometry=False)
    assert np.abs(kin.closure_residual(rob, rob.q0)).max() <= ik_floor(rob, rob.q0)
    assert_mobility(rob, rob.q0, 4)
    T = kin.platform_twist_basis(rob, rob.q0)
    assert T.shape == (6, 4)
    np.testing.assert_allclose(T[3:5], 0.0, rtol=0, atol=twist_atol(rob, rob.q0))  # no rx, ry
    target = np.array([0.0, 0.25, 0.35, 0.3])
    res = kin.solve_ik(rob, target)
    assert max(res.closure_residual, res.task_residual) <= ik_floor(rob, res.q)
    dk = kin.solve_dk(rob, kin.actuated_values(rob, res.q))
    np.testing.assert_allclose(
        kin.task_residual(rob, dk.q, target), 0.0, rtol=0, atol=dk_task_atol(rob, res.q)
    )


def test_revolute_closure_is_smooth_at_joint_angle_pi(tmp_path, four_bar):
    """Frames chosen so that the loop joint sits at +-pi about its axis at home: the rows,
    their Jacobian and the DK are as good as anywhere (log3 of R_A^T R_B would jump there)."""
    th = float(np.sum(four_bar.q0))  # rocker direction in world
    text = (
        (LOOPS / "four_bar.urdf")
        .read_text()
        .replace('<origin xyz="0.7 0 0"/>', f'<origin xyz="0.7 0 0" rpy="0 0 {th - np.pi!r}"/>')
    )
    path = tmp_path / "four_bar_pi.urdf"
    path.write_text(text)
    rob = load_robot(path, geometry=False)
    assert_same_root(rob, rob.q0, four_bar.q0, cols=passive(rob))  # the same home pose
    for dq in (0.0, 1e-3, -1e-3):
        q = rob.q0 + np.array([0.0, dq, -dq])
        Jfd = fd_jacobian(lambda x: kin.closure_residual(rob, x), rob.model, q)
        np.testing.assert_allclose(kin.closure_jacobian(rob, q), Jfd, atol=fd_atol(rob, q), rtol=0)
    dk = kin.solve_dk(rob, [1.0], q0=rob.q0 + np.array([0.0, 0.05, -0.05]))
    assert dk.closure_residual <= ik_floor(rob, dk.q)
    assert dk.iterations <= 8  # measured 4: far from the edge
    assert_same_root(rob, dk.q, four_bar.q0, cols=passive(rob))
