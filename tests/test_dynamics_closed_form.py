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

Bounds (:func:`newmark_bound`): Newmark's average acceleration has no amplitude error and
lengthens the period by ``(w dt)^2 / 12``, so mode n drifts in phase by
``phi_n = w_n t ((w_n dt)^2 / 12 + 4 e_n)`` by time t (``e_n = (beta_n h)^4 / 1440`` the
Hermite elements' frequency error to leading order, h = L / 8, a factor 4 for the higher
orders), and a response component of amplitude A_n is off by at most ``A_n min(phi_n, 2)``;
the modes beyond the third, left out of the reference, count twice the third's share (their
shares fall faster than by 1/7 per mode). The static modal sum alternates in sign with falling
terms: its remainder is below the first term left out. Round-off: ``10 eps cond`` of the
matrices solved (tests/tolerances.py).

Measured: tip deviation vs 3-mode Duhamel 0.13 % of its peak (4.3 mm) at dt = 2.5e-4 s (0.50 % at
5e-4, 0.012 % at 1.25e-4: Newmark dt^2; bound 0.85 %); free-vibration energy constant to 3e-12
(Newmark's midpoint invariant), equal to the modal energy to 5.1e-4; elastic inertia reactions
2.3 % (slide force) and 0.67 % (clamp torque) of their peaks (bounds 3.8 %, 1.1 %: nearly all
of it the phase drift of mode 2, 0.39 rad by the end; Newmark accelerations: 1.4 %, 0.47 % at
dt/2, dt/4); gravity sag 4.7e-13 relative; quasi-static limit 0.34 % of the peak (the damping
lag ``2 zeta / w1 * u'/u``), quasi_static=True vs statics 0 (bitwise) and vs closed form 5e-13.
"""

from __future__ import annotations

import functools
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from tolerances import EPS, modes_roundoff, roundoff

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
    """eta_n(t) by quadrature of the Duhamel integral (a check of :func:`modal`), and the
    quadrature's error estimate."""
    W = OMEGA[n]
    val, err = quad(
        lambda s: float(base(s)[0]) * np.sin(W * (t - s)),
        0.0,
        min(t, T_MOVE),
        limit=400,
        epsabs=1e-15,
    )
    return -GAMMA[n] / W * val, abs(GAMMA[n] / W) * err


def static_term(n):
    """Mode n's share ``phi_n(L) Gamma_n / w_n^2`` of the static tip deflection per unit base
    acceleration (0-based; beyond N_MODES from its own root)."""
    bl = _roots(n + 1)[n]
    b = bl / L
    s = (np.cosh(bl) + np.cos(bl)) / (np.sinh(bl) + np.sin(bl))

    def shape(y):
        return (np.cosh(b * y) - np.cos(b * y) - s * (np.sinh(b * y) - np.sin(b * y))) / np.sqrt(
            RHO_A * L
        )

    return shape(L) * RHO_A * _integral(shape) / (bl**2 / L**2 * np.sqrt(EI / RHO_A)) ** 2


#: leading-order frequency error of 8 Hermite cubics (consistent mass) per mode, 4 times
FE_RTOL = 4 * (BETA_L / 8) ** 4 / 1440


def newmark_bound(t_end, shares, dt=DT):
    """Bound of a response's error (module doc), as a fraction of its peak, from the shares
    (peak of each mode's part / the peak) of the N_MODES modes, by time t_end."""
    phase = OMEGA * t_end * ((OMEGA * dt) ** 2 / 12 + FE_RTOL)
    shares = np.asarray(shares)
    return float(np.sum(shares * np.minimum(phase, 2.0)) + 2 * shares[-1])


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
            options=DynamicsOptions(gravity=False, damping=0.0, damping_modes=6, reduction="none"),
        )
    return tr, resp


def reference_tip(t):
    return sum(TIP[n] * modal(n, t)[0] for n in range(N_MODES))


# --------------------------------------------------------------------------- tests
def test_reference_is_sound():
    """The beam-theory reference checks itself: tabulated roots, the modal sum of the static
    tip deflection, the closed-form Duhamel integral against quadrature."""
    # tabulated to 6 decimals: off by half a unit of the last at most
    np.testing.assert_allclose(BETA_L**2, [3.516015, 22.034492, 61.697214], rtol=0, atol=5e-7)
    static = np.sum(TIP * GAMMA / OMEGA**2)  # tip deflection per unit base acceleration
    # 3 modes: the remainder of an alternating series with falling terms (1.013, -1.4e-2,
    # 1.1e-3, -2.0e-4, 5.7e-5 of it) is below its first term left out (truncation 1.6e-4)
    closed = RHO_A * L**4 / (8 * EI)
    assert abs(static / closed - 1) <= abs(static_term(N_MODES)) / closed
    for n in range(N_MODES):
        scale = np.abs(modal(n, np.linspace(0, 0.4, 801))[0]).max()
        for ti in (0.05, T_MOVE, 0.3):
            # the quadrature's error estimate, and the closed form's rounding (terms ~ scale)
            ref, err = duhamel(n, ti)
            assert abs(modal(n, ti)[0] - ref) <= err + 100 * EPS * scale


def test_first_frequencies_are_euler_bernoulli():
    m = pp.build_model(layout(), [0.0, 0.0])
    modes = pp.compute_modes(m, 6)
    f = modes.frequencies_hz
    # circle section: bending in x-y and y-z at the same frequencies; FE error (beta h)^4 /
    # 1440 from above (measured 0.99, 0.97, 0.94 of it), plus the eigenvalues' round-off
    er = 0.5 * modes_roundoff(m.K, m.M, modes.eigenvalues, modes.vectors)
    for pair in (slice(0, None, 2), slice(1, None, 2)):
        err = f[pair] / (OMEGA / (2 * np.pi)) - 1
        assert np.all((err > -er[pair]) & (err <= FE_RTOL + er[pair])), err / FE_RTOL


def tip_shares(t):
    """Peak of each mode's part of the reference tip deviation over its peak, and the peak
    (the shares of :func:`newmark_bound`)."""
    ref = reference_tip(t)
    peak = np.abs(ref).max()
    shares = [np.abs(TIP[n] * modal(n, t)[0]).max() / peak for n in range(N_MODES)]
    return np.array(shares), peak


def test_tip_deviation_equals_modal_duhamel_solution():
    """Within :func:`newmark_bound` (0.85 % of the peak) over the motion and the free vibration
    (measured 0.13 %)."""
    tr, resp = base_move()
    ref = reference_tip(tr.t)
    shares, peak = tip_shares(tr.t)
    assert peak > 1e-3
    assert np.abs(resp.deviation[:, 0] - ref).max() <= newmark_bound(tr.t[-1], shares) * peak
    # no other component: bending in the x-y plane only, no axial, no torsion; what round-off
    # feeds them (10 eps cond of the Newmark matrix per step) at most adds up over the steps
    m = pp.build_model(layout(), tr.q[-1])
    noise = tr.t.size * roundoff(m.K + 4 / DT**2 * m.M)
    assert np.abs(resp.deviation[:, 1:5]).max() <= noise * peak
    # the free vibration after the stop is a large part of it
    assert np.abs(ref[~tr.moving]).max() > 0.5 * peak


def test_summary_numbers():
    """Peak during the motion, residual amplitude after the stop, dominant mode: beam theory."""
    tr, resp = base_move()
    ref = reference_tip(tr.t)
    shares, peak = tip_shares(tr.t)
    tol = newmark_bound(tr.t[-1], shares) * peak  # those of the deviation
    assert abs(resp.peak_deviation_m - np.abs(ref[tr.moving]).max()) <= tol
    assert abs(resp.residual_amplitude_m - np.abs(ref[~tr.moving]).max()) <= tol
    np.testing.assert_array_equal(resp.static_deviation, 0.0)  # gravity off: no load at all
    # the final model's first frequency: the FE error (and its round-off, far below)
    assert abs(resp.dominant_frequency_hz / (OMEGA[0] / (2 * np.pi)) - 1) <= FE_RTOL[0]
    assert resp.settling_time_s is None  # undamped: never settles


def test_actuator_reactions_of_the_elastic_inertia():
    """Locked actuators: elastic = rigid + the elastic inertia's reaction. Slide force
    ``int rho A w''`` within 3 % of its peak (measured 2.3 %), clamp torque
    ``-int rho A y w''`` within 1 % (0.67 %); rigid: ``(m_c + m_b) a`` and ``-m_b L/2 a``."""
    tr, resp = base_move()
    a = tr.a[:, 0]
    m_beam = RHO_A * L
    assert resp.joints == ("slide", "clamp")
    # pinocchio's rnea of two rigid bodies: a few roundings of the force's scale
    F, C = (M_CARRIAGE + m_beam) * a, -0.5 * L * m_beam * a
    np.testing.assert_allclose(resp.rigid_torque[:, 0], F, rtol=0, atol=10 * EPS * np.abs(F).max())
    np.testing.assert_allclose(resp.rigid_torque[:, 1], C, rtol=0, atol=10 * EPS * np.abs(C).max())
    acc = [modal(n, tr.t)[2] for n in range(N_MODES)]
    force = sum(GAMMA[n] * acc[n] for n in range(N_MODES))
    torque = -sum(LAMBDA[n] * acc[n] for n in range(N_MODES))
    d = resp.elastic_torque - resp.rigid_torque
    # newmark_bound of the modal parts (force: 95 %, 5.0 %, 0.34 %; torque: 98 %, 1.5 %,
    # 0.06 %): 3.8 % and 1.1 % (measured 2.3 %, 0.67 %: the phase drift of mode 2)
    for got, ref, lam in ((d[:, 0], force, GAMMA), (d[:, 1], torque, -LAMBDA)):
        peak = np.abs(ref).max()
        shares = [np.abs(lam[n] * acc[n]).max() / peak for n in range(N_MODES)]
        assert np.abs(got - ref).max() <= newmark_bound(tr.t[-1], shares) * peak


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
    k = np.flatnonzero(tr.t >= T_MOVE - 0.5 * tr.dt)[:-1]  # the samples from the stop on
    v = (y[k + 1] - y[k]) / tr.dt
    u = 0.5 * (y[k + 1] + y[k])
    E = 0.5 * (np.einsum("ni,ij,nj->n", v, model.M, v) + np.einsum("ni,ij,nj->n", u, model.K, u))
    # exact in exact arithmetic; each step's solve moves the state by 10 eps cond of the
    # Newmark matrix, the energy by twice that, adding up at most over the steps (2.6e-10)
    noise = 2 * k.size * roundoff(model.K + 4 / tr.dt**2 * model.M)
    assert np.ptp(E) <= noise * E.mean()
    s = T_MOVE + 0.05
    energies = [
        0.5 * (modal(n, s)[1] ** 2 + OMEGA[n] ** 2 * modal(n, s)[0] ** 2) for n in range(N_MODES)
    ]
    modal_energy = sum(energies)
    # the energy is set at the stop: each mode's energy share off by twice its phase error by
    # then (twice newmark_bound of the shares, 1.5e-3; measured 5.1e-4)
    shares = np.array(energies) / modal_energy
    assert abs(E.mean() / modal_energy - 1) <= 2 * newmark_bound(T_MOVE, shares)
    # during the motion the base does work: the same measure is not constant there
    j = np.flatnonzero(tr.moving)[:-1]
    vj = (y[j + 1] - y[j]) / tr.dt
    Ej = 0.5 * np.einsum("ni,ij,nj->n", vj, model.M, vj)
    assert np.ptp(Ej) > 0.5 * E.mean()


def test_gravity_sag_of_the_cantilever():
    """``static_deflection(model, gravity=True)``: tip ``q L^4 / 8EI`` down, slope ``q L^3/6EI``:
    Hermite cubics with the consistent load are exact at the nodes, so to the solve's
    round-off, 10 eps cond(K) = 4.9e-11 (measured 4.7e-13)."""
    m = pp.build_model(layout(), [0.3, 0.0])
    d = pp.static_deflection(m, gravity=True).displacement("tip")
    q = RHO_A * 9.81
    tol = roundoff(m.K)
    assert abs(d[2] / (-q * L**4 / (8 * EI)) - 1) <= tol
    assert abs(d[3] / (-q * L**3 / (6 * EI)) - 1) <= tol  # rotation about x (beam along y)
    assert np.abs(d[[0, 1, 4, 5]]).max() <= tol * abs(d[2])


def test_quasi_static_limit():
    """A slow move (4 s): the dynamic response (5 % modal damping) equals ``quasi_static=True``
    once the start transient has decayed (t >= 1 s), to twice the first terms of the slow
    response's expansion ``u = u_s - 2 zeta / w1 u_s' - u_s'' / w1^2 ...`` plus the start
    transient left (measured 0.34 %: the damping lag; bound 0.74 %); ``quasi_static=True``
    equals the static deflection under the same loads at the same pose (gravity vector ``-a``
    on the model at q(t)) and the closed form ``rho A a L^4 / (8 EI)``, both to the solves'
    round-off (exact Hermite nodes)."""
    T, dt = 4.0, 5e-3
    tr = quintic(robot(), [0.0, 0.0], [0.5, 0.0], T, dt=dt)
    with pytest.warns(UserWarning, match="resolves the first 2 mode"):
        dyn = elastic_response(
            layout(),
            tr,
            frame="tip",
            options=DynamicsOptions(gravity=False, damping=0.05, reduction="none"),
        )
    qs = elastic_response(
        layout(),
        tr,
        frame="tip",
        options=DynamicsOptions(gravity=False, quasi_static=True, reduction="none"),
    )
    a = tr.a[:, 0]
    closed = -RHO_A * a * L**4 / (8 * EI)
    peak = np.abs(closed).max()
    tol = roundoff(pp.build_model(layout(), tr.q[0]).K)  # K does not change along x
    assert np.abs(qs.deviation[:, 0] - closed).max() <= tol * peak
    late = tr.t >= 1.0
    # the slow response's first terms (the quintic's a', a'') and the start transient,
    # excited by the jerk a'(0) (amplitude a'(0) / w1 of the peak's a), decayed by
    # exp(-zeta w1 t)
    w1, zeta = OMEGA[0], 0.05
    amax, ad, add = np.abs(a).max(), *base(tr.t, 0.5, T)[1:3]
    lag = (2 * zeta / w1 * np.abs(ad[late]).max() + np.abs(add[late]).max() / w1**2) / amax
    transient = abs(ad[0]) / (w1 * amax) * np.exp(-zeta * w1 * tr.t[late][0])
    bound = 2 * (lag + transient)
    assert np.abs(dyn.deviation[late, 0] - qs.deviation[late, 0]).max() <= bound * peak
    for k in (tr.t.size // 5, tr.t.size // 3, tr.t.size - 1):
        m = pp.build_model(layout(), tr.q[k])
        st = pp.static_deflection(m, gravity=np.array([-a[k], 0.0, 0.0])).displacement("tip")
        assert np.abs(st - qs.deviation[k]).max() <= 2 * tol * peak  # two solves with K
