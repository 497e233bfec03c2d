"""The motion-induced terms of ``model="ked-geometric"`` (pkm_pin.analysis.motion_terms) and the
second-order deviation (pkm_pin.analysis.second_order), against outside truth.

* Southwell's coefficients of a uniform cantilever spinning at W about an axis through its
  root, perpendicular to it (the cantilever of tests/data/cantilever.urdf: along x, spin
  about z): out of the plane of rotation ``w^2 = w0^2 + K1 W^2``, in it
  ``w^2 = w0^2 + (K1 - 1) W^2`` (R. V. Southwell & B. S. Gough, "The free transverse vibration
  of airscrew blades", ARC R&M 766, 1921; the coefficient of the first mode, 1.193, in
  Bramwell, *Helicopter Dynamics*, 2nd ed., 2001, §9.2). K1 is computed here from the exact
  cantilever mode: ``K1 = int (1 - x^2)/2 phi'^2 dx / int phi^2 dx`` (L = 1).
* An undamped free vibration about a steady spin conserves
  ``1/2 u'^T M u' + 1/2 u^T (K + K_G + D) u`` (G is skew; Newmark's average acceleration
  conserves that quadratic form exactly), to round-off.
* W -> 0: the terms vanish with the motion (exact zeros at rest without gravity), and the
  difference between the two models on a motion falls as 1/T^2 when it is slowed down.
* Foreshortening: a cantilever bent to the curvature k by a tip moment ends at
  ``(sin(kL)/k, (1 - cos(kL))/k)``; the linear deviation plus the second-order part gets its
  axial shortening ``kL - sin kL`` to the third-order term ``(kL)^3 L / 24`` of the transverse
  one and the elements' h^2 error.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from conftest import UR5_SHORT_MOTION
from scipy.integrate import quad
from test_closed_form_cantilever import BETA_L
from test_stress import cantilever

import pkm_pin as pp
from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response
from pkm_pin.analysis.motion_terms import motion_terms
from pkm_pin.analysis.newmark import NewmarkState, NewmarkStepper
from pkm_pin.analysis.second_order import second_order_translation
from pkm_pin.analysis.statics import static_deflection
from pkm_pin.linalg.decisions import dense


def southwell_k1() -> float:
    b = float(BETA_L[0])
    s = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))

    def phi(x):
        return math.cosh(b * x) - math.cos(b * x) - s * (math.sinh(b * x) - math.sin(b * x))

    def dphi(x):
        return b * (math.sinh(b * x) + math.sin(b * x) - s * (math.cosh(b * x) - math.cos(b * x)))

    num = quad(lambda x: 0.5 * (1 - x * x) * dphi(x) ** 2, 0, 1, epsabs=0, epsrel=1e-13)[0]
    return num / quad(lambda x: phi(x) ** 2, 0, 1, epsabs=0, epsrel=1e-13)[0]


def spin_coefficients(elements, ratio):
    """(flap, lag) ``(w^2 - w0^2) / W^2`` of the first mode at ``W = ratio w0``."""
    m = cantilever(elements=elements)
    K, M = dense(m.K), dense(m.M)
    w0 = math.sqrt(sla.eigh(K, M, eigvals_only=True)[0])
    W = ratio * w0
    data = m.layout.robot.model.createData()
    t = motion_terms(m, np.zeros(1), np.array([W]), np.zeros(1), gravity=np.zeros(3), data=data)
    lam, V = sla.eigh(K + t.K_G + 0.5 * (t.D + t.D.T), M)
    tip = (m.frame_map("tip_frame") @ m.expand(V[:, :2]))[:3]
    flap = [lam[k] for k in range(2) if abs(tip[2, k]) > abs(tip[1, k])][0]
    lag = [lam[k] for k in range(2) if abs(tip[2, k]) < abs(tip[1, k])][0]
    return (flap - w0**2) / W**2, (lag - w0**2) / W**2


def test_southwell_coefficients_of_a_spinning_cantilever():
    k1 = southwell_k1()
    assert k1 == pytest.approx(1.193, abs=5e-4)  # the tabulated value
    errors = []
    for n in (8, 16, 32):
        flap, lag = spin_coefficients(n, 0.02)  # W -> 0: Southwell's limit
        # the in-plane mode is softened by W^2 on its translational kinetic energy: all of it
        # but the sections' rotary inertia, (r beta_1)^2 = 8.8e-5 of it (r = D/4, D leaves
        # the rotary inertia out)
        assert lag == pytest.approx(flap - 1.0, abs=(0.005 * BETA_L[0]) ** 2)
        errors.append(abs(flap - k1))
    # converges to K1 as h^2 (the geometric stiffness of each element's mean axial force):
    # measured 2.2e-3, 5.6e-4, 1.4e-4 at 8, 16, 32 elements (ratios 3.95, 3.92)
    assert errors[2] < 2e-4
    for coarse, fine in zip(errors, errors[1:]):
        assert 3.5 < coarse / fine < 4.5


def test_the_terms_vanish_at_rest_and_the_models_meet_as_the_motion_slows():
    m = cantilever(elements=4)
    data = m.layout.robot.model.createData()
    z = np.zeros(1)
    t = motion_terms(m, z, z, z, gravity=np.zeros(3), data=data)
    assert not t.K_G.any() and not t.D.any() and not t.G.any()
    ur5 = pp.load_robot("ur5", geometry=False)
    layout = pp.elastic_model("ur5").layout
    gaps = []
    for T in (0.25, 0.5):
        traj = pp.quintic(ur5, [0, -1, 1, 0, 0, 0], [1.5, -1.5, 1.8, 0.5, 0, 0], T, dt=1e-3)
        runs = []
        for model in ("ked", "ked-geometric"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                opts = DynamicsOptions(model=model, gravity=False, damping=0.05)
                runs.append(elastic_response(layout, traj, frame="tool0", options=opts))
        assert runs[1].to_dict(series=False)["model"] == "ked-geometric"
        d = np.linalg.norm(runs[0].deviation[:, :3] - runs[1].deviation[:, :3], axis=1)
        gaps.append(d.max() / runs[0].peak_deviation_m)
    # the motion terms scale as W^2 and W: halving the speed divides the gap by ~2 to 4
    assert 0 < gaps[1] < 0.6 * gaps[0]


def test_free_vibration_about_a_steady_spin_conserves_energy():
    m0 = cantilever(elements=6)
    layout, robot = m0.layout, m0.layout.robot
    data = robot.model.createData()
    W, dt, n = 40.0, 2e-4, 200  # W about half the first frequency (28.8 Hz = 181 rad/s)
    stepper = NewmarkStepper(dt)

    def sample(k):
        q = np.array([W * k * dt])
        m = pp.build_model(layout, q, condensation="none")
        t = motion_terms(m, q, np.array([W]), np.zeros(1), gravity=np.zeros(3), data=data)
        return m, dense(m.K) + t.stiffness, dense(m.M), t.G

    m, K, M, G = sample(0)
    u0 = sla.eigh(K, M)[1][:, 0] * 1e-3
    udd0 = np.linalg.solve(M, -K @ u0)
    stepper.state = NewmarkState(u0, np.zeros_like(u0), udd0, m, m.structure.joint_R)
    energy = lambda s, K, M: 0.5 * s.ud @ M @ s.ud + 0.5 * s.u @ K @ s.u  # noqa: E731
    E0 = 0.5 * u0 @ K @ u0
    worst = 0.0
    for k in range(1, n):
        m, K, M, G = sample(k)
        s = stepper.step(m, K, M, np.zeros(len(u0)), G, k * dt, symmetric=False)
        worst = max(worst, abs(energy(s, K, M) - E0) / E0)
    assert np.abs(G + G.T).max() == 0 and np.abs(G).max() > 0  # skew and present
    # exact in exact arithmetic; each step's LU solve with K_eff rounds at eps cond(K_eff)
    cond = np.linalg.cond(K + 4 / dt**2 * M + 2 / dt * G)
    assert worst <= 10 * n * np.finfo(float).eps * cond


def test_second_order_deviation_of_a_bent_cantilever():
    kappa, errors = 0.05, []
    for n in (8, 16, 32):
        m = cantilever(elements=n)
        EI = 2.1e11 * math.pi * 0.02**4 / 64
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            d = static_deflection(m, [("tip_frame", [0, 0, 0, 0, 0, kappa * EI])])
        total = d.displacement("tip_frame")[:3] + second_order_translation(m, d.x, "tip_frame")
        exact = np.array([math.sin(kappa) / kappa - 1, (1 - math.cos(kappa)) / kappa, 0.0])
        assert abs(total[1] - exact[1]) <= 1.01 * kappa**3 / 24  # the third-order term
        errors.append(abs(total[0] - exact[0]))
    assert errors[2] < errors[1] < errors[0] and errors[2] < 0.02 * kappa**2 / 6


def test_the_command_line_says_which_model_ran(capsys):
    import json

    from pkm_pin.cli import main

    argv = [*UR5_SHORT_MOTION, "--json"]
    for extra, model in (([], "ked"), (["--model", "ked-geometric"], "ked-geometric")):
        assert main(argv + extra) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["model"] == model and out["request"]["model"] == model
