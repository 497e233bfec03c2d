"""What the mode viewer draws and how it moves (pure numpy: no meshcat server involved).

Everything is placed in world coordinates at the configuration of the analysis
(``model.structure``). A displacement field ``x = s phi`` (``phi``: (n_nodes, 6) nodal
``[ux uy uz rx ry rz]``, world axes; ``s`` a scalar) moves every object attached to node ``k``
(rest position ``c_k``) rigidly: a point ``p`` goes to ``c_k + s u_k + exp([s r_k]x) (p - c_k)``,
``exp([r]x)`` being the rotation by ``|r|`` about ``r`` (small rotations are its first order).

* rigid bodies (and their visual meshes) follow their centre-of-mass node;
* a flexible link's visual meshes are cut per node: triangles longer than the link's element
  length are bisected first (:func:`refine`), then each triangle follows the node nearest to
  it along the link's beam chain (projection on the chain's elements), so the mesh bends with
  the beam (as rigid pieces, one per node);
* the ground's meshes (links fixed to the world) do not move;
* a beam element (a tube of its real section, meshcat's cylinder axis is local +Y) joins its
  two displaced nodes: centre at their midpoint, axis along their chord, length scaled
  (``scale = [1, L/L0, 1]``), turned about the axis by the mean of the two nodal rotations.

A *view* (one mode, or a static deflection) samples ``s`` at ``frames + 1`` keyframes over one
period ``T``: ``s = a sin(2 pi t/T)`` for a mode, ``s = a (1 - cos(2 pi t/T)) / 2`` (0 -> a -> 0)
for a static deflection. :func:`auto_factor` picks ``a`` so the motion is visible.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from .errors import UnknownNameError

#: default largest nodal translation of a view, as a fraction of the robot's size
AUTO_FRACTION = 0.08
#: the automatic factor also keeps the largest nodal rotation below this (rad)
MAX_ROTATION = 0.35
#: keyframes per period (a multiple of 4: t = T/4 is a keyframe)
FRAMES = 32
#: animation period (s of animation time, not the physical period)
PERIOD = 2.0

COLORS = {"beam": 0x2f6fd0, "node": 0xf5c518, "com": 0xe8590c, "ground": 0x3a3a3a,
          "arm": 0x7a7a7a, "reference": 0xb8b8b8}


@dataclass(frozen=True)
class Part:
    """One drawable object.

    Attributes:
        name: path inside its folder, e.g. ``"skeleton/nodes/12"`` (``/`` separates folders).
        shape: ``"mesh"``, ``"cylinder"`` (axis local +Y), ``"sphere"`` or ``"box"``.
        size: cylinder ``(length, radius)``, sphere ``(radius,)``, box ``(lx, ly, lz)``.
        motion: ``"node"`` (rigid with ``node``), ``"beam"`` (between the nodes of ``element``)
            or ``"static"``.
        node: the node it follows (``motion == "node"``), else -1.
        element: the beam element it draws (``motion == "beam"``), else -1.
        rest_R, rest_t: placement at rest (world): ``p_world = rest_R p_local + rest_t``.
        vertices, faces: mesh data in the part's local frame (meshes only).
        color, opacity: material (0xRRGGBB, 0..1).
    """

    name: str
    shape: str
    motion: str
    rest_R: np.ndarray
    rest_t: np.ndarray
    size: tuple = ()
    node: int = -1
    element: int = -1
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    color: int = 0xcccccc
    opacity: float = 1.0


@dataclass
class Scene:
    """The drawable robot at the configuration of the analysis.

    Attributes:
        layout, structure: of the model.
        moving: parts drawn once per view (they follow the displacement field).
        static: parts drawn once (ground: base meshes, clamped node, fixed arms).
        reference: the undeformed skeleton (beams and arms), drawn once, faint.
        size: the robot's size (m), diagonal of the bounding box of nodes and meshes.
        center: centre of that box (m).
        points: (n, 3) sample of the robot's points (camera framing).
    """

    layout: object
    structure: object
    moving: list = field(default_factory=list)
    static: list = field(default_factory=list)
    reference: list = field(default_factory=list)
    size: float = 1.0
    center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    points: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))


# ------------------------------------------------------------------------------ triangles
def _rings(radius_of, z_of, n_around):
    """Vertices and faces of a surface of revolution about z through ``len(z_of)`` rings."""
    a = 2 * np.pi * np.arange(n_around) / n_around
    V = np.concatenate([np.column_stack([r * np.cos(a), r * np.sin(a), np.full(n_around, z)])
                        for r, z in zip(radius_of, z_of)])
    F = []
    for i in range(len(z_of) - 1):
        for j in range(n_around):
            a0, a1 = i * n_around + j, i * n_around + (j + 1) % n_around
            F += [(a0, a1, a1 + n_around), (a0, a1 + n_around, a0 + n_around)]
    return V, np.array(F, int)


def _capped(V, F, n_around, z_bottom, z_top):
    """Close a surface of revolution: fans from its first and last rings to apexes on the axis."""
    n = len(V)
    bottom, top = n, n + 1
    fans = [(bottom, (j + 1) % n_around, j) for j in range(n_around)]
    fans += [(top, n - n_around + j, n - n_around + (j + 1) % n_around) for j in range(n_around)]
    return np.vstack([V, [(0.0, 0.0, z_bottom), (0.0, 0.0, z_top)]]), np.vstack([F.reshape(-1, 3), fans])


def _sphere(radius, n=24):
    lat = np.linspace(-np.pi / 2, np.pi / 2, n // 2 + 1)[1:-1]
    V, F = _rings(radius * np.cos(lat), radius * np.sin(lat), n)
    return _capped(V, F, n, -radius, radius)


def _box(half):
    hx, hy, hz = half
    V = np.array([(x, y, z) for x in (-hx, hx) for y in (-hy, hy) for z in (-hz, hz)], float)
    F = np.array([(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
                  (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)], int)
    return V, F


def geometry_triangles(geom) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices (n, 3) and triangles (m, 3) of a coal geometry, in its own frame (m).

    Meshes (BVH, already scaled by pinocchio) and convex hulls are read as they are; boxes,
    spheres, ellipsoids, cylinders, cones and capsules (axis z) are triangulated. Returns None
    for anything else (planes, octrees, ...).
    """
    import coal

    n = 32
    if isinstance(geom, coal.BVHModelBase):
        if geom.num_tris == 0:
            return None
        F = np.array([[t[0], t[1], t[2]] for t in (geom.tri_indices(k) for k in range(geom.num_tris))], int)
        return np.asarray(geom.vertices(), float), F
    if isinstance(geom, coal.Box):
        return _box(np.asarray(geom.halfSide, float))
    if isinstance(geom, coal.Sphere):
        return _sphere(geom.radius)
    if isinstance(geom, coal.Ellipsoid):
        V, F = _sphere(1.0)
        return V * np.asarray(geom.radii, float), F
    if isinstance(geom, coal.Cylinder):
        h, r = geom.halfLength, geom.radius
        V, F = _rings([r, r], [-h, h], n)
        return _capped(V, F, n, -h, h)
    if isinstance(geom, coal.Cone):  # apex at +halfLength
        h, r = geom.halfLength, geom.radius
        V, F = _rings([r], [-h], n)
        return _capped(V, F, n, -h, h)
    if isinstance(geom, coal.Capsule):
        h, r = geom.halfLength, geom.radius
        lat = np.linspace(-np.pi / 2, np.pi / 2, 13)[1:-1]
        lo, hi = lat[lat < 0], lat[lat > 0]
        z = np.concatenate([-h + r * np.sin(lo), [-h, h], h + r * np.sin(hi)])
        rad = np.concatenate([r * np.cos(lo), [r, r], r * np.cos(hi)])
        V, F = _rings(rad, z, n)
        return _capped(V, F, n, -h - r, h + r)
    if isinstance(geom, coal.ConvexBase):
        P = np.asarray(geom.points(), float)
        if hasattr(geom, "polygons") and getattr(geom, "num_polygons", 0):
            F = np.array([[t[0], t[1], t[2]] for t in (geom.polygons(k) for k in range(geom.num_polygons))], int)
            return P, F
        from scipy.spatial import ConvexHull

        return P, ConvexHull(P).simplices
    return None


# ----------------------------------------------------------------------------- rotations
def rest_frame_of_axis(axis, ref=None) -> np.ndarray:
    """A rotation whose local +Y is ``axis`` (meshcat's cylinder axis); local Z near ``ref``."""
    y = np.asarray(axis, float) / np.linalg.norm(axis)
    z = np.array([0.0, 0.0, 1.0]) if ref is None else np.asarray(ref, float)
    z = z - (z @ y) * y
    if np.linalg.norm(z) < 1e-9:
        z = np.array([1.0, 0.0, 0.0]) - y[0] * y
    z /= np.linalg.norm(z)
    return np.column_stack([np.cross(y, z), y, z])


def _align(a, b) -> Rotation:
    """(F,) minimal rotations taking unit vectors a (F, 3) onto b (F, 3)."""
    c = np.cross(a, b)
    s = np.linalg.norm(c, axis=1)
    ang = np.arctan2(s, np.einsum("ij,ij->i", a, b))
    axis = np.where(s[:, None] > 1e-300, c / np.maximum(s, 1e-300)[:, None], 0.0)
    return Rotation.from_rotvec(axis * ang[:, None])


def _quat(rot: Rotation) -> np.ndarray:
    """(F, 4) quaternions ``[x y z w]`` (three.js order) with w >= 0."""
    q = rot.as_quat()
    return np.where(q[:, 3:4] < 0, -q, q)


# -------------------------------------------------------------------------------- motion
def part_motion(part: Part, structure, shape: np.ndarray, s: np.ndarray):
    """Placements of a part under the displacement fields ``s_f * shape`` (f = 0..F-1).

    Args:
        part: the part.
        structure: the placed structure (rest node positions ``structure.nodes``).
        shape: (n_nodes, 6) nodal displacements ``[u r]`` (world axes).
        s: (F,) scalars.

    Returns:
        ``(position (F, 3), quaternion (F, 4) [x y z w], scale (F, 3) or None)``: the world
        placement of the part's local frame; scale only for beams (``[1, L/L0, 1]``).
    """
    s = np.asarray(s, float).reshape(-1)
    if part.motion == "static":
        F = s.size
        return np.tile(part.rest_t, (F, 1)), np.tile(_quat(Rotation.from_matrix(part.rest_R[None])), (F, 1)), None
    nodes = structure.nodes
    if part.motion == "node":
        k = part.node
        rot = Rotation.from_rotvec(s[:, None] * shape[k, 3:])
        pos = nodes[k] + s[:, None] * shape[k, :3] + rot.apply(part.rest_t - nodes[k])
        return pos, _quat(rot * Rotation.from_matrix(part.rest_R)), None
    i, j = structure.layout.elements[part.element]
    Pi = nodes[i] + s[:, None] * shape[i, :3]
    Pj = nodes[j] + s[:, None] * shape[j, :3]
    d = Pj - Pi
    L = np.linalg.norm(d, axis=1)
    mid = Rotation.from_rotvec(s[:, None] * 0.5 * (shape[i, 3:] + shape[j, 3:]))
    axis0 = part.rest_R[:, 1]
    rot = _align(mid.apply(axis0), d / L[:, None]) * mid
    L0 = np.linalg.norm(nodes[j] - nodes[i])
    scale = np.column_stack([np.ones_like(L), L / L0, np.ones_like(L)])
    return 0.5 * (Pi + Pj), _quat(rot * Rotation.from_matrix(part.rest_R)), scale


def time_function(kind: str, frames: int = FRAMES) -> np.ndarray:
    """(frames + 1,) unit time function at keyframes f = 0..frames (t = f T / frames).

    ``"mode"``: ``sin(2 pi f / frames)``; ``"static"``: ``(1 - cos(2 pi f / frames)) / 2``.
    """
    if kind not in ("mode", "static"):
        raise ValueError(f"kind must be 'mode' or 'static', got {kind!r}")
    th = 2 * np.pi * np.arange(frames + 1) / frames
    out = np.sin(th) if kind == "mode" else 0.5 * (1.0 - np.cos(th))
    if frames % 4 == 0:  # exact at the quarter points (float sin(pi) is 1.2e-16, not 0)
        out[:: frames // 4] = (0.0, 1.0, 0.0, -1.0, 0.0) if kind == "mode" else (0.0, 0.5, 1.0, 0.5, 0.0)
    return out


def shape_extent(shape: np.ndarray) -> tuple[float, float]:
    """Largest nodal translation norm (m per unit) and rotation norm (rad per unit) of a shape."""
    shape = np.asarray(shape, float)
    return (float(np.linalg.norm(shape[:, :3], axis=1).max(initial=0.0)),
            float(np.linalg.norm(shape[:, 3:], axis=1).max(initial=0.0)))


def auto_factor(shape: np.ndarray, size: float, fraction: float = AUTO_FRACTION,
                max_rotation: float = MAX_ROTATION) -> float:
    """Factor ``a`` of ``x = a phi`` whose largest nodal translation is ``fraction * size``.

    The factor is lowered if needed so that the largest nodal rotation stays below
    ``max_rotation`` (rad); a shape without any translation is scaled by its rotations only.
    """
    umax, rmax = shape_extent(shape)
    cands = []
    if umax > 0:
        cands.append(fraction * size / umax)
    if rmax > 0:
        cands.append(max_rotation / rmax)
    return float(min(cands)) if cands else 0.0


def factor_for_amplitude(shape: np.ndarray, amplitude: float) -> float:
    """Factor ``a`` whose largest nodal translation ``a max|u_k|`` is ``amplitude`` (m)."""
    umax, _ = shape_extent(shape)
    return float(amplitude) / umax if umax > 0 else 0.0


# --------------------------------------------------------------------------------- scene
def _body_index(layout, geom_obj, model) -> int | None:
    """Body of a visual geometry object: by its link name, else by its parent joint."""
    link = model.frames[geom_obj.parentFrame].name
    try:
        b = layout.body(link)
        return next(i for i, x in enumerate(layout.bodies) if x is b)
    except (UnknownNameError, StopIteration):
        pass
    cands = [i for i, b in enumerate(layout.bodies) if b.joint == geom_obj.parentJoint]
    return cands[0] if cands else None


def refine(V, F, max_edge: float, max_rounds: int = 12, max_faces: int = 2_000_000):
    """Bisect the longest edge of every triangle longer than ``max_edge`` (m), repeatedly.

    A flexible link's mesh is cut per node; a long sliver (e.g. the side of a URDF cylinder,
    one triangle from end to end) would otherwise follow a single node. Midpoints are shared
    between the triangles that split the same edge.
    """
    V, F = np.asarray(V, float), np.asarray(F, int)
    for _ in range(max_rounds):
        if len(F) > max_faces:
            break
        a, b, c = F[:, 0], F[:, 1], F[:, 2]
        lengths = np.stack([np.linalg.norm(V[b] - V[a], axis=1), np.linalg.norm(V[c] - V[b], axis=1),
                            np.linalg.norm(V[a] - V[c], axis=1)], axis=1)
        k = np.argmax(lengths, axis=1)
        long = lengths[np.arange(len(F)), k] > max_edge
        if not long.any():
            break
        T, kk = F[long], k[long]
        rows = np.arange(len(T))
        p, q, r = T[rows, kk], T[rows, (kk + 1) % 3], T[rows, (kk + 2) % 3]
        edges, inv = np.unique(np.sort(np.column_stack([p, q]), axis=1), axis=0, return_inverse=True)
        mid = len(V) + inv.ravel()
        V = np.vstack([V, 0.5 * (V[edges[:, 0]] + V[edges[:, 1]])])
        F = np.vstack([F[~long], np.column_stack([p, mid, r]), np.column_stack([mid, q, r])])
    return V, F


def _assign_to_chain(points, layout, structure, body_index) -> np.ndarray:
    """Node of a flexible body nearest to each point along its beam chain (projection)."""
    el = layout.elements[layout.node_body[layout.elements[:, 0]] == body_index]
    nodes = structure.nodes
    A, B = nodes[el[:, 0]], nodes[el[:, 1]]
    d = B - A
    L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    rel = points[:, None, :] - A[None]
    tau = np.clip(np.einsum("pej,ej->pe", rel, d) / L2, 0.0, 1.0)
    dist = np.linalg.norm(rel - tau[..., None] * d[None], axis=2)
    best = np.argmin(dist, axis=1)
    t_best = tau[np.arange(len(points)), best]
    return np.where(t_best < 0.5, el[best, 0], el[best, 1])


def _rgba_int(rgba) -> tuple[int, float]:
    c = np.clip(np.asarray(rgba, float), 0, 1)
    r, g, b = (int(round(255 * v)) for v in c[:3])
    return (r << 16) | (g << 8) | b, float(c[3]) if c.size > 3 else 1.0


def _section_part_size(section, length):
    """(shape, size) of a beam drawn with its real section (box for rectangles)."""
    if hasattr(section, "width") and hasattr(section, "height"):
        return "box", (float(section.width), float(length), float(section.height))
    return "cylinder", (float(length), 0.5 * float(section.outer_size))


def build_scene(model, *, meshes: bool = True, mesh_opacity: float = 0.5) -> Scene:
    """Parts of the robot at the configuration of ``model`` (see the module docstring).

    Args:
        model: an :class:`~pkm_pin.model.ElasticModel`.
        meshes: draw the robot's visual meshes (``robot.visual_model``) when it has them.
        mesh_opacity: opacity of the meshes (the skeleton shows through).
    """
    st = model.structure
    lay = st.layout
    robot = lay.robot
    nodes = st.nodes
    sc = Scene(lay, st)
    bodies, nb = lay.bodies, lay.node_body
    el = lay.elements
    pts = [nodes]

    # visual meshes --------------------------------------------------------------------
    vm = robot.visual_model if meshes else None
    mesh_parts = []
    if vm is not None:
        for g in vm.geometryObjects:
            tri = geometry_triangles(g.geometry)
            if tri is None:
                warnings.warn(f"viewer: geometry {g.name!r} ({type(g.geometry).__name__}) is not drawn")
                continue
            bi = _body_index(lay, g, robot.model)
            if bi is None:
                continue
            V, F = tri
            M = g.placement
            j = g.parentJoint
            Vw = (st.joint_R[j] @ (M.rotation @ V.T + M.translation[:, None])).T + st.joint_t[j]
            pts.append(Vw)
            color, opacity = _rgba_int(g.meshColor)
            opacity = min(opacity, mesh_opacity)
            body = bodies[bi]
            if body.kind == "ground":
                mesh_parts.append(("static", Part(f"visuals/{g.name}", "mesh", "static", np.eye(3), np.zeros(3),
                                                   vertices=Vw, faces=F, color=color, opacity=opacity)))
                continue
            if body.kind == "rigid":
                owner = np.full(len(F), body.nodes[0])
            else:
                mine = lay.node_body[el[:, 0]] == bi
                L_el = np.linalg.norm(nodes[el[mine, 1]] - nodes[el[mine, 0]], axis=1)
                Vw, F = refine(Vw, F, float(np.median(L_el)))
                owner = _assign_to_chain(Vw[F].mean(axis=1), lay, st, bi)
            for k in np.unique(owner):
                Fk = F[owner == k]
                used, inv = np.unique(Fk, return_inverse=True)
                mesh_parts.append(("moving", Part(
                    f"visuals/{g.name}/{int(k)}", "mesh", "node", np.eye(3), nodes[k].copy(), node=int(k),
                    vertices=Vw[used] - nodes[k], faces=inv.reshape(-1, 3), color=color, opacity=opacity)))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    sc.size = float(np.linalg.norm(hi - lo)) or 1.0
    sc.center = 0.5 * (lo + hi)
    sc.points = allp[:: max(1, len(allp) // 5000)]

    # skeleton --------------------------------------------------------------------------
    outer = [bodies[nb[a]].spec.section.outer_size for a, _ in el] if len(el) else []
    d_ref = float(np.median(outer)) if outer else 0.02 * sc.size
    for e, (a, b) in enumerate(el):
        L0 = float(np.linalg.norm(nodes[b] - nodes[a]))
        sec = bodies[nb[a]].spec.section
        shape, size = _section_part_size(sec, L0)
        R0 = st.el_R[e]
        rest_R = np.column_stack([-R0[:, 1], R0[:, 0], R0[:, 2]])  # local +Y along the beam
        c = 0.5 * (nodes[a] + nodes[b])
        name = f"skeleton/beams/{e}"
        sc.moving.append(Part(name, shape, "beam", rest_R, c, size, element=e, color=COLORS["beam"]))
        sc.reference.append(Part(f"beams/{e}", shape, "static", rest_R, c, size,
                                 color=COLORS["reference"], opacity=0.35))
    for k in range(lay.n_nodes):
        body = bodies[nb[k]]
        if body.kind == "flexible":
            r = 0.54 * body.spec.section.outer_size  # bulges out of the tube
            sc.moving.append(Part(f"skeleton/nodes/{k}", "sphere", "node", np.eye(3), nodes[k].copy(), (r,),
                                  node=k, color=COLORS["node"]))
        elif body.kind == "rigid":
            h = 1.2 * d_ref
            sc.moving.append(Part(f"skeleton/com/{k}", "box", "node", np.eye(3), nodes[k].copy(), (h, h, h),
                                  node=k, color=COLORS["com"]))
        else:
            h = 1.0 * d_ref
            sc.static.append(Part(f"skeleton/clamp/{k}", "box", "static", np.eye(3), nodes[k].copy(), (h, h, h),
                                  color=COLORS["ground"]))
    # arms: a node to the joint points of its connections when they are apart (rigid offsets)
    seen = set()
    for c, P in zip(lay.connections, st.conn_P):
        for n in (c.node_a, c.node_b):
            d = P - nodes[n]
            L = float(np.linalg.norm(d))
            key = (n, tuple(np.round(P, 9)))
            if L <= max(1e-6, 1e-3 * d_ref) or key in seen:
                continue
            seen.add(key)
            R = rest_frame_of_axis(d)
            mid = nodes[n] + 0.5 * d
            size = (L, 0.3 * d_ref)
            name = f"skeleton/arms/{len(seen) - 1}"
            if bodies[nb[n]].kind == "ground":
                sc.static.append(Part(name, "cylinder", "static", R, mid, size, color=COLORS["ground"]))
            else:
                sc.moving.append(Part(name, "cylinder", "node", R, mid, size, node=n, color=COLORS["arm"]))
            sc.reference.append(Part(f"arms/{len(seen) - 1}", "cylinder", "static", R, mid, size,
                                     color=COLORS["reference"], opacity=0.35))
    for where, p in mesh_parts:
        (sc.static if where == "static" else sc.moving).append(p)
    return sc
