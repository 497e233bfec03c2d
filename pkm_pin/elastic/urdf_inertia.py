"""The URDF inertia of a flexible link kept exactly (``mass = "urdf-exact"``, docs §4.1).

In ``urdf`` mode a flexible link carries its URDF mass as one uniform density along its beams
(:mod:`pkm_pin.elastic.layout`); its centre of mass and rotational inertia are the beams', not
the URDF's. ``urdf-exact`` puts the difference back, element by element, so that every rigid
motion of the link carries exactly the URDF spatial inertia. About the link's joint node ``O``,
joint-frame axes, ``[linear; angular]`` (the nodal order):

    I_urdf = G(c - O)^T diag(m 1, I_c) G(c - O)         (URDF mass m, CoM c, I_c about c)
    I_beams = sum_e X_e^T M_e X_e,   X_e = [G(x_1 - O); G(x_2 - O)]

with ``M_e`` the element mass matrices (consistent or lumped, rotary inertia as the spec says)
and ``x_1, x_2`` the element's nodes. Both have the mass ``m``; the correction
``dI = I_urdf - I_beams`` has zero mass and is in general indefinite: added as one lumped 6x6
it makes M indefinite on real arms (measured on the UR5's upper arm, the Panda's links 2, 4).
It is carried instead by moving the beams' mass, node by node, rigidly towards the URDF body:

1. each node's sections carry their mass at the offset ``d_k = c + alpha (x_k - c_b) - x_k``
   (``c_b`` the beams' centre of mass): the mass cloud is the beams' moved onto ``c`` and
   shrunk by ``alpha``, ``M_e' = G_e^T M_e G_e`` with ``G_e = diag(G(d_1), G(d_2))`` in element
   axes (seed eq. 7's rigid offset). A congruence: ``M_e'`` stays positive definite, and the
   first moment becomes the URDF's, ``m (c - O)``;
2. the rotational remainder ``J = rot(I_urdf - sum_e X_e^T M_e' X_e)`` (symmetric 3x3, the
   same about any point) is spread over the elements in proportion to their mass, half on
   each node's rotation block. ``alpha = 1`` (a uniform eccentricity) unless ``J`` then has a
   negative eigenvalue (the URDF mass is more compact than the beams: a beam path tilted from
   the link's body); then the largest ``alpha`` in [0, 1] with ``J >= 0`` (bisection).

Then ``sum_e X_e^T M_e' X_e = I_urdf`` to round-off. When even ``alpha = 0`` leaves ``J``
negative (a section whose own torsional or rotary inertia exceeds the URDF's) the link's mass
block (its elements on its nodes) may be indefinite: then the link is refused
(:class:`~pkm_pin.errors.SpecError`, naming the link and the remedies). The correction lives
in the local element mass matrices, built once per layout and mass model
(``Layout.plans.local_matrices``): no per-pose cost; the loads of a rigid motion
(:mod:`pkm_pin.elastic.loads`) use the same element matrices, so gravity sees the URDF centre
of mass.
"""

from __future__ import annotations

import numpy as np

from pkm_pin.elastic.beam import element_frames, to_world
from pkm_pin.errors import SpecError
from pkm_pin.geometry import G, G_batch
from pkm_pin.robot.inertia import link_inertias
from pkm_pin.robot.tree import LinkTree

__all__ = ["EXACT_MODES", "PD_RTOL", "exact_bodies", "urdf_spatial_inertia", "with_urdf_inertia"]

#: link mass modes whose URDF inertia is kept exactly (module docstring)
EXACT_MODES = ("urdf-exact",)
#: a link's mass block is positive definite when its smallest eigenvalue exceeds this fraction
#: of its largest
PD_RTOL = 1e-12
#: bisection steps for the largest scale ``alpha`` of the mass cloud (module docstring)
ALPHA_STEPS = 40


def exact_bodies(lay) -> list[int]:
    """Indices of the flexible bodies of ``lay`` whose mass mode is in :data:`EXACT_MODES`."""
    return [
        i
        for i, b in enumerate(lay.bodies)
        if b.kind == "flexible" and b.spec is not None and b.spec.mass in EXACT_MODES
    ]


def urdf_spatial_inertia(lay, body, point, tree=None, inertias=None) -> np.ndarray:
    """URDF spatial inertia of a body about ``point`` (m, in the body's joint frame).

    Args:
        lay: the layout.
        body: one of its bodies (its URDF links: the link and the massless links merged in).
        point: (3,) reference point in the frame of the body's joint (m).
        tree, inertias: the robot's :class:`~pkm_pin.robot.tree.LinkTree` and
            :func:`~pkm_pin.robot.inertia.link_inertias` (computed when None).

    Returns:
        (6, 6) ``sum G(c - O)^T diag(m 1, R I_c R^T) G(c - O)`` over the body's links, joint-frame
        axes, ``[linear; angular]`` (kg, kg m, kg m^2).
    """
    model = lay.robot.model
    tree = LinkTree(model) if tree is None else tree
    inertias = link_inertias(model) if inertias is None else inertias
    out = np.zeros((6, 6))
    for link in body.links:
        inertia = inertias[link]
        if inertia.mass <= 0.0:
            continue
        M = tree.link_in_joint(link)
        R = np.array(M.rotation)
        D = np.zeros((6, 6))
        D[:3, :3] = inertia.mass * np.eye(3)
        D[3:, 3:] = R @ np.array(inertia.inertia) @ R.T
        Gc = G(M.act(np.array(inertia.lever)) - np.asarray(point, float))
        out += Gc.T @ D @ Gc
    return out


def _first_moment(I6):
    """``m (c - O)`` of a spatial inertia about ``O``: its block ``[3:, :3]`` is ``m [c - O]x``."""
    return np.array([I6[5, 1], I6[3, 2], I6[4, 0]])


def _rigid_inertia(Mj, X):
    """``sum_e X_e^T M_e X_e`` of (n, 12, 12) element masses and (n, 12, 6) rigid maps."""
    return np.einsum("eji,ejk,ekl->il", X, Mj, X)


def _diag6(R):
    """(n, 12, 12) ``diag(R, R, R, R)`` of (n, 3, 3) rotations (or rigid offsets' G, 6x6)."""
    n, k = R.shape[0], R.shape[1]
    T = np.zeros((n, 12, 12))
    for i in range(12 // k):
        T[:, k * i : k * i + k, k * i : k * i + k] = R
    return T


def _body_block(lay, Mj, el):
    """The mass block (6 n x 6 n) of elements ``el`` (n_e, 2) on their nodes, and the nodes."""
    nodes = np.unique(el)
    index = {int(n): k for k, n in enumerate(nodes)}
    B = np.zeros((6 * len(nodes), 6 * len(nodes)))
    off = np.arange(6)
    for e, (a, b) in zip(Mj, el):
        d = np.concatenate([6 * index[int(a)] + off, 6 * index[int(b)] + off])
        B[np.ix_(d, d)] += e
    return B, nodes


def _check_definite(body, B, J):
    """Refuse a link whose corrected mass block is not positive definite."""
    ev = np.linalg.eigvalsh(0.5 * (B + B.T))
    if ev[0] > PD_RTOL * ev[-1]:
        return
    jv, jw = np.linalg.eigh(J)
    axis = np.round(jw[:, 0], 3).tolist()
    raise SpecError(
        f'link {body.name!r}: mass = "urdf-exact" makes its mass matrix indefinite (smallest '
        f"eigenvalue {ev[0] / ev[-1]:.2e} of the largest): its URDF rotational inertia is "
        f"{-jv[0]:.3g} kg m^2 short of its beams' along {axis} (joint-frame axes) even with "
        "their mass moved onto its centre of mass: the section's own torsional or rotary "
        "inertia is too large. Use a thinner section, rotary_inertia = false, or "
        'mass = "urdf" (uniform beams with the URDF mass; centre of mass and inertia not kept)'
    )


def _shifted(Ml, Rb, X, el, x, c, c_b, alpha):
    """Element masses with each node's sections carrying their mass at the offset
    ``d_k = c + alpha (x_k - c_b) - x_k`` (joint frame), and their rigid inertia about O."""
    d = c + alpha * (x - c_b) - x  # (n_nodes, 3) by local node index
    da, db = (np.einsum("eji,ej->ei", Rb, d[el[:, s]]) for s in (0, 1))  # element axes
    Ge = np.zeros((len(el), 12, 12))
    Ge[:, :6, :6], Ge[:, 6:, 6:] = G_batch(da), G_batch(db)
    Ms = Ge.transpose(0, 2, 1) @ Ml @ Ge
    return Ms, _rigid_inertia(to_world(Ms, Rb), X)


def _correct_body(lay, body_index, Ml, Rl, mine, robot_data):
    """The corrected local element masses of one body (module docstring, steps 1-2)."""
    body = lay.bodies[body_index]
    el = lay.elements[mine]
    O = lay.node_local[body.nodes[0]]
    I_u = urdf_spatial_inertia(lay, body, O, *robot_data)
    m = I_u[0, 0]
    Ml = Ml[mine]
    if m <= 0.0:  # a massless link: massless beams, nothing to keep
        return Ml
    nodes, local = np.unique(el, return_inverse=True)
    local = local.reshape(el.shape)
    x = lay.node_local[nodes] - O
    X = np.concatenate([G_batch(x[local[:, 0]]), G_batch(x[local[:, 1]])], axis=1)
    Rb = Rl[mine]
    I_b = _rigid_inertia(to_world(Ml, Rb), X)
    c, c_b = _first_moment(I_u) / m, _first_moment(I_b) / I_b[0, 0]

    def remainder(alpha):
        Ms, I_s = _shifted(Ml, Rb, X, local, x, c, c_b, alpha)
        rest = I_u - I_s
        return Ms, 0.5 * (rest[3:, 3:] + rest[3:, 3:].T)

    floor = -PD_RTOL * np.trace(I_b[3:, 3:])  # J >= 0 up to round-off

    def positive(J):
        return np.linalg.eigvalsh(J)[0] >= floor

    Ms, J = remainder(1.0)
    if not positive(J):  # the largest alpha in [0, 1] keeping J >= 0
        lo, hi = 0.0, 1.0
        for _ in range(ALPHA_STEPS):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if positive(remainder(mid)[1]) else (lo, mid)
        Ms, J = remainder(lo)
    w = np.trace(Ml[:, :3, :3], axis1=1, axis2=2)  # 3 m_e: the elements' mass shares
    Jl = (0.5 * w / w.sum())[:, None, None] * (Rb.transpose(0, 2, 1) @ J @ Rb)
    Ms[:, 3:6, 3:6] += Jl
    Ms[:, 9:12, 9:12] += Jl
    B, _ = _body_block(lay, to_world(Ms, Rb), el)
    _check_definite(body, B, J)
    return Ms


def with_urdf_inertia(lay, KM) -> np.ndarray:
    """Local element matrices with the URDF inertia of the ``urdf-exact`` links kept.

    Args:
        lay: the layout.
        KM: (2 n_el, 12, 12) local element stiffness then mass matrices (element axes).

    Returns:
        ``KM`` itself when no link is in ``urdf-exact`` mode, else a read-only copy whose mass
        matrices of those links' elements carry the correction (module docstring).

    Raises:
        SpecError: a link whose corrected mass matrix is not positive definite.
    """
    bodies = exact_bodies(lay)
    if not bodies:
        return KM
    n = KM.shape[0] // 2
    el = lay.elements
    Rl, _ = element_frames(lay.node_local[el[:, 0]], lay.node_local[el[:, 1]], lay.el_props.ref)
    Ml = KM[n:].copy()
    owner = lay.node_body[el[:, 0]]
    robot_data = LinkTree(lay.robot.model), link_inertias(lay.robot.model)
    for b in bodies:
        mine = owner == b
        Ml[mine] = _correct_body(lay, b, Ml, Rl, mine, robot_data)
    out = np.concatenate([KM[:n], Ml])
    out.setflags(write=False)
    return out
