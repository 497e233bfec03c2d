"""The elimination's map ``x = T z`` (built from the unrolled tree terms of
pkm_pin.elastic.tree_terms) against the joint equations themselves: every displacement it
produces satisfies ``u_B(P) - u_A(P) - H theta = 0`` at every tree and loop joint, clamped
nodes do not move, and each coordinate of ``z`` is one raw DOF of ``x``."""

import numpy as np
import pytest
from tolerances import EPS

import pkm_pin as pp
from pkm_pin.elastic.elimination import eliminate
from pkm_pin.elastic.structure import place
from pkm_pin.geometry import G
from pkm_pin.spec.resolve import resolve_spec

SERIAL = ["ur5", "panda", "talos"]
CLOSED = ["five_bar", "delta", "schoenflies_3t1r"]


def poses(robot, rng):
    if robot.loops:
        return list(robot.poses.values())
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    return [rng.uniform(np.maximum(lo, -3), np.minimum(hi, 3)) for _ in range(2)]


@pytest.mark.parametrize("name", SERIAL + CLOSED)
def test_T_satisfies_every_joint_equation(name):
    rng = np.random.default_rng(7)
    robot = pp.load_robot(name, geometry=name in SERIAL)
    lay = pp.build_layout(robot, resolve_spec(robot) if robot.loops else pp.default_spec(robot))
    for q in poses(robot, rng):
        st = place(lay, q, lay.plans.data(robot.model))
        el = eliminate(st)
        z = rng.standard_normal((el.n, 3))
        # x = T z rounds each entry over the <= nnz terms of its row of T; a joint equation's
        # row sums 3 + 3 + ndof more products: each residual row is within (nnz + 6 + ndof + 2)
        # eps of the size of its terms (Higham's gamma_n; measured <= 4.8 eps)
        nnz = int(np.diff(el.T.tocsr().indptr).max())
        for x in (el.apply(z), el.T @ z):
            u = x[: 6 * lay.n_nodes].reshape(lay.n_nodes, 6, -1)
            assert np.abs(u[lay.clamped]).max(initial=0.0) == 0.0
            worst = 0.0
            for i, c in enumerate(lay.connections):
                P = st.conn_P[i]
                Gb, Ga, H = G(P - st.nodes[c.node_b]), G(P - st.nodes[c.node_a]), st.conn_H[i]
                r = Gb @ u[c.node_b] - Ga @ u[c.node_a] - H @ x[c.theta]
                terms = np.abs(Gb) @ np.abs(u[c.node_b]) + np.abs(Ga) @ np.abs(u[c.node_a])
                terms += np.abs(H) @ np.abs(x[c.theta])
                bound = (nnz + 8 + H.shape[1]) * EPS * terms
                worst = max(worst, float(np.max(np.abs(r) / np.maximum(bound, 1e-300))))
            assert worst <= 1.0, (name, worst)
        # every z coordinate is a raw DOF that stayed independent: x there equals z
        ok = el.z_of_raw >= 0
        np.testing.assert_array_equal(el.apply(z)[ok], z[el.z_of_raw[ok]])


def test_slave_rows_are_evaluated_only_when_a_projection_needs_them():
    """A serial arm's locked joints fold every slave row into its master: the dense model is
    built without evaluating ``Ts``; read afterwards, it gives the map the sparse ``T`` gives."""
    robot = pp.load_robot("ur5", geometry=False)
    spec = pp.default_spec(robot)
    lay = pp.build_layout(robot, spec)
    q = np.array([0.3, -1.1, 1.4, -0.5, 0.8, 0.2])
    m = pp.build_model(lay, q, condensation="none")
    el = m.elimination
    assert el.plan.keep_rows.size == 0 and "Ts" not in el.__dict__
    z = np.random.default_rng(0).standard_normal(el.n)
    x = el.apply(z)  # evaluates Ts
    assert "Ts" in el.__dict__
    # the same products summed in another order: within nnz eps |T| |z| per entry (gamma_n)
    nnz = int(np.diff(el.T.tocsr().indptr).max())
    atol = nnz * EPS * float((abs(el.T) @ np.abs(z)).max())
    np.testing.assert_allclose(x, el.T @ z, rtol=0, atol=atol)
