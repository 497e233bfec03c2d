"""Per-robot kinematic plans: held by the robot, built once and shared by threads (each with its
own scratch Data), pickled empty and rebuilt; duck-typed robots get theirs by model."""

from __future__ import annotations

import gc
import pickle
import threading
import types
import weakref

import numpy as np
import pinocchio as pin
import pytest

from pkm_pin.errors import UnknownNameError
from pkm_pin.kinematics import residuals
from pkm_pin.kinematics.plans import RobotPlans, model_plans, plans_of
from pkm_pin.kinematics.solver import solve_ik
from pkm_pin.robot.loading import load_robot


@pytest.fixture(scope="module")
def five_bar():
    return load_robot("five_bar", geometry=False)


def _q(rob):
    return pin.integrate(rob.model, rob.q0, np.full(rob.model.nv, 0.01))


def test_plans_are_the_robots_and_built_on_first_use():
    rob = load_robot("five_bar", geometry=False)
    assert plans_of(rob) is rob.plans and isinstance(rob.plans, RobotPlans)
    fresh = load_robot("five_bar", geometry=False)
    assert repr(fresh.plans) == "RobotPlans(nothing built yet)"
    residuals.closure_residual(fresh, fresh.q0)
    assert repr(fresh.plans) == "RobotPlans(loops)"
    tcp = fresh.task.frame
    assert fresh.frame_id(tcp) == residuals.frame_id(fresh, tcp) == fresh.plans.frames[tcp]
    assert fresh.plans is not rob.plans and fresh.plans.loops is not rob.plans.loops


def test_unknown_frame_message_is_unchanged(five_bar):
    with pytest.raises(UnknownNameError, match="frame 'nowhere'"):
        five_bar.frame_id("nowhere")
    with pytest.raises(UnknownNameError, match="frame 'nowhere'"):
        residuals.frame_id(five_bar, "nowhere")


def test_threads_share_one_plan_each_with_its_own_data(monkeypatch):
    rob = load_robot("five_bar", geometry=False)
    built, real = [], residuals._Loops

    def counting(robot):
        built.append(robot)
        return real(robot)

    monkeypatch.setattr(residuals, "_Loops", counting)
    barrier, out, datas = threading.Barrier(6), [], []
    q = _q(rob)

    def work():
        barrier.wait()
        out.append(residuals.closure_jacobian(rob, q))
        datas.append(rob.plans.data(rob.model))
        assert rob.plans.data(rob.model) is datas[-1]  # one per thread, reused

    threads = [threading.Thread(target=work) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(built) == 1 and len(out) == 6
    assert len({id(d) for d in datas}) == 6
    for J in out[1:]:
        np.testing.assert_array_equal(J, out[0])


def test_pickled_robot_carries_empty_plans_and_rebuilds_them(five_bar):
    q = _q(five_bar)
    r = residuals.closure_residual(five_bar, q)
    J = residuals.closure_jacobian(five_bar, q)
    assert five_bar.plans.loops is not None
    copy = pickle.loads(pickle.dumps(five_bar))
    assert isinstance(copy.plans, RobotPlans) and copy.plans.loops is None
    np.testing.assert_array_equal(residuals.closure_residual(copy, q), r)
    np.testing.assert_array_equal(residuals.closure_jacobian(copy, q), J)
    target = residuals.task_residual(five_bar, q, np.zeros(len(five_bar.task.dofs))) + 0.01
    a, b = solve_ik(five_bar, target, q0=q), solve_ik(copy, target, q0=q)
    np.testing.assert_array_equal(a.q, b.q)  # the same iterates, bit for bit
    assert pickle.loads(pickle.dumps(RobotPlans())).loops is None


def _duck(rob, loops=None):
    return types.SimpleNamespace(
        model=rob.model,
        loops=rob.loops if loops is None else loops,
        name=rob.name,
        task=rob.task,
        actuated=rob.actuated,
        q0=rob.q0,
    )


def test_duck_typed_robots_get_plans_by_model(five_bar):
    duck = _duck(five_bar)
    assert plans_of(duck) is model_plans(five_bar.model) is plans_of(_duck(five_bar))
    assert plans_of(duck) is not five_bar.plans
    q = _q(five_bar)
    np.testing.assert_array_equal(
        residuals.closure_jacobian(duck, q), residuals.closure_jacobian(five_bar, q)
    )
    assert residuals.closure_size(_duck(five_bar, loops=())) == 0  # loops changed: rebuilt
    assert residuals.closure_size(duck) == five_bar.plans.loops.plan.n_rows
    # a robot-like object whose plans are someone else's (a Layout's) falls back too
    other = types.SimpleNamespace(model=five_bar.model, loops=five_bar.loops, plans=object())
    assert plans_of(other) is model_plans(five_bar.model)


def test_plans_kept_by_model_go_with_the_model():
    model = pin.buildSampleModelManipulator()
    duck = types.SimpleNamespace(model=model, loops=())
    residuals.closure_residual(duck, pin.neutral(model))
    assert residuals.scratch_data(model) is plans_of(duck).data(model)
    ref = weakref.ref(model)
    del duck, model
    gc.collect()
    assert ref() is None  # the plans kept for it do not keep it alive
