"""Closed-form checks of the elastic response: a steel cantilever carried by a prismatic joint.

URDF ``tests/data/dynamics/sliding_cantilever.urdf``: ``slide`` (prismatic along world x) ->
``carriage`` (rigid) -> ``clamp`` (revolute, locked in the elastic model) -> ``beam`` (flexible,
L = 1 m along y, steel E = 210 GPa, rho = 7850 kg/m^3, solid d = 20 mm, 8 consistent-mass
elements) -> ``tip``. The URDF beam mass is rho A L, so rigid and elastic inertias agree.

References, all from Euler-Bernoulli beam theory written here:

* base acceleration a(t) (quintic along x): the relative deflection obeys
  ``rho A w'' + EI w'''' = -rho A a(t)``; clamped-free modes ``phi_n`` (roots of
  ``cos x cosh x = -1``, checked against the tabulated (beta L)^2 = 3.516015, 22.034492,
  61.697214), M-normalised, participations ``Gamma_n = rho A int phi_n``, modal Duhamel
  integrals ``eta_n'' + w_n^2 eta_n = -Gamma_n a(t)`` from rest (closed form for the cubic
  acceleration of a quintic; cross-checked by quadrature of the Duhamel integral);
* the actuator reactions of the elastic inertia: slide force ``int rho A w'' dy``, clamp
  torque ``-int rho A y w'' dy`` (moment about z of the elastic d'Alembert forces);
* gravity sag ``q L^4 / (8 EI)``, ``q L^3 / (6 EI)``, ``q = rho A g``; static tip deflection
  under a uniform base acceleration ``rho A a L^4 / (8 EI)``.

Measured: tip deviation vs 3-mode Duhamel 0.13 % of its peak (4.3 mm) at dt = 2.5e-4 s (0.50 % at
5e-4, 0.012 % at 1.25e-4: Newmark dt^2); free-vibration energy constant to 3e-12 (Newmark's
midpoint invariant), equal to the modal energy to 5.1e-4; elastic inertia reactions 2.3 % (slide
force) and 0.67 % (clamp torque) of their peaks (Newmark accelerations: 1.4 %, 0.47 % at dt/2,
dt/4); gravity sag 4.7e-13 relative; quasi-static limit 0.34 % of the peak (the damping lag
``2 zeta / w1 * u'/u``), quasi_static=True vs statics 0 (bitwise) and vs closed form 5e-13.
"""

from __future__ import annotations

import functools
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

import pkm_pin as pp
from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response
from pkm_pin.kinematics.trajectory import quintic
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Circle

URDF = Path(__file__).parent / "data" / "dynamics" / "sliding_cantilever.urdf"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0)
ROD = Circle(0.02)
L = 1.0
EI = STEEL.E * ROD.Iy
RHO_A = STEEL.rho * ROD.A
M_CARRIAGE = 5.0
N_MODES = 3
#: the base move: stroke (m), motion time (s), settle (s), time step (s)
STROKE, T_MOVE, T_SETTLE, DT = 0.05, 0.15, 0.25, 2.5e-4


# --------------------------------------------------------------------------- beam theory
def _roots(n):
    f = lambda x: np.cos(x) * np.cosh(x) + 1.0  # noqa: E731
    return np.array(
        [brentq(f, (k - 1) * np.pi, k * np.pi, xtol=1e-15, rtol=1e-15) for k in range(1, n + 1)]
    )


BETA_L = _roots(N_MODES)
OMEGA = BETA_L**2 / L**2 * np.sqrt(EI / RHO_A)  # rad/s


def phi(n, y):
    """Clamped-free mode n (0-based), M-normalised: rho A int phi^2 = 1."""
    b = BETA_L[n] / L
    s = (np.cosh(BETA_L[n]) + np.cos(BETA_L[n])) / (np.sinh(BETA_L[n]) + np.sin(BETA_L[n]))
    return (np.cosh(b * y) - np.cos(b * y) - s * (np.sinh(b * y) - np.sin(b * y))) / np.sqrt(
        RHO_A * L
    )


def _integral(f):
    return quad(f, 0.0, L, epsabs=1e-14, epsrel=1e-13, limit=200)[0]


GAMMA = np.array([RHO_A * _integral(lambda y, n=n: phi(n, y)) for n in range(N_MODES)])
LAMBDA = np.array([RHO_A * _integral(lambda y, n=n: y * phi(n, y)) for n in range(N_MODES)])
TIP = np.array([phi(n, L) for n in range(N_MODES)])


def base(t, stroke=STROKE, T=T_MOVE):
    """Base acceleration of the quintic and its derivatives 1-3 (zero after T)."""
    tau = np.clip(np.asarray(t, float) / T, 0.0, 1.0)
    on = np.asarray(t, float) <= T
    c = 60.0 * stroke
    return (
        c / T**2 * (tau - 3 * tau**2 + 2 * tau**3) * on,
        c / T**3 * (1 - 6 * tau + 6 * tau**2) * on,
        c / T**4 * (-6 + 12 * tau) * on,
        c / T**5 * 12.0 * on,
    )


def modal(n, t):
    """eta_n, eta_n', eta_n'' of ``eta'' + w^2 eta = -Gamma a(t)`` from rest: the Duhamel
    integral in closed form (particular solution ``-Gamma (a/w^2 - a''/w^4)`` of the cubic
    acceleration plus the free vibration matching the rest start; free vibration after T)."""
    t = np.asarray(t, float)
    W, Gm = OMEGA[n], GAMMA[n]

    def forced(tt):
        a, ad, add, addd = base(tt)
        return -Gm * (a / W**2 - add / W**4), -Gm * (ad / W**2 - addd / W**4)

    p0, pd0 = forced(0.0)
    A, B = -p0, -pd0 / W

    def during(tt):
        p, pd = forced(tt)
        return (
            p + A * np.cos(W * tt) + B * np.sin(W * tt),
            pd - A * W * np.sin(W * tt) + B * W * np.cos(W * tt),
        )

    e, ed = during(np.minimum(t, T_MOVE))
    eT, edT = during(T_MOVE)
    s = t - T_MOVE
    e = np.where(s > 0, eT * np.cos(W * s) + edT / W * np.sin(W * s), e)
    ed = np.where(s > 0, -eT * W * np.sin(W * s) + edT * np.cos(W * s), ed)
    return e, ed, -Gm * base(t)[0] - W**2 * e


def duhamel(n, t):
    """eta_n(t) by quadrature of the Duhamel integral (a check of :func:`modal`)."""
    W = OMEGA[n]
    val = quad(
        lambda s: float(base(s)[0]) * np.sin(W * (t - s)),
        0.0,
        min(t, T_MOVE),
        limit=400,
        epsabs=1e-15,
    )[0]
    return -GAMMA[n] / W * val


# --------------------------------------------------------------------------- the model
@functools.cache
def robot():
    return pp.load_robot(URDF, geometry=False)


@functools.cache
def layout():
    beam = LinkSpec(material=STEEL, section=ROD, elements=8, mass="material", tip="tip")
    return pp.build_layout(
        robot(), ElasticSpec(defaults=LinkSpec(flexible=False), links={"beam": beam})
    )


@functools.cache
def base_move():
    tr = quintic(robot(), [0.0, 0.0], [STROKE, 0.0], T_MOVE, dt=DT, settle=T_SETTLE)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # dt resolves the 6 damping modes: no warning
        resp = elastic_response(
            layout(),
            tr,
            frame="tip",
            options=DynamicsOptions(gravity=False, damping=0.0, damping_modes=6),
        )
    return tr, resp


def reference_tip(t):
    return sum(TIP[n] * modal(n, t)[0] for n in range(N_MODES))


# --------------------------------------------------------------------------- tests
def test_reference_is_sound():
    """The beam-theory reference checks itself: tabulated roots, the modal sum of the static
    tip deflection, the closed-form Duhamel integral against quadrature."""
    np.testing.assert_allclose(BETA_L**2, [3.516015, 22.034492, 61.697214], atol=1e-6)
    static = np.sum(TIP * GAMMA / OMEGA**2)  # tip deflection per unit base acceleration
    assert abs(static / (RHO_A * L**4 / (8 * EI)) - 1) < 3e-4  # 3 modes: truncation 1.6e-4
    for n in range(N_MODES):
        for ti in (0.05, T_MOVE, 0.3):
            assert (
                abs(modal(n, ti)[0] - duhamel(n, ti))
                <= 1e-9 * np.abs(modal(n, np.linspace(0, 0.4, 801))[0]).max()
            )


def test_first_frequencies_are_euler_bernoulli():
    m = pp.build_model(layout(), [0.0, 0.0])
    f = pp.compute_modes(m, 6).frequencies_hz
    # circle section: bending in x-y and y-z at the same frequencies
    np.testing.assert_allclose(f[::2], OMEGA / (2 * np.pi), rtol=1e-3)
    np.testing.assert_allclose(f[1::2], OMEGA / (2 * np.pi), rtol=1e-3)


def test_tip_deviation_equals_modal_duhamel_solution():
    """<= 1 % of the peak over the motion and the free vibration (measured 0.13 %)."""
    tr, resp = base_move()
    ref = reference_tip(tr.t)
    peak = np.abs(ref).max()
    assert peak > 1e-3
    assert np.abs(resp.deviation[:, 0] - ref).max() <= 0.01 * peak
    # no other component: bending in the x-y plane only, no axial, no torsion
    assert np.abs(resp.deviation[:, 1:5]).max() <= 1e-9 * peak
    # the free vibration after the stop is a large part of it
    assert np.abs(ref[~tr.moving]).max() > 0.5 * peak


def test_summary_numbers():
    """Peak during the motion, residual amplitude after the stop, dominant mode: beam theory."""
    tr, resp = base_move()
    ref = reference_tip(tr.t)
    peak = np.abs(ref).max()
    assert abs(resp.peak_deviation_m - np.abs(ref[tr.moving]).max()) <= 0.01 * peak
    assert abs(resp.residual_amplitude_m - np.abs(ref[~tr.moving]).max()) <= 0.01 * peak
    np.testing.assert_allclose(resp.static_deviation, 0.0, atol=1e-15)  # gravity off
    assert abs(resp.dominant_frequency_hz / (OMEGA[0] / (2 * np.pi)) - 1) < 1e-4
    assert resp.settling_time_s is None  # undamped: never settles


def test_actuator_reactions_of_the_elastic_inertia():
    """Locked actuators: elastic = rigid + the elastic inertia's reaction. Slide force
    ``int rho A w''`` within 3 % of its peak (measured 2.3 %), clamp torque
    ``-int rho A y w''`` within 1 % (0.67 %); rigid: ``(m_c + m_b) a`` and ``-m_b L/2 a``."""
    tr, resp = base_move()
    a = tr.a[:, 0]
    m_beam = RHO_A * L
    assert resp.joints == ("slide", "clamp")
    np.testing.assert_allclose(resp.rigid_torque[:, 0], (M_CARRIAGE + m_beam) * a, atol=1e-10)
    np.testing.assert_allclose(resp.rigid_torque[:, 1], -0.5 * L * m_beam * a, atol=1e-10)
    acc = [modal(n, tr.t)[2] for n in range(N_MODES)]
    force = sum(GAMMA[n] * acc[n] for n in range(N_MODES))
    torque = -sum(LAMBDA[n] * acc[n] for n in range(N_MODES))
    d = resp.elastic_torque - resp.rigid_torque
    assert np.abs(d[:, 0] - force).max() <= 0.03 * np.abs(force).max()
    assert np.abs(d[:, 1] - torque).max() <= 0.01 * np.abs(torque).max()


def test_free_vibration_conserves_energy():
    """After the stop (constant pose, no load, no damping) the elastic energy
    ``1/2 v'M v + 1/2 u'K u`` of the final pose's model is constant and equals the modal
    energy of the beam. The Response exposes no elastic velocities: the coordinates are read
    from ``response.nodal`` and Newmark's exact invariant is used, the energy of the midpoint
    state ``u = (y1 + y0)/2``, ``v = (y1 - y0)/dt`` (measured constant to 3e-12)."""
    tr, resp = base_move()
    model = pp.build_model(layout(), tr.q[-1])
    y = resp.nodal.reshape(tr.t.size, -1)[:, model.coordinate_dofs]
    assert np.array_equal(model.expand(y[-1])[: resp.nodal[-1].size], resp.nodal[-1].ravel())
    k = np.flatnonzero(tr.t >= T_MOVE - 1e-12)[:-1]
    v = (y[k + 1] - y[k]) / tr.dt
    u = 0.5 * (y[k + 1] + y[k])
    E = 0.5 * (np.einsum("ni,ij,nj->n", v, model.M, v) + np.einsum("ni,ij,nj->n", u, model.K, u))
    assert np.ptp(E) <= 1e-9 * E.mean()
    s = T_MOVE + 0.05
    modal_energy = sum(
        0.5 * (modal(n, s)[1] ** 2 + OMEGA[n] ** 2 * modal(n, s)[0] ** 2) for n in range(N_MODES)
    )
    assert abs(E.mean() / modal_energy - 1) <= 0.01  # measured 5.1e-4
    # during the motion the base does work: the same measure is not constant there
    j = np.flatnonzero(tr.moving)[:-1]
    vj = (y[j + 1] - y[j]) / tr.dt
    Ej = 0.5 * np.einsum("ni,ij,nj->n", vj, model.M, vj)
    assert np.ptp(Ej) > 0.5 * E.mean()


def test_gravity_sag_of_the_cantilever():
    """``static_deflection(model, gravity=True)``: tip ``q L^4 / 8EI`` down, slope ``q L^3/6EI``
    to 1e-9 relative (measured 4.7e-13)."""
    m = pp.build_model(layout(), [0.3, 0.0])
    d = pp.static_deflection(m, gravity=True).displacement("tip")
    q = RHO_A * 9.81
    assert abs(d[2] / (-q * L**4 / (8 * EI)) - 1) <= 1e-9
    assert abs(d[3] / (-q * L**3 / (6 * EI)) - 1) <= 1e-9  # rotation about x (beam along y)
    assert np.abs(d[[0, 1, 4, 5]]).max() <= 1e-9 * abs(d[2])


def test_quasi_static_limit():
    """A slow move (4 s): the dynamic response (5 % modal damping) equals ``quasi_static=True``
    once the start transient has decayed (t >= 1 s) to 1 % of the peak (measured 0.34 %: the
    damping lag); ``quasi_static=True`` equals the static deflection under the same loads at the
    same pose (gravity vector ``-a`` on the model at q(t)) and the closed form
    ``rho A a L^4 / (8 EI)``, both to 1e-9 of the peak."""
    T, dt = 4.0, 5e-3
    tr = quintic(robot(), [0.0, 0.0], [0.5, 0.0], T, dt=dt)
    with pytest.warns(UserWarning, match="resolves the first 2 mode"):
        dyn = elastic_response(
            layout(), tr, frame="tip", options=DynamicsOptions(gravity=False, damping=0.05)
        )
    qs = elastic_response(
        layout(), tr, frame="tip", options=DynamicsOptions(gravity=False, quasi_static=True)
    )
    a = tr.a[:, 0]
    closed = -RHO_A * a * L**4 / (8 * EI)
    peak = np.abs(closed).max()
    assert np.abs(qs.deviation[:, 0] - closed).max() <= 1e-9 * peak
    late = tr.t >= 1.0
    assert np.abs(dyn.deviation[late, 0] - qs.deviation[late, 0]).max() <= 0.01 * peak
    for k in (tr.t.size // 5, tr.t.size // 3, tr.t.size - 1):
        m = pp.build_model(layout(), tr.q[k])
        st = pp.static_deflection(m, gravity=np.array([-a[k], 0.0, 0.0])).displacement("tip")
        assert np.abs(st - qs.deviation[k]).max() <= 1e-9 * peak
