"""The ``--joints`` option of the model commands: the joint model of the embedded defaults.

``--joints locked`` (the default) locks every joint, which gives upper bounds on the
frequencies; ``--joints elastic-from-limits`` makes each revolute joint elastic with the
torsional stiffness estimated from its URDF effort limit (N m -> N m/rad,
:mod:`pkm_pin.spec.joint_stiffness`, docs/modelling.md). It applies to the embedded defaults
only: a robot with a spec of its own (``--spec``, or its shipped TOML) is refused. Also the
stderr note of a command that runs on the embedded defaults (:func:`defaults_note`).
"""

from __future__ import annotations

#: ``pkm_pin.spec.joint_stiffness.JOINT_MODELS`` (kept equal by tests/test_modelling_rules.py),
#: spelled here so that building the parser does not import the spec stack
JOINT_CHOICES = ("locked", "elastic-from-limits")

#: the joint sentence of the default note, ``--joints locked``
LOCKED_NOTE = (
    "all joints locked: locked joints give upper bounds on the frequencies "
    "(--joints elastic-from-limits adds a gearbox compliance estimated from the URDF effort "
    "limits)"
)


def add_joints_option(parser) -> None:
    """Add ``--joints locked|elastic-from-limits`` (default locked) to ``parser``."""
    parser.add_argument(
        "--joints",
        choices=JOINT_CHOICES,
        default="locked",
        help="joints of the embedded defaults: all locked (upper bounds on the frequencies), "
        "or revolute joints elastic with k = a T^b N m/rad from their URDF effort limit T "
        "(N m), fitted to a strain-wave gear catalogue (docs/modelling.md); "
        "not with a spec of the robot's own (default: %(default)s)",
    )


DEFAULT_NOTE = (
    "no --spec given: using the embedded default spec (aluminium tubes sized from the "
    "collision geometry, URDF link masses; {joints})"
)
MESHLESS_NOTE = (
    "no --spec given: using the embedded default spec, its tubes sized from the URDF link "
    "inertias where the meshes are missing (see the warning; {joints})"
)


def defaults_note(args, robot, meshless: bool, same_named) -> str:
    """The stderr note of a command that uses the embedded defaults: why (no ``--spec``, or
    ``--spec embedded``), how the tubes are sized (``meshless``: from the inertias, the meshes
    missing), the joints, and a TOML of the URDF's name that was not read (``same_named``)."""
    sentence = joints_sentence(args, robot)
    if meshless:
        note = MESHLESS_NOTE.format(joints=sentence)
    else:
        note = DEFAULT_NOTE.format(joints=sentence)
    if args.spec is not None:
        return note.replace("no --spec given: using", f"--spec {args.spec}: using")
    if same_named is not None:
        note += f"; {same_named} lies beside the URDF but is not read: --spec {same_named} uses it"
    return note


def joints_sentence(args, robot) -> str:
    """The joint sentence of the embedded defaults' stderr note for ``args.joints`` (what is
    locked says it gives upper bounds; elastic joints say where their stiffness came from)."""
    from pkm_pin.spec.joint_stiffness import limit_stiffness  # loads when a command runs

    if getattr(args, "joints", "locked") == "locked":
        return LOCKED_NOTE
    return limit_stiffness(robot).note()
