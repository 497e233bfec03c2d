"""The pieces the IKP's Levenberg-Marquardt was split into: the problem (IKProblem: stacked
residual and Jacobian) and the solve's state (damping updates, the double-root and stall
tests), against the rules the solver's docstring states."""

from __future__ import annotations

import numpy as np
import pytest
from test_kinematics import LOOPS, five_bar_ik

from pkm_pin.errors import OptionError
from pkm_pin.kinematics import solver
from pkm_pin.kinematics.ik_problem import IKProblem
from pkm_pin.robot.loading import load_robot


@pytest.fixture(scope="module")
def five_bar():
    return load_robot(LOOPS / "five_bar.urdf", geometry=False)


def test_problem_stacks_closure_then_task(five_bar):
    target = np.array([0.03, 0.35 - 0.3 * 0.03])
    problem = IKProblem(five_bar, target, None)
    closure = IKProblem(five_bar, None, None)
    q = five_bar_ik(target)
    r = problem.residual(q)
    assert r.size == problem.n_closure + 2 and closure.target is None
    np.testing.assert_array_equal(r[: problem.n_closure], closure.residual(q))
    assert np.abs(r).max() < 1e-12
    assert problem.jacobian().shape == (r.size, five_bar.model.nv)
    with pytest.raises(OptionError, match="finite"):
        IKProblem(five_bar, [np.nan, 0.0], None)


def state(**kw):
    return solver._LMState(np.zeros(2), np.ones(2), **{"mu": 1e-4, **kw})


def test_damping_updates():
    s = state()
    q, r = np.ones(2), np.zeros(2)
    s.update(q, r, 0.5, 1.0)  # kept, not quadratic: / 10
    assert s.mu == pytest.approx(1e-5) and s.q is q and s.r is r and s.step_of is None
    s.update(q, r, 0.01, 1.0)  # kept, below QUADRATIC_DECREASE of it: / 100
    assert s.mu == pytest.approx(1e-7)
    s.update(np.zeros(2), r, 2.0, 1.0)  # not kept: x 10, iterate unchanged
    assert s.mu == pytest.approx(1e-6) and s.q is q
    s = state(mu=2 * solver.MU_MIN)
    s.update(q, r, 0.0, 1.0)
    assert s.mu == solver.MU_MIN


def test_double_root_and_stall_tests():
    s = state()
    assert not s.on_double_root()
    s.ratios += [0.06, 0.07]
    assert s.on_double_root()
    s.ratios.append(0.2)
    assert not s.on_double_root()
    for cost in [1.0] * 11:
        s.costs.append(cost)
    assert s.stalled()
    s.costs[-11] = 2.0
    assert not s.stalled()
    s = state()
    ec, et, cost = s.errors(1)
    assert (ec, et, cost) == (1.0, 1.0, 2.0) and s.costs == [2.0]
