"""A design problem on an elastic spec: varied parameters, objective and constraints, and the
responses with their analytic gradients at one design (the inside of
:func:`pkm_pin.design.optimize.optimize`).

Texts (the CLI's, accepted by the API too)::

    --vary      PATH=LOW..HIGH       a parameter path (:mod:`pkm_pin.spec.params`) and its
                                     bounds (SI units of the parameter, LOW < HIGH)
    --minimize  mass                 total mass of the elastic model (kg)
                -fK                  maximise the K-th natural frequency (Hz, K from 1)
                compliance(FRAME).C  minimise a compliance entry
    --subject-to fK>=V, fK<=V        the K-th frequency (Hz), zero modes counted as the
                                     ``modes`` command lists them
                 compliance(FRAME).C<=V   C = x, y, z (m/N), rx, ry, rz (rad/(N m)): the
                                     diagonal; or [i,j] (0-based, [ux uy uz rx ry rz] =
                                     C [Fx Fy Fz Cx Cy Cz], world axes at the frame origin)
                 mass<=V             (kg)

Mass of the elastic model (pose-independent)::

    m = sum_e rho_e A_e L_e + sum_r m_r + sum_P m_P

(beams, rigid bodies, point and joint masses: what a rigid translation of the whole model
carries, ``1^T M_raw 1``), and ``dm/dp = sum_e d(rho A)_e/dp L_e + sum_P dm_P/dp`` with the
element-level ``d(rho A)/dp`` of :mod:`pkm_pin.elastic.derivatives` (``rho d(A)/dp`` for a
section key, ``A`` for ``rho``, 0 for a ``urdf`` link whose beam mass is the URDF's; 1 for a
point or joint mass).
"""

from __future__ import annotations

import itertools
import math
import re
import sys
from dataclasses import dataclass

import numpy as np

from pkm_pin.elastic.derivatives import parameter_paths, raw_derivative, resolved_joint
from pkm_pin.elastic.model_options import ModelOptions, resolve_model_options
from pkm_pin.errors import OptionError, SpecError, UnknownNameError
from pkm_pin.progress import progress_bar
from pkm_pin.spec.params import parameter_value, parse_path, with_parameter

#: compliance entry names: the diagonal of C in [ux uy uz rx ry rz] order
ENTRIES = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_COMPLIANCE = r"compliance\(\s*([^()\s]+)\s*\)\s*(?:\.(x|y|z|rx|ry|rz)|\[\s*(\d)\s*,\s*(\d)\s*\])"
_QUANTITY = rf"(?:(mass)|f(\d+)|{_COMPLIANCE})"
_CONSTRAINT = re.compile(rf"^\s*{_QUANTITY}\s*(>=|<=)\s*({_NUM})\s*$")
_OBJECTIVE = re.compile(rf"^\s*(-)?\s*{_QUANTITY}\s*$")
_VARY = re.compile(rf"^\s*([^=\s]+)\s*=\s*({_NUM})\s*\.\.\s*({_NUM})\s*$")
#: up to this many parameters every corner of the ranges is checked before the start
MAX_CORNERS_CHECKED = 10
CONSTRAINT_FORMS = "fK>=V, fK<=V (Hz), compliance(FRAME).x|y|z|rx|ry|rz<=V, compliance(FRAME)[i,j]<=V, mass<=V (kg)"  # noqa: E501


@dataclass(frozen=True)
class Vary:
    """A varied parameter: its path and bounds (SI units of the parameter)."""

    path: str
    lower: float
    upper: float


@dataclass(frozen=True)
class Quantity:
    """A response: ``kind`` ``"mass"``, ``"frequency"`` (``mode``, 1-based) or
    ``"compliance"`` (``frame``, ``entry`` (i, j) 0-based); ``text`` as written."""

    kind: str
    mode: int = 0
    frame: str = ""
    entry: tuple = (0, 0)
    text: str = ""

    @property
    def unit(self) -> str:
        if self.kind == "mass":
            return "kg"
        if self.kind == "frequency":
            return "Hz"
        i, j = self.entry
        return ("m" if i < 3 else "rad") + "/" + ("N" if j < 3 else "(N m)")


@dataclass(frozen=True)
class Constraint:
    """``quantity sense bound``: sense ``">="`` or ``"<="``, bound in the quantity's unit."""

    quantity: Quantity
    sense: str
    bound: float
    text: str

    def margin(self, value: float) -> float:
        """Scaled margin ``(value - bound) / |bound|`` for ``>=`` (sign flipped for ``<=``;
        ``|bound|`` replaced by 1 for a zero bound): >= 0 where the constraint holds."""
        scale = abs(self.bound) if self.bound != 0 else 1.0
        sign = 1.0 if self.sense == ">=" else -1.0
        return sign * (value - self.bound) / scale

    def margin_gradient(self, grad: np.ndarray) -> np.ndarray:
        scale = abs(self.bound) if self.bound != 0 else 1.0
        return (1.0 if self.sense == ">=" else -1.0) * np.asarray(grad) / scale


def _quantity(m, offset: int, text: str) -> Quantity:
    g = m.groups()[offset : offset + 6]
    if g[0]:
        return Quantity("mass", text=text)
    if g[1]:
        k = int(g[1])
        if k < 1:
            raise OptionError(f"{text!r}: frequencies are numbered from f1")
        return Quantity("frequency", mode=k, text=text)
    entry = (ENTRIES[g[3]],) * 2 if g[3] else (int(g[4]), int(g[5]))
    if max(entry) > 5:
        raise OptionError(f"{text!r}: compliance indices run from 0 to 5 ([ux uy uz rx ry rz])")
    return Quantity("compliance", frame=g[2], entry=entry, text=text)


def parse_vary(text) -> Vary:
    """``"PATH=LOW..HIGH"`` (or a :class:`Vary`, or ``(path, low, high)``) as a :class:`Vary`.

    Raises:
        OptionError: An unparseable text, non-finite bounds or ``LOW >= HIGH``.
    """
    if isinstance(text, Vary):
        v = text
    elif isinstance(text, (tuple, list)) and len(text) == 3:
        v = Vary(str(text[0]), float(text[1]), float(text[2]))
    else:
        m = _VARY.match(text) if isinstance(text, str) else None
        if m is None:
            raise OptionError(
                f"{text!r}: expected PATH=LOW..HIGH, e.g. "
                "links.upper_arm_link.section.outer_diameter=0.04..0.12",
                argument="vary",
            )
        v = Vary(m.group(1), float(m.group(2)), float(m.group(3)))
    if not (math.isfinite(v.lower) and math.isfinite(v.upper)) or not v.lower < v.upper:
        raise OptionError(
            f"{v.path}: the range {v.lower:g}..{v.upper:g} is empty or inverted "
            "(LOW must be below HIGH, both finite)",
            argument="vary",
        )
    return v


def parse_constraint(text) -> Constraint:
    """A constraint text (module docstring) as a :class:`Constraint`.

    Raises:
        OptionError: Text of none of the forms (they are listed).
    """
    if isinstance(text, Constraint):
        return text
    m = _CONSTRAINT.match(text) if isinstance(text, str) else None
    if m is None:
        raise OptionError(f"{text!r}: expected one of {CONSTRAINT_FORMS}", argument="subject_to")
    q = _quantity(m, 0, text.split("<")[0].split(">")[0].strip())
    if q.kind == "mass" and m.group(7) != "<=":
        raise OptionError(
            f"{text!r}: a mass constraint is an upper bound, mass<=V", argument="subject_to"
        )
    return Constraint(q, m.group(7), float(m.group(8)), re.sub(r"\s+", "", text))


def parse_objective(text) -> tuple[Quantity, float]:
    """``(quantity, sign)`` of an objective text: ``mass``, ``-fK``, ``compliance(F).C``; the
    optimiser minimises ``sign * quantity``.

    Raises:
        OptionError: Text of none of the forms, or a maximised mass / minimised frequency.
    """
    m = _OBJECTIVE.match(text) if isinstance(text, str) else None
    if m is None:
        raise OptionError(
            f"{text!r}: expected mass, -fK (maximise the K-th frequency) or "
            "compliance(FRAME).x|y|z|rx|ry|rz",
            argument="minimize",
        )
    q = _quantity(m, 1, text.strip().lstrip("-").strip())
    sign = -1.0 if m.group(1) else 1.0
    if (q.kind == "frequency") != (sign < 0):
        raise OptionError(
            f"{text!r}: minimise mass or a compliance, maximise a frequency (-fK)",
            argument="minimize",
        )
    return q, sign


def check_parameters(layout, vary) -> None:
    """Refuse unknown or unsupported paths and bounds the spec cannot take, before any work.

    Raises:
        UnknownNameError: A path naming no parameter of the layout (the valid ones listed).
        OptionError: A path given twice. SpecError: A bound the spec refuses (a tube
            thickness beyond half its diameter, ...), a malformed path.
    """
    paths = [v.path for v in vary]
    if not paths:
        raise OptionError("is empty: give at least one PATH=LOW..HIGH", argument="vary")
    if len(set(paths)) != len(paths):
        raise OptionError(f"parameter paths given twice: {paths}")
    valid = parameter_paths(layout)
    for v in vary:
        parse_path(v.path)
        if v.path not in valid:
            raise UnknownNameError("parameter", v.path, valid)
        raw_derivative(layout, v.path)
    if len(vary) <= MAX_CORNERS_CHECKED:  # ranges that combine into an invalid section
        for corner in itertools.product(*[(v.lower, v.upper) for v in vary]):
            try:
                spec_at(layout, dict(zip(paths, corner)))
            except SpecError as exc:
                at = ", ".join(f"{p}={x:g}" for p, x in zip(paths, corner))
                raise SpecError(f"the varied ranges reach an invalid design ({at}): {exc}") from exc
    else:
        for v in vary:
            for bound in (v.lower, v.upper):
                spec_at(layout, {v.path: bound})


def _joint(layout, path):
    p = parse_path(path)
    return resolved_joint(layout, p.name) if p.table == "joints" else None


def spec_at(layout, values: dict):
    """The layout's spec with parameters set (``{path: value}``, SI units)."""
    spec = layout.spec
    for path, value in values.items():
        spec = with_parameter(spec, path, value, _joint(layout, path))
    return spec


def initial_values(layout, vary) -> np.ndarray:
    """The spec's current values of the varied parameters (SI units)."""
    return np.array([parameter_value(layout.spec, v.path, _joint(layout, v.path)) for v in vary])


def model_mass(model) -> float:
    """Total mass of an elastic model (kg): beams, rigid bodies, point and joint masses."""
    lay, st = model.layout, model.structure
    beams = float(np.sum(lay.el_props["rho"] * lay.el_props["A"] * st.el_L)) if len(st.el_L) else 0
    return beams + float(np.sum(lay.rigid_mass)) + float(sum(p[3] for p in lay.point_masses))


def mass_gradient(model, paths) -> np.ndarray:
    """(P,) ``dm/dp`` of :func:`model_mass` (kg per unit of each parameter; module docstring)."""
    out = []
    L = model.structure.el_L
    for path in paths:
        d = raw_derivative(model.layout, path)
        beams = float(d.dm[:, 0] @ L) if len(L) else 0.0
        out.append(beams + float(sum(m[3] for m in d.masses)))
    return np.array(out)


@dataclass(frozen=True)
class DesignPoint:
    """The responses of one design and their analytic derivatives.

    Attributes:
        values: (P,) parameter values (SI). spec: the spec with them.
        mass: total mass (kg); d_mass: (P,) ``dm/dp`` (kg per unit of p).
        frequencies_hz: (n_poses, k) lowest frequencies per pose (Hz), k = 0 when none is
            needed; d_frequencies_hz: (n_poses, k, P) ``df/dp`` (Hz per unit of p).
        compliance: ``{frame: (n_poses, 6, 6)}`` (m/N, rad/(N m), ...); d_compliance:
            ``{frame: (n_poses, P, 6, 6)}``.
    """

    values: np.ndarray
    spec: object
    mass: float
    d_mass: np.ndarray
    frequencies_hz: np.ndarray
    d_frequencies_hz: np.ndarray
    compliance: dict
    d_compliance: dict

    def value(self, q: Quantity, pose: int = 0) -> float:
        """The quantity's value at a pose (its unit: kg, Hz, m/N ...)."""
        if q.kind == "mass":
            return self.mass
        if q.kind == "frequency":
            return float(self.frequencies_hz[pose, q.mode - 1])
        return float(self.compliance[q.frame][pose][q.entry])

    def gradient(self, q: Quantity, pose: int = 0) -> np.ndarray:
        """(P,) its derivatives w.r.t. the parameters (unit per unit of each parameter)."""
        if q.kind == "mass":
            return self.d_mass
        if q.kind == "frequency":
            return self.d_frequencies_hz[pose, q.mode - 1]
        i, j = q.entry
        return self.d_compliance[q.frame][pose][:, i, j]


def evaluate(
    layout,
    paths,
    values,
    poses,
    *,
    count=0,
    frames=(),
    model_options: ModelOptions | None = None,
    mass: str | None = None,
    condensation: str | None = None,
) -> DesignPoint:
    """Build the design ``values`` of ``paths`` (a new layout of the robot) and its responses.

    Args:
        layout: the starting layout (robot and spec). paths, values: the parameters (SI).
        poses: configurations (None: the reference posture).
        count: number of modes per pose (0: none). frames: frames whose compliance is needed.
        model_options: the :class:`~pkm_pin.elastic.model_options.ModelOptions` of the
            models; default ``ModelOptions()``.
        mass, condensation: shorthand for ``model_options`` (not with it).
    """
    from pkm_pin.design.sensitivity import compliance_sensitivity, frequency_sensitivity
    from pkm_pin.elastic.layout import build_layout
    from pkm_pin.elastic.model import build_model, layout_loops

    paths = list(paths)
    spec = spec_at(layout, dict(zip(paths, values)))
    lay = build_layout(layout.robot, spec, loops=layout_loops(layout))
    options = resolve_model_options(model_options, mass=mass, condensation=condensation)
    models = [build_model(lay, q, options=options) for q in poses]
    P = len(paths)
    f, df = np.zeros((len(models), 0)), np.zeros((len(models), 0, P))
    if count:
        ss = [frequency_sensitivity(m, paths, count) for m in models]
        n = min(s.frequencies_hz.size for s in ss)  # clipped to the number of DOFs
        f = np.array([s.frequencies_hz[:n] for s in ss])
        df = np.array([s.d_frequencies_hz[:n] for s in ss])
    C, dC = {}, {}
    for frame in frames:
        cs = [compliance_sensitivity(m, frame, paths) for m in models]
        C[frame] = np.array([c.compliance for c in cs])
        dC[frame] = np.array([c.d_compliance for c in cs])
    return DesignPoint(
        np.array(values, float),
        spec,
        model_mass(models[0]),
        mass_gradient(models[0], paths),
        f,
        df,
        C,
        dC,
    )


class Progress:
    """A tqdm bar when tqdm is installed (an optional dependency; shown on a terminal only),
    else one stderr line per iteration; nothing when disabled."""

    def __init__(self, enabled: bool, total: int):
        self.enabled = enabled
        self.bar = progress_bar(total, "optimize", "it", enabled=enabled, terminal_only=True)

    def update(self, entry: dict, objective: str) -> None:
        if not self.enabled:
            return
        viol = entry.get("max_violation", 0.0)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(f"{objective} {entry['objective']:.6g}, violation {viol:.2g}")
        else:
            print(
                f"optimize: iteration {entry['iteration']}: {objective} = "
                f"{entry['objective']:.6g}, max violation {viol:.2g}",
                file=sys.stderr,
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
