"""Scratch ``pin.Data`` (pkm_pin.scratch): one per owner and thread, reused, never shared.

The layout's plans hand out their Data through :class:`~pkm_pin.scratch.ScratchData`; the
kinematics keep their own, so that a model built after an IK solve leaves the IK's Data (and
the pose it holds) alone, and an IK solve leaves the layout's."""

from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin

import pkm_pin as pp
from pkm_pin.kinematics.residuals import scratch_data
from pkm_pin.scratch import ScratchData


def _in_thread(fn):
    out = []
    t = threading.Thread(target=lambda: out.append(fn()))
    t.start()
    t.join()
    return out[0]


def test_one_data_per_thread_reused_and_replaced_with_the_model():
    model, other = pin.buildSampleModelManipulator(), pin.buildSampleModelHumanoidRandom()
    scratch = ScratchData()
    data = scratch.get(model)
    assert scratch.get(model) is data
    assert _in_thread(lambda: scratch.get(model)) is not data
    assert scratch.get(model) is data  # the other thread's Data did not replace this one
    assert ScratchData().get(model) is not data  # another owner
    replaced = scratch.get(other)
    assert replaced is not data and len(replaced.oMi) == other.njoints


def test_layout_plans_data_is_per_thread_and_not_the_kinematics_one():
    robot = pp.load_robot("five_bar")
    layout = pp.build_layout(robot, pp.resolve_spec(robot))
    data = layout.plans.data(robot.model)
    assert layout.plans.data(robot.model) is data
    assert _in_thread(lambda: layout.plans.data(robot.model)) is not data
    assert data is not scratch_data(robot.model)


def _placements(data):
    return [np.array(M.homogeneous) for M in data.oMi]


def _same(data, held):
    for M, before in zip(data.oMi, held):
        np.testing.assert_array_equal(M.homogeneous, before)


def test_the_elastic_layer_and_the_ik_do_not_overwrite_each_others_data():
    """The elastic placement runs on the layout's Data, the IK on the kinematics' (the
    closure check of ``build_model`` is a kinematics call: it evaluates on the kinematics'
    Data, hence ``check_closure=False`` here)."""
    robot = pp.load_robot("five_bar")
    layout = pp.build_layout(robot, pp.resolve_spec(robot))
    qa, qb = list(robot.poses.values())[:2]
    pp.solve_ik(robot, None, q0=qa)
    ik = scratch_data(robot.model)
    held = _placements(ik)
    pp.build_model(layout, qb, check_closure=False)
    assert scratch_data(robot.model) is ik
    _same(ik, held)
    elastic = layout.plans.data(robot.model)
    held = _placements(elastic)
    pp.solve_ik(robot, None, q0=qb)
    _same(elastic, held)
