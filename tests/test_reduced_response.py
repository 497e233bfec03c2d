"""The elastic response on a pose-dependent reduced basis (``reduction="modal"``).

Checks:

* the load matrix: ``B(q) p(v, a)`` is the loads of :func:`~pkm_pin.elastic.loads.motion_loads`
  (beams, rigid bodies, point masses; a serial arm and a closed loop) to the rounding of the
  products (``FACTOR eps sum |B_ij p_j|``);
* against the full model (the package's KED at every sample):
  - a *complete* basis (every coordinate) with a window per sample is the full model: the
    same carry of the state, the same operators (to the rounding of the two algorithms'
    solves: ``FACTOR eps cond`` of the Newmark matrix per step, summed over the steps);
  - the elastic-joint UR5 (6 coordinates: the basis is complete; windows of many samples):
    the basis continues the carried one exactly, so only the interpolation between the window
    ends is left, within the run's estimate;
  - the UR5 steel frame (144 coordinates, 19 in the basis): within 1e-3 of the peak (the
    issue's bound; measured 5.7e-5 on this 0.3 s motion) and within the run's own error
    estimate (measured 8.8e-5: :data:`~pkm_pin.analysis.reduced.response.RICHARDSON`);
  - quasi-static: the basis holds the static corrections of every load direction, so the
    reduced static answers are the full ones within the interpolation's estimate;
* against beam theory (the sliding cantilever of ``test_dynamics_closed_form``): within the
  full model's Newmark bound plus the reduced run's estimate;
* the choices: ``auto`` runs the reduced basis for a serial arm and the full model for a
  closed loop, stresses or ``ked-geometric``; ``modal`` with them is refused; a run whose
  estimate exceeds ``reduction_tol`` gives way to the full model (with a warning, bit for bit
  the full answer).
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pinocchio as pin
import pytest
import test_dynamics_closed_form as beam
from tolerances import EPS, FACTOR, cond

import pkm_pin as pp
from pkm_pin.analysis.dynamics import DynamicsOptions, ReductionWarning, elastic_response
from pkm_pin.elastic.load_matrix import field_parameters, load_matrix
from pkm_pin.elastic.loads import motion_loads, rigid_motion
from pkm_pin.errors import OptionError
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec
from pkm_pin.spec.materials import MATERIALS
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.spec.sections import Tube
from pkm_pin.sweep.workspace import home_target

Q0, Q1 = [0, -1.2, 1.5, 0, 0.7, 0], [1.2, -0.8, 1.1, 0, 0.7, 0]


@functools.cache
def robot(name):
    return pp.load_robot(name, geometry=False)


@functools.cache
def frame_layout():
    """The UR5 steel frame of ``benchmarks/bench_dynamics.py`` (tubes 60 x 4 mm, 4
    elements a link, joints locked)."""
    spec = ElasticSpec(
        defaults=LinkSpec(material=MATERIALS["steel"], section=Tube(0.06, 0.004), elements=4),
        links={"wrist_3_link": {"tip": "tool0"}, "base_link": {"flexible": False}},
    )
    return pp.build_layout(robot("ur5"), spec)


@functools.cache
def frame_motion(duration=0.3, settle=0.1):
    return pp.quintic(robot("ur5"), Q0, Q1, duration, dt=1e-3, settle=settle)


def respond(layout, trajectory, frame="tool0", **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the time step's resolution
        return elastic_response(layout, trajectory, frame=frame, options=DynamicsOptions(**options))


def deviation_error(a, b) -> float:
    """max |u_a - u_b| / max |u_b| (translation rows)."""
    diff = np.linalg.norm(a.deviation[:, :3] - b.deviation[:, :3], axis=1).max()
    return float(diff / b.peak_deviation_m)


def stepping_roundoff(layout, trajectory) -> float:
    """``FACTOR eps cond`` of the Newmark matrix ``K + 4/dt^2 M`` at the first pose, summed
    over the steps: the rounding two algorithms of the same equations may differ by."""
    m = pp.build_model(layout, trajectory.q[0])
    A = pp.linalg.decisions.dense(m.K) + 4.0 / trajectory.dt**2 * pp.linalg.decisions.dense(m.M)
    return trajectory.t.size * FACTOR * EPS * cond(A)


# -- the load matrix -----------------------------------------------------------------------


def _load_cases():
    ur5 = robot("ur5")
    with_mass = resolve_spec(ur5).replace_joint(
        "elbow_joint", JointSpec(mass=2.0, inertia=(2e-3, 3e-3, 4e-3), side=0.3)
    )
    pkm = robot("schoenflies_3t1r")
    x0 = home_target(pkm)
    tr = pp.quintic_task(pkm, x0, x0 + np.array([0.1, 0.05, 0.02, 0.3]), 0.2, dt=1e-2)
    rng = np.random.default_rng(3)
    cases = []
    for r, spec, kind in ((ur5, with_mass, "point_masses"), (robot("panda"), None, "rigid_nodes")):
        nv = r.model.nv
        q = pin.randomConfiguration(r.model) if r.name == "panda" else rng.normal(size=nv)
        cases.append((r, spec, kind, q, rng.normal(size=nv), rng.normal(size=nv)))
    cases.append((pkm, None, "rigid_nodes", tr.q[10], tr.v[10], tr.a[10]))
    return cases


@pytest.mark.parametrize("case", range(3), ids=["ur5-point-mass", "panda-rigid-bodies", "3t1r"])
def test_load_matrix_times_field_parameters_is_the_motion_loads(case):
    r, spec, kind, q, v, a = _load_cases()[case]
    lay = pp.build_layout(r, spec if spec is not None else resolve_spec(r))
    model = pp.build_model(lay, q, check_closure=False)
    g = np.array([0.3, -0.2, -9.81])
    f = motion_loads(model, q, v, a, gravity=g)
    B = load_matrix(model).dense()
    p = field_parameters(rigid_motion(r.model, r.model.createData(), q, v, a), g)
    # both sum products of (n_raw, 12 njoints) terms in their own order: the rounding of a
    # 12-term dot product of 12-term products, on the largest of them
    bound = 12 * FACTOR * EPS * float((np.abs(B) @ np.abs(p)).max())
    assert np.abs(B @ p - f).max() <= bound
    # the case has the kind of load it is named for (beams: all of them), large enough
    assert len(getattr(lay, kind)) and len(lay.elements) and np.abs(f).max() > 1.0
    # apply() is the product with the dense matrix, column by column
    P = np.column_stack([p, 2.0 * p, np.zeros_like(p)])
    np.testing.assert_allclose(load_matrix(model).apply(P), B @ P, rtol=0, atol=bound)
    assert load_matrix(model).apply(np.zeros((p.size, 0))).shape == (lay.n_raw, 0)


def test_load_matrix_projection_is_its_transpose_product():
    lay = frame_layout()
    model = pp.build_model(lay, Q0)
    L = load_matrix(model)
    X = np.random.default_rng(0).normal(size=(lay.n_raw, 5))
    B = L.dense()
    bound = FACTOR * EPS * (np.abs(X).T @ np.abs(B))
    assert np.all(np.abs(L.project(X) - X.T @ B) <= bound)


# -- against the full model ------------------------------------------------------------


def test_a_complete_basis_renewed_every_sample_is_the_full_model():
    lay, tr = frame_layout(), frame_motion(0.05, 0.0)
    n = pp.build_model(lay, Q0).n_dofs
    # undamped: the full model's damping modes are solved every 10 samples and carried
    # between, the reduced run's at every window end
    full = respond(lay, tr, damping=0.0, reduction="none")
    red = respond(lay, tr, damping=0.0, reduction="modal", basis_modes=n, basis_samples=1)
    assert red.reduction["basis_size"] == n
    assert deviation_error(red, full) <= stepping_roundoff(lay, tr)


@functools.cache
def elastic_joint_case():
    spec = ElasticSpec(
        defaults=LinkSpec(flexible=False), joint_default=JointSpec("elastic", stiffness=1e4)
    )
    lay = pp.build_layout(robot("ur5"), spec)
    tr = pp.quintic(robot("ur5"), Q0, np.add(Q0, 0.3), 0.4, dt=1e-3, settle=0.1)
    return lay, tr


def test_the_basis_rides_with_the_bodies_as_the_full_model_state_does():
    lay, tr = elastic_joint_case()
    full = respond(lay, tr, damping=0.0, reduction="none")
    red = respond(lay, tr, damping=0.0, reduction="modal")
    assert red.reduction["basis_size"] == 6 and red.reduction["basis_poses"] < tr.t.size / 5
    assert full.peak_deviation_m > 1e-4
    # the same transport: what is left is the operators' interpolation between the window
    # ends (measured 2.6e-7 of the peak, the estimate 2.4e-6), no projection of the state
    err = deviation_error(red, full)
    assert err <= red.reduction["error_estimate_relative"] <= 1e-4


def test_ur5_frame_within_the_issue_bound_and_its_own_estimate():
    lay, tr = frame_layout(), frame_motion()
    full = respond(lay, tr, reduction="none")
    red = respond(lay, tr)  # auto: a serial arm runs reduced
    info = red.reduction
    assert info["method"] == "modal" and info["basis_size"] < 30
    err = deviation_error(red, full)
    assert err <= 1e-3
    assert err <= info["error_estimate_relative"]
    # the torques' elastic part and f1 follow
    elastic = np.abs(full.elastic_torque - full.rigid_torque).max()
    assert np.abs(red.elastic_torque - full.elastic_torque).max() <= 0.05 * elastic
    # f1: Ritz values at the window ends (from above), linear along the path between
    f1 = np.isfinite(full.f1_hz)
    assert np.abs(red.f1_hz[f1] / full.f1_hz[f1] - 1).max() <= 1e-3


def test_quasi_static_reduced_answers_are_the_static_ones():
    """Exact at the window ends (every load direction's static correction is in the basis),
    interpolated between: within the issue's 1e-3 (measured 5.7e-5; the estimate, 4.4e-5,
    is not a bound here: the coarse run's error is not 15 times the fine one's)."""
    lay, tr = frame_layout(), frame_motion()
    full = respond(lay, tr, quasi_static=True, reduction="none")
    red = respond(lay, tr, quasi_static=True, reduction="modal")
    assert deviation_error(red, full) <= 1e-3


def test_sliding_cantilever_within_beam_theory():
    """Against the modal Duhamel solution: the full model's Newmark bound plus the reduced
    run's estimate."""
    tr = beam.quintic(
        beam.robot(), [0.0, 0.0], [beam.STROKE, 0.0], beam.T_MOVE, dt=beam.DT, settle=beam.T_SETTLE
    )
    red = respond(
        beam.layout(), tr, "tip", gravity=False, damping=0.0, damping_modes=6, reduction="modal"
    )
    ref = beam.reference_tip(tr.t)
    shares, peak = beam.tip_shares(tr.t)
    bound = beam.newmark_bound(tr.t[-1], shares) + red.reduction["error_estimate_relative"]
    assert np.abs(red.deviation[:, 0] - ref).max() <= bound * peak


# -- the choices --------------------------------------------------------------------------


def test_auto_runs_the_full_model_for_closed_loops_stresses_and_the_geometric_model():
    pkm = robot("schoenflies_3t1r")
    x0 = home_target(pkm)
    tr = pp.quintic_task(pkm, x0, x0 + np.array([0.05, 0.0, 0.0, 0.0]), 0.02, dt=1e-3)
    lay = pp.build_layout(pkm, resolve_spec(pkm))
    assert respond(lay, tr, "platform").reduction["reason"].startswith("closed loops")
    ur5 = frame_layout()
    short = frame_motion(0.02, 0.0)
    assert respond(ur5, short, model="ked-geometric").reduction["method"] == "full"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        stressed = elastic_response(ur5, short, frame="tool0", stress=True)
    assert stressed.reduction == {"method": "full", "reason": "stresses (reduction='auto')"}
    asked = respond(lay, tr, "platform", reduction="modal", reduction_tol=0.5).reduction
    assert asked["method"] == "modal"


def test_modal_with_what_it_does_not_model_is_refused():
    ur5, short = frame_layout(), frame_motion(0.02, 0.0)
    with pytest.raises(OptionError, match="reduction='modal' runs model='ked'"):
        respond(ur5, short, model="ked-geometric", reduction="modal")
    with pytest.raises(OptionError, match="stresses"):
        elastic_response(
            ur5, short, frame="tool0", stress=True, options=DynamicsOptions(reduction="modal")
        )


@pytest.mark.parametrize(
    "bad",
    [
        {"reduction": "pod"},
        {"basis_rotation": 0.0},
        {"basis_rotation": float("nan")},
        {"basis_rotation": 2.0},
        {"basis_samples": 0},
        {"basis_modes": 0},
        {"reduction_tol": -1e-3},
    ],
)
def test_bad_reduction_options_are_refused(bad):
    with pytest.raises(OptionError):
        DynamicsOptions(**bad)


def test_an_estimate_above_the_tolerance_gives_way_to_the_full_model():
    lay, tr = frame_layout(), frame_motion(0.1, 0.05)
    full = respond(lay, tr, reduction="none")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = elastic_response(lay, tr, frame="tool0", options=DynamicsOptions(reduction_tol=1e-15))
    assert any(issubclass(w.category, ReductionWarning) for w in caught)
    np.testing.assert_array_equal(out.deviation, full.deviation)
    assert out.reduction["method"] == "full" and "reduction_tol" in out.reduction["reason"]
    assert out.reduction["rejected"]["error_estimate_relative"] > 1e-15


def test_the_json_says_how_the_response_was_computed():
    lay, tr = frame_layout(), frame_motion(0.05, 0.0)
    assert respond(lay, tr).to_dict(series=False)["reduction"]["method"] == "modal"
    assert respond(lay, tr, reduction="none").to_dict(series=False)["reduction"] == {
        "method": "full",
        "reason": "reduction='none'",
    }


def test_rayleigh_damping_on_the_reduced_basis():
    """C = alpha M + beta K projected: the same damping as the full model's, exactly."""
    lay, tr = frame_layout(), frame_motion()
    full = respond(lay, tr, rayleigh=(2.0, 1e-5), reduction="none")
    red = respond(lay, tr, rayleigh=(2.0, 1e-5), reduction="modal")
    assert deviation_error(red, full) <= min(1e-3, red.reduction["error_estimate_relative"])


def test_cli_reduction_options_and_summary(capsys):
    import json

    from pkm_pin.cli import main

    argv = ["dynamics", "ur5", "--from", "0 -1.2 1.5 0 0.7 0", "--to", "0.3 -1.1 1.4 0 0.7 0",
            "--duration", "0.1", "--settle", "0", "--dt", "0.002", "--frame", "tool0"]  # fmt: skip
    assert main([*argv, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["reduction"]["method"] == "modal" and d["request"]["reduction"] == "auto"
    assert main([*argv, "--reduction", "none", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["reduction"]["method"] == "full"
    assert main(argv) == 0
    assert "reduced basis:" in capsys.readouterr().out
    assert main([*argv, "--reduction", "pod"]) == 2  # argparse's choices
    capsys.readouterr()
    assert main([*argv, "--basis-rotation", "2"]) == 2  # out of (0, 0.5]: an OptionError
    assert "basis_rotation" in capsys.readouterr().err


def test_a_free_floating_robot_is_refused_as_the_full_model_refuses_it():
    from pkm_pin.errors import MechanismError

    solo = robot("solo12")
    lay = pp.build_layout(solo, resolve_spec(solo))
    q = solo.q0.copy()
    tr = pp.quintic(solo, q, q, 0.01, dt=1e-3)
    for reduction in ("modal", "none"):
        with pytest.raises(MechanismError, match="no static equilibrium to start from"):
            respond(lay, tr, solo.model.frames[-1].name, reduction=reduction)


def test_short_and_still_motions():
    """Three samples (two windows: the estimate compares them with one), a motion that does
    not move, and one without any load (at rest, no gravity: no static correction)."""
    lay = frame_layout()
    ur5 = robot("ur5")
    three = pp.quintic(ur5, Q0, np.add(Q0, 0.01), 0.004, dt=2e-3)
    still = pp.quintic(ur5, Q0, Q0, 0.05, dt=1e-3)
    for tr, options in ((three, {}), (still, {}), (still, {"gravity": False})):
        full = respond(lay, tr, reduction="none", **options)
        red = respond(lay, tr, reduction="modal", **options)
        assert red.reduction["basis_poses"] >= min(3, tr.t.size)
        scale = max(full.peak_deviation_m, 1e-300)
        err = np.abs(red.deviation - full.deviation).max() / scale
        assert err <= 1e-3, (tr.t.size, options, err)
    assert np.all(red.deviation == 0.0)  # no load, no deviation


def test_point_masses_on_the_reduced_basis():
    """A 2 kg mass at the elbow (its inertia, d'Alembert and weight loads): within 1e-3 of
    the peak (measured 1.0e-4; here the estimate, 7.7e-5, is below the error: not a bound)."""
    spec = frame_layout().spec.replace_joint(
        "elbow_joint", JointSpec(mass=2.0, inertia=(2e-3, 3e-3, 4e-3), side=0.3)
    )
    lay = pp.build_layout(robot("ur5"), spec)
    assert lay.point_masses
    tr = frame_motion()
    full = respond(lay, tr, reduction="none", modes_every=1)
    red = respond(lay, tr, reduction="modal")
    assert deviation_error(red, full) <= 1e-3


def test_a_run_dominated_by_its_interpolation_is_retried_on_shorter_windows():
    """The estimate above the tolerance, mostly the windows' interpolation: once more on
    windows RETRY_SHORTER times shorter (the answer kept if that one passes)."""
    lay, tr = frame_layout(), frame_motion()
    first = respond(lay, tr, reduction="modal", reduction_tol=0.9).reduction
    assert first["interpolation_m"] > first["residual_m"]
    tol = 0.5 * first["error_estimate_relative"]  # the first run fails it
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ReductionWarning)
        out = respond(lay, tr, reduction="modal", reduction_tol=tol)
    assert out.reduction.get("retried", out.reduction.get("rejected", {}).get("retried")) == first
    if out.reduction["method"] == "modal":
        assert out.options.basis_rotation == pytest.approx(0.03 / 3)
        assert out.reduction["error_estimate_relative"] <= tol
