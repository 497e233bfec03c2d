"""The name table of example-robot-data: robot name -> URDF, SRDF, reference posture, base.

Transcribed from the table of example-robot-data's upstream Python loader
(``python/example_robot_data/robots_loader.py``, which the data-only wheel lacks), for every
robot whose URDF the installed data (6.0) ships. Paths are relative to
:func:`pkm_pin.robot.registry.robots_dir`. A reference posture is only read with an SRDF (as
upstream); without one ``Robot.q0`` is the neutral configuration.

Deliberate differences from upstream: ``ur3`` loads the UR3 (upstream loads the UR5), and the
SO-100/SO-101 arms keep a fixed base (upstream gives them a free flyer). Upstream robots that
are not a URDF of the data are absent: ``cassie`` (SDF only) and ``talos_legs`` (a model cut
out of ``talos`` in Python). URDFs shipped without an upstream name load by path.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ERD_ROBOTS", "RobotEntry"]


@dataclass(frozen=True)
class RobotEntry:
    """One robot of example-robot-data.

    Attributes:
        urdf: URDF path relative to :func:`~pkm_pin.robot.registry.robots_dir`.
        srdf: SRDF path relative to :func:`~pkm_pin.robot.registry.robots_dir` (reference
            postures), or None.
        ref_posture: Name of the SRDF ``group_state`` used as ``Robot.q0``, or None (neutral).
        free_flyer: True if the root link floats (a ``JointModelFreeFlyer`` root joint).
    """

    urdf: str
    srdf: str | None = None
    ref_posture: str | None = None
    free_flyer: bool = False


def _d(
    folder: str,
    urdf: str,
    srdf: str | None = None,
    ref: str | None = None,
    free_flyer: bool = False,
) -> RobotEntry:
    return RobotEntry(f"{folder}/{urdf}", srdf and f"{folder}/{srdf}", ref, free_flyer)


def _free(folder: str, urdf: str, srdf: str | None = None, ref: str | None = None) -> RobotEntry:
    """A floating robot (free-flyer root joint)."""
    return _d(folder, urdf, srdf, ref, True)


_UR, _TALOS, _TS, _TIAGO = "ur_description", "talos_data", "srdf/talos.srdf", "tiago_description"
_PANDA, _PS, _DP = "panda_description", "srdf/panda.srdf", "double_pendulum_description"
_ALEX, _ALLEGRO, _B1, _SOLO = (
    "alex_description",
    "allegro_hand_description",
    "b1_description",
    "solo_description",
)
_ANYB, _ICUB, _SH = "anymal_b_simple_description", "icub_description", "simple_humanoid_description"
_HALF = "half_sitting"

#: Names as in example-robot-data's python loader (except ``ur3``, which loads the UR3 here).
ERD_ROBOTS: dict[str, RobotEntry] = {
    # ---------------------------------------------------------------- fixed-base arms
    "ur3": _d(_UR, "urdf/ur3_robot.urdf"),
    "ur3_gripper": _d(_UR, "urdf/ur3_gripper.urdf", "srdf/ur3_gripper.srdf"),
    "ur3_limited": _d(_UR, "urdf/ur3_joint_limited_robot.urdf"),
    "ur5": _d(_UR, "urdf/ur5_robot.urdf", "srdf/ur5.srdf"),
    "ur5_gripper": _d(_UR, "urdf/ur5_gripper.urdf", "srdf/ur5_gripper.srdf"),
    "ur5_limited": _d(
        _UR, "urdf/ur5_joint_limited_robot.urdf", "srdf/ur5_joint_limited_robot.srdf"
    ),
    "ur10": _d(_UR, "urdf/ur10_robot.urdf"),
    "ur10_limited": _d(_UR, "urdf/ur10_joint_limited_robot.urdf"),
    "panda": _d(_PANDA, "urdf/panda.urdf", _PS, "default"),
    "panda_collision": _d(_PANDA, "urdf/panda_collision.urdf", _PS, "default"),
    "kinova": _d("kinova_description", "robots/kinova.urdf", "srdf/kinova.srdf", "arm_up"),
    "z1": _d("z1_description", "urdf/z1.urdf", "srdf/z1.srdf", "arm_up"),
    "xarm7": _d("xarm_description", "urdf/xarm7.urdf", "srdf/xarm7.srdf", "home"),
    "so100": _d("so_arm_description", "urdf/so100.urdf"),
    "so101": _d("so_arm_description", "urdf/so101.urdf"),
    "baxter": _d(
        "baxter_description", "urdf/baxter.urdf", "srdf/baxter_manipulation.srdf", "neutral"
    ),
    "talos_arm": _d(_TALOS, "robots/talos_left_arm.urdf", _TS, _HALF),
    "tiago": _d(_TIAGO, "robots/tiago.urdf"),
    "tiago_no_hand": _d(_TIAGO, "robots/tiago_no_hand.urdf"),
    "tiago_dual": _d(_TIAGO, "robots/tiago_dual.urdf"),
    "tiago_pro": _d("tiago_pro_description", "robots/tiago_pro.urdf"),
    "finger_edu": _d(
        "finger_edu_description", "robots/finger_edu.urdf", "srdf/finger_edu.srdf", "hanging"
    ),
    "asr_twodof": _d("asr_twodof_description", "urdf/TwoDofs.urdf"),
    "double_pendulum": _d(_DP, "urdf/double_pendulum.urdf"),
    "double_pendulum_continuous": _d(_DP, "urdf/double_pendulum_continuous.urdf"),
    "double_pendulum_simple": _d(_DP, "urdf/double_pendulum_simple.urdf"),
    "alex_nub_hands": _d(_ALEX, "urdf/alex_nub_hands.urdf", "srdf/alex_nub_hands.srdf", "default"),
    "alex_psyonic_hands": _d(
        _ALEX, "urdf/alex_psyonic_hands.urdf", "srdf/alex_psyonic_hands.srdf", "default"
    ),
    "alex_sake_hands": _d(
        _ALEX, "urdf/alex_sake_hands.urdf", "srdf/alex_sake_hands.srdf", "default"
    ),
    "allegro_left_hand": _d(_ALLEGRO, "urdf/allegro_left_hand.urdf"),
    "allegro_right_hand": _d(_ALLEGRO, "urdf/allegro_right_hand.urdf"),
    # ---------------------------------------------------------------- humanoids
    "talos": _free(_TALOS, "robots/talos_reduced.urdf", _TS, _HALF),
    "talos_box": _free(_TALOS, "robots/talos_reduced_box.urdf", _TS, _HALF),
    "talos_full": _free(_TALOS, "robots/talos_full_v2.urdf", _TS, _HALF),
    "talos_full_box": _free(_TALOS, "robots/talos_full_v2_box.urdf", _TS, _HALF),
    "icub": _free(_ICUB, "robots/icub.urdf", "srdf/icub.srdf", _HALF),
    "icub_reduced": _free(_ICUB, "robots/icub_reduced.urdf", "srdf/icub.srdf", _HALF),
    "romeo": _free("romeo_description", "urdf/romeo.urdf"),
    "g1": _free("g1_description", "urdf/g1_29dof_rev_1_0.urdf"),
    "g1_with_hands": _free("g1_description", "urdf/g1_29dof_with_hand_rev_1_0.urdf"),
    "human": _free("human_description", "robots/human.urdf"),
    "simple_humanoid": _free(_SH, "urdf/simple_humanoid.urdf", "srdf/simple_humanoid.srdf", _HALF),
    "simple_humanoid_classical": _free(
        _SH, "urdf/simple_humanoid_classical.urdf", "srdf/simple_humanoid_classical.srdf", _HALF
    ),
    "alexander": _free(
        "alexander_description",
        "urdf/alexander_v1.lowerBodyOnly.urdf",
        "srdf/alexander.srdf",
        "default",
    ),
    "bolt": _free("bolt_description", "robots/bolt.urdf", "srdf/bolt.srdf", "standing"),
    # ---------------------------------------------------------------- legged and mobile
    "solo8": _free(_SOLO, "robots/solo.urdf", "srdf/solo.srdf", "standing"),
    "solo12": _free(_SOLO, "robots/solo12.urdf", "srdf/solo.srdf", "standing"),
    "anymal": _free(_ANYB, "robots/anymal.urdf", "srdf/anymal.srdf", "standing"),
    "anymal_kinova": _free(
        _ANYB, "robots/anymal-kinova.urdf", "srdf/anymal-kinova.srdf", "standing_with_arm_up"
    ),
    "anymal_c": _free(
        "anymal_c_simple_description", "urdf/anymal.urdf", "srdf/anymal.srdf", "standing"
    ),
    "a1": _free("a1_description", "urdf/a1.urdf", "srdf/a1.srdf", "standing"),
    "b1": _free(_B1, "urdf/b1.urdf", "srdf/b1.srdf", "standing"),
    "b1_z1": _free(_B1, "urdf/b1-z1.urdf", "srdf/b1-z1.srdf", "standing_with_arm_home"),
    "go1": _free("go1_description", "urdf/go1.urdf", "srdf/go1.srdf", "standing"),
    "go2": _free("go2_description", "urdf/go2.urdf", "srdf/go2.srdf", "standing"),
    "hyq": _free("hyq_description", "robots/hyq_no_sensors.urdf", "srdf/hyq.srdf", "standing"),
    "laikago": _free("laikago_description", "urdf/laikago.urdf"),
    "quadruped": _free("quadruped_description", "urdf/quadruped.urdf"),
    "centauro": _free(
        "centauro_description", "urdf/centauro.urdf", "srdf/centauro.srdf", "homing_balanced"
    ),
    "pr2": _free("pr2_description", "urdf/pr2.urdf", "srdf/pr2.srdf", "tuck_left_arm"),
    # ---------------------------------------------------------------- aerial
    "hector": _free("hector_description", "robots/quadrotor_base.urdf"),
    "iris": _free("iris_description", "robots/iris_simple.urdf"),
    "borinot": _free(
        "borinot_description",
        "urdf/borinot_flying_arm_2.urdf",
        "srdf/borinot_flying_arm_2.srdf",
        "home",
    ),
    "hextilt": _free(
        "hextilt_description",
        "urdf/hextilt_flying_arm_5.urdf",
        "srdf/hextilt_flying_arm_5.srdf",
        "home",
    ),
}
