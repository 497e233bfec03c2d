"""Checks of a least-squares fit before it runs: its bounds, and whether the measurements can
identify its parameters (:mod:`pkm_pin.design.updating`)."""

from __future__ import annotations

import numpy as np

from pkm_pin.errors import OptionError, UnidentifiableError
from pkm_pin.linalg.decisions import shape_signs

__all__ = ["check_bounds", "check_identifiable"]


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
