"""The elastic response of a robot with one joint (nv = 1), where pinocchio returns the (6, nv)
joint Jacobian as a (6,) vector.

``tests/data/dynamics/sliding_cantilever.urdf`` has two joints, ``slide`` (prismatic) and
``clamp`` (revolute, locked in the elastic model); fixing one of them in the URDF gives a robot
with the other joint only, and the same bodies. Moving the kept joint, the one-joint robot
answers what the two-joint robot answers with the other joint held still: the same tip
deviation and the same elastic actuator torque, to the round-off of the Newmark solves. And
``pkm-pin dynamics`` runs on the one-revolute cantilever of ``tests/data/cantilever.urdf``.
"""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from tolerances import roundoff

import pkm_pin as pp
from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response
from pkm_pin.kinematics.trajectory import quintic
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Circle

DATA = Path(__file__).parent / "data"
TWO = DATA / "dynamics" / "sliding_cantilever.urdf"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0)
#: the move of the kept joint: stroke (m or rad), motion time, settle, time step (s)
STROKE = {"slide": 0.01, "clamp": 0.05}
T_MOVE, T_SETTLE, DT = 0.05, 0.02, 1e-3


def _one_joint_urdf(tmp_path, fixed: str) -> Path:
    """The sliding cantilever with joint ``fixed`` made a fixed joint (its limit dropped)."""
    text = re.sub(
        rf'<joint name="{fixed}" type="\w+">(.*?)<limit[^>]*/>',
        rf'<joint name="{fixed}" type="fixed">\1',
        TWO.read_text(),
        flags=re.S,
    )
    path = tmp_path / f"without_{fixed}.urdf"
    path.write_text(text)
    return path


def _layout(robot):
    beam = LinkSpec(material=STEEL, section=Circle(0.02), elements=8, mass="material", tip="tip")
    return pp.build_layout(
        robot, ElasticSpec(defaults=LinkSpec(flexible=False), links={"beam": beam})
    )


@pytest.mark.parametrize("kept", ["slide", "clamp"])
def test_a_one_joint_robot_answers_as_the_two_joint_robot_held_still(tmp_path, kept):
    """Tip deviation and the kept joint's elastic torque (rigid + the elastic inertia's
    reaction) equal the two-joint robot's within ``n_steps`` round-offs of ``K_eff`` (the
    Newmark solve: stable, its errors add at most linearly; measured 0 and 3e-16 relative)."""
    other = "clamp" if kept == "slide" else "slide"
    one = pp.load_robot(_one_joint_urdf(tmp_path, other), geometry=False)
    two = pp.load_robot(TWO, geometry=False)
    assert (one.model.nv, two.model.nv) == (1, 2)
    i = two.model.joints[two.model.getJointId(kept)].idx_q
    q1 = np.zeros(2)
    q1[i] = STROKE[kept]
    opt = DynamicsOptions(damping_modes=6, reduction="none")  # the full model's identity
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # dt does not resolve the 6 modes: not the point
        r1 = elastic_response(
            _layout(one),
            quintic(one, [0.0], [STROKE[kept]], T_MOVE, dt=DT, settle=T_SETTLE),
            frame="tip",
            options=opt,
        )
        r2 = elastic_response(
            _layout(two),
            quintic(two, np.zeros(2), q1, T_MOVE, dt=DT, settle=T_SETTLE),
            frame="tip",
            options=opt,
        )
    assert r1.joints == (kept,) and r2.joints == ("slide", "clamp")
    m = pp.build_model(_layout(one), [0.0])
    K, M = pp.linalg.dense(m.K), pp.linalg.dense(m.M)
    tol = r1.t.size * roundoff(K + 4.0 / DT**2 * M)
    assert tol < 1e-6  # a bound that can fail
    peak = np.abs(r2.deviation).max()
    assert peak > 1e-4  # the move bends the beam
    assert np.abs(r1.deviation - r2.deviation).max() <= tol * peak
    tau1, tau2 = r1.elastic_torque[:, 0], r2.elastic_torque[:, r2.joints.index(kept)]
    reaction = tau2 - r2.rigid_torque[:, r2.joints.index(kept)]
    assert np.abs(reaction).max() > 1e-3 * np.abs(tau2).max()  # the elastic part is there
    assert np.abs(tau1 - tau2).max() <= tol * np.abs(tau2).max()
    np.testing.assert_allclose(
        r1.rigid_torque[:, 0], r2.rigid_torque[:, r2.joints.index(kept)], rtol=1e-12, atol=1e-12
    )


def test_dynamics_command_on_the_one_revolute_cantilever(capsys):
    from pkm_pin.cli import main

    args = [
        "dynamics",
        str(DATA / "cantilever.urdf"),
        "--from",
        "0",
        "--to",
        "0.3",
        "--duration",
        "0.05",
        "--settle",
        "0.02",
        "--dt",
        "0.005",
        "--frame",
        "tip_frame",
        "--json",
    ]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["joints"] == ["j1"]
    tau = np.array(out["elastic_torque"])
    assert tau.shape == (out["n_samples"], 1) and np.isfinite(tau).all()
    assert np.abs(tau - np.array(out["rigid_torque"])).max() > 0  # the elastic inertia's part
