"""The ``--orientation`` option of the commands that take a pose (``ik``, ``map``, ``dynamics``):
which convention a pose's rotation values are in. The task's own is roll, pitch, yaw
(``R = Rz Ry Rx``, :mod:`pkm_pin.kinematics.task`); a rotation vector is converted on input
and on output (:func:`~pkm_pin.kinematics.task.to_task_orientation`)."""

from __future__ import annotations

#: ``pkm_pin.kinematics.task.ORIENTATIONS`` (kept equal by tests/test_orientation.py), spelled
#: here so that building the parser imports no numerical stack
ORIENTATION_CHOICES = ("rpy", "rotvec")


def add_orientation(parser, what: str) -> None:
    """Add ``--orientation rpy|rotvec`` (default rpy): the convention of ``what``'s rotations."""
    parser.add_argument(
        "--orientation",
        choices=ORIENTATION_CHOICES,
        default="rpy",
        help=f"convention of the rotation values of {what}: rpy (roll, pitch, yaw in rad, "
        "R = Rz Ry Rx) or rotvec (rotation vector, axis times angle in rad: pin.log3) "
        "(default %(default)s)",
    )
