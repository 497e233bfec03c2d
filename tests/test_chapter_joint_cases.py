"""The seed chapter's closed forms for one joint vs the general pipeline (DESIGN §4.3).

Literal transcriptions, typed here in numpy from the seed text:

* case a) rigid body -- joint -- beam: eqs. 7, 9, 12-15 (stiffness) and 42a (Guyan mass);
* case c) beam -- joint -- rigid body: eqs. 29-31 (stiffness) and 42c (mass);
* case b) beam -- joint -- beam: eq. 22 is misprinted (DESIGN §4.2), so K_b is derived here
  by minimising V_b (eq. 16) over the joint node and theta (a plain static condensation),
  and also through the seed's own chain 18-28 with eq. 22 re-derived.

Beam element: the 12x12 Euler-Bernoulli stiffness (Przemieniecki, eq. 6 of the seed with its
``4I`` misprint of K^{1,2} corrected to ``2I``) and consistent mass, typed here in local axes
and rotated to world with the beam axes from my own forward kinematics of the URDF numbers.

How the comparison is made. The pipeline's independent coordinates are not the seed's
(u_1^1, u_2^2): a floating root keeps the 6 free-flyer joint coordinates instead of its CoM
array, and a locked joint ties a beam root to a rigid body. So the seed's pair is read off the
pipeline's own maps: the rows of ``T`` (elimination, raw = T z) for the two nodes, times
``Ts`` (condensation, z = Ts y), give ``Tm`` with (u_1^1; u_2^2) = Tm y. The pipeline's
energy must then be the seed's: ``model.K == Tm^T K_seed Tm`` (and the same for M), to
round-off. Tm is checked invertible, so this is a full 12x12 comparison.

Why floating roots (URDFs in tests/data/, loaded with free_flyer=True):

* case a: R must have free DOFs of its own; it is the floating root, its CoM array is an
  invertible image of the 6 free-flyer coordinates.
* case c and b: the beam's root node u_1^1 would be clamped (zero) if the beam hung from the
  world, and only the u_2^2 block of K_c / K_b could be compared. Hanging the beam from a
  floating rigid root R0 through a *locked* joint makes u_1^1 = G(x_1 - x_R0) u_R0 free and
  independent, so the whole 12x12 matrix (including the u_1^1 rows, i.e. the Y^1/X^1 terms)
  is compared. R0 adds only its own mass dyad (accounted for in the mass checks).

Every case is checked at the neutral configuration and at a generic one (floating root
translated and rotated, joint angles non-zero), the passive joint axis along no world axis.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from tolerances import EPS, FACTOR, ik_floor, roundoff

import pkm_pin as pp
from pkm_pin.elastic.beam import consistent_mass_local, stiffness_local
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Circle, Rectangle

DATA = Path(__file__).parent / "data"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0)

I3, O3 = np.eye(3), np.zeros((3, 3))


# --------------------------------------------------------------------------- small algebra
def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def G_of(d):
    """Seed eq. 7: u_P = G u_G, G = [[1, -D], [O, 1]], D the cross-product matrix of d = P - G."""
    return np.block([[I3, -skew(d)], [O3, I3]])


def rpy_matrix(r, p, y):
    """URDF rpy: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp_, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return (
        np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        @ np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
        @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    )


def axis_rotation(a, t):
    """Rodrigues: rotation by t about the unit axis a."""
    K = skew(a)
    return I3 + np.sin(t) * K + (1 - np.cos(t)) * K @ K


def quat_matrix(x, y, z, w):
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rot12(R):
    T = np.zeros((12, 12))
    for k in range(4):
        T[3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = R
    return T


def rel_err(A, B):
    return float(np.abs(A - B).max() / np.abs(B).max())


def chain_tol(ref, *factors, solve=0.0) -> float:
    """Round-off bound for ``rel_err(pipeline, ref)``, ``ref`` the product of ``factors``
    (``Tm^T X^T K_beam X Tm``): each side sums the same products in its own grouping, within
    ``gamma_m |F_1| ... |F_n|`` (m the inner dimensions, plus 24 for the beam's rotation
    ``T K_local T^T``), and ``solve`` (relative: 10 eps cond of a condensed block) of that
    magnitude for the solve of a condensation; max-norm, relative to ``max |ref|``."""
    mag = np.abs(factors[0])
    for F in factors[1:]:
        mag = mag @ np.abs(F)
    m = sum(F.shape[1] for F in factors[:-1]) + 24
    return float(2 * (m * EPS + solve) * mag.max() / np.abs(ref).max())


def rotation_tol(robot) -> float:
    """Round-off of a unit vector or rotation's entries from two forward kinematics: the nq
    joint rotations composed, each a few eps per entry (<= 1)."""
    return FACTOR * EPS * robot.model.nq


# --------------------------------------------------------------------------- beam (typed)
def beam_K_local(E, G, A, Iy, Iz, J, L):
    """12x12 Euler-Bernoulli stiffness, local axes, [u v w tx ty tz] node 1 then node 2.

    Seed eq. 5-6 with separate Iy (bending in x-z) and Iz (bending in x-y) and the K^{1,2}
    rotational entries 2I (Przemieniecki eq. 5.115), not the seed's misprinted 4I.
    """
    a, t = A, G * J / E
    K11 = np.array(
        [
            [a, 0, 0, 0, 0, 0],
            [0, 12 * Iz / L**2, 0, 0, 0, 6 * Iz / L],
            [0, 0, 12 * Iy / L**2, 0, -6 * Iy / L, 0],
            [0, 0, 0, t, 0, 0],
            [0, 0, -6 * Iy / L, 0, 4 * Iy, 0],
            [0, 6 * Iz / L, 0, 0, 0, 4 * Iz],
        ]
    )
    K12 = np.array(
        [
            [-a, 0, 0, 0, 0, 0],
            [0, -12 * Iz / L**2, 0, 0, 0, 6 * Iz / L],
            [0, 0, -12 * Iy / L**2, 0, -6 * Iy / L, 0],
            [0, 0, 0, -t, 0, 0],
            [0, 0, 6 * Iy / L, 0, 2 * Iy, 0],
            [0, -6 * Iz / L, 0, 0, 0, 2 * Iz],
        ]
    )
    K22 = np.array(
        [
            [a, 0, 0, 0, 0, 0],
            [0, 12 * Iz / L**2, 0, 0, 0, -6 * Iz / L],
            [0, 0, 12 * Iy / L**2, 0, 6 * Iy / L, 0],
            [0, 0, 0, t, 0, 0],
            [0, 0, 6 * Iy / L, 0, 4 * Iy, 0],
            [0, -6 * Iz / L, 0, 0, 0, 4 * Iz],
        ]
    )
    return E / L * np.block([[K11, K12], [K12.T, K22]])


def beam_M_local(rho, A, Ip, L):
    """12x12 consistent mass (Przemieniecki eq. 11.41, no rotary inertia), local axes.

    Translations 1/3, 1/6 (axial) and 156, 22L, 54, -13L, 4L^2, -3L^2 over 420 (bending),
    torsion rho Ip L/3 and /6.
    """
    m, c = rho * A * L, Ip / A
    M11 = np.array(
        [
            [1 / 3, 0, 0, 0, 0, 0],
            [0, 13 / 35, 0, 0, 0, 11 * L / 210],
            [0, 0, 13 / 35, 0, -11 * L / 210, 0],
            [0, 0, 0, c / 3, 0, 0],
            [0, 0, -11 * L / 210, 0, L**2 / 105, 0],
            [0, 11 * L / 210, 0, 0, 0, L**2 / 105],
        ]
    )
    M12 = np.array(
        [
            [1 / 6, 0, 0, 0, 0, 0],
            [0, 9 / 70, 0, 0, 0, -13 * L / 420],
            [0, 0, 9 / 70, 0, 13 * L / 420, 0],
            [0, 0, 0, c / 6, 0, 0],
            [0, 0, -13 * L / 420, 0, -(L**2) / 140, 0],
            [0, 13 * L / 420, 0, 0, 0, -(L**2) / 140],
        ]
    )
    M22 = np.array(
        [
            [1 / 3, 0, 0, 0, 0, 0],
            [0, 13 / 35, 0, 0, 0, -11 * L / 210],
            [0, 0, 13 / 35, 0, 11 * L / 210, 0],
            [0, 0, 0, c / 3, 0, 0],
            [0, 0, 11 * L / 210, 0, L**2 / 105, 0],
            [0, -11 * L / 210, 0, 0, 0, L**2 / 105],
        ]
    )
    return m * np.block([[M11, M12], [M12.T, M22]])


def beam_world(section, R, L):
    """(K, M) of one beam element in world axes; R = local axes (columns) in world."""
    T = rot12(R)
    K = beam_K_local(STEEL.E, STEEL.G, section.A, section.Iy, section.Iz, section.J, L)
    M = beam_M_local(STEEL.rho, section.A, section.Ip, L)
    return T @ K @ T.T, T @ M @ T.T


def blocks(K):
    return K[:6, :6], K[:6, 6:], K[6:, :6], K[6:, 6:]


def dyad(m, I):
    """Seed eq. 35: diag(m 1, J)."""
    return np.block([[m * I3, O3], [O3, I]])


# --------------------------------------------------------------------------- URDF + FK (own)
@functools.cache
def urdf(name):
    """Joints (parent, child, xyz, rpy, axis) and inertials (xyz, rpy, m, I) of a URDF."""
    root = ET.parse(DATA / f"{name}.urdf").getroot()

    def vec(el, attr, default="0 0 0"):
        return np.array(
            [
                float(v)
                for v in (el.get(attr) if el is not None and el.get(attr) else default).split()
            ]
        )

    joints = {}
    for j in root.iter("joint"):
        o, ax = j.find("origin"), j.find("axis")
        joints[j.get("name")] = dict(
            parent=j.find("parent").get("link"),
            child=j.find("child").get("link"),
            xyz=vec(o, "xyz"),
            rpy=vec(o, "rpy"),
            axis=vec(ax, "xyz", "1 0 0") / np.linalg.norm(vec(ax, "xyz", "1 0 0")),
        )
    inertials = {}
    for link in root.iter("link"):
        i = link.find("inertial")
        if i is None:
            continue
        t = i.find("inertia")
        g = {k: float(t.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        Ic = np.array(
            [
                [g["ixx"], g["ixy"], g["ixz"]],
                [g["ixy"], g["iyy"], g["iyz"]],
                [g["ixz"], g["iyz"], g["izz"]],
            ]
        )
        inertials[link.get("name")] = dict(
            xyz=vec(i.find("origin"), "xyz"),
            rpy=vec(i.find("origin"), "rpy"),
            m=float(i.find("mass").get("value")),
            I=Ic,
        )
    return joints, inertials


def forward(name, root_pose, angles):
    """World placement (R, p) of every link: root pose, then each joint origin * Rot(axis, q)."""
    joints, _ = urdf(name)
    root_link = (
        {j["parent"] for j in joints.values()} - {j["child"] for j in joints.values()}
    ).pop()
    pose = {root_link: root_pose}
    axes, points = {}, {}
    pending = dict(joints)
    while pending:
        for jn, j in list(pending.items()):
            if j["parent"] not in pose:
                continue
            Rp, pp_ = pose[j["parent"]]
            Ro = Rp @ rpy_matrix(*j["rpy"])
            points[jn] = Rp @ j["xyz"] + pp_
            axes[jn] = Ro @ j["axis"]
            pose[j["child"]] = (Ro @ axis_rotation(j["axis"], angles.get(jn, 0.0)), points[jn])
            del pending[jn]
    return pose, points, axes


def com(name, pose, link):
    """World CoM and world rotational inertia about it (seed eq. 35) of a link."""
    _, inertials = urdf(name)
    i = inertials[link]
    R, p = pose[link]
    Ri = R @ rpy_matrix(*i["rpy"])
    return R @ i["xyz"] + p, i["m"], Ri @ i["I"] @ Ri.T


# --------------------------------------------------------------------------- pipeline side
CASES = {
    "a": (
        "case_a_rigid_joint_beam",
        Circle(0.03),
        {"R": {"flexible": False}, "beam": {"tip": "tip"}},
    ),
    "b": (
        "case_b_beam_joint_beam",
        Rectangle(0.03, 0.018),
        {"R0": {"flexible": False}, "beam2": {"tip": "tip"}},
    ),
    "c": (
        "case_c_beam_joint_rigid",
        Rectangle(0.025, 0.04),
        {"R0": {"flexible": False}, "R2": {"flexible": False}},
    ),
}

# generic configuration: floating root moved and rotated, joints off zero (locked ones too)
Q_GENERIC = dict(
    xyz=np.array([0.3, -0.2, 0.5]),
    quat=np.array([0.2, -0.4, 0.1, 0.85]),
    angles={"jp": 0.6, "j0": -0.35},
)


@functools.cache
def layout(case):
    name, section, links = CASES[case]
    robot = pp.load_robot(DATA / f"{name}.urdf", free_flyer=True, geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=STEEL,
            section=section,
            elements=1,
            mass="material",
            tip=None,
            rotary_inertia=False,
        ),
        links=links,
        joints={"jp": "passive"},
    )
    return pp.build_layout(robot, spec)


def configuration(case, generic):
    """(q for pinocchio, root pose (R, p), joint angles) of the case."""
    lay = layout(case)
    model = lay.robot.model
    q = np.array(lay.robot.q0, float)
    if not generic:
        return q, (I3, np.zeros(3)), {}
    g = Q_GENERIC
    quat = g["quat"] / np.linalg.norm(g["quat"])
    q[:3], q[3:7] = g["xyz"], quat
    angles = {j: a for j, a in g["angles"].items() if model.existJointName(j)}
    for j, a in angles.items():
        q[model.idx_qs[model.getJointId(j)]] = a
    return q, (quat_matrix(*quat), g["xyz"]), angles


def build(case, generic, mass="consistent"):
    q, root, angles = configuration(case, generic)
    return pp.build_model(layout(case), q=q, condensation="cammarata", mass=mass), root, angles


def seed_map(model, node1, node2):
    """Tm (12 x n): (u_1^1; u_2^2) = Tm y from the pipeline's T (rows of the nodes) and Ts."""
    T = model.elimination.T.toarray()
    rows = np.r_[6 * node1 + np.arange(6), 6 * node2 + np.arange(6)]
    Tm = T[rows] @ model.condensation.Ts
    assert Tm.shape == (12, model.n_dofs) == (12, 12)
    # invertible, far from the edge (cond(Tm) measured <= 1.2)
    assert np.linalg.cond(Tm) < 1e6, "the seed's (u_1^1, u_2^2) must be independent coordinates"
    return Tm


def check_nodes(model, expected):
    """The pipeline's geometry is the URDF's (my own FK): node -> world position, to both
    forward kinematics' round-off (tolerances.ik_floor)."""
    tol = ik_floor(model.layout.robot, model.q)
    for node, x in expected.items():
        np.testing.assert_allclose(model.structure.nodes[node], x, rtol=0, atol=tol)


def beam_axes(pose, link):
    """Beam local axes in world: x along the beam (link x), y/z = link y/z (section axes)."""
    return pose[link][0]


GENERIC = [False, True]
IDS = ["neutral", "generic"]


# --------------------------------------------------------------------------- beam element
def test_typed_beam_matches_library_element():
    """Separate check: the typed Przemieniecki element equals pkm_pin.beam in local axes."""
    for sec, L in ((Circle(0.03), 0.6), (Rectangle(0.03, 0.018), 0.45)):
        K = stiffness_local(STEEL.E, STEEL.G, sec.A, sec.Iy, sec.Iz, sec.J, L)[0]
        M = consistent_mass_local(STEEL.rho, sec.A, sec.Iy, sec.Iz, sec.Ip, L)[0]
        # the same formulas, their few products and quotients (E I / L^3 ...) in another
        # order: each entry within a few roundings (measured <= 2 eps)
        tol = FACTOR * EPS
        assert rel_err(K, beam_K_local(STEEL.E, STEEL.G, sec.A, sec.Iy, sec.Iz, sec.J, L)) <= tol
        assert rel_err(M, beam_M_local(STEEL.rho, sec.A, sec.Ip, L)) <= tol


def test_typed_beam_is_a_beam():
    """The typed element has the 6 rigid-body modes (and only those) in its null space."""
    K, _ = beam_world(Rectangle(0.03, 0.018), rpy_matrix(0.3, -0.2, 0.9), 0.45)
    w = np.linalg.eigvalsh(K)
    # zero to round-off: the rotation's (gamma_24 |T| |K_local| |T|^T, ~ 24 eps |K|) and
    # eigvalsh's backward error (c(n) eps |K|_2); the 7th is physics (measured 2.6e-5 |K|_2)
    zero_tol = FACTOR * EPS * (24 + K.shape[0]) * w[-1]
    assert np.all(np.abs(w[:6]) <= zero_tol) and w[6] > 1e-8 * w[-1]
    x1, x2 = np.zeros(3), rpy_matrix(0.3, -0.2, 0.9)[:, 0] * 0.45
    for k in range(6):  # rigid motion about x1: node 2 moves by G(x2 - x1)
        u = np.eye(6)[k]
        v = np.r_[u, G_of(x2 - x1) @ u]
        # K v = 0 but for K's rotation (gamma_24) and the product's rounding (gamma_12)
        tol = (24 + 12) * EPS * (np.abs(K) @ np.abs(v)).max()
        assert np.abs(K @ v).max() <= tol


# --------------------------------------------------------------------------- case a
def seed_case_a(generic):
    """Literal eqs. 7, 9, 12-15 (K_a) and 42a (M_a) at the configuration."""
    name, section, _ = CASES["a"]
    _, root, angles = configuration("a", generic)
    pose, points, axes = forward(name, root, angles)
    xR, mR, IR = com(name, pose, "R")
    P, e = points["jp"], axes["jp"]
    Rb = beam_axes(pose, "beam")
    L = np.linalg.norm(points["tip_joint"] - P)
    Kb, Mb = beam_world(section, Rb, L)
    K11, K12, K21, K22 = blocks(Kb)
    H = np.r_[np.zeros(3), e][:, None]  # eq. 2
    G = G_of(P - xR)  # eq. 7, d from R's CoM
    S = np.linalg.inv(H.T @ K11 @ H)
    Y1 = -S @ H.T @ K11 @ G  # eq. 12a
    Y2 = -S @ H.T @ K12  # eq. 12b
    X1 = G + H @ Y1  # eq. 14
    X2 = H @ Y2
    X = np.block([[X1, X2], [np.zeros((6, 6)), np.eye(6)]])
    Ka = X.T @ Kb @ X  # eq. 15
    Ma = X.T @ Mb @ X  # eq. 42a
    Ma[:6, :6] += dyad(mR, IR)  # R's own dyad at u_1^1
    Md = np.zeros((12, 12))
    Md[:6, :6] = dyad(mR, IR)
    return dict(
        K=Ka, M=Ma, xR=xR, P=P, tip=points["tip_joint"], Y=(Y1, Y2), H=H, X=X, Kb=Kb, Mb=Mb, Md=Md
    )


@pytest.mark.parametrize("generic", GENERIC, ids=IDS)
def test_case_a_stiffness(generic):
    model, _, _ = build("a", generic)
    ref = seed_case_a(generic)
    lay = model.layout
    nR, nb = lay.body("R").nodes[0], lay.body("beam").nodes
    check_nodes(model, {nR: ref["xR"], nb[0]: ref["P"], nb[-1]: ref["tip"]})
    np.testing.assert_allclose(
        model.structure.conn_H[[c.name for c in lay.connections].index("jp")],
        ref["H"],
        rtol=0,
        atol=rotation_tol(lay.robot),
    )
    Tm = seed_map(model, nR, nb[-1])
    K_ref = Tm.T @ ref["K"] @ Tm
    X = ref["X"]
    assert rel_err(model.K, K_ref) <= chain_tol(K_ref, Tm.T, X.T, ref["Kb"], X, Tm)
    # the condensed joint angle follows eq. 11: theta = Y^1 u_1^1 + Y^2 u_2^2
    T = model.elimination.T.toarray()
    theta = T[[c for c in lay.connections if c.name == "jp"][0].dof0] @ model.condensation.Ts
    Y1, Y2 = ref["Y"]
    Y = np.hstack([Y1, Y2])
    # Y = -S H^T [K11 G, K12] (S the 1x1 inverse): the products' round-off, both sides
    S = np.linalg.inv(ref["H"].T @ blocks(ref["Kb"])[0] @ ref["H"])
    KG = np.hstack([blocks(ref["Kb"])[0] @ G_of(ref["P"] - ref["xR"]), blocks(ref["Kb"])[1]])
    theta_ref = (Y @ Tm).ravel()
    tol = chain_tol(theta_ref, S, ref["H"].T, KG, Tm) * np.abs(theta_ref).max()
    np.testing.assert_allclose(theta, theta_ref, rtol=0, atol=tol)


@pytest.mark.parametrize("generic", GENERIC, ids=IDS)
def test_case_a_mass_guyan(generic):
    model, _, _ = build("a", generic)
    ref = seed_case_a(generic)
    lay = model.layout
    Tm = seed_map(model, lay.body("R").nodes[0], lay.body("beam").nodes[-1])
    M_ref = Tm.T @ ref["M"] @ Tm
    X = ref["X"]
    tol = chain_tol(M_ref, Tm.T, X.T, ref["Mb"], X, Tm) + chain_tol(M_ref, Tm.T, ref["Md"], Tm)
    assert rel_err(model.M, M_ref) <= tol


def test_case_a_condensation_none_is_the_same_energy():
    """With condensation='none' theta stays; minimising over it by hand gives K_a again."""
    q, root, angles = configuration("a", True)
    m = pp.build_model(layout("a"), q=q, condensation="none")
    lay = m.layout
    T = m.elimination.T.toarray()
    nR, nt = lay.body("R").nodes[0], lay.body("beam").nodes[-1]
    jp = [c for c in lay.connections if c.name == "jp"][0]
    z_theta = int(np.flatnonzero(T[jp.dof0])[0])
    keep = [k for k in range(m.n_dofs) if k != z_theta]
    K = m.K
    Kc = K[np.ix_(keep, keep)] - np.outer(K[keep, z_theta], K[z_theta, keep]) / K[z_theta, z_theta]
    rows = np.r_[6 * nR + np.arange(6), 6 * nt + np.arange(6)]
    Tm = T[rows][:, keep]
    ref = seed_case_a(True)
    K_ref, X = Tm.T @ ref["K"] @ Tm, ref["X"]
    assert rel_err(Kc, K_ref) <= chain_tol(K_ref, Tm.T, X.T, ref["Kb"], X, Tm)


# --------------------------------------------------------------------------- case c
def seed_case_c(generic):
    """Literal eqs. 29-31 (K_c) and 42c (M_c); the root rigid body R0 adds its dyad at u_1^1."""
    name, section, _ = CASES["c"]
    _, root, angles = configuration("c", generic)
    pose, points, axes = forward(name, root, angles)
    x0, m0, I0 = com(name, pose, "R0")
    x2, m2, I2 = com(name, pose, "R2")
    A, P, e = points["j0"], points["jp"], axes["jp"]
    Kb, Mb = beam_world(section, beam_axes(pose, "beam"), np.linalg.norm(P - A))
    K11, K12, K21, K22 = blocks(Kb)
    H = np.r_[np.zeros(3), e][:, None]
    G = G_of(P - x2)  # d from R2's CoM to the joint
    S = np.linalg.inv(H.T @ K22 @ H)
    Y1 = -S @ H.T @ K21  # eq. 29a
    Y2 = -S @ H.T @ K22 @ G  # eq. 29b
    X1 = H @ Y1  # eq. 30a
    X2 = G + H @ Y2  # eq. 30b
    X = np.block([[np.eye(6), np.zeros((6, 6))], [X1, X2]])
    Kc = X.T @ Kb @ X  # eq. 31
    Mc = X.T @ Mb @ X  # eq. 42c
    Mc[6:, 6:] += dyad(m2, I2)  # R2 at u_2^2
    G0 = G_of(x0 - A)  # u_R0 = G(x_R0 - x_1) u_1^1
    Mc[:6, :6] += G0.T @ dyad(m0, I0) @ G0
    Md = np.zeros((12, 12))
    Md[6:, 6:], Md[:6, :6] = dyad(m2, I2), G0.T @ dyad(m0, I0) @ G0
    return dict(K=Kc, M=Mc, nodes=(A, P, x2), X=X, Kb=Kb, Mb=Mb, Md=Md)


@pytest.mark.parametrize("generic", GENERIC, ids=IDS)
def test_case_c_stiffness_and_mass(generic):
    model, _, _ = build("c", generic)
    ref = seed_case_c(generic)
    lay = model.layout
    nb, n2 = lay.body("beam").nodes, lay.body("R2").nodes[0]
    A, P, x2 = ref["nodes"]
    check_nodes(model, {nb[0]: A, nb[-1]: P, n2: x2})
    Tm = seed_map(model, nb[0], n2)
    K_ref, M_ref, X = Tm.T @ ref["K"] @ Tm, Tm.T @ ref["M"] @ Tm, ref["X"]
    assert rel_err(model.K, K_ref) <= chain_tol(K_ref, Tm.T, X.T, ref["Kb"], X, Tm)
    # plus the rigid bodies' dyads (G0^T D G0 rounds as the other products: its 24 slack)
    m_tol = chain_tol(M_ref, Tm.T, X.T, ref["Mb"], X, Tm) + chain_tol(M_ref, Tm.T, ref["Md"], Tm)
    assert rel_err(model.M, M_ref) <= m_tol


def test_section_axes_follow_link_axes():
    """Rectangle sections: width along the link's y axis (the typed matrices assume it)."""
    for case, link in (("c", "beam"), ("b", "beam1"), ("b", "beam2")):
        model, root, angles = build(case, True)
        pose, _, _ = forward(CASES[case][0], root, angles)
        b = model.layout.body(link)
        el = [k for k, (n1, _) in enumerate(model.layout.elements) if n1 in b.nodes]
        assert len(el) == 1  # elements=1: one beam element per flexible link
        for k in el:
            tol = rotation_tol(model.layout.robot)
            np.testing.assert_allclose(
                model.structure.el_R[k], beam_axes(pose, link), rtol=0, atol=tol
            )


# --------------------------------------------------------------------------- case b
def seed_case_b(generic):
    """K_b and M_b of beam 1 -- joint -- beam 2, derived here (eq. 22 is misprinted).

    V_b (eq. 16) with u_2^1 = u_1^2 + H theta (eq. 17, theta's sign is immaterial) is a quadratic
    form in m = (u_1^1, u_2^2) and s = (u_1^2, theta). Minimising over s:
    s = -K_ss^-1 K_sm m, K_b = K_mm - K_ms K_ss^-1 K_sm, and the same map (Guyan) gives M_b.
    """
    name, section, _ = CASES["b"]
    _, root, angles = configuration("b", generic)
    pose, points, axes = forward(name, root, angles)
    x0, m0, I0 = com(name, pose, "R0")
    A, P, e, tip = points["j0"], points["jp"], axes["jp"], points["tip_joint"]
    K1, M1 = beam_world(section, beam_axes(pose, "beam1"), np.linalg.norm(P - A))
    K2, M2 = beam_world(section, beam_axes(pose, "beam2"), np.linalg.norm(tip - P))
    H = np.r_[np.zeros(3), e][:, None]
    # full coordinates w = (u_1^1, u_1^2, theta, u_2^2);
    # u_1^1..: beam 1 = (w0, w1), beam 2 = (w1 + H w2, w3)
    B1 = np.zeros((12, 19))
    B1[:6, :6] = B1[6:, 6:12] = np.eye(6)
    B2 = np.zeros((12, 19))
    B2[:6, 6:12], B2[:6, 12:13], B2[6:, 13:] = np.eye(6), H, np.eye(6)
    Kw = B1.T @ K1 @ B1 + B2.T @ K2 @ B2
    Mw = B1.T @ M1 @ B1 + B2.T @ M2 @ B2
    m_idx, s_idx = np.r_[0:6, 13:19], np.r_[6:13]
    Xs = -np.linalg.solve(Kw[np.ix_(s_idx, s_idx)], Kw[np.ix_(s_idx, m_idx)])
    W = np.zeros((19, 12))
    W[m_idx, np.arange(12)] = 1.0
    W[s_idx] = Xs
    Kb, Mb = W.T @ Kw @ W, W.T @ Mw @ W
    G0 = G_of(x0 - A)
    Mb[:6, :6] += G0.T @ dyad(m0, I0) @ G0
    # the condensation's solve: within 10 eps cond(K_ss) (Jacobi-scaled; the 7x7 block)
    solve = roundoff(Kw[np.ix_(s_idx, s_idx)])
    return dict(
        K=Kb,
        M=Mb,
        K1=K1,
        K2=K2,
        M1=M1,
        M2=M2,
        H=H,
        nodes=(A, P, tip),
        W=W,
        Kw=Kw,
        Mw=Mw,
        solve=solve,
        G0=G0,
        D0=dyad(m0, I0),
    )


def seed_case_b_chain(ref, printed=False):
    """The seed's route 18-28 (minimise over theta, then over u_2^1; u_1^2 dependent).

    ``printed=False``: eq. 22 re-derived. From 18-19, u_1^2 = (1 + H F^2) u_2^1 + H F^1 u_1^1;
    dV_b/du_2^1 = 0 (eq. 20) gives
    G^1 = -(P^T K1^{22} P + K2^{11})^-1 P^T (K1^{21} + K1^{22} H F^1),
    G^2 = -(P^T K1^{22} P + K2^{11})^-1 K2^{12},  P = 1 + H F^2,
    whose expansion is the printed eq. 22 plus the term K1^{22} H F^2 in the inverse and with
    K2^{12} (not K1^{12}) in eq. 22b. ``printed=True``: eq. 22 as printed.
    """
    K11a, K12a, K21a, K22a = blocks(ref["K1"])
    K11b, K12b, K21b, K22b = blocks(ref["K2"])
    H = ref["H"]
    S = np.linalg.inv(H.T @ K22a @ H)
    F1 = -S @ H.T @ K21a  # eq. 19a
    F2 = -S @ H.T @ K22a  # eq. 19b
    if printed:
        Z = np.linalg.inv(K22a + K11b + F2.T @ H.T @ K22a + F2.T @ H.T @ K22a @ H @ F2)
        G1 = -Z @ (K21a + K22a @ H @ F1 + F2.T @ H.T @ K21a + F2.T @ H.T @ K22a @ H @ F1)  # 22a
        G2 = -Z @ K12a  # eq. 22b as printed
    else:
        Z = np.linalg.inv(
            K22a + K11b + K22a @ H @ F2 + F2.T @ H.T @ K22a + F2.T @ H.T @ K22a @ H @ F2
        )
        G1 = -Z @ (K21a + K22a @ H @ F1 + F2.T @ H.T @ K21a + F2.T @ H.T @ K22a @ H @ F1)
        G2 = -Z @ K12b
    Y1, Y2 = F1 + F2 @ G1, F2 @ G2  # eq. 24
    X1, X2 = G1 + H @ Y1, G2 + H @ Y2  # eq. 26
    A1 = np.block([[np.eye(6), np.zeros((6, 6))], [X1, X2]])
    A2 = np.block([[G1, G2], [np.zeros((6, 6)), np.eye(6)]])
    K = A1.T @ ref["K1"] @ A1 + A2.T @ ref["K2"] @ A2  # eq. 28
    M = A1.T @ ref["M1"] @ A1 + A2.T @ ref["M2"] @ A2  # eq. 42b
    return K, M


@pytest.mark.parametrize("generic", GENERIC, ids=IDS)
def test_case_b_stiffness_and_mass(generic):
    model, _, _ = build("b", generic)
    ref = seed_case_b(generic)
    lay = model.layout
    n1, n2 = lay.body("beam1").nodes, lay.body("beam2").nodes
    A, P, tip = ref["nodes"]
    check_nodes(model, {n1[0]: A, n1[-1]: P, n2[0]: P, n2[-1]: tip})
    Tm = seed_map(model, n1[0], n2[-1])
    K_ref, M_ref, W, c = Tm.T @ ref["K"] @ Tm, Tm.T @ ref["M"] @ Tm, ref["W"], ref["solve"]
    assert rel_err(model.K, K_ref) <= chain_tol(K_ref, Tm.T, W.T, ref["Kw"], W, Tm, solve=c)
    G0 = np.zeros((6, 12))
    G0[:, :6] = ref["G0"]
    m_tol = chain_tol(M_ref, Tm.T, W.T, ref["Mw"], W, Tm, solve=c)
    m_tol += chain_tol(M_ref, Tm.T, G0.T, ref["D0"], G0, Tm)
    assert rel_err(model.M, M_ref) <= m_tol


@pytest.mark.parametrize("generic", GENERIC, ids=IDS)
def test_case_b_seed_route_rederived(generic):
    """The seed's chain 18-28 / 42b with eq. 22 re-derived equals the direct condensation;
    eq. 22 as printed does not (DESIGN §4.2 erratum, confirmed)."""
    ref = seed_case_b(generic)
    K, M = seed_case_b_chain(ref)
    Mb = ref["M"].copy()
    _, root, angles = configuration("b", generic)
    pose, points, _ = forward(CASES["b"][0], root, angles)
    x0, m0, I0 = com(CASES["b"][0], pose, "R0")
    G0 = G_of(x0 - points["j0"])
    Mb[:6, :6] -= G0.T @ dyad(m0, I0) @ G0
    # the route's inverses (1x1 S, 6x6 Z) against the 7x7 solve: both within 10 eps cond of
    # their block (the 7x7's bounds the 6x6 Schur complement's, by interlacing), plus products
    W, c = ref["W"], ref["solve"]
    assert rel_err(K, ref["K"]) <= 2 * chain_tol(ref["K"], W.T, ref["Kw"], W, solve=c)
    assert rel_err(M, Mb) <= 2 * chain_tol(Mb, W.T, ref["Mw"], W, solve=c)
    Kp, _ = seed_case_b_chain(ref, printed=True)
    assert rel_err(Kp, ref["K"]) > 1e-3  # the erratum is O(1) (measured 8.7e2)
