"""Stresses and f1 along a motion (pkm_pin.analysis.stress_history, Response.f1_hz).

* Quasi-static (``K u = f`` at every sample, no elastic inertia): the clamp section of the
  UR5 carries the whole robot's d'Alembert and gravity load, the sum of every raw nodal load
  of :func:`~pkm_pin.elastic.loads.motion_loads` carried to the clamp (consistent element
  loads of a linear acceleration field sum to its force and moment exactly).
* ``f1_hz``: at the samples whose modes are solved, the solver's lowest frequency; in
  between, one subspace-iteration step's Ritz value, an upper bound of the exact f1 within
  the product's requirement of 1e-5 (reported to 4 digits; measured 2.5e-8 on this motion).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from tolerances import EPS, eig_roundoff, force_roundoff, span

import pkm_pin as pp
from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response
from pkm_pin.analysis.modal import lowest_eigenpairs
from pkm_pin.analysis.stress import section_forces, von_mises
from pkm_pin.elastic.loads import motion_loads
from pkm_pin.linalg.decisions import dense

Q0, Q1 = [0, -1, 1, 0, 0, 0], [1.5, -1.5, 1.8, 0.5, 0, 0]


@pytest.fixture(scope="module")
def ur5():
    robot = pp.load_robot("ur5", geometry=False)
    layout = pp.elastic_model("ur5").layout
    return robot, layout, pp.quintic(robot, Q0, Q1, 0.25, dt=1e-3, settle=0.02)


def stress_of(layout, force):
    """The largest von Mises change (Pa) that ``force`` (N, N m) on every resultant makes."""
    out = 0.0
    for b in layout.bodies:
        if b.spec is not None:
            sigma, tau = b.spec.section.peak_stresses(force, force, force, force)
            out = max(out, sigma + np.sqrt(3.0) * tau)
    return out


def run(layout, traj, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return elastic_response(
            layout, traj, frame="tool0", options=DynamicsOptions(**options), stress=True
        )


def test_quasi_static_clamp_carries_the_whole_load(ur5):
    robot, layout, traj = ur5
    r = run(layout, traj, quasi_static=True)
    s = r.stress
    assert s.von_mises.shape == (traj.t.size, len(layout.elements), 2)
    first = int(np.flatnonzero(layout.node_body[layout.elements[:, 0]] == 1)[0])
    for k in (0, 60, 120, traj.t.size - 1):
        model = pp.build_model(layout, traj.q[k])
        f = motion_loads(model, traj.q[k], traj.v[k], traj.a[k])
        y = np.linalg.solve(
            dense(model.K), model.condensation.reduce_load(model.elimination.restrict(f))
        )
        x = model.expand(y)
        nodes = model.structure.nodes
        clamp = nodes[layout.elements[first, 0]]
        F = f[: 6 * layout.n_nodes].reshape(-1, 2, 3)
        want = np.r_[F[:, 0].sum(0), (F[:, 1] + np.cross(nodes - clamp, F[:, 0])).sum(0)]
        # the section at the clamp, in world axes, from the recorded stresses' own forces
        from pkm_pin.analysis.stress import motion_accelerations

        acc = motion_accelerations(
            model,
            robot.model.createData(),
            traj.q[k],
            traj.v[k],
            traj.a[k],
            robot.model.gravity.linear,
            np.zeros_like(x),
        )
        sf = section_forces(model, x, acc)
        got = sf.world()[first, 0]
        tol = force_roundoff(model, x) * (1 + span(model)) + 10 * EPS * np.abs(f).sum() * (
            1 + span(model)
        )
        np.testing.assert_allclose(got, want, rtol=0, atol=tol)
        # the recorder kept the von Mises of these forces (its x from its own solve: within
        # tol on every resultant, so within the stress of tol on all six)
        vm = von_mises(layout, np.stack([sf.start, sf.end], axis=1))
        np.testing.assert_allclose(s.von_mises[k], vm, rtol=0, atol=stress_of(layout, tol))
    peaks = {x.link: x for x in s.links}
    assert set(peaks) == {b.name for b in layout.bodies if b.kind == "flexible"}
    for x in peaks.values():
        k = int(np.argmin(np.abs(traj.t - x.t_s)))
        assert x.max_von_mises_pa == s.von_mises[k, x.element, x.side]
        assert x.max_von_mises_pa == s.von_mises[:, x.element].max()


def test_f1_along_the_motion(ur5):
    robot, layout, traj = ur5
    r = run(layout, traj, modes_every=10)
    assert r.f1_hz.shape == traj.t.shape and np.all(np.isfinite(r.f1_hz))
    for k in range(0, traj.t.size, 3):
        model = pp.build_model(layout, traj.q[k])
        K, M = dense(model.K), dense(model.M)
        w2, V, _, _ = lowest_eigenpairs(K, M, 10)
        exact = np.sqrt(w2[0]) / (2 * np.pi)
        # two solves of the pencil, each within half of eig_roundoff in f (f ~ sqrt(w2))
        floor = eig_roundoff(K, M, w2[:1], V[:, :1])[0]
        rel = (r.f1_hz[k] - exact) / exact
        if k % 10 == 0:  # solved here: the same call on the sample's own matrices
            assert abs(rel) <= floor, k
        else:  # a Ritz value: from above, within the requirement
            assert -floor <= rel <= 1e-5, k
    # f1 rises as the UR5 folds in (63.4 Hz at Q0): the pose dependence is real
    assert r.f1_hz[-1] - r.f1_hz[0] > 5.0
    d = r.to_dict()
    assert d["f1_range_hz"] == [r.f1_hz.min(), r.f1_hz.max()] and len(d["f1_hz"]) == traj.t.size
