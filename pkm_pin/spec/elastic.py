"""The elastic specification of a robot as plain Python objects.

An :class:`ElasticSpec` says which links are flexible beams (material, section, number of
elements, mass mode, tip frame), how each joint behaves (locked, passive or elastic with a
stiffness) and which point masses are attached to frames. It knows no robot: names are checked
against a robot with :meth:`ElasticSpec.check_names`. The TOML form is in
:mod:`pkm_pin.spec.toml_io`.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.robot.inertia import inertia_problem
from pkm_pin.spec.materials import MATERIALS, Material
from pkm_pin.spec.sections import Section, Tube

JOINT_STATES = ("locked", "passive", "elastic")
MASS_MODES = ("material", "urdf", "urdf-exact")
#: beam theories of a flexible link (:mod:`pkm_pin.elastic.beam`)
BEAM_THEORIES = ("euler", "timoshenko")


def _as_floats(what: str, value: object, *, positive: bool) -> tuple[float, ...]:
    """A scalar or a sequence of reals -> tuple of finite floats (> 0 or >= 0)."""
    items = (value,) if isinstance(value, numbers.Real) else value
    try:
        items = tuple(items)  # type: ignore[arg-type]
    except TypeError:
        raise SpecError(f"{what} must be a number or a list of numbers, got {value!r}") from None
    out = []
    for v in items:
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v)):
            raise SpecError(f"{what} must hold finite numbers, got {value!r}")
        if (v <= 0.0) if positive else (v < 0.0):
            raise SpecError(f"{what} must be {'> 0' if positive else '>= 0'}, got {value!r}")
        out.append(float(v))
    return tuple(out)


@dataclass(frozen=True)
class LinkSpec:
    """How one link is modelled.

    Args:
        flexible: True for a chain of beams (see ``beam``), False for a rigid body.
        material: Beam material (E, G in Pa, rho in kg/m^3).
        section: Beam cross-section (A in m^2, I and J in m^4).
        elements: Number of beam elements per segment of the link path, int >= 1.
        mass: "material" (``rho A L``), "urdf" (the URDF mass) or "urdf-exact" (+ CoM, inertia).
        tip: Frame name a terminal flexible link runs to (None: no tip segment).
        rotary_inertia: Include the rotary inertia terms (``rho I``) in the consistent beam mass
            of Euler-Bernoulli beams (Timoshenko beams always include them).
        beam: "euler" (Euler-Bernoulli, the default) or "timoshenko" (shear deformation with
            the section's shear coefficients, ``Section.shear_coefficients(material.nu)``,
            and rotary inertia).

    Raises:
        SpecError: For a value of the wrong type or out of range, or a Timoshenko beam on a
            section without shear coefficients.
    """

    flexible: bool = True
    material: Material = MATERIALS["aluminium"]
    section: Section = Tube(0.05, 0.004)
    elements: int = 4
    mass: str = "material"
    tip: str | None = None
    rotary_inertia: bool = False
    beam: str = "euler"

    def __post_init__(self) -> None:
        for name in ("flexible", "rotary_inertia"):
            if not isinstance(getattr(self, name), bool):
                raise SpecError(f"link {name} must be true or false, got {getattr(self, name)!r}")
        if not isinstance(self.material, Material):
            raise SpecError(f"link material must be a Material, got {self.material!r}")
        if not isinstance(self.section, Section):
            raise SpecError(
                f"link section must be a Section (Circle, Tube, ...), got {self.section!r}"
            )
        e = self.elements
        if isinstance(e, bool) or not isinstance(e, numbers.Integral) or e < 1:
            raise SpecError(f"link elements must be an integer >= 1, got {e!r}")
        object.__setattr__(self, "elements", int(e))
        if self.mass not in MASS_MODES:
            raise SpecError(f"link mass mode {self.mass!r} is not one of {', '.join(MASS_MODES)}")
        if self.tip is not None and (not isinstance(self.tip, str) or not self.tip):
            raise SpecError(f"link tip must be a frame name or None, got {self.tip!r}")
        if not isinstance(self.beam, str) or self.beam not in BEAM_THEORIES:
            raise SpecError(
                f"link beam theory {self.beam!r} is not one of {', '.join(BEAM_THEORIES)}"
            )
        if self.beam == "timoshenko":
            try:
                self.section.shear_coefficients(self.material.nu)
            except NotImplementedError:
                raise SpecError(
                    f"a timoshenko beam needs shear coefficients: section "
                    f"{type(self.section).__name__} gives none"
                ) from None


#: Names of the LinkSpec fields, i.e. the keys a per-link override may set.
LINK_FIELDS = tuple(f.name for f in dataclasses.fields(LinkSpec))


@dataclass(frozen=True)
class JointSpec:
    """How one joint is modelled.

    Args:
        state: "locked" (rigid, no relative motion), "passive" (free, zero stiffness) or
            "elastic" (a spring of the given stiffness).
        stiffness: Spring rates, N m/rad (revolute dof) or N/m (prismatic dof), one per joint
            dof; a single value applies to every dof of the joint. A scalar is accepted and
            stored as a 1-tuple. Required (all > 0) iff ``state == "elastic"``.
        mass, inertia: The joint's own mass (motor, gearbox, bearing; kg, >= 0) and principal
            moments about the joint frame axes (kg m^2), checked as a PointMass's (seed §5.3).
        side: Their split (seed eq. 43-44): "both" (half on each side's node), "parent",
            "child", or the fraction (0 to 1) on the parent side.

    Raises:
        SpecError: For an unknown state, a bad stiffness (elastic: > 0; else none) or mass.
    """

    state: str = "locked"
    stiffness: tuple[float, ...] | None = None
    mass: float = 0.0
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)
    side: str | float = "both"

    def __post_init__(self) -> None:
        if self.state not in JOINT_STATES:
            raise SpecError(f"joint state {self.state!r} is not one of {', '.join(JOINT_STATES)}")
        if self.state == "elastic":
            k, what = self.stiffness, "joint stiffness (N m/rad or N/m)"
            k = () if k is None else _as_floats(what, k, positive=True)
            if not k:
                raise SpecError("an elastic joint needs a stiffness: at least one value > 0")
            object.__setattr__(self, "stiffness", k)
        elif self.stiffness is not None:
            raise SpecError(
                f"a {self.state} joint takes no stiffness (got {self.stiffness!r}); "
                "use state 'elastic' for a spring"
            )
        (m,) = _as_floats("joint mass (kg)", (self.mass,), positive=False)
        try:  # the checks of a point mass; a zero mass carries no inertia
            inertia = PointMass("joint", m or 1.0, self.inertia).inertia
        except SpecError as err:
            raise SpecError(str(err).replace("point mass at 'joint'", "joint mass")) from None
        if not m and any(inertia):
            raise SpecError(f"a joint inertia {inertia} needs a joint mass (kg, > 0)")
        s = self.side
        s = s if isinstance(s, str) else _as_floats("joint side", (s,), positive=False)[0]
        if s not in ("both", "parent", "child") and not (isinstance(s, float) and s <= 1.0):
            raise SpecError(f"joint side {s!r} is not one of both, parent, child or 0-1")
        for name, value in (("mass", m), ("inertia", inertia), ("side", s)):
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class PointMass:
    """A rigid point mass with rotational inertia attached at a frame (motor, payload, hub).

    Args:
        frame: Name of the pinocchio frame it is attached to (its centre is the frame origin).
        mass: Mass (kg), > 0.
        inertia: Principal moments of inertia about the frame axes (kg m^2), each >= 0.

    Raises:
        SpecError: For a non-positive mass or a bad inertia.
    """

    frame: str
    mass: float
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not isinstance(self.frame, str) or not self.frame:
            raise SpecError(f"point mass frame must be a frame name, got {self.frame!r}")
        (m,) = _as_floats(f"point mass at {self.frame!r}: mass (kg)", (self.mass,), positive=True)
        inertia = _as_floats(
            f"point mass at {self.frame!r}: inertia (kg m^2)", self.inertia, positive=False
        )
        if len(inertia) != 3:
            raise SpecError(
                f"point mass at {self.frame!r}: inertia needs 3 principal moments "
                f"(kg m^2), got {self.inertia!r}"
            )
        problem = inertia_problem(inertia, m)
        if problem:
            raise SpecError(f"point mass at {self.frame!r}: inertia {inertia}: {problem}")
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "inertia", inertia)


def _frozen(d: Mapping) -> MappingProxyType:
    return MappingProxyType(dict(d))


@dataclass(frozen=True)
class ElasticSpec:
    """The elastic specification: link defaults and overrides, joint states, point masses.

    Args:
        defaults: The LinkSpec of every link without an override.
        links: Per-link overrides: link name -> {LinkSpec field: value}, only the fields given
            (the others come from ``defaults``). A LinkSpec value overrides every field.
            Stored as read-only mappings.
        joint_default: The JointSpec of every joint not in ``joints`` but the actuated joints of
            a robot that declares them (a PKM): tree and loop joints alike. None (not given):
            passive for the loop joints and the non-actuated joints of a PKM, locked for the
            other joints (the rule: :meth:`joint`).
        joints: Joint name -> JointSpec (a state string such as "passive" is accepted).
        masses: Point masses attached to frames.
        source: Where the spec came from ("python", a TOML path, "embedded defaults"); not part
            of equality or hash.
        actuated_default: The JointSpec of the declared actuated joints of a PKM that are not in
            ``joints`` (locked by default, as for a modal analysis at a frozen pose).

    Raises:
        SpecError: For an unknown override field or a bad value (the message names the link).
    """

    defaults: LinkSpec = field(default_factory=LinkSpec)
    links: Mapping[str, Mapping[str, object]] = field(default_factory=lambda: _frozen({}))
    joint_default: JointSpec | None = None
    joints: Mapping[str, JointSpec] = field(default_factory=lambda: _frozen({}))
    masses: tuple[PointMass, ...] = ()
    source: str = field(default="python", compare=False)
    actuated_default: JointSpec = field(default_factory=JointSpec)

    def __post_init__(self) -> None:
        if not isinstance(self.defaults, LinkSpec):
            raise SpecError(f"defaults must be a LinkSpec, got {self.defaults!r}")
        for name in ("joint_default", "actuated_default"):
            js = getattr(self, name)
            if isinstance(js, str):
                object.__setattr__(self, name, JointSpec(js))
            elif not (isinstance(js, JointSpec) or (js is None and name == "joint_default")):
                raise SpecError(f"{name} must be a JointSpec, got {js!r}")
        links = {}
        for name, ov in dict(self.links).items():
            if not isinstance(name, str) or not name:
                raise SpecError(f"link names must be non-empty strings, got {name!r}")
            if isinstance(ov, LinkSpec):
                ov = {f: getattr(ov, f) for f in LINK_FIELDS}
            if not isinstance(ov, Mapping):
                raise SpecError(f"override of link {name!r} must be a mapping, got {ov!r}")
            bad = sorted(set(ov) - set(LINK_FIELDS))
            if bad:
                raise SpecError(
                    f"unknown field(s) {', '.join(bad)} in the override of link "
                    f"{name!r}; valid fields: {', '.join(LINK_FIELDS)}"
                )
            try:
                full = dataclasses.replace(self.defaults, **ov)
            except SpecError as err:
                raise SpecError(f"link {name!r}: {err}") from None
            links[name] = _frozen({k: getattr(full, k) for k in ov})  # normalised values
        object.__setattr__(self, "links", _frozen(links))
        joints = {}
        for name, js in dict(self.joints).items():
            if not isinstance(name, str) or not name:
                raise SpecError(f"joint names must be non-empty strings, got {name!r}")
            if isinstance(js, str):
                try:
                    js = JointSpec(js)
                except SpecError as err:
                    raise SpecError(f"joint {name!r}: {err}") from None
            if not isinstance(js, JointSpec):
                raise SpecError(f"joint {name!r} must have a JointSpec, got {js!r}")
            joints[name] = js
        object.__setattr__(self, "joints", _frozen(joints))
        masses = tuple(self.masses)
        for m in masses:
            if not isinstance(m, PointMass):
                raise SpecError(f"masses must be PointMass objects, got {m!r}")
        object.__setattr__(self, "masses", masses)
        if not isinstance(self.source, str):
            raise SpecError(f"source must be a string, got {self.source!r}")

    def __reduce__(self):
        """Pickle support (sweeps send specs to worker processes); read-only mappings are
        rebuilt from plain dicts."""
        links = {k: dict(v) for k, v in self.links.items()}
        head = (self.defaults, links, self.joint_default, dict(self.joints))
        return ElasticSpec, (*head, self.masses, self.source, self.actuated_default)

    def __hash__(self) -> int:
        links = tuple(sorted((k, tuple(sorted(v.items()))) for k, v in self.links.items()))
        head = (self.defaults, links, self.joint_default, tuple(sorted(self.joints.items())))
        return hash((*head, self.masses, self.actuated_default))

    def link(self, name: str) -> LinkSpec:
        """The LinkSpec of link ``name``: the defaults with its overrides applied."""
        ov = self.links.get(name)
        return dataclasses.replace(self.defaults, **ov) if ov else self.defaults

    def overrides(self, name: str) -> Mapping[str, object]:
        """The fields explicitly overridden for link ``name`` (an empty mapping if none)."""
        return self.links.get(name, _frozen({}))

    def joint(self, name: str, *, free_root=False, actuated=(), loop=False) -> JointSpec:
        """The JointSpec joint ``name`` gets (one rule, tree and loop joints alike):

        1. a joint named in ``[joints.<name>]`` (``joints``) follows its table;
        2. a free-flyer root (``free_root``) is passive (a free body);
        3. a PKM's declared actuated joint (in ``actuated``) follows ``actuated_default``;
        4. every other joint follows ``joint_default`` when the spec gives one;
        5. otherwise loop joints (``loop``) and the non-actuated joints of a PKM (``actuated``
           not empty) are passive (the mechanism's passive joints), every other joint locked.

        A spec knows no robot: the keywords are its context (the elastic model's call:
        :func:`pkm_pin.elastic.joints.rules.resolved_joint_spec`); none: a fixed serial arm's.
        """
        if name in self.joints:
            return self.joints[name]
        if free_root:
            return JointSpec("passive")
        if name in actuated:
            return self.actuated_default
        return self.joint_default or JointSpec("passive" if (loop or actuated) else "locked")

    def check_names(
        self, links: Collection[str], joints: Collection[str], frames: Collection[str]
    ) -> None:
        """Check every name of the spec against a robot.

        Args:
            links: Link (body) names of the robot.
            joints: Joint names of the robot.
            frames: Frame names of the robot (for point masses and tips).

        Raises:
            UnknownNameError: For the first (alphabetically) overridden link, joint, point-mass
                frame or tip frame that the robot does not have; the message lists the valid
                names of that kind.
        """
        links, joints, frames = set(links), set(joints), set(frames)
        for name in sorted(self.links):
            if name not in links:
                raise UnknownNameError("link", name, links)
        for name in sorted(self.joints):
            if name not in joints:
                raise UnknownNameError("joint", name, joints)
        wanted = (
            [m.frame for m in self.masses]
            + [self.defaults.tip]
            + [ov.get("tip") for ov in self.links.values()]
        )
        for name in sorted({f for f in wanted if f is not None}):
            if name not in frames:
                raise UnknownNameError("frame", name, frames)

    def replace_link(self, name: str, **fields: object) -> ElasticSpec:
        """A new spec with ``fields`` added to (or replacing) the overrides of link ``name``."""
        return dataclasses.replace(
            self, links={**self.links, name: {**self.overrides(name), **fields}}
        )

    def reset_link(self, name: str) -> ElasticSpec:
        """A new spec where link ``name`` has no overrides (it follows ``defaults``)."""
        return dataclasses.replace(self, links={k: v for k, v in self.links.items() if k != name})

    def replace_defaults(self, **fields: object) -> ElasticSpec:
        """A new spec with ``fields`` of ``defaults`` replaced (overrides are kept)."""
        return dataclasses.replace(self, defaults=dataclasses.replace(self.defaults, **fields))

    def replace_joint(
        self, name: str, joint: JointSpec | str | None = None, **fields: object
    ) -> ElasticSpec:
        """A new spec with the JointSpec of joint ``name`` replaced.

        Args:
            name: Joint name.
            joint: The new JointSpec or state string; if None, ``fields`` (``state``,
                ``stiffness``) update ``self.joint(name)``, a fixed serial arm's (:meth:`joint`
                without the robot's context: for a PKM's or a free root's joint without a table
                give the JointSpec). Setting ``state`` to locked or passive without a
                ``stiffness`` drops the old stiffness.
        """
        if joint is None:
            if fields.get("state", "elastic") != "elastic" and "stiffness" not in fields:
                fields["stiffness"] = None
            joint = dataclasses.replace(self.joint(name), **fields)
        elif fields:
            raise SpecError("replace_joint takes either a JointSpec/state or fields, not both")
        return dataclasses.replace(self, joints={**self.joints, name: joint})

    def add_masses(self, *masses: PointMass) -> ElasticSpec:
        """A new spec with ``masses`` appended to the point masses."""
        return dataclasses.replace(self, masses=self.masses + tuple(masses))
