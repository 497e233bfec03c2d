"""Joint stiffness estimated from URDF effort limits (opt-in, ``joints="elastic-from-limits"``).

The gearboxes of robot arms (strain-wave gears, "harmonic drives", in most light arms) usually
dominate their compliance, and a URDF says nothing about them but each joint's effort limit.
The rule (docs/modelling.md, "Joint compliance from effort limits"): a revolute joint whose
effort limit ``T`` (N m) is positive and finite gets the torsional stiffness of the
strain-wave gear whose limit for repeated peak torque is ``T``, read off a power law fitted
through a real catalogue,

    k = a * T^b   (N m/rad, T in N m),

with ``a``, ``b`` the least-squares fit of ``log k = log a + b log T`` through the rows of
:data:`CATALOGUE` (Harmonic Drive CSF series, ratio 100: repeated peak torque against the
low-torque stiffness K1). Prismatic joints, joints without a usable limit and other joint
types (spherical, planar, mimic) keep the default rule (locked, a free-flyer root passive);
:class:`LimitStiffness` lists each of them with the reason.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from pkm_pin.errors import SpecError
from pkm_pin.geometry import is_free_root
from pkm_pin.spec.elastic import JointSpec

__all__ = [
    "CATALOGUE",
    "CATALOGUE_SOURCE",
    "JOINT_MODELS",
    "LimitStiffness",
    "POWER_LAW",
    "limit_stiffness",
    "stiffness_from_effort",
]

#: joint models of the embedded defaults: every joint locked, or revolute joints elastic with
#: the stiffness :func:`stiffness_from_effort` of their URDF effort limit
JOINT_MODELS = ("locked", "elastic-from-limits")

#: where :data:`CATALOGUE` comes from
CATALOGUE_SOURCE = (
    "Harmonic Drive LLC, CSF & CSG Series Cup Type Component Sets & Housed Units catalogue: "
    "rating table (CSF, ratio 100) and torsional stiffness table (ratio 80 and above)"
)

#: (size, rated torque at 2000 rpm input (N m), limit for repeated peak torque (N m),
#: K1, K2, K3 torsional stiffness (N m/rad)) of Harmonic Drive CSF component sets, ratio 100
#: (stiffness columns: ratio 80 and above); K1 holds below T1, K3 above T2 (about 0.1 and
#: 0.3 of the repeated peak torque).
CATALOGUE = (
    (14, 7.8, 28.0, 0.47e4, 0.61e4, 0.71e4),
    (17, 24.0, 54.0, 1.0e4, 1.4e4, 1.6e4),
    (20, 40.0, 82.0, 1.6e4, 2.5e4, 2.9e4),
    (25, 67.0, 157.0, 3.1e4, 5.0e4, 5.7e4),
    (32, 137.0, 333.0, 6.7e4, 11.0e4, 12.0e4),
    (40, 265.0, 647.0, 13.0e4, 20.0e4, 23.0e4),
)


def _fit(rows) -> tuple[float, float]:
    """Least-squares ``(a, b)`` of ``log K1 = log a + b log T_peak`` over catalogue rows."""
    T = np.log([r[2] for r in rows])
    k = np.log([r[3] for r in rows])
    b, log_a = np.polyfit(T, k, 1)
    return float(math.exp(log_a)), float(b)


#: ``(a, b)`` of ``k = a T^b`` (k in N m/rad, T in N m), fitted to :data:`CATALOGUE`
POWER_LAW = _fit(CATALOGUE)
#: the catalogue's range of repeated peak torques (N m); outside it the law extrapolates
TORQUE_RANGE = (CATALOGUE[0][2], CATALOGUE[-1][2])


def stiffness_from_effort(effort: float) -> float:
    """Torsional stiffness ``k = a T^b`` (N m/rad) of a gear rated for ``effort`` (N m).

    Args:
        effort: The joint's URDF effort limit ``T`` (N m), read as the gear's limit for
            repeated peak torque; finite and > 0.

    Raises:
        SpecError: For a non-finite or non-positive effort.
    """
    T = float(effort)
    if not (math.isfinite(T) and T > 0):
        raise SpecError(f"an effort limit must be finite and > 0 N m, got {effort!r}")
    a, b = POWER_LAW
    return a * T**b


def _kind(joint) -> str:
    """``"revolute"``, ``"prismatic"`` or ``"other"`` for a pinocchio joint model."""
    name = joint.shortname()
    if joint.nv != 1 or "Mimic" in name:
        return "other"
    if name.startswith("JointModelR"):
        return "revolute"
    if name.startswith("JointModelP") and "Planar" not in name:
        return "prismatic"
    return "other"


@dataclass(frozen=True)
class LimitStiffness:
    """Joint stiffnesses estimated from a robot's URDF effort limits.

    Attributes:
        stiffness: Joint name -> (effort limit (N m), stiffness (N m/rad)) of every joint made
            elastic.
        kept: Joint name -> why it keeps the default rule (locked; a free-flyer root passive).
        extrapolated: The elastic joints whose effort lies outside :data:`TORQUE_RANGE`.
    """

    stiffness: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    kept: Mapping[str, str] = field(default_factory=dict)
    extrapolated: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "stiffness", MappingProxyType(dict(self.stiffness)))
        object.__setattr__(self, "kept", MappingProxyType(dict(self.kept)))

    @property
    def joints(self) -> dict[str, JointSpec]:
        """The ``joints`` of an :class:`~pkm_pin.spec.ElasticSpec`: elastic JointSpecs."""
        return {n: JointSpec("elastic", k) for n, (_, k) in self.stiffness.items()}

    def note(self) -> str:
        """One paragraph for stderr: the stiffness per joint and the joints left locked."""
        parts = [f"{n} {T:g} N m -> {k:.3g} N m/rad" for n, (T, k) in self.stiffness.items()]
        text = (
            "joints elastic from their URDF effort limits (strain-wave gear catalogue rule, "
            f"docs/modelling.md): {'; '.join(parts) or 'none'}"
        )
        if self.extrapolated:
            lo, hi = TORQUE_RANGE
            text += f" (extrapolated outside {lo:g}-{hi:g} N m: {', '.join(self.extrapolated)})"
        if self.kept:
            kept = "; ".join(f"{n} ({why})" for n, why in self.kept.items())
            text += f"; kept locked: {kept}: locked joints give upper bounds on the frequencies"
        return text


def limit_stiffness(robot) -> LimitStiffness:
    """Stiffness of each revolute joint of ``robot`` from its URDF effort limit (module doc).

    The joints considered are the movable joints of the pinocchio model, or only the declared
    actuated joints of a robot that declares them (a PKM: its other joints are passive, they
    carry no gear). A free-flyer root is not a gear joint and is not listed.

    Args:
        robot: A loaded :class:`~pkm_pin.robot.Robot`.

    Returns:
        The :class:`LimitStiffness` (elastic joints, joints kept with their reason).
    """
    model = robot.model
    actuated = set(getattr(robot, "actuated", ()) or ())
    lo, hi = TORQUE_RANGE
    stiff, kept, extra = {}, {}, []
    for j in range(1, model.njoints):
        joint, name = model.joints[j], model.names[j]
        if is_free_root(model, j):
            continue
        if joint.nv == 0 or (actuated and name not in actuated):
            continue
        kind = _kind(joint)
        if kind != "revolute":
            kept[name] = (
                "prismatic: no catalogue rule for linear axes"
                if kind == "prismatic"
                else f"{joint.shortname()}: not a single revolute axis"
            )
            continue
        T = float(model.effortLimit[joint.idx_v])
        if not (math.isfinite(T) and 0 < T < 1e300):
            kept[name] = f"no usable effort limit ({T:g} N m)"
            continue
        stiff[name] = (T, stiffness_from_effort(T))
        if not lo <= T <= hi:
            extra.append(name)
    return LimitStiffness(stiff, kept, tuple(extra))
