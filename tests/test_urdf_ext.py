"""Tests of pkm_pin.robot.urdf_ext: the urn:pkm_pin URDF extension (syntax in urdf/README.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from tolerances import EPS, FACTOR

from pkm_pin.errors import PkmPinError, UnknownNameError, UrdfError
from pkm_pin.kinematics.task import Task
from pkm_pin.robot.loops import LoopJoint, add_loop_frames, loop_frame_names
from pkm_pin.robot.urdf_ext import PkmDeclarations, parse_pkm

LOOPS = Path(__file__).resolve().parent / "data" / "loops"
FIVE_BAR = LOOPS / "five_bar.urdf"
FOUR_BAR = LOOPS / "four_bar.urdf"


def _model(path: Path) -> pin.Model:
    return pin.buildModelFromUrdf(str(path))


def _with(tmp_path: Path, extra: str) -> Path:
    """The five-bar with its pkm: block replaced by ``extra``."""
    text = FIVE_BAR.read_text()
    head, _, _ = text.partition("  <pkm:loop_joint")
    path = tmp_path / "fb.urdf"
    path.write_text(head + extra + "\n</robot>\n")
    return path


LOOP = """<pkm:loop_joint name="c_joint" type="{type}">
    <pkm:link_a link="{a}"><origin xyz="0.3 0 0" rpy="0.1 0.2 0.3"/></pkm:link_a>
    <pkm:link_b link="right_distal"><origin xyz="0.3 0 0"/></pkm:link_b>{axes}
  </pkm:loop_joint>"""


def _loop(type="revolute", a="left_distal", axes='<axis xyz="0 0 2"/>'):
    return LOOP.format(type=type, a=a, axes=axes)


def test_five_bar_declarations():
    d = parse_pkm(FIVE_BAR, _model(FIVE_BAR))
    assert isinstance(d, PkmDeclarations)
    (lj,) = d.loops
    assert isinstance(lj, LoopJoint) and lj.name == "c_joint" and lj.type == "revolute"
    assert (lj.link_a, lj.link_b) == ("left_distal", "right_distal")
    # the parsed numbers themselves (rpy 0 0 0: cos 0 = 1, sin 0 = 0 exactly)
    np.testing.assert_array_equal(lj.placement_a.translation, [0.3, 0, 0])
    np.testing.assert_array_equal(
        lj.placement_b.homogeneous, pin.SE3(np.eye(3), np.array([0.3, 0, 0])).homogeneous
    )
    assert lj.axis == (0.0, 0.0, 1.0)
    assert d.actuated == ("left_base", "right_base")
    assert d.task == Task("tcp", ("x", "y"))
    assert list(d.poses) == ["home", "left"]
    home = d.poses["home"]
    np.testing.assert_array_equal(home.q, [2.26, -1.55, 0.88, 1.55])
    np.testing.assert_array_equal(home.task, [0.0, 0.35])
    assert not home.q.flags.writeable and d.poses["left"].task is None


def test_robot_without_extension_is_empty():
    path = FIVE_BAR.parent.parent / "cantilever.urdf"
    d = parse_pkm(path, pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer()))
    assert d.loops == () and d.actuated == () and d.task is None and d.poses == {}


def test_origin_rpy_and_axis_normalised(tmp_path):
    d = parse_pkm(p := _with(tmp_path, _loop()), _model(p))
    R = pin.rpy.rpyToMatrix(0.1, 0.2, 0.3)
    # pin.rpy.rpyToMatrix of the same parsed numbers: bitwise
    np.testing.assert_array_equal(d.loops[0].placement_a.rotation, R)
    assert d.loops[0].axis == (0.0, 0.0, 1.0)


_E = np.eye(6)


@pytest.mark.parametrize(
    "type,axes,expected,H",
    [
        ("prismatic", '<axis xyz="1 0 0"/>', (1.0, 0.0, 0.0), _E[:, [0]]),  # [e; 0]
        ("spherical", "", (1.0, 0.0, 0.0), _E[:, 3:]),  # [0; I]
        ("fixed", "", (1.0, 0.0, 0.0), np.zeros((6, 0))),  # no motion
        (
            "universal",
            '<axis xyz="0 0 3"/><pkm:axis xyz="0 1 0"/>',
            ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
            _E[:, [5, 4]],
        ),  # [0; e1 e2]
    ],
)
def test_every_loop_type_parses(tmp_path, type, axes, expected, H):
    d = parse_pkm(p := _with(tmp_path, _loop(type, axes=axes)), _model(p))
    assert d.loops[0].type == type and d.loops[0].axis == expected
    # accepted by the elastic model too: the joint matrix of the seed's eqs. 1-3
    np.testing.assert_array_equal(d.loops[0].motion_subspace(), H)


@pytest.mark.parametrize(
    "extra,match",
    [
        (_loop("hinge"), "type must be one of"),
        (_loop("universal"), "needs two <axis>"),
        (_loop("universal", axes='<axis xyz="1 0 0"/><axis xyz="2 0 0"/>'), "parallel"),
        (_loop(axes='<axis xyz="0 0 0"/>'), "zero vector"),
        (_loop(axes='<axis xyz="0 1"/>'), "expected 3 numbers"),
        (_loop(axes='<axis xyz="0 a 1"/>'), "expected numbers"),
        (_loop(a="right_distal"), "to itself"),
        (_loop().replace('name="c_joint"', 'name="left_elbow"'), "unique among all joints"),
        (_loop() + _loop(), "unique among all joints"),
        ('<pkm:actuated joints="left_base left_base"/>', "actuated twice"),
        ('<pkm:task frame="tcp" dofs="x q"/>', "task dofs"),
        ('<pkm:task frame="tcp" dofs="x x"/>', "task dofs"),
        ('<pkm:task frame="tcp" dofs=""/>', "task dofs"),
        ('<pkm:task frame="tcp" dofs="x"/><pkm:task frame="tcp" dofs="y"/>', "at most one"),
        ('<pkm:pose name="p" q="1 2 3"/>', "nq = 4"),
        ('<pkm:pose name="p" task="0 0.3"/>', "no <pkm:task>"),
        ('<pkm:task frame="tcp" dofs="x y"/><pkm:pose name="p" task="0.3"/>', "expected 2"),
        ('<pkm:pose name="p"/>', "and/or"),
        ('<pkm:pose name="p" q="1 2 3 4"/><pkm:pose name="p" q="1 2 3 4"/>', "twice"),
    ],
)
def test_bad_declarations_raise_urdf_error(tmp_path, extra, match):
    p = _with(tmp_path, extra)
    with pytest.raises(UrdfError, match=match):
        parse_pkm(p, _model(p))


@pytest.mark.parametrize(
    "extra,kind,valid",
    [
        (_loop(a="left_distl"), "link", "left_distal"),
        ('<pkm:actuated joints="tcp_fix"/>', "actuated joint", "right_elbow"),
        ('<pkm:actuated joints="nope"/>', "actuated joint", "left_base"),
        ('<pkm:task frame="tool" dofs="x"/>', "task frame", "tcp"),
    ],
)
def test_unknown_names_list_valid_names(tmp_path, extra, kind, valid):
    p = _with(tmp_path, extra)
    with pytest.raises(UnknownNameError) as info:
        parse_pkm(p, _model(p))
    assert info.value.kind == kind and valid in info.value.valid and valid in str(info.value)
    if kind == "actuated joint":  # movable URDF joints only
        assert "tcp_fix" not in info.value.valid


def test_task_frame_may_be_a_loop_frame(tmp_path):
    p = _with(tmp_path, _loop() + '<pkm:task frame="c_joint__b" dofs="x y rz"/>')
    assert parse_pkm(p, _model(p)).task.frame == "c_joint__b"


def test_free_flyer_pose_takes_tree_q(tmp_path):
    model = pin.buildModelFromUrdf(str(FOUR_BAR), pin.JointModelFreeFlyer())
    q = parse_pkm(FOUR_BAR, model).poses["home"].q
    assert q.shape == (model.nq,)
    np.testing.assert_array_equal(q[:7], [0, 0, 0, 0, 0, 0, 1])


def test_entities_are_not_resolved(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    doctype = f'<!DOCTYPE robot [<!ENTITY s SYSTEM "{secret.as_uri()}">]>'
    text = FIVE_BAR.read_text().replace(
        '<?xml version="1.0"?>', f'<?xml version="1.0"?>\n{doctype}'
    )
    text = text.replace('<pkm:task frame="tcp"', '<pkm:task frame="&s;"')
    p = tmp_path / "xxe.urdf"
    p.write_text(text)
    with pytest.raises(PkmPinError) as info:
        parse_pkm(p, _model(FIVE_BAR))
    assert "TOPSECRET" not in str(info.value)


def test_add_loop_frames_copies_the_model():
    model = _model(FIVE_BAR)
    loops = parse_pkm(FIVE_BAR, model).loops
    n = model.nframes
    out = add_loop_frames(model, loops)
    assert model.nframes == n and out.nframes == n + 2 and out is not model
    data = out.createData()
    q = np.array([2.0, -1.0, 0.5, 1.0])
    pin.framesForwardKinematics(out, data, q)
    for name, link, M in zip(
        loop_frame_names(loops[0]),
        ("left_distal", "right_distal"),
        (loops[0].placement_a, loops[0].placement_b),
    ):
        f = out.frames[out.getFrameId(name)]
        assert f.type == pin.FrameType.OP_FRAME and out.frames[f.parentFrame].name == link
        expected = data.oMf[out.getFrameId(link, pin.FrameType.BODY)] * M
        # the same three placements composed in another order: a few roundings of unit
        # rotations and lever arms (<= 1 m)
        np.testing.assert_allclose(
            data.oMf[out.getFrameId(name)].homogeneous,
            expected.homogeneous,
            rtol=0,
            atol=FACTOR * EPS,
        )
    with pytest.raises(UrdfError, match="already exists"):
        add_loop_frames(out, loops)
    with pytest.raises(UnknownNameError):
        add_loop_frames(model, [LoopJoint("x", "left_distal", "nowhere")])
