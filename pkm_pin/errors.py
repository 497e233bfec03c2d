"""Every error raised by pkm_pin, in one hierarchy.

Every error derives from :class:`PkmPinError`, so ``except PkmPinError`` catches all bad input
and failed computations of the package. Each subclass also derives from the matching built-in
(``KeyError``, ``ValueError``, ``RuntimeError``, ``FileNotFoundError``, ``ImportError``) so
that generic handlers keep working.

=========================== =====================================================================
type                        raised for
=========================== =====================================================================
:class:`UnknownNameError`   a link, joint, frame, robot, material or section name that does not
                            exist (the message lists the valid names)
:class:`SpecError`          a non-physical or inconsistent elastic specification
:class:`UrdfError`          a robot description pinocchio cannot parse, or a wrong ``pkm:``
                            declaration in it
:class:`RobotFileError`     a URDF, SRDF or mesh file that does not exist
:class:`OptionError`        a numerical option or argument out of range (mass model, solver,
                            mode count, grid step, ``q`` of the wrong size, a wrench, ...)
:class:`UnidentifiableError` (an OptionError) parameters a fit cannot tell apart
:class:`GeometryError`      geometry the model cannot use (zero-length beam, zero axis)
:class:`KinematicsError`    an IKP / loop closure that did not converge (gives the residual)
:class:`MechanismError`     a structure that is a mechanism where a stiff one was required
:class:`SweepError`         rows of a workspace map lost for good (workers died on every retry)
:class:`ViewerError`        the meshcat viewer could not start or was used wrongly
:class:`MissingDependency`  an optional dependency is not installed (names the extra)
=========================== =====================================================================
"""

from __future__ import annotations

from collections.abc import Iterable


class PkmPinError(Exception):
    """Base class of every error raised by pkm_pin."""


class UnknownNameError(PkmPinError, KeyError):
    """A link, joint, frame, robot, material or section name that does not exist.

    Args:
        kind: What was looked up ("link", "joint", "frame", "robot", ...).
        name: The name that was asked for.
        valid: The names that would have been accepted (listed in the message).
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str]):
        self.kind = kind
        self.name = name
        self.valid = sorted(str(v) for v in valid)
        shown = ", ".join(self.valid[:100]) + (" ..." if len(self.valid) > 100 else "")
        super().__init__(f"unknown {kind} {name!r}; valid {kind} names: {shown}")

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]


class SpecError(PkmPinError, ValueError):
    """A non-physical or inconsistent elastic specification (negative E, zero thickness, ...)."""


class UrdfError(PkmPinError, ValueError):
    """A robot description that cannot be used: pinocchio cannot parse it, or one of its
    ``urn:pkm_pin`` declarations (loop joints, actuation, task, poses) is wrong."""


class RobotFileError(PkmPinError, FileNotFoundError):
    """A robot description file (URDF, SRDF or mesh) that does not exist."""


class OptionError(PkmPinError, ValueError):
    """A numerical option or argument out of range: an unknown mass model, condensation or
    solver, a mode count < 1, a grid step <= 0, a configuration of the wrong size, ...

    Attributes:
        argument: the keyword argument of the library call the error is about (``"vary"``,
            ``"subject_to"``), or None; the message then starts with it, and the command
            line shows the matching option instead (``--vary``, ``--subject-to``).
        detail: the message without the argument's name.
    """

    def __init__(self, message: str = "", *, argument: str | None = None):
        super().__init__(message if argument is None else f"{argument} {message}")
        self.argument, self.detail = argument, message


class UnidentifiableError(OptionError):
    """Parameters of a fit whose effects cannot be told apart (rank-deficient Jacobian).

    Attributes:
        parameters: the parameters of the ``combination``.
        combination: (n,) the change of the scaled parameters ``p / p0`` that changes no
            residual.
    """

    def __init__(self, message: str, parameters: tuple, combination):
        super().__init__(message)
        self.parameters, self.combination = parameters, combination


class GeometryError(PkmPinError, ValueError):
    """Geometry the model cannot use: a zero-length beam, a degenerate joint axis, ..."""


class KinematicsError(PkmPinError, RuntimeError):
    """Inverse kinematics or loop closure that did not converge (the message gives the residual)."""


class MechanismError(PkmPinError, RuntimeError):
    """A structure that is a mechanism where a stiff one was required (singular K).

    Attributes:
        shapes: (n_dof, k) array of the mechanism (zero-stiffness) modes, when known.
    """

    def __init__(self, message: str, shapes=None):
        super().__init__(message)
        self.shapes = shapes


class SweepError(PkmPinError, RuntimeError):
    """Rows of a map lost for good: their worker processes died on every retry.

    Attributes:
        rows: indices of the rows lost (rows along the map's last swept axis, C order).
        partial_map: the :class:`~pkm_pin.sweep.workspace.FrequencyMap` of the rows done.
    """

    def __init__(self, message: str, rows, partial_map):
        super().__init__(message)
        self.rows, self.partial_map = list(rows), partial_map


class ViewerError(PkmPinError, RuntimeError):
    """The meshcat viewer could not start, stopped, or was asked for what it does not have."""


class MissingDependency(PkmPinError, ImportError):
    """An optional dependency is not installed.

    Args:
        package: The module that could not be imported (``"matplotlib"``).
        extra: The pkm_pin extra that installs it (``"plot"``).
        purpose: What needs it (``"plots"``).
    """

    def __init__(self, package: str, extra: str, purpose: str):
        self.package, self.extra = package, extra
        super().__init__(
            f'{purpose} need(s) {package}, an optional dependency: pip install "pkm_pin[{extra}]"'
        )


def require(module: str, extra: str, purpose: str):
    """Import an optional dependency, or raise :class:`MissingDependency` naming the extra.

    Args:
        module: Dotted module name (``"matplotlib.pyplot"``).
        extra: The pkm_pin extra that installs it.
        purpose: What needs it, for the message.

    Returns:
        The imported module.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependency(module.split(".")[0], extra, purpose) from exc
