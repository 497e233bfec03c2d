"""Sections from TOML inline tables: the shape names and :func:`section_from_dict`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.sections.base import Section
from pkm_pin.spec.sections.rectangular import Rectangle, RectTube
from pkm_pin.spec.sections.round import Circle, Tube

__all__ = ["SHAPES", "section_from_dict"]


#: TOML shape name -> section class.
SHAPES: dict[str, type[Section]] = {c.shape: c for c in (Circle, Tube, Rectangle, RectTube)}


def section_from_dict(d: Mapping[str, object]) -> Section:
    """Build a section from a TOML inline table such as
    ``{ shape = "tube", outer_diameter = 0.06, thickness = 0.004 }`` (lengths in m).

    Shapes and keys: ``circle`` (diameter), ``tube`` (outer_diameter, thickness),
    ``rectangle`` (width, height), ``rect_tube`` (width, height, thickness).

    Raises:
        UnknownNameError: For an unknown ``shape`` (kind "section shape").
        SpecError: For a missing ``shape``, missing or extra keys (named), or a bad value.
    """
    if not isinstance(d, Mapping):
        raise SpecError(f"a section must be a table {{shape = ..., ...}}, got {d!r}")
    if "shape" not in d:
        raise SpecError(
            f"section table {dict(d)!r} misses the key 'shape' (one of {', '.join(SHAPES)})"
        )
    shape = d["shape"]
    if shape not in SHAPES:
        raise UnknownNameError("section shape", str(shape), SHAPES)
    cls = SHAPES[shape]
    names = [f.name for f in fields(cls)]
    given = set(d) - {"shape"}
    missing = [n for n in names if n not in given]
    extra = sorted(given - set(names))
    if missing or extra:
        parts = []
        if missing:
            parts.append(f"missing key(s) {', '.join(missing)}")
        if extra:
            parts.append(f"unknown key(s) {', '.join(extra)}")
        raise SpecError(
            f"{shape} section: {'; '.join(parts)}; a {shape} takes shape, {', '.join(names)}"
        )
    return cls(**{n: d[n] for n in names})
