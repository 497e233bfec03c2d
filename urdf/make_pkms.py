#!/usr/bin/env python
"""Generate the shipped parallel kinematic machines (PKMs) of ``urdf/``.

    python urdf/make_pkms.py            # writes urdf/<stem>.urdf and urdf/<stem>.toml
    python urdf/make_pkms.py --out DIR  # the same files into DIR (used by the tests)
    python urdf/make_pkms.py --check    # also sample the workspace and print conditioning
    python urdf/make_pkms.py --variants --out DIR  # also the non-shipped variants (into DIR)

Every robot is an ordinary URDF whose joints form a spanning tree of the mechanism, plus the
``pkm:`` extension of ``urdf/README.md`` (loop joints, actuated joints, task frame, named poses)
and a TOML elastic specification beside it with the same stem. Dimensions below are the single
source of truth: the URDF inertias are computed from the same tube/box dimensions and
materials that the TOML gives to the elastic model (``mass = "material"``: beam mass
``rho A L``), so an outside FE model rebuilt from URDF + TOML sees the same robot.

Only pinocchio and numpy are used. The output is deterministic (no random numbers,
numbers written with ``repr`` so they read back bit for bit). The closed configurations of the
named poses are solved here with a Gauss-Newton on pinocchio frame placements and Jacobians
(loop residuals: 3 position rows + 2 axis-alignment rows per revolute, 3 rows per spherical;
task residuals on the ``tcp`` frame), starting from an analytic guess, to |r| < 1e-13.

Units: m, kg, kg m^2, rad, Pa, kg/m^3. World frame: z up, the base plane is z = 0 and the
moving platform hangs below it.

Conventions used by all three robots
------------------------------------
- Every flexible link is a straight tube along its own +x axis, from its joint origin
  (0, 0, 0) to (L, 0, 0), where its child joint or its loop joint sits; URDF inertia of a thin
  walled tube is exact for the tube (``m = rho pi (D^2 - d^2)/4 L``, axial
  ``m (ro^2 + ri^2)/2``, transverse ``m (3 (ro^2 + ri^2) + L^2)/12`` about the centre).
- Rigid links (short Pi links, platforms, universal-joint crosses, ball housings) are solid
  boxes, cylinders or spheres of a named material; their URDF inertia is the solid's.
- Revolute axes are always +x, +y or +z of the joint frame (pinocchio RX/RY/RZ joints, nq = 1);
  joint limits are +-pi (pinocchio does not enforce them; they only keep nq = 1).
- ``q`` of a ``<pkm:pose>`` is in pinocchio's order, which is the order of the movable
  ``<joint>`` elements in the file (the generator writes them depth first, siblings sorted by
  joint name, which is the order ``pin.buildModelFromUrdf`` uses, and checks it).
- Loop joint frames: ``link_a`` / ``link_b`` origins in the link frames; at every closed
  configuration the two frames coincide up to the joint's own motion (a rotation about the
  axis for a revolute, any rotation for a spherical).
"""

from __future__ import annotations

import argparse
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

HERE = Path(__file__).resolve().parent
PI = math.pi

# ------------------------------------------------------------------------------- materials
#: Named materials (the same values as pkm_pin's presets): E (Pa), nu, rho (kg/m^3).
MATERIALS = {
    "steel": dict(E=2.1e11, nu=0.3, rho=7850.0),
    "aluminium": dict(E=7.0e10, nu=0.33, rho=2700.0),
}


def rho(material: str) -> float:
    return MATERIALS[material]["rho"]


# ------------------------------------------------------------------------ small linear algebra
def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    """Rotation about z; exact for multiples of 90 degrees (no 6e-17 round-off)."""
    k = a / (PI / 2)
    if abs(k - round(k)) < 1e-15:
        c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][int(round(k)) % 4]
    else:
        c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], float)


def elbow(A, La, T, Lb):
    """Planar (r, z) elbow point E with |E - A| = La and |T - E| = Lb, the one farther out."""
    D = float(np.linalg.norm(T - A))
    if not abs(La - Lb) < D < La + Lb:
        raise ValueError(f"unreachable: |T - A| = {D:.4f} with links {La}, {Lb}")
    u = (T - A) / D
    x = (La**2 - Lb**2 + D**2) / (2 * D)
    h = math.sqrt(La**2 - x**2)
    cands = [A + x * u + sg * h * np.array([-u[1], u[0]]) for sg in (1.0, -1.0)]
    return max(cands, key=lambda E: E[0])


def rpy_of(R) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of R (R = Rz(yaw) Ry(pitch) Rx(roll)); zeros cleaned."""
    rpy = np.asarray(pin.rpy.matrixToRpy(np.asarray(R, float)), float)
    assert np.allclose(pin.rpy.rpyToMatrix(rpy), R, atol=1e-14)
    return tuple(0.0 if abs(v) < 1e-15 else float(v) for v in rpy)


def clean(v):
    """Tuple of floats with |x| < 1e-15 set to 0 (written with repr: exact round trip)."""
    return tuple(0.0 if abs(float(x)) < 1e-15 else float(x) for x in np.ravel(v))


def fmt(v) -> str:
    return " ".join(repr(x) for x in clean(v))


# ------------------------------------------------------------------------------ URDF objects
@dataclass
class Link:
    """A URDF link: inertial (mass, CoM and inertia about the CoM in the link frame), one
    primitive shape used both as visual and collision, and its elastic role for the TOML."""

    name: str
    mass: float = 0.0
    com: tuple = (0.0, 0.0, 0.0)
    inertia: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # ixx iyy izz ixy ixz iyz
    shape: str = ""  # XML of the geometry element, e.g. '<box size="..."/>'
    shape_xyz: tuple = (0.0, 0.0, 0.0)
    shape_rpy: tuple = (0.0, 0.0, 0.0)
    role: str = "frame"  # "flexible" | "rigid" | "ground" | "frame"
    toml: dict = field(default_factory=dict)  # [links.name] keys beyond flexible
    doc: str = ""


@dataclass
class Joint:
    name: str
    type: str  # revolute | fixed
    parent: str
    child: str
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    effort: float = 1000.0
    velocity: float = 10.0
    doc: str = ""


@dataclass
class Loop:
    name: str
    type: str  # revolute | spherical
    link_a: str
    xyz_a: tuple
    rpy_a: tuple
    link_b: str
    xyz_b: tuple
    rpy_b: tuple
    axis: tuple = (0.0, 0.0, 1.0)
    doc: str = ""

    def placements(self):
        return (pin.SE3(pin.rpy.rpyToMatrix(np.array(self.rpy_a, float)), np.array(self.xyz_a, float)),
                pin.SE3(pin.rpy.rpyToMatrix(np.array(self.rpy_b, float)), np.array(self.xyz_b, float)))


def tube(name, L, D, t, material, doc="", toml=None) -> Link:
    """A flexible tube along +x from the link origin, length L, outer diameter D, wall t."""
    ro, ri = D / 2, D / 2 - t
    m = rho(material) * PI * (ro**2 - ri**2) * L
    ia = m * (ro**2 + ri**2) / 2
    it = m * (3 * (ro**2 + ri**2) + L**2) / 12
    return Link(name, m, (L / 2, 0.0, 0.0), (ia, it, it, 0.0, 0.0, 0.0),
                f'<cylinder radius="{ro!r}" length="{L!r}"/>', (L / 2, 0.0, 0.0), (0.0, PI / 2, 0.0),
                "flexible", dict(toml or {}),
                doc or f"{material} tube {D * 1e3:g} x {t * 1e3:g} mm, L = {L!r} m, m = {m:.4f} kg")


def box(name, size, center, material, doc="", role="rigid", yaw=0.0) -> Link:
    """A solid box of the given material, sides `size` along the link axes turned by `yaw`
    about z, centred at `center`."""
    a, b, c = size
    m = rho(material) * a * b * c
    R = Rz(yaw)
    Ic = R @ np.diag([m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12]) @ R.T
    return Link(name, m, tuple(center), (Ic[0, 0], Ic[1, 1], Ic[2, 2], Ic[0, 1], Ic[0, 2], Ic[1, 2]),
                f'<box size="{fmt(size)}"/>', tuple(center), (0.0, 0.0, yaw), role, {},
                doc or f"{material} box {a * 1e3:g} x {b * 1e3:g} x {c * 1e3:g} mm, m = {m:.4f} kg")


def disc(name, radius, thickness, center, material, doc="", role="rigid") -> Link:
    """A solid cylinder (axis z) of the given material."""
    m = rho(material) * PI * radius**2 * thickness
    ixx = m * (3 * radius**2 + thickness**2) / 12
    return Link(name, m, tuple(center), (ixx, ixx, m * radius**2 / 2, 0.0, 0.0, 0.0),
                f'<cylinder radius="{radius!r}" length="{thickness!r}"/>', tuple(center), (0.0, 0.0, 0.0),
                role, {}, doc or f"{material} disc r = {radius * 1e3:g} mm, h = {thickness * 1e3:g} mm, "
                              f"m = {m:.4f} kg")


def sphere(name, radius, material, doc="") -> Link:
    m = rho(material) * 4 / 3 * PI * radius**3
    i = 2 / 5 * m * radius**2
    return Link(name, m, (0.0, 0.0, 0.0), (i, i, i, 0.0, 0.0, 0.0), f'<sphere radius="{radius!r}"/>',
                (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), "rigid", {},
                doc or f"{material} sphere r = {radius * 1e3:g} mm, m = {m:.4f} kg")


def massless(link: Link, doc: str) -> Link:
    """The same link shape without mass or inertia (a kinematic intermediate)."""
    import dataclasses

    return dataclasses.replace(link, mass=0.0, inertia=(0.0,) * 6, role="frame", doc=doc)


@dataclass
class Robot:
    name: str
    doc: str
    links: list
    joints: list
    loops: list
    actuated: list
    task_frame: str
    task_dofs: str
    poses: dict  # name -> (task target tuple, q guess by joint name)
    toml_defaults: dict
    toml_doc: str = ""
    solved: dict = field(default_factory=dict)  # name -> q (pinocchio order)

    # --- writing -------------------------------------------------------------------------
    def ordered_joints(self):
        """Depth first from the root, siblings sorted by joint name (pinocchio's URDF order)."""
        children = {}
        for j in self.joints:
            children.setdefault(j.parent, []).append(j)
        childs = {j.child for j in self.joints}
        roots = [l.name for l in self.links if l.name not in childs]
        assert len(roots) == 1, roots
        out = []

        def walk(link):
            for j in sorted(children.get(link, []), key=lambda j: j.name):
                out.append(j)
                walk(j.child)

        walk(roots[0])
        assert len(out) == len(self.joints)
        return out

    def movable(self):
        return [j.name for j in self.ordered_joints() if j.type != "fixed"]

    def urdf(self, with_poses=True) -> str:
        L = ['<?xml version="1.0"?>',
             f"<!-- {self.name}: generated by urdf/make_pkms.py; do not edit by hand, edit the script. -->",
             "<!--", *("  " + s if s else "" for s in self.doc.strip("\n").splitlines()), "-->",
             f'<robot name="{self.name}" xmlns:pkm="urn:pkm_pin">']
        for l in self.links:
            L.append(f"  <!-- {l.role}: {l.doc} -->" if l.doc else f"  <!-- {l.role} -->")
            L.append(f'  <link name="{l.name}">')
            if l.mass > 0:
                ixx, iyy, izz, ixy, ixz, iyz = clean(l.inertia)
                L += [f'    <inertial><origin xyz="{fmt(l.com)}" rpy="0 0 0"/><mass value="{l.mass!r}"/>',
                      f'      <inertia ixx="{ixx!r}" iyy="{iyy!r}" izz="{izz!r}" ixy="{ixy!r}" '
                      f'ixz="{ixz!r}" iyz="{iyz!r}"/></inertial>']
            if l.shape:
                for tag in ("visual", "collision"):
                    L.append(f'    <{tag}><origin xyz="{fmt(l.shape_xyz)}" rpy="{fmt(l.shape_rpy)}"/>'
                             f'<geometry>{l.shape}</geometry></{tag}>')
            L.append("  </link>")
        for j in self.ordered_joints():
            if j.doc:
                L.append(f"  <!-- {j.doc} -->")
            L.append(f'  <joint name="{j.name}" type="{j.type}"><parent link="{j.parent}"/>'
                     f'<child link="{j.child}"/>')
            L.append(f'    <origin xyz="{fmt(j.xyz)}" rpy="{fmt(j.rpy)}"/>')
            if j.type != "fixed":
                L.append(f'    <axis xyz="{fmt(j.axis)}"/><limit lower="{-PI!r}" upper="{PI!r}" '
                         f'effort="{j.effort!r}" velocity="{j.velocity!r}"/>')
            L.append("  </joint>")
        L.append("  <!-- ===== pkm: extension (urdf/README.md): loop joints, actuation, task, poses ===== -->")
        for c in self.loops:
            if c.doc:
                L.append(f"  <!-- {c.doc} -->")
            L += [f'  <pkm:loop_joint name="{c.name}" type="{c.type}">',
                  f'    <pkm:link_a link="{c.link_a}"><origin xyz="{fmt(c.xyz_a)}" rpy="{fmt(c.rpy_a)}"/></pkm:link_a>',
                  f'    <pkm:link_b link="{c.link_b}"><origin xyz="{fmt(c.xyz_b)}" rpy="{fmt(c.rpy_b)}"/></pkm:link_b>']
            if c.type == "revolute":
                L.append(f'    <axis xyz="{fmt(c.axis)}"/>')
            L.append("  </pkm:loop_joint>")
        L.append(f'  <pkm:actuated joints="{" ".join(self.actuated)}"/>')
        L.append(f'  <pkm:task frame="{self.task_frame}" dofs="{self.task_dofs}"/>')
        if with_poses:
            names = self.movable()
            for pname, (task, _) in self.poses.items():
                q = self.solved[pname]
                L.append(f"  <!-- pose {pname}: " + ", ".join(f"{n} = {v:.6f}" for n, v in zip(names, q)) + " -->")
                L.append(f'  <pkm:pose name="{pname}" q="{fmt(q)}" task="{fmt(task)}"/>')
        L.append("</robot>")
        text = "\n".join(L) + "\n"
        assert all("--" not in c for c in re.findall(r"<!--(.*?)-->", text, re.S)), "'--' in a comment"
        return text

    def toml(self) -> str:
        out = [f"# Elastic specification of {self.name} (urdf/{self.name}.urdf), generated by",
               "# urdf/make_pkms.py: edit the script, not this file. Units: Pa, kg/m^3, m.",
               *("# " + s if s else "#" for s in self.toml_doc.strip("\n").splitlines()), ""]
        used = sorted({self.toml_defaults["material"]} | {l.toml["material"] for l in self.links
                                                          if "material" in l.toml})
        for m in used:
            out += [f"[materials.{m}]", *(f"{k} = {v!r}" for k, v in MATERIALS[m].items()), ""]
        d = self.toml_defaults
        out += ["[defaults]                 # every flexible link without its own [links.X] table",
                "flexible = true", f'material = "{d["material"]}"',
                f'section = {{ shape = "tube", outer_diameter = {d["D"]!r}, thickness = {d["t"]!r} }}',
                f'elements = {d["elements"]!r}', 'mass = "material"', ""]
        for l in self.links:
            if l.role in ("rigid", "ground"):
                out += [f"[links.{l.name}]           # {l.role}: {l.doc}", "flexible = false", ""]
            elif l.role == "flexible" and l.toml:
                out.append(f"[links.{l.name}]           # {l.doc}")
                t = l.toml
                if "material" in t:
                    out.append(f'material = "{t["material"]}"')
                if "D" in t:
                    out.append(f'section = {{ shape = "tube", outer_diameter = {t["D"]!r}, '
                               f'thickness = {t["t"]!r} }}')
                if "elements" in t:
                    out.append(f'elements = {t["elements"]!r}')
                out.append("")
        out += ["[joints]", 'default = "passive"        # every tree and loop joint not listed below', ""]
        for a in self.actuated:
            out += [f"[joints.{a}]", 'state = "locked"           # actuated (locked for the modal analysis)', ""]
        return "\n".join(out)


# ---------------------------------------------------------------------------- kinematics (GN)
class Kin:
    """Pinocchio model of a generated URDF with the loop-joint frames added as OP frames."""

    def __init__(self, robot: Robot, text: str):
        self.robot = robot
        self.model = pin.buildModelFromXML(text)
        assert list(self.model.names)[1:] == robot.movable(), "pinocchio joint order != file order"
        assert self.model.nq == self.model.nv == len(robot.movable())
        self.loops = []
        for c in robot.loops:
            fa, fb = [self._add(f"{c.name}__{s}", link, M)
                      for s, link, M in (("a", c.link_a, c.placements()[0]), ("b", c.link_b, c.placements()[1]))]
            self.loops.append((c, fa, fb))
        self.data = self.model.createData()
        self.task = self.model.getFrameId(robot.task_frame)
        self.dofs = robot.task_dofs.split()

    def _add(self, name, link, M):
        fid = self.model.getFrameId(link, pin.BODY)
        f = self.model.frames[fid]
        return self.model.addFrame(pin.Frame(name, f.parentJoint, fid, f.placement * M, pin.OP_FRAME))

    def q_of(self, by_name: dict) -> np.ndarray:
        return np.array([by_name.get(n, 0.0) for n in self.robot.movable()], float)

    def update(self, q):
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)

    def J(self, fid):
        return pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)

    def closure(self, q, update=True):
        """Stacked loop residual and Jacobian (revolute: 3 + 2 rows, spherical: 3 rows)."""
        if update:
            self.update(q)
        rs, Js = [], []
        for c, fa, fb in self.loops:
            Ma, Mb = self.data.oMf[fa], self.data.oMf[fb]
            Ja, Jb = self.J(fa), self.J(fb)
            rs.append(Ma.translation - Mb.translation)
            Js.append(Ja[:3] - Jb[:3])
            if c.type == "revolute":
                e = np.array(c.axis, float) / np.linalg.norm(c.axis)
                u = np.cross(e, [1.0, 0, 0] if abs(e[0]) < 0.9 else [0, 1.0, 0])
                u /= np.linalg.norm(u)
                v = np.cross(e, u)
                eb = Mb.rotation @ e
                for w in (u, v):
                    wa = Ma.rotation @ w
                    rs.append([wa @ eb])
                    Js.append(np.cross(wa, eb) @ (Ja[3:] - Jb[3:]))
        return np.concatenate(rs), np.vstack(Js)

    def task_value(self, q=None):
        if q is not None:
            self.update(q)
        M = self.data.oMf[self.task]
        rpy = pin.rpy.matrixToRpy(M.rotation)
        val = dict(x=M.translation[0], y=M.translation[1], z=M.translation[2], rx=rpy[0], ry=rpy[1], rz=rpy[2])
        return np.array([val[d] for d in self.dofs])

    def solve(self, q, target=None, tol=1e-13, iters=60):
        """Gauss-Newton (minimum-norm steps) on closures (+ task = target)."""
        idx = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}
        q = np.array(q, float)
        for _ in range(iters):
            r, J = self.closure(q)
            if target is not None:
                t = self.task_value() - np.asarray(target, float)
                t = np.array([(a + PI) % (2 * PI) - PI if d.startswith("r") else a for a, d in zip(t, self.dofs)])
                Jt = self.J(self.task)[[idx[d] for d in self.dofs]]
                r, J = np.concatenate([r, t]), np.vstack([J, Jt])
            if np.linalg.norm(r) < tol:
                return q
            dq = np.linalg.lstsq(J, r, rcond=1e-10)[0]
            q = q - dq * min(1.0, 0.2 / np.abs(dq).max())  # at most 0.2 rad per joint and step
            q = (q + PI) % (2 * PI) - PI
        raise RuntimeError(f"{self.robot.name}: Gauss-Newton did not converge (|r| = {np.linalg.norm(r):.3e})")

    def mobility(self, q, locked=()):
        """Dimension of the null space of the closure Jacobian (columns of `locked` removed)."""
        _, J = self.closure(q)
        keep = [i for i, n in enumerate(self.robot.movable()) if n not in locked]
        s = np.linalg.svd(J[:, keep], compute_uv=False)
        rank = int(np.sum(s > 1e-9 * s[0]))
        return len(keep) - rank, s


# ====================================================================== 1. Schoenflies 3T1R
# Dimensions (m). Leg i sits at psi_i = (i-1) 90 deg; its leg frame has x radial outward
# (r_i), y tangent to the base circle (e_i, the axis of the actuated and Pi joints), z up.
# Design notes (checked with --check and with pkm_pin's elastic model while choosing them):
# - the distal link absorbs the platform motion tangent to its leg by swinging about the two
#   vertical axes; it must be long compared with the platform offset p_plat[1] plus the
#   workspace half width (0.35 m against 0.10 + 0.20 m), else a leg reaches a serial
#   singularity (distal link tangent to the base circle) a few cm from home;
# - the couplers are inclined ~45 deg at home: with steep couplers the legs push the platform
#   almost vertically and the horizontal stiffness collapses (0.45 m couplers at 74 deg gave
#   1.3 mm/N along x, these give 0.055 mm/N);
# - legs 2 and 4 are mirror images of legs 1 and 3 (platform axes symmetric about both base
#   diagonals, symmetry group C2v). Four identical legs in 4-fold symmetry (C4, a "pinwheel":
#   arrangement="pinwheel", the non-shipped variant schoenflies_3t1r_pinwheel) are singular at
#   every pose on the central axis (x = y = 0, any z and rz, so at home), whatever the platform
#   offset: with its actuator locked a leg transmits one wrench within the 3T1R space (a force
#   on a line meeting the swivel and platform axes; its constraint couple about the radial axis
#   has no fz and no mz). A rotation about z keeps fz and the moment mz about the central axis,
#   so the four legs' wrenches have the same (fz, mz) and span one direction of that plane: the
#   screw about the central axis with vz fz + wz mz = 0 (pitch -mz/fz; pure rz when the distal
#   links point at the centre) is free. In group terms the four actuators carry the regular
#   representation A + B + E of C4, the 3T1R twists E (x, y) + 2 A (z, rz): one A is missing.
#   The mirror flips mz of legs 2 and 4 and keeps fz, so the (fz, mz) plane is spanned (C2v:
#   actuators A1 + A2 + B1 + B2 = twists vz + wz + (vx + vy) + (vx - vy)) and the locked robot
#   is rigid; the price is that C2v has only 1-D representations (no degenerate frequencies).
S3 = dict(
    base_side=0.90,      # square base plate, side (ground)
    R_base=0.40,         # actuated pivots A_i at R_base r_i, z = 0
    L_prox=0.35,         # proximal link (actuated arm), pivot A_i to elbow B_i
    prox=(0.040, 0.003, "steel"),      # tube D x t, material
    s_pi=0.08,           # Pi joint: hinge spacing on the input link I and the output link O
    L_coupler=0.50,      # Pi joint: coupler length (hinge to hinge)
    coupler=(0.025, 0.002, "aluminium"),
    h_swivel=0.03,       # O: vertical swivel this far below O's lower Pi hinge
    L_dist=0.35,         # distal link, swivel axis on O to platform axis (horizontal)
    dist=(0.040, 0.003, "aluminium"),
    p_plat=(0.06, 0.10),  # platform axis of leg 1 in the platform frame (radial, tangential)
    plat=(0.28, 0.12, 0.012, "aluminium"),  # platform plate along the x = y diagonal: length, width, thickness
    plat_c4=(0.22, 0.22, 0.012, "aluminium"),  # pinwheel variant: square plate (4-fold inertia)
    z_home=-0.50,        # platform (tcp) height at home
    gamma0=PI / 3,       # coupler inclination below the horizontal at q = 0 (zero configuration)
)


def schoenflies(arrangement: str = "mirror") -> Robot:
    """The shipped 3T1R machine (``arrangement="mirror"``: legs 2 and 4 mirror images of legs 1
    and 3, C2v) or its non-shipped C4 variant (``"pinwheel"``: four identical legs turned by
    90 deg, square platform plate), which is singular on the whole central axis (see the notes
    above ``S3``); its elastic model has one zero mode there and degenerate pairs."""
    if arrangement not in ("mirror", "pinwheel"):
        raise ValueError(f"arrangement must be 'mirror' or 'pinwheel', got {arrangement!r}")
    c4 = arrangement == "pinwheel"
    d = S3
    s, h, L1, L2, L3 = d["s_pi"], d["h_swivel"], d["L_prox"], d["L_coupler"], d["L_dist"]
    px, py = d["p_plat"]
    links = [box("base", (d["base_side"], d["base_side"], 0.03), (0, 0, 0.04), "aluminium",
                 role="ground", doc=f"square aluminium base plate {d['base_side']} x {d['base_side']} x 0.03 m "
                                    f"above the pivots (the clamped ground)")]
    joints, loops = [], []
    Rc = Rz(PI) @ Ry(d["gamma0"])  # coupler frame in the Pi input frame at q = 0
    a_, b_, c_ = 0.03, 0.05, 0.10  # I block: 30 (radial) x 50 (along the hinge axes) x 100 mm (along s)
    o_h = s + h + 0.02               # O block height: 10 mm above the upper hinge to 10 mm below the swivel
    guesses = {}
    # --- analytic home guess (symmetric, in the leg plane; refined by Gauss-Newton) --------
    # swivel point S_i on the leg plane, distal link horizontal from S_i to the platform axis P_i
    ty = py / L3
    sx = px + L3 * math.sqrt(1 - ty**2)        # radial coordinate of the swivel axis
    zt = d["z_home"] + h + s                    # O's upper Pi hinge height
    top = np.array([sx, zt])                    # O's upper hinge (r, z)

    # elbow B: |B - A| = L1 and |top - (B + s/2 z)| = L2, the outer solution (elbow out)
    B = elbow(np.array([d["R_base"], 0.0]), L1, top - [0, s / 2], L2)
    alpha = math.atan2(-B[1], B[0] - d["R_base"])  # arm angle below the horizontal
    cvec = top - (B + [0, s / 2])
    gamma = math.atan2(-cvec[1], -cvec[0])      # coupler inclination below the horizontal (inward)
    for i in range(1, 5):
        psi = (i - 1) * PI / 2
        sg = 1.0 if i % 2 or c4 else -1.0           # mirror: legs 2 and 4 mirror images of legs 1 and 3
        theta = math.atan2(-sg * py, sx - px)       # distal direction (-cos th, -sin th) = (P - S)/L3
        n = f"leg{i}"
        links += [
            tube(f"{n}_proximal", L1, *d["prox"][:2], d["prox"][2],
                 toml=dict(material=d["prox"][2], D=d["prox"][0], t=d["prox"][1])),
            box(f"{n}_pi_in", (a_, b_, c_), (0, 0, 0), "aluminium",
                doc=f"Pi input link I: hinges at z = +-{s / 2!r} m, elbow at its centre; "
                    f"aluminium block 30 x 50 x 100 mm, m = {rho('aluminium') * a_ * b_ * c_:.4f} kg"),
            tube(f"{n}_coupler_top", L2, *d["coupler"][:2], d["coupler"][2]),
            tube(f"{n}_coupler_bottom", L2, *d["coupler"][:2], d["coupler"][2]),
            box(f"{n}_pi_out", (a_, b_, o_h), (0, 0, 0.01 - o_h / 2), "aluminium",
                doc=f"Pi output link O: upper hinge at its origin, lower hinge at z = -{s!r}, "
                    f"swivel at z = -{s + h!r}; aluminium block 30 x 50 x {o_h * 1e3:g} mm, "
                    f"m = {rho('aluminium') * a_ * b_ * o_h:.4f} kg"),
            tube(f"{n}_distal", L3, *d["dist"][:2], d["dist"][2],
                 toml=dict(material=d["dist"][2], D=d["dist"][0], t=d["dist"][1])),
        ]
        Rpsi = Rz(psi)
        joints += [
            Joint(f"{n}_actuated", "revolute", "base", f"{n}_proximal",
                  clean(Rpsi @ [d["R_base"], 0, 0]), (0.0, 0.0, psi), (0, 1, 0), 200.0, 10.0,
                  doc=f"{n} at psi = {math.degrees(psi):g} deg: actuated revolute, axis tangent e_{i} "
                      f"(leg frame y); q > 0 lowers the arm"),
            Joint(f"{n}_elbow", "revolute", f"{n}_proximal", f"{n}_pi_in", (L1, 0, 0), (0, 0, 0), (0, 1, 0),
                  doc=f"{n}: passive revolute // e_{i} between the arm and the Pi input link I"),
            Joint(f"{n}_pi_in_top", "revolute", f"{n}_pi_in", f"{n}_coupler_top", (0, 0, s / 2),
                  rpy_of(Rc), (0, 1, 0), doc=f"{n}: Pi hinge I-upper coupler (axis // e_{i})"),
            Joint(f"{n}_pi_in_bottom", "revolute", f"{n}_pi_in", f"{n}_coupler_bottom", (0, 0, -s / 2),
                  rpy_of(Rc), (0, 1, 0), doc=f"{n}: Pi hinge I-lower coupler (axis // e_{i})"),
            Joint(f"{n}_pi_out_top", "revolute", f"{n}_coupler_top", f"{n}_pi_out", (L2, 0, 0),
                  rpy_of(Rc.T), (0, 1, 0), doc=f"{n}: Pi hinge upper coupler-O (axis // e_{i})"),
            Joint(f"{n}_swivel", "revolute", f"{n}_pi_out", f"{n}_distal", (0, 0, -(s + h)), (0, 0, PI),
                  (0, 0, 1), doc=f"{n}: vertical revolute O-distal link"),
        ]
        loops.append(Loop(f"{n}_pi_out_bottom", "revolute", f"{n}_coupler_bottom", (L2, 0, 0), rpy_of(Rc.T),
                          f"{n}_pi_out", (0, 0, -s), (0, 0, 0), (0, 1, 0),
                          doc=f"{n}: Pi hinge lower coupler-O, closing the parallelogram (axis // e_{i})"))
        P = Rpsi @ [px, sg * py, 0] - np.array([px, py, 0])  # platform axis of leg i in the platform frame
        if i == 1:
            joints.append(Joint("leg1_platform", "revolute", "leg1_distal", "platform", (L3, 0, 0), (0, 0, PI),
                                (0, 0, 1), doc="leg1: vertical revolute distal link-platform (the tree "
                                               "reaches the platform through leg 1)"))
        else:
            loops.append(Loop(f"{n}_platform", "revolute", f"{n}_distal", (L3, 0, 0), (0, 0, PI),
                              "platform", clean(P), (0, 0, psi), (0, 0, 1),
                              doc=f"{n}: vertical revolute distal link-platform, closing leg {i} on the platform"))
        guesses.update({f"{n}_actuated": alpha, f"{n}_elbow": -alpha, f"{n}_pi_in_top": gamma - d["gamma0"],
                        f"{n}_pi_in_bottom": gamma - d["gamma0"], f"{n}_pi_out_top": gamma - d["gamma0"],
                        f"{n}_swivel": theta})
        if i == 1:
            guesses["leg1_platform"] = -theta
    pl, pw, tp, pm = d["plat_c4" if c4 else "plat"]
    links.append(box("platform", (pl, pw, tp), (-px, -py, 0), pm, yaw=0.0 if c4 else PI / 4,
                     doc=f"moving platform: {pm} plate {pl * 1e3:g} x {pw * 1e3:g} x {tp * 1e3:g} mm "
                         f"{'square, sides along x and y' if c4 else 'along the x = y diagonal'}, "
                         f"m = {rho(pm) * pl * pw * tp:.4f} kg; its frame is on "
                         f"leg 1's platform axis, ({px!r}, {py!r}) m from the centre"))
    links.append(Link("tcp", doc="massless task frame at the platform centre"))
    joints.append(Joint("tcp_joint", "fixed", "platform", "tcp", (-px, -py, 0), (0, 0, 0)))
    zh = d["z_home"]
    if c4:
        plat_doc = f"""platform: axis of leg i at Rz(psi_i) ({px}, {py}) m from the centre (all four legs alike,
      a pinwheel: the distal links are offset tangentially in the same sense); rigid {pm}
      square plate {pl} x {pw} x {tp} m, sides along x and y; tcp at its centre, mid plane"""
        sym_doc = f"""
NOT SHIPPED (make_pkms.py option "variants"): the 4-fold (C4) variant of schoenflies_3t1r. It is
singular at every pose on the central axis (x = y = 0, any z and rz, so at home), for any
platform offset: locked, the four legs' wrenches have the same fz and mz, and the screw
about the central axis with vz fz + wz mz = 0 is free (its elastic model has one zero mode
there). Away from the axis it is regular; at home its spectrum has C4's degenerate pairs.
Poses: home, offset, and "axis" (tcp at (0, 0, {zh + 0.05:g}) m, rz = 0.2), again on the axis."""
    else:
        plat_doc = f"""platform: axis of leg i at Rz(psi_i) ({px}, +-{py}) m from the centre, + for legs 1 and 3,
      - for legs 2 and 4 (mirror images): the platform axes are ({px}, {py}), ({py}, {px}),
      (-{px}, -{py}), (-{py}, -{px}) m, symmetric about both diagonals of the base; rigid
      {pm} plate {pl} x {pw} x {tp} m along the x = y diagonal; tcp at its centre, mid plane"""
        sym_doc = ""
    doc = f"""
Schoenflies-motion (3T1R) PKM of the chapter's case study (seed section 7): four legs at
psi = 0, 90, 180, 270 deg on a square base; per leg

  base -R(e)- proximal -R(e)- I =Pi(e)= O -R(z)- distal -R(z)- platform
  (actuated)  (flexible)      (rigid, 2 flexible couplers)  (flexible)      (rigid)

e = tangent to the base circle (leg frame y). R(e) R(e) Pi(e) R(z) R(z): each leg's twist
system has rank 5 and exerts one constraint couple about its radial axis; legs at 0/180 and
90/270 together forbid rx and ry: the platform has 3 translations and rz.
Spanning tree: leg 1 reaches the platform; legs 2-4 close on it with revolute loop joints
leg{{2,3,4}}_platform. In each Pi the lower coupler is a child of I and closes on O with the
revolute loop joint leg{{i}}_pi_out_bottom.

Dimensions (the chapter publishes none; a plausible pick-and-place machine):
  base: square {d['base_side']} m; actuated axes at {d['R_base']} m from the centre, z = 0
  proximal: {L1} m, {d['prox'][2]} tube {d['prox'][0] * 1e3:g} x {d['prox'][1] * 1e3:g} mm (flexible)
  Pi: hinge spacing {s} m on I and O (rigid aluminium blocks), couplers {L2} m,
      {d['coupler'][2]} tube {d['coupler'][0] * 1e3:g} x {d['coupler'][1] * 1e3:g} mm (flexible)
  O: vertical swivel {h} m below the lower Pi hinge
  distal: {L3} m, {d['dist'][2]} tube {d['dist'][0] * 1e3:g} x {d['dist'][1] * 1e3:g} mm (flexible), horizontal
  {plat_doc}
Home: tcp at (0, 0, {zh}) m, rz = 0, all legs alike{"" if c4 else " up to the mirror"} (arms
{math.degrees(abs(alpha)):.3f} deg {"below" if alpha > 0 else "above"} the horizontal, couplers {math.degrees(gamma):.3f} deg below the
horizontal, distal links {math.degrees(abs(theta)):.3f} deg off the inward radial direction).
Zero configuration q = 0: arms horizontal, I and O upright, couplers {math.degrees(d['gamma0']):g} deg
below the horizontal, distal links pointing at the base axis, platform turned by 180 deg
relative to leg 1's distal link.{sym_doc}
"""
    tdoc = """Flexible: proximal (steel), Pi couplers (aluminium, [defaults]), distal (aluminium) links.
Rigid: base (ground), Pi input/output links, platform. All joints passive except the four
actuated base revolutes (locked). Loop joints (leg*_pi_out_bottom, leg*_platform) are passive."""
    return Robot("schoenflies_3t1r_pinwheel" if c4 else "schoenflies_3t1r", doc, links, joints, loops, [f"leg{i}_actuated" for i in range(1, 5)],
                 "tcp", "x y z rz",
                 {"home": ((0.0, 0.0, zh, 0.0), guesses),
                  "offset": ((0.05, -0.02, zh - 0.03, 0.3), None),
                  # pinwheel: a second pose on the (singular) central axis
                  **({"axis": ((0.0, 0.0, zh + 0.05, 0.2), None)} if c4 else {})},
                 dict(material=d["coupler"][2], D=d["coupler"][0], t=d["coupler"][1], elements=4), tdoc)


# ============================================================================== 2. five-bar
F5 = dict(
    a=0.10,              # base pivots at (+-a, 0, 0)
    L_prox=0.20,         # proximal links
    L_dist=0.30,         # distal links
    tube_prox=(0.025, 0.002, "aluminium"),
    tube_dist=(0.020, 0.002, "aluminium"),
    home=(0.0, 0.30),    # tip (tcp) at home
    offset=(0.05, 0.33),
)


def five_bar() -> Robot:
    d = F5
    a, L1, L2 = d["a"], d["L_prox"], d["L_dist"]
    links = [box("base", (0.40, 0.08, 0.02), (0, 0, -0.03), "aluminium", role="ground",
                 doc="base bar 0.40 x 0.08 x 0.02 m under the pivots (the clamped ground)")]
    joints = []
    tx, ty = d["home"]
    guesses = {}
    for side, sx in (("left", -1.0), ("right", 1.0)):
        A = np.array([sx * a, 0.0])
        T = np.array([tx, ty])
        dist = np.linalg.norm(T - A)
        u = (T - A) / dist
        x = (L1**2 - L2**2 + dist**2) / (2 * dist)
        hgt = math.sqrt(L1**2 - x**2)
        nrm = np.array([-u[1], u[0]]) * (-sx)  # elbows outward (left elbow to the left)
        E = A + x * u + hgt * nrm
        th1 = math.atan2(E[1] - A[1], E[0] - A[0])
        th2 = math.atan2(T[1] - E[1], T[0] - E[0]) - th1
        guesses[f"{side}_base"], guesses[f"{side}_elbow"] = th1, (th2 + PI) % (2 * PI) - PI
        links += [tube(f"{side}_proximal", L1, *d["tube_prox"][:2], d["tube_prox"][2]),
                  tube(f"{side}_distal", L2, *d["tube_dist"][:2], d["tube_dist"][2],
                       toml=dict(D=d["tube_dist"][0], t=d["tube_dist"][1]))]
        joints += [Joint(f"{side}_base", "revolute", "base", f"{side}_proximal", (sx * a, 0, 0), (0, 0, 0),
                         (0, 0, 1), 50.0, 10.0, doc=f"{side} actuated base revolute, axis z, at x = {sx * a:+g} m"),
                   Joint(f"{side}_elbow", "revolute", f"{side}_proximal", f"{side}_distal", (L1, 0, 0), (0, 0, 0),
                         (0, 0, 1), doc=f"{side} passive elbow"), ]
    links.append(Link("tcp", doc="massless task frame at the tip axis"))
    joints.append(Joint("tcp_joint", "fixed", "left_distal", "tcp", (L2, 0, 0), (0, 0, 0)))
    loops = [Loop("tip_joint", "revolute", "left_distal", (L2, 0, 0), (0, 0, 0), "right_distal", (L2, 0, 0),
                  (0, 0, 0), (0, 0, 1), doc="tip revolute closing the two arms (loop joint)")]
    doc = f"""
Planar five-bar (2 dof, x-y plane, all axes z): base pivots at (+-{a}, 0, 0) m (actuated),
proximal links {L1} m (aluminium tube {d['tube_prox'][0] * 1e3:g} x {d['tube_prox'][1] * 1e3:g} mm),
distal links {L2} m (aluminium tube {d['tube_dist'][0] * 1e3:g} x {d['tube_dist'][1] * 1e3:g} mm), all flexible.
Tree: base -> left_base -> left_proximal -> left_elbow -> left_distal (-> tcp) and
      base -> right_base -> right_proximal -> right_elbow -> right_distal;
the tip revolute tip_joint (loop joint) joins the two distal ends. Working mode: elbows outward.
Home: tip at {d['home']} m; pose "offset": tip at {d['offset']} m.
"""
    return Robot("five_bar", doc, links, joints, loops, ["left_base", "right_base"], "tcp", "x y",
                 {"home": (d["home"], guesses), "offset": (d["offset"], None)},
                 dict(material="aluminium", D=d["tube_prox"][0], t=d["tube_prox"][1], elements=4),
                 "All four links are flexible aluminium tubes; the base bar is the ground.")


# ================================================================================ 3. Delta
DL = dict(
    R_base=0.20,         # actuated axes at R_base r_i, z = 0 (legs at 0, 120, 240 deg)
    L_arm=0.35,          # upper arm, actuated axis to the elbow bar axis
    arm=(0.050, 0.004, "aluminium"),
    w=0.10,              # parallelogram width: rod spacing along e (elbow bar and platform)
    bar=(0.015, 0.12, "aluminium"),  # elbow bar: solid shaft radius, length (along e)
    L_rod=0.80,          # forearm rods, joint centre to joint centre
    rod=(0.020, 0.002, "aluminium"),
    r_plat=0.06,         # rod lower ends at r_plat r_i +- w/2 e_i from the platform centre
    plat=(0.10, 0.012, "aluminium"),  # platform disc radius, thickness
    cross=(0.012, "steel"),   # universal-joint cross / ball housing: steel sphere radius
    z_home=-0.70,        # platform (tcp) height at home
    gamma0=PI / 3,       # rod inclination below the horizontal at q = 0
)


def delta() -> Robot:
    d = DL
    La, Lr, w, rp = d["L_arm"], d["L_rod"], d["w"], d["r_plat"]
    links = [disc("base", 0.30, 0.03, (0, 0, 0.04), "aluminium", role="ground",
                  doc="base plate r = 0.30 m, 0.03 m thick above the actuated axes (the clamped ground)")]
    joints, loops, guesses = [], [], {}
    Rc = Rz(PI) @ Ry(d["gamma0"])  # rod frame in the elbow bar frame at q = 0 (x along the rod)

    E = elbow(np.array([d["R_base"], 0.0]), La, np.array([rp, d["z_home"]]), Lr)
    alpha = math.atan2(-E[1], E[0] - d["R_base"])
    rv = np.array([rp, d["z_home"]]) - E
    gamma = math.atan2(-rv[1], -rv[0])
    cr, cm = d["cross"]
    br, bl = d["bar"][0], d["bar"][1]
    first = None
    for i in range(1, 4):
        psi = (i - 1) * 2 * PI / 3
        n = f"leg{i}"
        Rpsi = Rz(psi)
        links += [tube(f"{n}_upper_arm", La, *d["arm"][:2], d["arm"][2],
                       toml=dict(D=d["arm"][0], t=d["arm"][1])),
                  Link(f"{n}_elbow_bar", *_shaft_y(br, bl, d["bar"][2]),
                       f'<cylinder radius="{br!r}" length="{bl!r}"/>', (0, 0, 0), (PI / 2, 0, 0), "rigid", {},
                       f"elbow bar: {d['bar'][2]} shaft r = {br * 1e3:g} mm along e, {bl} m long, "
                       f"m = {_shaft_y(br, bl, d['bar'][2])[0]:.4f} kg, carries the two rod universal joints")]
        joints += [Joint(f"{n}_actuated", "revolute", "base", f"{n}_upper_arm", clean(Rpsi @ [d["R_base"], 0, 0]),
                         (0.0, 0.0, psi), (0, 1, 0), 200.0, 10.0,
                         doc=f"{n} at psi = {math.degrees(psi):g} deg: actuated revolute, axis tangent "
                             f"e_{i}; q > 0 lowers the arm"),
                   Joint(f"{n}_elbow_fix", "fixed", f"{n}_upper_arm", f"{n}_elbow_bar", (La, 0, 0), (0, 0, 0),
                         doc=f"{n}: elbow bar welded to the arm end")]
        guesses[f"{n}_actuated"] = alpha
        for j, sy in ((1, 1.0), (2, -1.0)):
            r = f"{n}_rod{j}"
            links += [sphere(f"{r}_cross", cr, cm, doc=f"universal-joint cross: {cm} sphere "
                                                       f"r = {cr * 1e3:g} mm, m = {rho(cm) * 4 / 3 * PI * cr**3:.4f} kg"),
                      tube(r, Lr, *d["rod"][:2], d["rod"][2])]
            joints += [Joint(f"{r}_u1", "revolute", f"{n}_elbow_bar", f"{r}_cross", (0, sy * w / 2, 0),
                             rpy_of(Rc), (0, 1, 0), doc=f"{r}: universal joint, first axis // e_{i}"),
                       Joint(f"{r}_u2", "revolute", f"{r}_cross", r, (0, 0, 0), (0, 0, 0), (0, 0, 1),
                             doc=f"{r}: universal joint, second axis normal to e_{i} and to the rod")]
            guesses[f"{r}_u1"] = gamma + alpha - d["gamma0"]
            Pp = Rpsi @ [rp, sy * w / 2, 0]  # rod lower end, from the platform centre
            if first is None:
                first = Pp
                # spherical joint in the tree: three revolutes x, y, z through one point, two balls
                R0 = (Rz(psi) @ Rc).T   # s-frame world aligned at q = 0 with the arm at 0 (nominal)
                # massless: the other rods' spherical joints are loop joints without intermediate
                # bodies, so masses here would break the three-fold symmetry of the machine
                links += [massless(sphere(f"{r}_ball1", cr, cm), "massless intermediate of the tree's "
                                   "spherical joint (first of three revolutes)"),
                          massless(sphere(f"{r}_ball2", cr, cm), "massless intermediate of the tree's "
                                   "spherical joint (second of three revolutes)")]
                joints += [Joint(f"{r}_s1", "revolute", r, f"{r}_ball1", (Lr, 0, 0), rpy_of(R0), (1, 0, 0),
                                 doc=f"{r}: spherical joint to the platform as three revolutes (x)"),
                           Joint(f"{r}_s2", "revolute", f"{r}_ball1", f"{r}_ball2", (0, 0, 0), (0, 0, 0), (0, 1, 0),
                                 doc=f"{r}: spherical joint, second revolute (y)"),
                           Joint(f"{r}_s3", "revolute", f"{r}_ball2", "platform", (0, 0, 0), (0, 0, 0), (0, 0, 1),
                                 doc=f"{r}: spherical joint, third revolute (z) to the platform")]
                # nominal (arm at 0, rod at gamma0) -> home: the rod turned by (gamma - gamma0)
                # about its u1 axis and the arm by alpha; platform world aligned at home
                Rrod = Rz(psi) @ Ry(alpha) @ Rc @ Ry(gamma + alpha - d["gamma0"])
                rel = (Rrod @ R0).T  # platform (world aligned) in the s-frame
                sx_, sy_, sz_ = _xyz_euler(rel)
                guesses.update({f"{r}_s1": sx_, f"{r}_s2": sy_, f"{r}_s3": sz_})
            else:
                loops.append(Loop(f"{r}_s", "spherical", r, (Lr, 0, 0), (0, 0, 0), "platform",
                                  clean(Pp - first), (0, 0, 0), doc=f"{r}: spherical joint rod-platform (loop joint)"))
    pr, pt = d["plat"][0], d["plat"][1]
    links.append(disc("platform", pr, pt, clean(-first), d["plat"][2],
                      doc=f"moving platform: aluminium disc r = {pr * 1e3:g} mm, {pt * 1e3:g} mm thick, "
                          f"m = {rho('aluminium') * PI * pr * pr * pt:.4f} kg; its frame is at the lower "
                          f"joint of leg1_rod1"))
    links.append(Link("tcp", doc="massless task frame at the platform centre"))
    joints.append(Joint("tcp_joint", "fixed", "platform", "tcp", clean(-first), (0, 0, 0)))
    doc = f"""
Delta robot (3 translations): three legs at psi = 0, 120, 240 deg. Per leg: actuated revolute
(axis e tangent to the base circle) -> upper arm {La} m (aluminium tube
{d['arm'][0] * 1e3:g} x {d['arm'][1] * 1e3:g} mm, flexible) -> elbow bar (rigid, welded) -> forearm:
spatial parallelogram of two rods {Lr} m (aluminium tube {d['rod'][0] * 1e3:g} x {d['rod'][1] * 1e3:g} mm,
flexible) {w} m apart along e.
Rod joints: upper end a universal joint (two revolutes in the tree, first axis // e, second
normal to e and the rod, through a small rigid cross), lower end a spherical joint. U-S rods
have no idle spin about their axis (an S-S rod would, and its elastic model a zero mode);
each rod still transmits only a force along its line, as in the S-S Delta.
Spanning tree: leg1_rod1 reaches the platform through a spherical joint written as three
revolutes x, y, z through one point with two small rigid intermediate bodies (ball housing,
ball); the other five rods close on the platform with spherical loop joints leg*_rod*_s.
Dimensions: base axes at {d['R_base']} m from the centre (z = 0); rod lower ends at
{rp} r_i +- {w / 2} e_i m from the platform centre; platform disc r = {pr} m; U/S bodies:
steel spheres r = {cr} m.
Home: tcp at (0, 0, {d['z_home']}) m, arms {math.degrees(alpha):.3f} deg below the horizontal,
rods {math.degrees(gamma):.3f} deg below the horizontal.
"""
    return Robot("delta", doc, links, joints, loops, [f"leg{i}_actuated" for i in range(1, 4)], "tcp", "x y z",
                 {"home": ((0.0, 0.0, d["z_home"]), guesses),
                  "offset": ((0.08, -0.05, d["z_home"] - 0.05), None)},
                 dict(material="aluminium", D=d["rod"][0], t=d["rod"][1], elements=4),
                 "Flexible: upper arms and rods (aluminium). Rigid: base (ground), elbow bars, U crosses,\n"
                 "ball bodies, platform. All joints passive except the three actuated base revolutes.")


def _shaft_y(r, length, material):
    """Mass, CoM and inertia of a solid shaft of radius r along the link y axis."""
    m = rho(material) * PI * r * r * length
    it = m * (3 * r * r + length**2) / 12
    return m, (0.0, 0.0, 0.0), (it, m * r * r / 2, it, 0.0, 0.0, 0.0)


def _xyz_euler(R):
    """Angles (a, b, c) with R = Rx(a) Ry(b) Rz(c)."""
    b = math.asin(max(-1.0, min(1.0, R[0, 2])))
    a = math.atan2(-R[1, 2], R[2, 2])
    c = math.atan2(-R[0, 1], R[0, 0])
    assert np.allclose(Rx(a) @ Ry(b) @ Rz(c), R, atol=1e-12)
    return a, b, c


# =================================================================================== driver
def build(robot: Robot) -> Robot:
    """Solve the named poses on the pinocchio model of the URDF (without poses).

    A pose with a guess starts from it (the analytic home); a pose without one is reached from
    the previous pose by continuation (ten equal steps of the task target).
    """
    kin = Kin(robot, robot.urdf(with_poses=False))
    q = prev = None
    for name, (task, guess) in robot.poses.items():
        if guess is not None:
            q = kin.solve(kin.q_of(guess), task)
        else:
            for k in range(1, 11):
                q = kin.solve(q, np.asarray(prev) + (np.asarray(task) - np.asarray(prev)) * k / 10)
        robot.solved[name], prev = q, task
    return robot


def locked_sv(kin: Kin, q) -> float:
    """Smallest singular value of the closure Jacobian without the actuated columns (the
    constraint system of the locked robot; rows: m/rad for positions, 1/rad for axes)."""
    return float(kin.mobility(q, kin.robot.actuated)[1][-1])


def conditioning(kin: Kin, q) -> tuple[int, float, float]:
    """(mobility with the actuators locked, smallest and largest singular values of the task
    Jacobian d task / d actuated on the closed configuration). Away from singularities: 0,
    smallest > 0 (no serial singularity), largest finite (no parallel singularity)."""
    robot = kin.robot
    locked, _ = kin.mobility(q, robot.actuated)
    _, J = kin.closure(q)
    U, s, Vt = np.linalg.svd(J)
    N = Vt[int(np.sum(s > 1e-9 * s[0])):].T  # null space of the closure Jacobian
    names = robot.movable()
    A = N[[names.index(a) for a in robot.actuated]]
    idx = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}
    T = kin.J(kin.task)[[idx[d] for d in kin.dofs]] @ N
    if locked or np.linalg.matrix_rank(A) < len(robot.actuated):
        return locked, 0.0, np.inf
    s = np.linalg.svd(T @ np.linalg.inv(A), compute_uv=False)
    return locked, float(s[-1]), float(s[0])


def check(robot: Robot, samples) -> None:
    """Print closure, mobility and conditioning at the poses, and along straight task paths
    from home to each workspace sample (ten continuation steps, conditioning at each)."""
    kin = Kin(robot, robot.urdf())
    for name, q in robot.solved.items():
        r, _ = kin.closure(q)
        mob, _ = kin.mobility(q)
        lock, smin, smax = conditioning(kin, q)
        print(f"  {name:8s} |closure| = {np.linalg.norm(r):.1e}  mobility {mob}  locked mobility {lock}  "
              f"sv of d task/d actuated in [{smin:.3f}, {smax:.3f}]  smallest locked sv {locked_sv(kin, q):.4g}")
    home = np.array(robot.poses["home"][0])
    lo, hi, low = np.inf, 0.0, np.inf
    for t in samples:
        qs = robot.solved["home"]
        try:
            for k in range(1, 11):
                qs = kin.solve(qs, home + (np.asarray(t) - home) * k / 10)
                lock, smin, smax = conditioning(kin, qs)
                lo, hi = min(lo, smin if lock == 0 else 0.0), max(hi, smax)
                low = min(low, locked_sv(kin, qs))
        except RuntimeError:
            print(f"  task {t}: NOT reached")
            lo = low = 0.0
    print(f"  {len(samples)} straight paths home -> workspace corners: sv of d task/d actuated "
          f"in [{lo:.3f}, {hi:.3f}], smallest locked sv {low:.4g}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=HERE, help="output folder (default: urdf/)")
    ap.add_argument("--check", action="store_true", help="print closure and workspace checks")
    ap.add_argument("--variants", action="store_true",
                    help="also write the non-shipped variants (schoenflies_3t1r_pinwheel); use with --out")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    samples = {
        "schoenflies_3t1r": [(x, y, z, c) for x in (-0.2, 0.2) for y in (-0.2, 0.2) for z in (-0.4, -0.6)
                             for c in (-0.5, 0.5)],
        "five_bar": [(x, y) for x in (-0.15, 0.15) for y in (0.2, 0.4)],
        "delta": [(x, y, z) for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (-0.6, -0.8)],
    }
    samples["schoenflies_3t1r_pinwheel"] = samples["schoenflies_3t1r"]
    makers = [schoenflies, five_bar, delta]
    if args.variants:
        makers.append(lambda: schoenflies("pinwheel"))
    for make in makers:
        robot = build(make())
        (args.out / f"{robot.name}.urdf").write_text(robot.urdf(), encoding="utf-8")
        (args.out / f"{robot.name}.toml").write_text(robot.toml(), encoding="utf-8")
        print(f"wrote {args.out / robot.name}.urdf/.toml: {len(robot.movable())} tree joints, "
              f"{len(robot.loops)} loop joints")
        if args.check:
            check(robot, samples[robot.name])


if __name__ == "__main__":
    main()
