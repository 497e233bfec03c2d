"""Independent FE reference for pkm_pin: UR5 with flexible steel-tube links in OpenSeesPy.

Validation only: pkm_pin never imports this module, and this module does not use pkm_pin's
geometry. The beam paths are computed here from the URDF with yourdfpy forward kinematics:
the flexible link ``k`` is the straight segment from its parent joint's origin to the next
joint's origin at ``q`` (wrist_3_link runs to the ``tool0`` frame). Every link is split in
``elements`` ``elasticBeamColumn`` elements with the consistent mass (``-cMass``); consecutive
links share the node at their common joint (a locked joint is a rigid connection); the
shoulder_pan joint origin is clamped.

Mass model (checked in OpenSees' ``ElasticBeam3d::getMass``, SRC/element/elasticBeamColumn,
and numerically in ``tests/test_opensees_ur5.py``): with ``-cMass`` the local consistent mass has
axial ``m/6 [2 1; 1 2]``, bending ``m/420 [156 22L 54 -13L ...]`` in both planes and torsion
``(rho_l J_x / A) L/6 [2 1; 1 2]`` with ``rho_l`` the mass per length, i.e. ``rho J L/3`` on the
diagonal. pkm_pin uses ``rho Ip L/3`` with the polar moment ``Ip = Iy + Iz``. For a circular
tube ``J = Ip`` exactly, so the two mass matrices are identical term by term and no nodal
correction is needed (for a non-circular section they would differ, ``J != Ip``).

Run ``python -m validation.opensees_ur5`` (from the repository root) to print the comparison
table and the timings and to write ``validation/opensees_ur5.md``.
"""

from __future__ import annotations

import functools
import math
import statistics
import time
from pathlib import Path

import numpy as np

# UR5 serial chain: flexible link -> the frame its beam runs to (the next joint's child link
# frame, which coincides with that joint's origin at any q, or the tool frame for the last).
UR5_CHAIN = (
    ("shoulder_link", "upper_arm_link"),
    ("upper_arm_link", "forearm_link"),
    ("forearm_link", "wrist_1_link"),
    ("wrist_1_link", "wrist_2_link"),
    ("wrist_2_link", "wrist_3_link"),
    ("wrist_3_link", "tool0"),
)

STEEL = {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}

Q_VALIDATION = (
    np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2]),
    np.array([-0.8, -0.5, -1.9, 1.1, -1.3, 2.4]),
)


def tube_section(D: float, t: float) -> dict[str, float]:
    """Area and second/polar moments of a circular tube of outer diameter ``D``, wall ``t``."""
    d = D - 2.0 * t
    A = math.pi / 4.0 * (D**2 - d**2)
    I = math.pi / 64.0 * (D**4 - d**4)
    return {"A": A, "Iy": I, "Iz": I, "J": 2.0 * I}


@functools.cache
def _ur5_urdf_path() -> str:
    import pkm_pin as pp  # only to locate the installed URDF file, not for geometry

    return str(pp.load_robot("ur5", geometry=False).urdf_path)


@functools.cache
def _ur5_urdf():
    import yourdfpy

    return yourdfpy.URDF.load(_ur5_urdf_path(), build_scene_graph=True, load_meshes=False)


def ur5_link_paths(q) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Straight beam path of every UR5 link at ``q``: ``(link, start, end)`` in the URDF root frame.

    ``start`` is the world origin of the link's frame (= its parent joint's origin), ``end``
    the origin of the next link's frame (= the next joint's origin) or of ``tool0``.
    """
    urdf = _ur5_urdf()
    urdf.update_cfg(np.asarray(q, dtype=float))
    root = urdf.base_link
    pos = {}
    for a, b in UR5_CHAIN:
        for name in (a, b):
            if name not in pos:
                pos[name] = np.array(urdf.get_transform(name, root)[:3, 3], dtype=float)
    return [(a, pos[a], pos[b]) for a, b in UR5_CHAIN]


def _vecxz(direction: np.ndarray) -> tuple[float, float, float]:
    """A vector in the local x-z plane: the world axis least aligned with the element."""
    k = int(np.argmin(np.abs(direction)))
    v = np.zeros(3)
    v[k] = 1.0
    return tuple(float(c) for c in v)


def _freqs_from_eigen(n_modes: int, solver: str | None) -> np.ndarray:
    import openseespy.opensees as ops

    lam = ops.eigen(solver, n_modes) if solver else ops.eigen(n_modes)
    lam = np.asarray(lam, dtype=float)
    return np.sqrt(np.maximum(lam, 0.0)) / (2.0 * math.pi)


def build_chain(segments, elements: int, sec: dict[str, float], mat=STEEL) -> int:
    """Build (after ``wipe``) an OpenSees model of a chain of straight beams.

    ``segments`` is a list of ``(start, end)`` points; consecutive segments share their common
    node (rigid connection); the first start point is clamped. Returns the number of nodes.
    """
    import openseespy.opensees as ops

    E, rho = mat["E"], mat["rho"]
    G = E / (2.0 * (1.0 + mat["nu"]))
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    tag = 1
    ops.node(tag, *map(float, segments[0][0]))
    ops.fix(tag, 1, 1, 1, 1, 1, 1)
    ele = 0
    for s, (p0, p1) in enumerate(segments, start=1):
        p0 = np.asarray(p0, float)
        p1 = np.asarray(p1, float)
        d = p1 - p0
        L = float(np.linalg.norm(d))
        if L <= 0.0:
            raise ValueError(f"segment {s} has zero length")
        ops.geomTransf("Linear", s, *_vecxz(d / L))
        for k in range(1, elements + 1):
            i = tag
            tag += 1
            ops.node(tag, *map(float, p0 + d * (k / elements)))
            ele += 1
            ops.element(
                "elasticBeamColumn",
                ele,
                i,
                tag,
                sec["A"],
                E,
                G,
                sec["J"],
                sec["Iy"],
                sec["Iz"],
                s,
                "-mass",
                rho * sec["A"],
                "-cMass",
            )
    return tag


def opensees_frequencies(
    q,
    n_modes: int = 10,
    elements: int = 4,
    D: float = 0.06,
    t: float = 0.004,
    solver: str | None = None,
) -> np.ndarray:
    """Lowest ``n_modes`` natural frequencies (Hz) of the UR5, all links steel tubes, joints locked.

    Geometry from yourdfpy forward kinematics at ``q`` (see module docstring); OpenSees model
    wiped and rebuilt on every call. ``solver`` is passed to ``ops.eigen``: ``None`` is the
    default symmetric band ARPACK solver (agrees with pkm_pin to ~1e-11), ``"-fullGenLapack"``
    the dense unsymmetric QZ solver (agrees to ~1e-9: QZ loses a little on the low modes).
    """
    segs = [(p0, p1) for _, p0, p1 in ur5_link_paths(q)]
    build_chain(segs, elements, tube_section(D, t))
    return _freqs_from_eigen(n_modes, solver)


def opensees_tip_forces(
    q, wrench, elements: int = 4, D: float = 0.06, t: float = 0.004
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Element end forces of the UR5 frame (as :func:`opensees_frequencies`) under a wrench
    ``[F; C]`` (N, N m, world) on its last node (tool0), by a linear static analysis.

    Returns:
        Per element ``(p_i, p_j, axes, local_force)``: its end points (m), its local axes as
        the columns of a 3x3 (OpenSees' ``LinearCrdTransf3d``: ``y = vecxz x x``,
        ``z = x x y``) and ``eleResponse(e, "localForce")`` (12: the forces and moments the
        nodes apply to the element at i then j, local axes).
    """
    import openseespy.opensees as ops

    segs = [(p0, p1) for _, p0, p1 in ur5_link_paths(q)]
    last = build_chain(segs, elements, tube_section(D, t))
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(last, *map(float, wrench))
    ops.system("FullGeneral")
    ops.numberer("Plain")
    ops.constraints("Plain")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees static analysis failed")
    out = []
    for e in ops.getEleTags():
        i, j = ops.eleNodes(e)
        pi, pj = np.array(ops.nodeCoord(i)), np.array(ops.nodeCoord(j))
        x = (pj - pi) / np.linalg.norm(pj - pi)
        y = np.cross(_vecxz(x), x)
        y /= np.linalg.norm(y)
        axes = np.column_stack([x, y, np.cross(x, y)])
        out.append((pi, pj, axes, np.array(ops.eleResponse(e, "localForce"), float)))
    return out


def cantilever_frequencies(
    L: float = 1.0,
    elements: int = 8,
    n_modes: int = 6,
    D: float = 0.06,
    t: float = 0.004,
    direction=(1.0, 0.0, 0.0),
    solver: str | None = None,
) -> np.ndarray:
    """Frequencies (Hz) of one straight clamped-free steel tube of length ``L`` in OpenSees."""
    u = np.asarray(direction, float)
    u = u / np.linalg.norm(u)
    build_chain([(np.zeros(3), L * u)], elements, tube_section(D, t))
    return _freqs_from_eigen(n_modes, solver)


def pkm_pin_frequencies(
    q, n_modes: int = 10, elements: int = 4, D: float = 0.06, t: float = 0.004, layout=None
) -> np.ndarray:
    """The same problem solved by pkm_pin (``condensation="none"``, consistent mass)."""
    import pkm_pin as pp

    if layout is None:
        layout = pkm_pin_layout(elements, D, t)
    model = pp.build_model(layout, np.asarray(q, float), condensation="none", mass="consistent")
    return np.asarray(pp.compute_modes(model, n_modes).frequencies_hz, dtype=float)


def pkm_pin_layout(elements: int = 4, D: float = 0.06, t: float = 0.004):
    import pkm_pin as pp
    from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
    from pkm_pin.spec.sections import Tube

    robot = pp.load_robot("ur5", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=pp.MATERIALS["steel"], section=Tube(D, t), elements=elements, mass="material"
        ),
        links={"wrist_3_link": {"tip": "tool0"}},
    )
    return pp.build_layout(robot, spec)


def _interleaved_times(fns: dict, runs: int) -> dict[str, list[float]]:
    """Wall times of each callable, run in turn ``runs`` times (load spikes hit all alike)."""
    times = {k: [] for k in fns}
    for _ in range(runs):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return times


def main(runs: int = 25, n_modes: int = 10, write: bool = True) -> str:
    from importlib.metadata import version

    import pinocchio

    layout = pkm_pin_layout()
    lines = [
        "# OpenSeesPy vs pkm_pin: UR5, all links flexible steel tubes, joints locked",
        "",
        "Generated by `python -m validation.opensees_ur5`. Tube D = 60 mm, t = 4 mm, steel "
        "E = 210 GPa, nu = 0.3, rho = 7850 kg/m^3; 4 Euler-Bernoulli elements per link, "
        "consistent mass, base (shoulder_pan origin) clamped, wrist_3_link to tool0. "
        'pkm_pin: `condensation="none"`, `mass="consistent"`. OpenSees '
        f"{version('openseespy')}: `elasticBeamColumn ... -cMass`, geometry from "
        "yourdfpy forward kinematics (independent of pkm_pin), `eigen` with the default "
        "(ARPACK) solver; the last column repeats the OpenSees solve with `-fullGenLapack`.",
        "",
    ]
    worst = worst_lp = 0.0
    for q in Q_VALIDATION:
        f_pp = pkm_pin_frequencies(q, n_modes, layout=layout)
        f_os = opensees_frequencies(q, n_modes)
        f_lp = opensees_frequencies(q, n_modes, solver="-fullGenLapack")
        rel = np.abs(f_os - f_pp) / f_pp
        rel_lp = np.abs(f_lp - f_pp) / f_pp
        worst = max(worst, float(rel.max()))
        worst_lp = max(worst_lp, float(rel_lp.max()))
        lines += [
            f"## q = {np.array2string(q, separator=', ')}",
            "",
            "| mode | pkm_pin (Hz) | OpenSees (Hz) | rel. diff | rel. diff, fullGenLapack |",
            "|---:|---:|---:|---:|---:|",
        ]
        for k in range(n_modes):
            lines.append(
                f"| {k + 1} | {f_pp[k]:.9f} | {f_os[k]:.9f} | {rel[k]:.1e} | {rel_lp[k]:.1e} |"
            )
        lines.append("")
    lines += [
        f"Largest relative difference: {worst:.1e} with the default solver, "
        f"{worst_lp:.1e} with fullGenLapack (criterion 1e-4).",
        "",
    ]

    # timings: per pose, both sides rebuilt from scratch for the pose, runs interleaved
    lines += [
        f"## Timing per pose ({runs} interleaved runs each)",
        "",
        "| q | code | what is timed | median (ms) | min (ms) |",
        "|---|---|---|---:|---:|",
    ]
    what = {
        "pkm_pin": "build_model + compute_modes",
        "OpenSees": "FK + wipe + build + eigen (default ARPACK)",
        "OpenSees fullGenLapack": "FK + wipe + build + eigen -fullGenLapack",
    }
    for q in Q_VALIDATION:
        times = _interleaved_times(
            {
                "pkm_pin": lambda q=q: pkm_pin_frequencies(q, n_modes, layout=layout),
                "OpenSees": lambda q=q: opensees_frequencies(q, n_modes),
                "OpenSees fullGenLapack": lambda q=q: opensees_frequencies(
                    q, n_modes, solver="-fullGenLapack"
                ),
            },
            runs,
        )
        qs = np.array2string(q, precision=2, separator=",")
        for k, ts in times.items():
            lines.append(
                f"| {qs} | {k} | {what[k]} | {1e3 * statistics.median(ts):.2f} "
                f"| {1e3 * min(ts):.2f} |"
            )
    lines += [
        "",
        f"pinocchio {pinocchio.__version__}; layout (`build_layout`) built once, "
        "outside the timing; the URDF is parsed once for OpenSees as well.",
        "",
    ]
    text = "\n".join(lines)
    if write:
        Path(__file__).with_suffix(".md").write_text(text)
    return text


if __name__ == "__main__":
    print(main())
