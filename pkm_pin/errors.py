"""Errors raised by pkm_pin.

Every error derives from :class:`PkmPinError`, so ``except PkmPinError`` catches all bad input
and failed computations of the package. Each subclass also derives from the matching built-in
(``KeyError``, ``ValueError``, ``RuntimeError``) so that generic handlers keep working.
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
        shown = ", ".join(self.valid[:60]) + (" ..." if len(self.valid) > 60 else "")
        super().__init__(f"unknown {kind} {name!r}; valid {kind} names: {shown}")

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]


class SpecError(PkmPinError, ValueError):
    """A non-physical or inconsistent elastic specification (negative E, zero thickness, ...)."""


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
