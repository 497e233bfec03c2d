"""The URDF objects of the generator (links, joints, loop joints, parts of a robot) and
``Mechanism``, a generated robot."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Link:
    """A URDF link: inertial (mass (kg), CoM (m) and inertia about the CoM in the link frame
    (kg m^2)), one primitive shape used both as visual and collision, and its elastic role
    for the TOML (``toml``: the keys of its ``[links.<name>]`` table, ``"material"`` a preset
    name and ``"section"`` a :class:`~pkm_pin.spec.Section`)."""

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
    """A URDF joint (origin xyz in m, rpy in rad; effort in N m, velocity in rad/s)."""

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
    """A ``<pkm:loop_joint>``: joint frames on ``link_a`` and ``link_b`` (xyz in m, rpy in rad)."""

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


@dataclass
class Parts:
    """Links, joints, loop joints and home guesses (rad, by joint name) of a robot part."""

    links: list = field(default_factory=list)
    joints: list = field(default_factory=list)
    loops: list = field(default_factory=list)
    guesses: dict = field(default_factory=dict)

    def add(self, *others: Parts) -> Parts:
        """Append the other parts (in order: links and loops are written in list order)."""
        for o in others:
            self.links += o.links
            self.joints += o.joints
            self.loops += o.loops
            self.guesses.update(o.guesses)
        return self


@dataclass
class Mechanism:
    """A generated robot: its URDF parts, ``pkm:`` declarations and TOML data.

    Attributes:
        poses: Name -> (task target (m, rad), home guess (rad) by joint name or None:
            reached by continuation from the previous pose).
        toml_defaults: ``material`` (preset name), ``section`` (Tube), ``elements``.
        solved: Name -> closed q (rad, pinocchio order), filled by :func:`build`.
    """

    name: str
    doc: str
    links: list
    joints: list
    loops: list
    actuated: list
    task_frame: str
    task_dofs: str
    poses: dict
    toml_defaults: dict
    toml_doc: str = ""
    solved: dict = field(default_factory=dict)

    def ordered_joints(self) -> list[Joint]:
        """Depth first from the root, siblings sorted by joint name (pinocchio's URDF order)."""
        children = {}
        for j in self.joints:
            children.setdefault(j.parent, []).append(j)
        childs = {j.child for j in self.joints}
        roots = [lk.name for lk in self.links if lk.name not in childs]
        assert len(roots) == 1, roots
        out = []

        def walk(link):
            """Append the joints below ``link``, depth first."""
            for j in sorted(children.get(link, []), key=lambda j: j.name):
                out.append(j)
                walk(j.child)

        walk(roots[0])
        assert len(out) == len(self.joints)
        return out

    def movable(self) -> list[str]:
        """Names of the movable joints, in file (= pinocchio) order."""
        return [j.name for j in self.ordered_joints() if j.type != "fixed"]
