"""Checks of a least-squares fit before it runs: its measurements and weights, its bounds, and
whether the measurements can identify its parameters (:mod:`pkm_pin.design.updating`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.errors import OptionError, UnidentifiableError
from pkm_pin.linalg.decisions import shape_signs

__all__ = [
    "Measurements",
    "check_bounds",
    "check_identifiable",
    "check_measurements",
    "check_weights",
]


@dataclass(frozen=True, eq=False)
class Measurements:
    """The checked measurements of a fit.

    Attributes:
        frequencies_hz: (m,) measured frequencies (Hz, finite, > 0).
        modes: (m,) the elastic mode (1-based) each one is.
        deflections: ``[(frame, loads, measured (6,), scale (6,)), ...]``: the measured
            ``[ux uy uz rx ry rz]`` (m, rad; NaN where not measured) under ``loads``, and the
            scale of each component's residual (the norm of that entry's measured
            translations, or rotations).
    """

    frequencies_hz: np.ndarray
    modes: np.ndarray
    deflections: list


def check_measurements(measured_hz, modes, sigma, deflections) -> Measurements:
    """The measurements of a fit, checked: frequencies finite numbers > 0 (Hz), ``sigma``
    None or a finite number > 0, ``modes`` one elastic mode number >= 1 per frequency (default
    ``1 .. m``), each deflection with a measured non-zero component."""
    try:
        meas = np.asarray(measured_hz, float).ravel()
    except (TypeError, ValueError):
        raise OptionError(
            f"measured frequencies must be numbers (Hz), got {measured_hz!r}"
        ) from None
    if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
        raise OptionError(f"sigma must be a finite number > 0, got {sigma!r}")
    if meas.size == 0 or not np.all(np.isfinite(meas)) or np.any(meas <= 0):
        raise OptionError(f"measured frequencies must be finite and > 0 Hz, got {meas.tolist()}")
    modes = np.arange(1, meas.size + 1) if modes is None else np.asarray(modes, int).ravel()
    if modes.size != meas.size or np.any(modes < 1):
        raise OptionError(f"modes must be {meas.size} elastic mode numbers >= 1, got {modes}")
    return Measurements(meas, modes, _deflection_data(deflections))


def _deflection_data(deflections) -> list:
    out = []
    for frame, loads, measured in deflections or ():
        meas = np.asarray(measured, float).reshape(6)
        scale = np.ones(6)
        for part in (slice(0, 3), slice(3, 6)):
            seen = meas[part][np.isfinite(meas[part])]
            scale[part] = np.linalg.norm(seen) if seen.size else 1.0
        if not np.isfinite(meas).any() or np.any(scale == 0):
            raise OptionError(f"deflection at {frame!r}: no measured component, or all zero")
        out.append((frame, loads, meas, scale))
    return out


def check_weights(weights, rows: int) -> np.ndarray:
    """(rows,) weights of the residuals: default 1, else ``rows`` finite numbers > 0."""
    w = np.ones(rows) if weights is None else np.asarray(weights, float).ravel()
    if w.size != rows or np.any(~(w > 0)) or not np.all(np.isfinite(w)):
        raise OptionError(f"weights must be {rows} finite numbers > 0, got {w.tolist()}")
    return w


def check_bounds(bounds, names, p0, factor: float):
    """(lo, hi) arrays of the bounds of a fit, checked: one ``(lo, hi)`` per parameter with
    ``0 <= lo < p0 < hi``; default ``[p0 / factor, p0 * factor]``; a dict by name."""
    wide = [(v / factor, v * factor) for v in p0]
    if isinstance(bounds, dict):
        if set(bounds) - set(names):
            raise OptionError(f"bounds for unknown parameters {sorted(set(bounds) - set(names))}")
        bounds = [bounds.get(n, w) for n, w in zip(names, wide)]
    pairs = wide if bounds is None else list(bounds)
    try:
        lo, hi = (np.array(v, float) for v in zip(*pairs))
    except (TypeError, ValueError):
        raise OptionError(
            f"bounds {pairs} must be one (lo, hi) pair of numbers per parameter"
        ) from None
    if lo.size != p0.size or np.any(lo < 0) or np.any(~(lo < p0)) or np.any(~(p0 < hi)):
        raise OptionError(
            f"bounds {pairs} must be one (lo, hi) per parameter, 0 <= lo < start < hi "
            f"(start {p0.tolist()})"
        )
    return lo, hi


def check_identifiable(Js, names, rank_rtol: float):
    """Singular values of the scaled Jacobian ``Js`` (m, n) of a fit; refuses fewer residuals
    than parameters and a rank-deficient ``Js`` (``s_min <= rank_rtol s_max``), naming the
    parameters of the combination that changes no residual."""
    if Js.shape[0] < Js.shape[1]:
        msg = f"{Js.shape[0]} residuals cannot identify {len(names)} parameters {names}"
        raise UnidentifiableError(msg, tuple(names), np.zeros(len(names)))
    s, V = np.linalg.svd(Js, full_matrices=False)[1:]
    if s[-1] <= rank_rtol * s[0]:
        v = V[-1] * shape_signs(V[-1][None])[0]  # mirror-equal entries: the first decides
        order = np.argsort(-np.round(np.abs(v), 6), kind="stable")  # ties keep the given order
        who = [i for i in order if abs(v[i]) > 0.05]
        combo = " ".join(f"{v[i]:+.3f} d({names[i]})/p0" for i in who)
        raise UnidentifiableError(
            f"parameters {', '.join(names[i] for i in who)} are not identifiable from these "
            f"measurements: the relative change {combo} leaves every residual unchanged "
            f"(singular value ratio {s[-1] / s[0]:.1e} <= {rank_rtol:g}); fix or tie them",
            tuple(names[i] for i in who),
            v,
        )
    return s
