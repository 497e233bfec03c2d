"""Frequency response (receptance) between a wrench at one frame and a displacement at another.

With the M-normalised modes ``phi_i`` of ``(K - w_i^2 M) phi = 0`` (seed eq. 50) and modal
damping ``zeta``, the receptance from the wrench ``[Fx Fy Fz Cx Cy Cz]`` at frame A to the
displacement ``[ux uy uz rx ry rz]`` of frame B (both at the frame origin, world axes) is

    H(w) = sum_i phi_B,i phi_A,i^T / (w_i^2 - w^2 + 2 j zeta w_i w)
           + (C_AB - sum_i phi_B,i phi_A,i^T / w_i^2),

``phi_X,i`` the (6,) displacement of frame X in mode i (:meth:`Modes.frame_shape`), ``C_AB`` the
static cross compliance (displacement of B under a unit wrench at A, :func:`cross_compliance`).
The bracket is the static correction of the truncated modes (and of the condensed coordinates'
direct static response), so ``H(0) = C_AB`` exactly. It is evaluated in the equivalent form

    H(w) = C_AB + sum_i phi_B,i phi_A,i^T (w^2 - 2 j zeta w_i w) / (w_i^2 D_i(w)),
    D_i(w) = w_i^2 - w^2 + 2 j zeta w_i w,

which gives ``C_AB`` at ``w = 0`` without cancellation. Reciprocity: ``H_AB = H_BA^T``.
Units of an entry: m/N, 1/N (m per N m), rad/N, rad/(N m). A mechanism (zero mode) has an
unbounded receptance and is refused (:class:`~pkm_pin.errors.MechanismError`).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from pkm_pin._blas import limited_blas
from pkm_pin.analysis.modal import Modes, compute_modes
from pkm_pin.analysis.statics import factor_stiffness
from pkm_pin.elastic.model import ElasticModel
from pkm_pin.errors import MechanismError, OptionError
from pkm_pin.options import check_choice, check_count

__all__ = [
    "FRF",
    "INPUTS",
    "OUTPUTS",
    "QUANTITIES",
    "cross_compliance",
    "default_frequencies",
    "frf",
]

#: wrench components at the input frame (N, N m, world axes)
INPUTS = ("Fx", "Fy", "Fz", "Cx", "Cy", "Cz")
#: displacement components at the output frame (m, rad, world axes)
OUTPUTS = ("ux", "uy", "uz", "rx", "ry", "rz")
#: default grid: this many log-spaced points ...
DEFAULT_POINTS = 400
#: ... from this fraction of the first natural frequency ...
LOW_RATIO = 0.1
#: ... to this multiple of the highest natural frequency used: its resonance and shoulder,
#: not beyond (higher modes are not in the modal sum, only in its static correction)
HIGH_RATIO = 1.25
#: the response quantities: displacement, velocity (``j w H``), acceleration (``-w^2 H``) per
#: unit input
QUANTITIES = ("receptance", "mobility", "accelerance")


@dataclass(frozen=True, eq=False)
class FRF:
    """Receptance of an elastic model between two frames over a frequency grid.

    Attributes:
        frequencies_hz: (m,) excitation frequencies (Hz).
        H: (m, 6, 6) complex receptance; ``H[:, o, i]`` is output component ``o``
            (``ux .. rz`` of ``output_frame``) per unit input ``i`` (``Fx .. Cz`` at
            ``input_frame``): m/N, 1/N, rad/N, rad/(N m).
        input_frame, output_frame: frame names (A and B).
        input, output: the selected components (``"Fz"``, ``"uz"``, ...).
        damping: modal damping ratio zeta of every mode.
        natural_frequencies_hz: (k,) natural frequencies of the modes used (Hz).
        static_compliance: (6, 6) ``H(0)``, the static cross compliance ``C_AB``.
        quantity: what :attr:`response` gives: ``"receptance"`` ``H``, ``"mobility"``
            ``j w H`` or ``"accelerance"`` ``-w^2 H`` (``H`` itself is always the receptance).
    """

    frequencies_hz: np.ndarray
    H: np.ndarray
    input_frame: str
    output_frame: str
    input: str
    output: str
    damping: float
    natural_frequencies_hz: np.ndarray
    static_compliance: np.ndarray
    quantity: str = "receptance"

    @property
    def modes_used(self) -> int:
        """Number of modes in the modal sum (the rest is in the static correction)."""
        return self.natural_frequencies_hz.size

    def entry(self, output: str | None = None, input: str | None = None) -> np.ndarray:
        """(m,) complex receptance of one output/input pair (default: the selected one)."""
        o = OUTPUTS.index(check_choice("output", output or self.output, OUTPUTS))
        i = INPUTS.index(check_choice("input", input or self.input, INPUTS))
        return self.H[:, o, i]

    @property
    def receptance(self) -> np.ndarray:
        """(m,) complex receptance of the selected pair ``output`` / ``input``."""
        return self.entry()

    @property
    def response(self) -> np.ndarray:
        """(m,) complex :attr:`quantity` of the selected pair: ``H``, ``j w H`` or ``-w^2 H``."""
        jw = 2j * np.pi * self.frequencies_hz
        power = QUANTITIES.index(self.quantity)
        return self.receptance * jw**power

    @property
    def magnitude(self) -> np.ndarray:
        """(m,) ``|response|`` of the selected pair (see :attr:`unit`)."""
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        """(m,) phase of the selected pair's response (degrees, in (-180, 180])."""
        return np.degrees(np.angle(self.response))

    @property
    def unit(self) -> str:
        """Unit of the selected response: receptance ``m/N``, ``1/N`` (m per N m), ``rad/N``
        or ``rad/(N m)``; mobility per ``s`` and accelerance per ``s^2`` more."""
        num = "m" if self.output[0] == "u" else "rad"
        den = "N" if self.input[0] == "F" else "N m"
        if (num, den) == ("m", "N m"):
            num, den = "1", "N"
        den += ("", " s", " s^2")[QUANTITIES.index(self.quantity)]
        return f"{num}/({den})" if " " in den else f"{num}/{den}"

    def save_csv(self, path):
        """Write ``f_hz, magnitude, phase_deg, real, imag`` of the selected response (its
        :attr:`unit`), one frequency a row, whole or not at all."""
        import csv

        from pkm_pin.files import atomic_write

        r = self.response
        rows = np.column_stack(
            [self.frequencies_hz, np.abs(r), np.degrees(np.angle(r)), r.real, r.imag]
        )

        def write(tmp):
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow([f"# {self.quantity} {self.output}/{self.input} ({self.unit})"])
                w.writerow(["f_hz", "magnitude", "phase_deg", "real", "imag"])
                w.writerows([[f"{v:.10g}" for v in row] for row in rows])

        return atomic_write(path, write)

    def to_dict(self, full: bool = False) -> dict:
        """JSON-ready dict of the selected entry; ``full=True`` adds the (m, 6, 6) real and
        imaginary parts of every entry."""
        h = self.response
        out = {
            "quantity": self.quantity,
            "input_frame": self.input_frame,
            "output_frame": self.output_frame,
            "input": self.input,
            "output": self.output,
            "unit": self.unit,
            "damping": self.damping,
            "modes_used": self.modes_used,
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "static": float(
                self.static_compliance[OUTPUTS.index(self.output), INPUTS.index(self.input)]
            ),
            "frequencies_hz": self.frequencies_hz.tolist(),
            "magnitude": np.abs(h).tolist(),
            "phase_deg": np.degrees(np.angle(h)).tolist(),
            "real": h.real.tolist(),
            "imag": h.imag.tolist(),
        }
        if full:
            out.update(
                H_real=self.H.real.tolist(),
                H_imag=self.H.imag.tolist(),
                static_compliance=self.static_compliance.tolist(),
            )
        return out


@limited_blas
def cross_compliance(
    model: ElasticModel, input_frame: str, output_frame: str | None = None
) -> np.ndarray:
    """6x6 static cross compliance: displacement of ``output_frame`` per unit wrench at
    ``input_frame``.

    ``C_AB = B_B T T_s K^-1 T_s^T T^T B_A^T`` with the condensed coordinates recovered from
    the load (exact with either condensation, as :mod:`pkm_pin.analysis.statics`); ``B_X`` the
    frame map of X. For ``A = B`` it is symmetrised and equals
    :func:`pkm_pin.analysis.statics.cartesian_compliance`; ``C_BA = C_AB^T`` (Maxwell-Betti).

    Args:
        model: the elastic model.
        input_frame: frame A whose origin carries the wrench ``[F; C]`` (N, N m, world axes).
        output_frame: frame B whose origin displacement ``[u; r]`` (m, rad) is read; default A.

    Returns:
        (6, 6) ``C[o, i]``: m/N, 1/N, rad/N, rad/(N m).

    Raises:
        UnknownNameError: an unknown frame.
        MechanismError: K is singular.
    """
    output_frame = input_frame if output_frame is None else output_frame
    Ba, Bb = model.frame_map(input_frame), model.frame_map(output_frame)
    el, c = model.elimination, model.condensation
    F = el.restrict(Ba.T.toarray())
    Z = c.recover(
        sla.cho_solve(factor_stiffness(model, "its receptance is unbounded"), c.reduce_load(F)), F
    )
    C = np.asarray(Bb @ el.apply(Z))
    return 0.5 * (C + C.T) if output_frame == input_frame else C


def default_frequencies(natural_hz, points: int = DEFAULT_POINTS) -> np.ndarray:
    """(points,) log-spaced grid from ``LOW_RATIO f_1`` to ``HIGH_RATIO f_max`` (Hz), ``f_max``
    the highest natural frequency used."""
    f = np.asarray(natural_hz, float)
    return np.logspace(
        np.log10(LOW_RATIO * f.min()),
        np.log10(HIGH_RATIO * f.max()),
        check_count("points", points, 2),
    )


def _grid(frequencies_hz, natural_hz) -> np.ndarray:
    if frequencies_hz is None:
        return default_frequencies(natural_hz)
    f = np.array(frequencies_hz, float, ndmin=1)
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or f.min() < 0:
        raise OptionError(
            "frequencies_hz must be a non-empty 1-D array of finite frequencies "
            f">= 0 Hz, got shape {f.shape}"
        )
    return f


def _modes(model: ElasticModel, modes: Modes | None, count: int) -> Modes:
    if modes is None:
        modes = compute_modes(model, check_count("count", count))
    elif modes.model is not model:
        raise OptionError("modes were computed on another model: pass the model's own modes")
    if modes.n_zero:
        raise MechanismError(
            f"the structure is a mechanism at this pose ({modes.n_zero} zero "
            "mode(s)): its receptance is unbounded; lock or stiffen a joint",
            model.expand(modes.shapes[:, : modes.n_zero]),
        )
    return modes


@limited_blas
def frf(
    model: ElasticModel,
    *,
    input_frame: str,
    output_frame: str | None = None,
    input: str = "Fz",
    output: str = "uz",
    frequencies_hz=None,
    damping: float = 0.02,
    count: int = 20,
    modes: Modes | None = None,
    quantity: str = "receptance",
) -> FRF:
    """Receptance between a wrench at ``input_frame`` and the displacement of
    ``output_frame`` (module doc: modal sum with damping plus the static correction).

    Args:
        model: the elastic model.
        input_frame: frame A whose origin carries the wrench (world axes).
        output_frame: frame B whose displacement is read; default A (driving point).
        input: selected wrench component, one of ``Fx Fy Fz Cx Cy Cz`` (N, N m).
        output: selected displacement component, one of ``ux uy uz rx ry rz`` (m, rad).
        frequencies_hz: (m,) excitation frequencies >= 0 (Hz); default
            :func:`default_frequencies` of the computed modes (400 log-spaced points from
            f_1 / 10 to 1.25 f_max).
        damping: modal damping ratio zeta of every mode, 0 < zeta < 1.
        count: number of modes in the modal sum (clipped to the model's coordinates).
        modes: the model's :class:`Modes`, to reuse them (then ``count`` is ignored).
        quantity: what :attr:`FRF.response` gives, one of :data:`QUANTITIES`.

    Returns:
        The :class:`FRF` (every input/output pair; ``input``/``output`` select one).

    Raises:
        OptionError: a bad component name, damping, grid or count.
        UnknownNameError: an unknown frame.
        MechanismError: the model has zero modes (a mechanism or a free body).
    """
    check_choice("input", input, INPUTS)
    check_choice("output", output, OUTPUTS)
    check_choice("quantity", quantity, QUANTITIES)
    if isinstance(damping, bool) or not (isinstance(damping, numbers.Real) and 0 < damping < 1):
        raise OptionError(f"damping must be a modal damping ratio in (0, 1), got {damping!r}")
    output_frame = input_frame if output_frame is None else output_frame
    for name in (input_frame, output_frame):
        model.layout.robot.frame_id(name)  # UnknownNameError before any work
    modes = _modes(model, modes, count)
    f = _grid(frequencies_hz, modes.frequencies_hz)
    C = cross_compliance(model, input_frame, output_frame)
    wi = 2 * np.pi * modes.frequencies_hz  # (k,) rad/s
    w = 2 * np.pi * f[:, None]  # (m, 1) rad/s
    damp = 2j * damping * wi * w
    g = (w**2 - damp) / (wi**2 * (wi**2 - w**2 + damp))  # 1/D_i - 1/w_i^2, (m, k)
    residues = np.einsum(
        "ko,ki->koi", modes.frame_shape(output_frame), modes.frame_shape(input_frame)
    )
    H = C[None] + np.einsum("mk,koi->moi", g, residues)
    nat = np.array(modes.frequencies_hz)
    for a in (f, H, nat, C):
        a.setflags(write=False)
    return FRF(f, H, input_frame, output_frame, input, output, float(damping), nat, C, quantity)
