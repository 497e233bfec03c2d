"""Design optimisation with the analytic gradients (issue 13, item 3) against outside truth.

* The mass of the elastic model against the closed form of a tube (``rho pi t (D - t) L``)
  and against the assembled mass matrix (``1^T M_raw 1`` of a rigid translation, joint and
  point masses included); its gradient against central finite differences of rebuilt specs.
* A tube cantilever (t held) minimised in mass subject to ``f1 >= f*``: the Euler-Bernoulli
  bending frequencies scale exactly as ``sqrt(I / A) ~ sqrt(D^2 + d^2)`` (``d = D - 2 t``,
  finite elements and continuum alike), so the optimum is the D with
  ``D^2 + d^2 = (D0^2 + d0^2) (f*/f0)^2``: ``D* = t + sqrt(S / 2 - t^2)``.
* The UR5 frame with three parameters and two poses: converged (KKT residual of the
  optimiser's and of finite-difference gradients small), both methods at the same optimum.

Tolerances: sums of element masses are exact to a few eps per term; finite differences are
checked against their truncation plus round-off bound (:func:`central_fd`, round-off of the
values from tests/tolerances.py); an optimum against the optimiser's stop (module
``pkm_pin.design.optimize``: ``tol = 1e-10``, KKT residual, active margins).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
import pytest
from tolerances import EPS, modes_roundoff, roundoff

import pkm_pin as pp
from pkm_pin.analysis.modal import compute_modes
from pkm_pin.analysis.statics import cartesian_compliance
from pkm_pin.cli import main
from pkm_pin.design.optimize import ACTIVE_TOL, FEASIBILITY_TOL, optimize
from pkm_pin.design.problem import mass_gradient, model_mass
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.elastic.derivatives import resolved_joint
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import OptionError, SpecError, UnknownNameError
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.materials import Material
from pkm_pin.spec.params import parameter_value, parse_path, with_parameter
from pkm_pin.spec.sections import Tube
from pkm_pin.spec.toml_io import dump_spec, load_spec

DATA = Path(__file__).parent / "data"
#: the optimiser's default tolerance (ftol of SLSQP; gtol, xtol, barrier_tol of trust-constr)
OPT_TOL = 1e-10
E, NU, RHO, T = 2.1e11, 0.3, 7850.0, 0.004
Q_UR5 = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
Q2_UR5 = np.array([0.3, -0.6, 1.2, -0.4, 0.7, 0.2])


@functools.cache
def cantilever_layout(D=0.05):
    """A 1 m steel tube cantilever, 8 elements (tests/data/cantilever.urdf)."""
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=Material.from_nu(E, NU, RHO), section=Tube(D, T), elements=8, mass="material"
        ),
        links={"beam": {"tip": "tip_frame"}},
    )
    return pp.build_layout(pp.load_robot(DATA / "cantilever.urdf", geometry=False), spec)


@functools.cache
def ur5_layout():
    """The steel UR5 frame of tests/test_sensitivity.py: elastic elbow with a motor mass,
    a payload at tool0."""
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=pp.MATERIALS["steel"], section=Tube(0.06, T), elements=4, mass="material"
        ),
        links={"wrist_3_link": {"tip": "tool0"}},
        joints={"elbow_joint": JointSpec("elastic", 2e5, mass=1.5, inertia=(1e-3, 1e-3, 2e-3))},
        masses=(PointMass("tool0", 0.7, (1e-3, 1e-3, 1e-3)),),
    )
    return pp.build_layout(pp.load_robot("ur5", geometry=False), spec)


UR5_VARY = [
    "links.upper_arm_link.section.outer_diameter=0.03..0.12",
    "links.forearm_link.section.outer_diameter=0.03..0.12",
    "links.shoulder_link.section.thickness=0.002..0.01",
]
UR5_CONS = ["f1>=45", "compliance(tool0).z<=3e-6"]
#: the local optimum of UR5_VARY under UR5_CONS at Q_UR5, Q2_UR5 (SLSQP, Haswell kernels)
UR5_OPTIMUM = np.array([0.08557057068, 0.06746600579, 0.005918628973])
#: smallest eigenvalue of the Lagrangian's Hessian on the active constraint's tangent plane at
#: UR5_OPTIMUM, scaled x (central differences, step 1e-5, of the analytic gradients; the
#: other one 2.06)
UR5_MU = 0.46


def rebuilt(layout, values: dict, q=None):
    """The model of the layout's robot with parameters set in the spec (independent of the
    optimiser's evaluation)."""
    spec = layout.spec
    for path, v in values.items():
        p = parse_path(path)
        js = resolved_joint(layout, p.name) if p.table == "joints" else None
        spec = with_parameter(spec, path, v, js)
    return build_model(pp.build_layout(layout.robot, spec), q)


def central_fd(fn, x, noise, rel=1e-2):
    """Richardson-extrapolated central differences of fn (vector) at x, per component, and a
    bound of their error.

    Steps 1 % and 0.5 %: ``D = (4 D_h/2 - D_h) / 3``, truncation ~ h^4 (smaller steps meet the
    round-off of the compliance). Bound: ``|D - D_h/2|`` (the h/2 level's error, h^2, exceeds
    D's) plus the round-off of the values, each off by at most ``noise`` (fn's shape):
    ``(4 * 2 + 1) / 3 * noise / h``.

    Returns:
        (J, bound), both (len(fn(x)), x.size).
    """
    x = np.asarray(x, float)
    cols, bounds = [], []
    for j in range(x.size):
        D = []
        for s in (1, 2):
            h = rel * abs(x[j]) / s
            e = np.zeros_like(x)
            e[j] = h
            D.append((np.asarray(fn(x + e)) - np.asarray(fn(x - e))) / (2 * h))
        cols.append((4 * D[1] - D[0]) / 3)
        bounds.append(np.abs(cols[-1] - D[1]) + 3 * np.asarray(noise) / (rel * abs(x[j])))
    return np.array(cols).T, np.array(bounds).T


def mass_noise(model):
    """Round-off bound of :func:`model_mass`: a sum of positive terms (beam elements
    ``rho A L``, rigid, point masses), each product a few eps: ``(n + 10) eps m``."""
    n = len(model.structure.el_L) + len(model.layout.rigid_mass) + len(model.layout.point_masses)
    return (n + 10) * EPS * model_mass(model)


# ------------------------------------------------------------------------------ the mass
def test_mass_closed_form_assembled_and_its_gradient():
    D = 0.05
    m = build_model(cantilever_layout(D))
    # A = pi (D^2 - d^2) / 4 loses (D^2 + d^2) / (D^2 - d^2) = 5.8 eps to the cancellation;
    # the sum of 8 elements a few eps more
    close = dict(rel=100 * EPS, abs=0)
    assert model_mass(m) == pytest.approx(RHO * np.pi * T * (D - T) * 1.0, **close)
    g = mass_gradient(m, ["links.beam.section.outer_diameter", "links.beam.section.thickness"])
    np.testing.assert_allclose(g, [RHO * np.pi * T, RHO * np.pi * (D - 2 * T)], rtol=100 * EPS)

    lay = ur5_layout()
    m = build_model(lay, Q_UR5)
    Mr = raw_matrices(m.structure)[1]
    ones = np.zeros(lay.n_raw)
    ones[0 : 6 * lay.n_nodes : 6] = 1.0  # every node translating by 1 m along x
    # 1^T M 1 sums the positive x-x entries of M: at most n_raw eps relative, as model_mass
    assert model_mass(m) == pytest.approx(ones @ Mr @ ones, rel=lay.n_raw * EPS, abs=0)
    assert model_mass(m) > 2.2  # beams plus the 1.5 kg motor and the 0.7 kg payload
    paths = [
        "links.upper_arm_link.section.outer_diameter",
        "links.forearm_link.section.thickness",
        "defaults.section.outer_diameter",
        "links.shoulder_link.material.rho",
        "defaults.material.E",
        "joints.elbow_joint.mass",
        "masses.0.mass",
    ]
    got = mass_gradient(m, paths)
    for j, path in enumerate(paths):
        p = parse_path(path)
        js = resolved_joint(lay, p.name) if p.table == "joints" else None
        v = parameter_value(lay.spec, path, js)
        fn = lambda x, path=path: [model_mass(rebuilt(lay, {path: x[0]}, Q_UR5))]  # noqa: E731
        ref, bound = central_fd(fn, [v], [mass_noise(m)])
        assert got[j] == pytest.approx(ref[0, 0], rel=0, abs=bound[0, 0]), path
    # E changes no mass; the joint's two halves and the payload count once each (exactly)
    assert got[4] == 0 and got[5] == 1.0 and got[6] == 1.0


# --------------------------------------------------------------------- closed-form optimum
def optimum_diameter(f_star, D0=0.05):
    """D* of the module docstring from the model's f1 at D0."""
    f0 = compute_modes(build_model(cantilever_layout(D0)), 1).frequencies_hz[0]
    S = (D0**2 + (D0 - 2 * T) ** 2) * (f_star / f0) ** 2
    return T + np.sqrt(S / 2 - T**2)


def optimum_rtol(D0=0.05):
    """Relative accuracy of the closed-form optimum's D*, f1(D*) and mass.

    One parameter, f1 >= f* active: SLSQP's steps are Newton steps on ``f1(D) = f*`` with the
    exact (analytic) gradient, so after its last step (a change of the scaled mass, linear in
    D, below OPT_TOL) D* is off by the square of that step, plus the round-off of f1 there and
    of f0 in :func:`optimum_diameter` (half of modes_roundoff each; ``d ln f1 / d ln D`` = 1.07).
    The mass ``rho pi t (D - t)`` doubles it at most (D / (D - t) = 1.09).
    """
    m = build_model(cantilever_layout(D0))
    modes = compute_modes(m, 1)
    er = modes_roundoff(m.K, m.M, modes.eigenvalues, modes.vectors)[0]
    return 2 * (er + OPT_TOL)


@pytest.mark.parametrize("f_star", [60.0, 90.0])
def test_cantilever_minimum_mass_closed_form(f_star):
    r = optimize(
        cantilever_layout(),
        ["links.beam.section.outer_diameter=0.02..0.12"],
        minimize="mass",
        subject_to=[f"f1>={f_star}"],
    )
    D_star = optimum_diameter(f_star)
    assert 0.02 < D_star < 0.12 and abs(D_star - 0.05) > 0.005  # inside, away from the start
    assert r.success and r.feasible, r.message
    close = dict(rel=optimum_rtol(), abs=0)
    assert r.values[0] == pytest.approx(D_star, **close)
    assert r.constraint_values[0, 0] == pytest.approx(f_star, **close)
    assert r.mass == pytest.approx(RHO * np.pi * T * (D_star - T), **close)
    # one parameter, one active constraint: grad J = lambda grad g solved to rounding
    grad = r.objective_gradient * (r.upper - r.lower) / r.initial_objective  # scaled, ~2.2
    assert r.kkt_residual <= 10 * EPS * np.linalg.norm(grad)
    # the reported gradients against finite differences of rebuilt models at the optimum
    lay, path = cantilever_layout(), "links.beam.section.outer_diameter"

    def f1(x):
        return [compute_modes(rebuilt(lay, {path: x[0]}), 1).frequencies_hz[0]]

    m = rebuilt(lay, {path: r.values[0]})
    modes = compute_modes(m, 1)
    noise = 0.5 * modes.frequencies_hz * modes_roundoff(m.K, m.M, modes.eigenvalues, modes.vectors)
    ref, bound = central_fd(f1, r.values, noise)
    assert r.constraint_gradients[0, 0, 0] == pytest.approx(ref[0, 0], rel=0, abs=bound[0, 0])
    assert r.objective_gradient[0] == pytest.approx(RHO * np.pi * T, rel=100 * EPS, abs=0)
    # history: start, iterations, each with values, objective, constraints, gradient norms
    h = r.history
    assert h[0]["values"] == [0.05] and h[-1]["values"][0] == pytest.approx(D_star, **close)
    assert {"objective", "constraints", "margins", "objective_gradient_norm"} <= set(h[1])
    assert len(h) == r.iterations + 1


def test_cli_writes_toml_that_reproduces_f_star(tmp_path, capsys):
    spec = tmp_path / "beam.toml"
    dump_spec(cantilever_layout().spec, spec)
    out, hist, f_star = tmp_path / "opt.toml", tmp_path / "h.json", 75.0
    argv = ["optimize", str(DATA / "cantilever.urdf"), "--spec", str(spec), "--json"]
    argv += ["--vary", "links.beam.section.outer_diameter=0.02..0.12", "--minimize", "mass"]
    argv += ["--subject-to", f"f1>={f_star}", "--out", str(out), "--history", str(hist)]
    assert main(argv) == 0
    res = json.loads(capsys.readouterr().out)
    close = dict(rel=optimum_rtol(), abs=0)
    assert res["feasible"] and res["values"][0] == pytest.approx(optimum_diameter(f_star), **close)
    lay = pp.build_layout(pp.load_robot(DATA / "cantilever.urdf", geometry=False), load_spec(out))
    reported = res["frequencies_hz"][0]
    m = build_model(lay)
    modes = compute_modes(m, len(reported))
    f = modes.frequencies_hz
    assert f[0] == pytest.approx(f_star, **close) and len(reported) >= 2
    # the same spec (TOML carries floats exactly), solved twice: each half modes_roundoff off
    er = modes_roundoff(m.K, m.M, modes.eigenvalues, modes.vectors)
    assert np.all(np.abs(f - reported) <= er * f)
    history = json.loads(hist.read_text())
    assert history[-1]["values"] == res["values"] and "constraint_gradient_norms" in history[-1]


def test_maximise_frequency_under_mass_budget(tmp_path, capsys):
    """max f1 s.t. mass <= m*: the mass bound is active, D from the tube's closed form."""
    m_star = 6.0
    r = optimize(
        cantilever_layout(),
        ["links.beam.section.outer_diameter=0.02..0.12"],
        minimize="-f1",
        subject_to=[f"mass<={m_star}"],
    )
    D = m_star / (RHO * np.pi * T) + T  # rho pi t (D - t) L = m*
    # the active mass constraint is linear in D: SLSQP meets it to its own rounding and the
    # mass's ((n + 10) eps, mass_noise), and p = lo + x span adds a few eps (measured 24 eps)
    close = dict(rel=1000 * EPS, abs=0)
    assert r.success and r.values[0] == pytest.approx(D, **close)
    m0 = build_model(cantilever_layout())
    modes = compute_modes(m0, 1)
    f0 = modes.frequencies_hz[0]
    scale = np.sqrt((D**2 + (D - 2 * T) ** 2) / (0.05**2 + 0.042**2))
    # f1 at D and f0: half modes_roundoff each; D's error (1000 eps) times d ln f / d ln D ~ 1
    er = modes_roundoff(m0.K, m0.M, modes.eigenvalues, modes.vectors)[0]
    assert r.objective_value == pytest.approx(f0 * scale, rel=er + 1000 * EPS, abs=0)
    spec = tmp_path / "beam.toml"
    dump_spec(cantilever_layout().spec, spec)
    argv = ["optimize", str(DATA / "cantilever.urdf"), "--spec", str(spec), "--json"]
    argv += ["--vary", "links.beam.section.outer_diameter=0.02..0.12", "--maximize", "f1"]
    assert main(argv + ["--subject-to", f"mass<={m_star}", "--no-progress"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["objective"] == "-f1" and out["values"][0] == pytest.approx(D, **close)


def test_infeasible_problem_is_reported(tmp_path, capsys):
    lay = cantilever_layout()
    vary = ["links.beam.section.outer_diameter=0.02..0.12"]
    r = optimize(lay, vary, subject_to=["f1>=6000"])
    assert not r.feasible and not r.success
    assert "no feasible design" in r.message and "f1>=6000 is" in r.message and "Hz" in r.message
    # as stiff as the range allows: at its upper end, as the optimiser counts a bound active
    assert r.values[0] == pytest.approx(0.12, rel=0, abs=ACTIVE_TOL * 0.1)
    spec = tmp_path / "beam.toml"
    dump_spec(lay.spec, spec)
    out = tmp_path / "opt.toml"
    argv = ["optimize", str(DATA / "cantilever.urdf"), "--spec", str(spec), "--vary", vary[0]]
    assert main(argv + ["--subject-to", "f1>=6000", "--out", str(out), "--no-progress"]) == 1
    assert "no feasible design" in capsys.readouterr().err and not out.exists()


# ------------------------------------------------------------------------------ the UR5
@pytest.mark.parametrize("method", ["SLSQP", "trust-constr"])
def test_ur5_three_parameters_two_poses_converge(method):
    lay = ur5_layout()
    r = optimize(
        lay, UR5_VARY, subject_to=UR5_CONS, poses=[Q_UR5, Q2_UR5], method=method, maxiter=400
    )
    assert r.success, r.message
    # the stop (a change of the scaled objective below OPT_TOL) leaves a KKT residual of at
    # most sqrt(2 OPT_TOL h) = 2e-5, h = 2.06 the largest curvature of the reduced problem
    # (UR5_MU's measurement); measured 8e-10 .. 9e-8 over the methods and OpenBLAS kernels
    assert r.kkt_residual < np.sqrt(2 * OPT_TOL * 2.06)
    assert r.history[0]["max_violation"] > 0.05  # the start (60 mm tubes) is infeasible
    # feasible as the package decides; compliance active at q1 (SLSQP holds an active
    # constraint to round-off, trust-constr to its barrier_tol / lambda ~ 2e-10)
    assert r.margins.min() > -FEASIBILITY_TOL and abs(r.margins[1, 0]) < FEASIBILITY_TOL
    # one local optimum for both methods: x (scaled, in [0, 1]) lies within kkt / UR5_MU of it
    # along the active constraint and |margin| / |grad margin| across it; the reference is
    # SLSQP's on Haswell (its own KKT 7.6e-10, margin 1e-10: within 3e-9)
    span = r.upper - r.lower
    grad_g = r.constraint_gradients[1, 0] * span / 3e-6
    dx = r.kkt_residual / UR5_MU + abs(r.margins[1, 0]) / np.linalg.norm(grad_g) + 3e-9
    np.testing.assert_allclose(r.values, UR5_OPTIMUM, rtol=0, atol=dx * span.max())
    # independent KKT check with finite-difference gradients of rebuilt models
    paths = [v.split("=")[0] for v in UR5_VARY]

    def responses(x):
        m = rebuilt(lay, dict(zip(paths, x)), Q_UR5)
        return [model_mass(m), cartesian_compliance(m, "tool0")[2, 2]]

    m = rebuilt(lay, dict(zip(paths, r.values)), Q_UR5)
    noise = [mass_noise(m), roundoff(m.K) * cartesian_compliance(m, "tool0")[2, 2]]
    J, bound = central_fd(responses, r.values, noise)
    J, bound = J * span, bound * span
    grad_f, grad_c = J[0] / r.initial_objective, -J[1] / 3e-6  # scaled as the optimiser's
    bf, bc = bound[0] / r.initial_objective, bound[1] / 3e-6
    lam = grad_f @ grad_c / (grad_c @ grad_c)
    # |grad_f - lam grad_c| = |P grad_f| (P: normal to grad_c) moves from the analytic residual
    # by |d grad_f| + 2 |grad_f| |d grad_c| / |grad_c| at most
    ng, nc = np.linalg.norm(grad_f), np.linalg.norm(grad_c)
    tol = r.kkt_residual + np.linalg.norm(bf) + 2 * ng * np.linalg.norm(bc) / nc
    assert lam > 0 and np.linalg.norm(grad_f - lam * grad_c) <= tol
    np.testing.assert_array_less(
        np.abs(r.constraint_gradients[1, 0] - J[1] / span), bound[1] / span
    )
    np.testing.assert_array_less(np.abs(r.objective_gradient - J[0] / span), bound[0] / span)


# --------------------------------------------------------------------------- bad input
def test_bad_input_is_refused_clearly(tmp_path, capsys):
    lay = ur5_layout()
    ok = "links.upper_arm_link.section.outer_diameter=0.04..0.12"
    with pytest.raises(UnknownNameError, match="links.forearm_link.section.outer_diameter"):
        optimize(lay, ["links.no_link.section.outer_diameter=0.04..0.12"], poses=Q_UR5)
    with pytest.raises(OptionError, match="empty or inverted"):
        optimize(lay, ["links.upper_arm_link.section.outer_diameter=0.12..0.04"])
    with pytest.raises(OptionError, match="empty or inverted"):
        optimize(lay, ["links.upper_arm_link.section.outer_diameter=0.05..0.05"])
    with pytest.raises(OptionError, match="PATH=LOW..HIGH"):
        optimize(lay, ["links.upper_arm_link.section.outer_diameter=0.04-0.12"])
    with pytest.raises(OptionError, match=r"fK>=V"):
        optimize(lay, [ok], subject_to=["f1 > 30"])
    with pytest.raises(OptionError, match=r"compliance\(FRAME\)"):
        optimize(lay, [ok], subject_to=["compliance(tool0).q<=1e-6"])
    with pytest.raises(OptionError, match="maximise a frequency"):
        optimize(lay, [ok], minimize="f1")
    with pytest.raises(OptionError, match="one pose"):
        optimize(lay, [ok], minimize="-f1", poses=[Q_UR5, Q2_UR5])
    with pytest.raises(OptionError, match="given twice"):
        optimize(lay, [ok, ok])
    with pytest.raises(SpecError):  # a thickness beyond half the diameter at the range's end
        optimize(lay, ["links.upper_arm_link.section.thickness=0.002..0.05"])
    with pytest.raises(SpecError, match="reach an invalid design"):  # D = 20 mm with t = 15 mm
        optimize(
            lay, [ok.replace("0.04", "0.02"), "links.upper_arm_link.section.thickness=0.002..0.015"]
        )
    with pytest.raises(OptionError, match="method"):
        optimize(lay, [ok], method="nelder-mead")
    spec = tmp_path / "arm.toml"
    dump_spec(lay.spec, spec)
    base = ["optimize", "ur5", "--spec", str(spec)]
    assert main(base + ["--vary", "links.x.section.outer_diameter=0.04..0.12"]) == 2
    assert "valid parameter names" in capsys.readouterr().err
    assert main(base + ["--vary", ok, "--subject-to", "f1=>3"]) == 2
    assert "expected one of" in capsys.readouterr().err
    poses = tmp_path / "p.txt"
    poses.write_text("# two poses\n0.3 -1.2 1.5 -0.4 0.7 0.2\n0.3,-0.6,1.2,-0.4,0.7,0.2\n")
    assert main(base + ["--vary", ok, "--poses", str(poses), "--q", "home"]) == 2
    assert "not both" in capsys.readouterr().err


def test_progress_line_without_tqdm(monkeypatch, capsys):
    """tqdm is optional: without it, one stderr line per iteration."""
    import sys

    monkeypatch.setitem(sys.modules, "tqdm", None)  # import tqdm raises ImportError
    optimize(
        cantilever_layout(),
        ["links.beam.section.outer_diameter=0.02..0.12"],
        subject_to=["f1>=60"],
        progress=True,
    )
    err = capsys.readouterr().err
    assert "optimize: iteration 0: mass = " in err and "optimize: iteration 2" in err


def test_minimising_a_mass_the_parameters_do_not_change_is_refused():
    """The embedded defaults give links their URDF mass (mass = "urdf"): a section does not
    change it, so "minimise mass" over sections has no objective; refused, naming the fix."""
    robot = pp.load_robot("ur5", geometry=True)
    layout = pp.build_layout(robot, pp.default_spec(robot))
    with pytest.raises(OptionError, match='mass = "material"'):
        optimize(
            layout,
            "links.upper_arm_link.section.outer_diameter=0.06..0.14",
            minimize="mass",
            subject_to="f1>=60",
            progress=False,
        )
