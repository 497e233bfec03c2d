"""Elastic response along a rigid motion: linear kineto-elastodynamics (docs §11).

About the rigid motion ``q_r(t)`` of a :class:`~pkm_pin.kinematics.trajectory.Trajectory` the
elastic coordinates ``u`` obey

    M(q_r) u'' + C u' + K(q_r) u = f(t),

with ``K``, ``M`` and the constraint elimination rebuilt at every sample (nothing stale), and
``f`` the d'Alembert loads of the rigid motion and gravity on every beam, rigid body and point
mass (:mod:`pkm_pin.elastic.loads`). Integration: Newmark's average acceleration (``beta = 1/4``,
``gamma = 1/2``, unconditionally stable, no numerical damping) with the matrices of the new
sample,

    (K + 4/dt^2 M + 2/dt C) u1 = f1 + M (4/dt^2 u0 + 4/dt u0' + u0'') + C (2/dt u0 + u0'),

from the static equilibrium under ``f(0)``. Between samples the state rides with the bodies: the
nodal arrays of ``(u, u', u'')`` are turned by each node's joint rotation increment, then read in
the new sample's coordinates (:mod:`pkm_pin.analysis.newmark`). Damping: modal,
``C = M Phi diag(2 zeta w) Phi^T M`` over the lowest ``damping_modes`` modes of each sample, or
Rayleigh ``C = alpha M + beta K``. ``quasi_static`` drops the elastic inertia (``K u = f``).
With ``model="ked-geometric"`` the sample's stiffness and damping gain the motion's own terms
(:mod:`pkm_pin.analysis.motion_terms`: ``M u'' + (C + G) u' + (K + K_G + D) u = f``, LU instead
of Cholesky when ``G`` or the Euler term make them unsymmetric) and the reported deviation its
second-order part (:mod:`pkm_pin.analysis.second_order`); ``"ked"`` (the default) leaves them
out: the coupling of the elastic velocity with the rigid motion, centrifugal stiffening.

The deviation of a frame is its displacement ``[u; r]`` from the rigid motion (m, rad, world).
Actuator torques: rigid from pinocchio (:mod:`pkm_pin.kinematics.rigid_dynamics`); elastic = rigid
+ the elastic inertia's reaction ``dx_a^T M x''`` for locked actuators (``dx_a``: the nodal
motion of a unit actuator rate, loops closed), the spring torque ``k theta`` for elastic ones
(:mod:`pkm_pin.analysis.recorder`).

The loop is: per sample, the model, its loads, one step of the
:class:`~pkm_pin.analysis.newmark.NewmarkStepper` (with the sample's damping,
:class:`~pkm_pin.analysis.newmark.SampleDamping`), then the
:class:`~pkm_pin.analysis.recorder.ResponseRecorder`, which builds the :class:`Response`.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace

import numpy as np

from pkm_pin._blas import limited_blas
from pkm_pin.analysis.motion_terms import MODELS, motion_terms
from pkm_pin.analysis.newmark import NewmarkStepper, SampleDamping
from pkm_pin.analysis.recorder import ResponseRecorder
from pkm_pin.analysis.reduced.response import reduced_response
from pkm_pin.analysis.response import Response
from pkm_pin.elastic.loads import motion_loads
from pkm_pin.elastic.model import build_model
from pkm_pin.elastic.model_options import ModelChoices
from pkm_pin.errors import OptionError
from pkm_pin.linalg.decisions import dense
from pkm_pin.options import check_choice, check_count, check_ratio

__all__ = ["REDUCTIONS", "RETRY_SHORTER", "DynamicsOptions", "ReductionWarning", "elastic_response"]

#: how the response is computed: reduced basis, full model, or the default rule
REDUCTIONS = ("auto", "modal", "none")


#: a reduced run whose estimate is above ``reduction_tol``, mostly from the interpolation
#: between its window ends, runs once more on windows this many times shorter
RETRY_SHORTER = 3.0


class ReductionWarning(UserWarning):
    """The reduced basis' error estimate exceeded ``reduction_tol``: the full model ran."""


@dataclass(frozen=True)
class DynamicsOptions(ModelChoices):
    """Numerical choices of an elastic response (``model_options``: the samples' model
    options).

    Attributes:
        damping: modal damping ratio zeta of every computed mode (default 0.02).
        rayleigh: ``(alpha, beta)`` of Rayleigh damping ``C = alpha M + beta K`` (1/s, s);
            replaces the modal damping when given.
        damping_modes: modes that carry the modal damping.
        modes_every: the damping modes are solved every this many samples and carried with
            the bodies in between (M-normalised at each sample's M); 1 solves them at every
            sample. K, M and the elimination are rebuilt at every sample regardless.
        gravity: include gravity (the robot model's, -9.81 m/s^2 along z by default).
        quasi_static: drop the elastic inertia (``K u = f`` at every sample).
        mass: beam mass model (``consistent`` or ``lumped``), as
            :class:`~pkm_pin.elastic.model_options.ModelOptions`.
        condensation: ``cammarata`` or ``none``, as ``ModelOptions``.
        band: settling band, relative to the peak dynamic deviation.
        model: ``"ked"`` (linear kineto-elastodynamics) or ``"ked-geometric"``: plus the
            motion-induced terms of :mod:`pkm_pin.analysis.motion_terms` (geometric stiffness
            of the rigid loads' axial forces, spin softening, gyroscopic coupling) and the
            frame's deviation to second order (:mod:`pkm_pin.analysis.second_order`).
        reduction: ``"modal"``: the response on a pose-dependent reduced basis (lowest modes,
            static corrections and the carried state, rebuilt as the bodies turn:
            :mod:`pkm_pin.analysis.reduced.response`, with its error estimate);
            ``"none"``: the full model at every sample; ``"auto"`` (default): ``modal`` for a
            tree robot (a serial arm: 7e-6 of the peak deviation on the UR5 frame, 4.2x
            faster per sample) with ``model="ked"`` and no stresses, else ``none`` (a closed
            loop's soft couplers spread its response over many modes: 1.2e-3 of the peak on
            the shipped 3T1R with 20 modes; ``modal`` there is on request). What ran, and
            why, is ``Response.reduction``.
        basis_rotation: the largest rotation of a body (rad; translations scaled by the
            robot's size) between two rebuilds of the reduced basis.
        basis_samples: the largest number of samples between two rebuilds.
        basis_modes: the lowest modes in the reduced basis (at least ``damping_modes``),
            besides the static corrections of the motion's loads; default 10 for a tree
            robot, 20 for one with closed loops
            (:data:`~pkm_pin.analysis.reduced.response.TREE_MODES`, ``LOOP_MODES``).
        reduction_tol: the reduced run's error estimate (relative to the peak deviation)
            above which its answer is not used. When the estimate is mostly the windows'
            interpolation, the run is repeated once on windows :data:`RETRY_SHORTER` times
            shorter (``Response.reduction["retried"]``: the first run's); if that is still
            above, the full model runs, with a :class:`ReductionWarning`
            (``Response.reduction["rejected"]``).
            Default 1 %: below the linear model's own error against a nonlinear simulation
            (1.1 % UR5, 2.5 % panda, ``tests/test_dynamics_reference.py``). The estimate is
            no bound: on seven serial arms it was 2 to 25 times the error, on a UR5 with a
            point mass 0.77 times it.
    """

    damping: float = 0.02
    rayleigh: tuple | None = None
    damping_modes: int = 10
    modes_every: int = 10
    gravity: bool = True
    quasi_static: bool = False
    mass: str = "consistent"
    condensation: str = "cammarata"
    band: float = 0.05
    model: str = "ked"
    reduction: str = "auto"
    basis_rotation: float = 0.03
    basis_samples: int = 50
    basis_modes: int | None = None
    reduction_tol: float = 1e-2

    def __post_init__(self):
        check_choice("model", self.model, MODELS)
        check_choice("reduction", self.reduction, REDUCTIONS)
        check_count("basis_samples", self.basis_samples)
        if self.basis_modes is not None:
            check_count("basis_modes", self.basis_modes)
        check_ratio("reduction_tol", self.reduction_tol)
        if not (np.isfinite(self.basis_rotation) and 0 < self.basis_rotation <= 0.5):
            raise OptionError(
                f"basis_rotation must be in (0, 0.5] rad, got {self.basis_rotation!r}"
            )
        check_ratio("damping", self.damping)
        check_count("damping_modes", self.damping_modes)
        check_count("modes_every", self.modes_every)
        self.model_options  # noqa: B018 (checks mass and condensation)
        check_ratio("band", self.band)
        if self.rayleigh is not None:
            r = tuple(float(v) for v in self.rayleigh)
            if len(r) != 2 or not all(np.isfinite(r)) or min(r) < 0:
                raise OptionError(f"rayleigh must be (alpha >= 0, beta >= 0), got {self.rayleigh}")
            object.__setattr__(self, "rayleigh", r)


@limited_blas
def elastic_response(
    layout,
    trajectory,
    *,
    frame: str,
    options: DynamicsOptions | None = None,
    progress=None,
    stress: bool = False,
) -> Response:
    """Elastic response of a robot along a rigid motion, and its tool deviation.

    Args:
        layout: The elastic :class:`~pkm_pin.elastic.layout.Layout` of the robot.
        trajectory: The rigid motion (:mod:`pkm_pin.kinematics.trajectory`).
        frame: Frame whose deviation is reported (a tool or platform frame).
        options: :class:`DynamicsOptions`.
        progress: Optional callable ``progress(k, n)``: ``k`` of the ``n`` samples done (after
            each sample; on the reduced basis after each window, and again from the start
            when the full model runs after a rejected reduced run).
        stress: Also record the section stresses of every sample (``Response.stress``,
            :mod:`pkm_pin.analysis.stress_history`).

    Returns:
        The :class:`~pkm_pin.analysis.response.Response`.

    Raises:
        MechanismError: The structure is a mechanism at the first pose (no static start).
    """
    options = options or DynamicsOptions()
    robot = layout.robot
    layout.robot.frame_id(frame)  # unknown frames fail before the work
    nq, nv = robot.model.nq, robot.model.nv
    if trajectory.q.shape[1:] != (nq,) or trajectory.v.shape[1:] != (nv,):
        raise OptionError(
            f"the trajectory has {trajectory.q.shape[1]} joint values per sample, "
            f"robot {robot.name!r} has nq = {nq} (a motion of another robot?)"
        )
    recorder = ResponseRecorder(layout, trajectory, frame=frame, options=options, stress=stress)
    why = _full_reason(options, stress, bool(getattr(robot, "loops", ())))
    if why is not None:
        full = _full_response(layout, trajectory, frame, options, recorder, progress)
        return full.with_reduction({"method": "full", "reason": why})
    reduced, caught = _reduced_run(layout, trajectory, frame, options, recorder, progress)
    info = reduced.reduction
    if info["error_estimate_relative"] > options.reduction_tol > 0 and (
        info["interpolation_m"] > info["residual_m"]
    ):  # the windows' interpolation dominates: once more on windows a third as long
        shorter = replace(options, basis_rotation=options.basis_rotation / RETRY_SHORTER)
        recorder = ResponseRecorder(layout, trajectory, frame=frame, options=shorter, stress=stress)
        reduced, caught = _reduced_run(layout, trajectory, frame, shorter, recorder, progress)
        reduced = reduced.with_reduction({**reduced.reduction, "retried": info})
    estimate = reduced.reduction["error_estimate_relative"]
    if estimate <= options.reduction_tol:
        for w in caught:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return reduced
    warnings.warn(
        f"the reduced basis estimates its error at {estimate:.2g} of the peak deviation, above "
        f"reduction_tol = {options.reduction_tol:g}: the full model runs instead "
        "(reduction='none' skips the reduced run; a smaller basis_rotation shortens its "
        "windows)",
        ReductionWarning,
        stacklevel=3,
    )
    recorder = ResponseRecorder(layout, trajectory, frame=frame, options=options, stress=stress)
    full = _full_response(layout, trajectory, frame, options, recorder, progress)
    why = "the reduced run's error estimate was above reduction_tol"
    return full.with_reduction({"method": "full", "reason": why, "rejected": reduced.reduction})


def _reduced_run(layout, trajectory, frame, options, recorder, progress):
    """The reduced response and the warnings it raised (kept for its caller to emit only if
    its answer is used)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        resp = reduced_response(
            layout, trajectory, frame=frame, options=options, recorder=recorder, progress=progress
        )
    return resp, caught


def _full_response(layout, trajectory, frame, options, recorder, progress) -> Response:
    """The response on the full model at every sample (the module doc's loop)."""
    robot = layout.robot
    stepper = NewmarkStepper(trajectory.dt, quasi_static=options.quasi_static)
    # the sample's modes: its damping, and f1 along the motion (quasi-static: f1 only)
    modes = SampleDamping(options)
    g = None if options.gravity else np.zeros(3)
    data, model_options = robot.model.createData(), options.model_options
    geometric = options.model == "ked-geometric"
    g_vec = np.array(robot.model.gravity.linear if options.gravity else np.zeros(3), float)
    n = trajectory.t.size
    for k in range(n):
        t0 = time.perf_counter()
        q, v, a = trajectory.q[k], trajectory.v[k], trajectory.a[k]
        model = build_model(layout, q, options=model_options)
        K, M = dense(model.K), dense(model.M)
        t1 = time.perf_counter()
        f_raw = motion_loads(model, q, v, a, gravity=g, data=data)
        f = model.condensation.reduce_load(model.elimination.restrict(f_raw))
        t2 = time.perf_counter()
        K_modes, symmetric = K, True
        if geometric:  # the motion's own stiffness and coupling (analysis/motion_terms.py)
            terms = motion_terms(model, q, v, a, gravity=g_vec, data=data, loads=f_raw)
            K_modes = K + terms.K_G + 0.5 * (terms.D + terms.D.T)
            K = K + terms.stiffness
            symmetric = not terms.G.any() and np.array_equal(terms.D, terms.D.T)
        C = modes.matrix(model, K_modes, M)
        if geometric and terms.G.any():
            C = C + terms.G
        state = stepper.step(model, K, M, f, C, trajectory.t[k], symmetric=symmetric)
        t3 = time.perf_counter()
        recorder.record(k, state, f1_hz=modes.lowest_hz())
        recorder.add_times((t0, t1, t2, t3, time.perf_counter()))
        if progress is not None:
            progress(k + 1, n)
    if not options.quasi_static:
        modes.warn_resolution(trajectory.dt)
    return recorder.response(stepper.state)


def _full_reason(options: DynamicsOptions, stress: bool, loops: bool) -> str | None:
    """Why the response runs on the full model (``DynamicsOptions.reduction``), None when it
    runs on the reduced basis.

    Raises:
        OptionError: ``reduction="modal"`` with stresses or ``model="ked-geometric"``.
    """
    if options.reduction == "none":
        return "reduction='none'"
    if options.model != "ked" or stress:
        what = "stresses" if stress else f"model={options.model!r}"
        if options.reduction == "modal":
            raise OptionError(
                f"reduction='modal' runs model='ked' without stresses; use reduction='none' "
                f"for {what}"
            )
        return f"{what} (reduction='auto')"
    if loops and options.reduction == "auto":
        return "closed loops (reduction='auto'; 'modal' on request)"
    return None
