"""Small linear algebra of the generator: rotations, the planar elbow, URDF angles and
exact number writing (``repr`` of cleaned floats)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

PI = math.pi


def Rx(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about x by ``a`` (rad)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about y by ``a`` (rad)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about z by ``a`` (rad); exact for multiples of 90 degrees (no
    6e-17 round-off)."""
    k = a / (PI / 2)
    if abs(k - round(k)) < 1e-15:
        c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][int(round(k)) % 4]
    else:
        c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], float)


def elbow(A, La: float, T, Lb: float, side: float | None = None) -> np.ndarray:
    """Planar elbow point E with |E - A| = La and |T - E| = Lb.

    Args:
        A, T: (2,) end points (m), e.g. (r, z) in a leg plane.
        La, Lb: Link lengths A-E and E-T (m).
        side: +1 or -1: the solution on the left or right of A -> T; None: the one with the
            larger first coordinate (the one farther out).

    Returns:
        E (2,) (m).

    Raises:
        ValueError: |T - A| out of reach of the two links.
    """
    D = float(np.linalg.norm(T - A))
    if not abs(La - Lb) < D < La + Lb:
        raise ValueError(f"unreachable: |T - A| = {D:.4f} with links {La}, {Lb}")
    u = (T - A) / D
    x = (La**2 - Lb**2 + D**2) / (2 * D)
    h = math.sqrt(La**2 - x**2)
    cands = [A + x * u + sg * h * np.array([-u[1], u[0]]) for sg in (1.0, -1.0)]
    if side is not None:
        return cands[0 if side > 0 else 1]
    return max(cands, key=lambda E: E[0])


def rpy_of(R) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (rad) of R (R = Rz(yaw) Ry(pitch) Rx(roll)); zeros cleaned."""
    rpy = np.asarray(pin.rpy.matrixToRpy(np.asarray(R, float)), float)
    assert np.allclose(pin.rpy.rpyToMatrix(rpy), R, atol=1e-14)
    return tuple(0.0 if abs(v) < 1e-15 else float(v) for v in rpy)


def xyz_euler(R) -> tuple[float, float, float]:
    """Angles (a, b, c) (rad) with R = Rx(a) Ry(b) Rz(c)."""
    b = math.asin(max(-1.0, min(1.0, R[0, 2])))
    a = math.atan2(-R[1, 2], R[2, 2])
    c = math.atan2(-R[0, 1], R[0, 0])
    assert np.allclose(Rx(a) @ Ry(b) @ Rz(c), R, atol=1e-12)
    return a, b, c


def clean(v) -> tuple[float, ...]:
    """Tuple of floats with |x| < 1e-15 set to 0 (written with repr: exact round trip)."""
    return tuple(0.0 if abs(float(x)) < 1e-15 else float(x) for x in np.ravel(v))


def fmt(v) -> str:
    """Space-separated ``repr`` of the cleaned values of ``v`` (a URDF vector attribute)."""
    return " ".join(repr(x) for x in clean(v))
