"""The result of an elastic response along a motion: time series and their summary.

Deviation ``[ux uy uz rx ry rz]`` of a frame from its rigid motion (m, rad, world axes); rigid
and elastic frame paths (m); actuator torques rigid vs elastic (N m or N). Summary:

* ``peak_deviation_m``, ``rms_deviation_m``: largest and RMS translation ``|u|`` during the motion;
* ``peak_rotation_rad``: largest ``|r|`` during the motion;
* ``static_deviation``: the equilibrium at the final pose (the gravity sag) that the vibration
  after the stop decays to;
* ``residual_amplitude_m``: largest ``|u - u_static|`` after the stop (the residual vibration);
* ``settling_time_s``: time after the stop from which ``|u - u_static|`` stays within the band
  (``band`` x ``peak_deviation_m``); None when the record ends outside it;
* ``dominant_mode``: the mode (1-based, of the final pose) that carries most of the frame's
  residual vibration, with its frequency.

The series are kept and the summary computed by
:class:`~pkm_pin.analysis.recorder.ResponseRecorder`.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from pkm_pin.files import atomic_write

__all__ = ["Response"]

AXES = ("ux", "uy", "uz", "rx", "ry", "rz")


@dataclass(frozen=True, eq=False)
class Response:
    """Elastic response of a robot along a rigid motion (see the module doc for the summary).

    Attributes:
        t: (n,) times (s); t_stop: end of the motion (s).
        frame: the frame whose deviation is reported.
        deviation: (n, 6) ``[u; r]`` of the frame from its rigid motion (m, rad, world).
        rigid_position: (n, 3) rigid path of the frame origin (m); elastic_position: rigid +
            the deviation's translation.
        joints: actuated joint names; rigid_torque, elastic_torque: (n, n_a) (N m, N).
        q: (n, nq) the rigid configurations.
        nodal: (n, n_nodes, 6) elastic displacement ``[u; r]`` of every node of the layout
            (world axes, m and rad), for the viewer.
        layout: the elastic layout the response was computed on.
        options: the :class:`~pkm_pin.analysis.dynamics.DynamicsOptions` used.
        f1_hz: (n,) the lowest elastic frequency at every sample (Hz; between the samples
            whose modes are solved, every ``modes_every``, the lowest Ritz value on the
            carried modes: an upper bound, see :class:`~pkm_pin.analysis.newmark.SampleDamping`).
        stress: the :class:`~pkm_pin.analysis.stress_history.StressHistory` (``stress=True``),
            else None.
        reduction: how the response was computed: ``method`` ``"modal"`` (the reduced
            basis: ``basis_poses``, ``basis_size``, ``error_estimate_m`` and its parts
            ``residual_m``, ``interpolation_m``, ``error_estimate_relative`` to the peak
            deviation, :mod:`pkm_pin.analysis.reduced.response`) or ``"full"`` (the full model
            at every sample, with its ``reason``; ``rejected``: the reduced run it replaced);
            None for a response built by hand.
        timing: seconds spent per stage (model rebuild, loads, integration, outputs); not part
            of :meth:`to_dict` (results are reproducible, timings are not).
    """

    t: np.ndarray
    t_stop: float
    frame: str
    deviation: np.ndarray
    rigid_position: np.ndarray
    joints: tuple
    rigid_torque: np.ndarray
    elastic_torque: np.ndarray
    peak_deviation_m: float
    rms_deviation_m: float
    peak_rotation_rad: float
    static_deviation: np.ndarray
    residual_amplitude_m: float | None
    settling_time_s: float | None
    dominant_mode: int | None
    dominant_frequency_hz: float | None
    q: np.ndarray | None = None
    nodal: np.ndarray | None = None
    layout: object = None
    options: object = None
    f1_hz: np.ndarray | None = None
    stress: object = None
    reduction: dict | None = None
    timing: dict = field(default_factory=dict, compare=False)

    def with_reduction(self, info: dict) -> Response:
        """The same response, saying how it was reduced (:attr:`reduction`)."""
        return replace(self, reduction=dict(info))

    @property
    def elastic_position(self) -> np.ndarray:
        """(n, 3) elastic path of the frame origin: rigid path + deviation (m)."""
        return self.rigid_position + self.deviation[:, :3]

    @property
    def moving(self) -> np.ndarray:
        """(n,) True during the motion."""
        return self.t <= self.t_stop + 1e-12

    def to_dict(self, series: bool = True) -> dict:
        """JSON-ready dict (lists; NaN-free); ``series=False`` leaves the time series out."""
        out = {
            "model": getattr(self.options, "model", "ked"),
            "frame": self.frame,
            "t_stop_s": self.t_stop,
            "joints": list(self.joints),
            "peak_deviation_m": self.peak_deviation_m,
            "rms_deviation_m": self.rms_deviation_m,
            "peak_rotation_rad": self.peak_rotation_rad,
            "static_deviation": self.static_deviation.tolist(),
            "residual_amplitude_m": self.residual_amplitude_m,
            "settling_time_s": self.settling_time_s,
            "dominant_mode": self.dominant_mode,
            "dominant_frequency_hz": self.dominant_frequency_hz,
            "peak_torque_difference": np.abs(self.elastic_torque - self.rigid_torque)
            .max(axis=0, initial=0.0)
            .tolist(),
        }
        if self.f1_hz is not None:
            f1 = self.f1_hz[np.isfinite(self.f1_hz)]
            out["f1_range_hz"] = [float(f1.min()), float(f1.max())] if f1.size else None
        if self.stress is not None:
            out["stress"] = self.stress.to_dict()
        if self.reduction is not None:
            out["reduction"] = self.reduction
        if series:
            out.update(
                t=self.t.tolist(),
                deviation=self.deviation.tolist(),
                rigid_position=self.rigid_position.tolist(),
                elastic_position=self.elastic_position.tolist(),
                rigid_torque=self.rigid_torque.tolist(),
                elastic_torque=self.elastic_torque.tolist(),
            )
            if self.f1_hz is not None:
                out["f1_hz"] = [float(v) if np.isfinite(v) else None for v in self.f1_hz]
        return out

    def save_csv(self, path) -> Path:
        """Write the time series (one row per sample) to a CSV file."""
        path = Path(path)
        head = (
            ["t"]
            + [f"deviation_{a}" for a in AXES]
            + [f"rigid_{c}" for c in "xyz"]
            + [f"elastic_{c}" for c in "xyz"]
            + [f"rigid_torque_{j}" for j in self.joints]
            + [f"elastic_torque_{j}" for j in self.joints]
        )
        columns = []
        if self.f1_hz is not None:
            head.append("f1_hz")
            columns.append(self.f1_hz)
        if self.stress is not None:  # the most loaded section's history
            s = self.stress
            head.append(f"von_mises_pa_{s.link}_{s.element}_{'start' if s.side == 0 else 'end'}")
            columns.append(s.history)
        rows = np.column_stack(
            [
                self.t,
                self.deviation,
                self.rigid_position,
                self.elastic_position,
                self.rigid_torque,
                self.elastic_torque,
                *columns,
            ]
        )

        def write(tmp):
            with tmp.open("w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(head)
                w.writerows([[f"{v:.10g}" for v in r] for r in rows])

        return atomic_write(path, write)
