"""Where the compliance lives: strain and kinetic energy per link, joint and loop joint.

A solution expanded to the raw DOFs ``x = T T_s y`` (modes: the M-normalised shapes; statics:
the deflection) splits its energies over groups of raw DOFs: each body's nodal arrays, each
non-locked joint's (tree or loop) coordinates. The raw matrices are block-diagonal over these
groups (a beam couples the nodes of its own link, a spring its joint's coordinates, a mass dyad
one node), so

    U_g = 1/2 x_g^T K_raw,g x_g,     T_g = 1/2 x_g^T M_raw,g x_g     (J per unit amplitude)

add up to the totals ``1/2 x^T K x`` and ``1/2 x^T M x`` exactly. A mode's strain energy is
``w^2 / 2`` and its kinetic energy (amplitude of the velocity) ``1/2``; shares are the parts
over the totals. Rigid bodies carry no strain energy, the clamped ground none at all; locked
joints have no coordinates: their stiffness is infinite and stores nothing.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pkm_pin.analysis.modal import Modes, compute_modes
from pkm_pin.analysis.modal_quantities import group_names
from pkm_pin.analysis.statics import Deflection
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.elastic.derivatives import resolved_joint
from pkm_pin.elastic.layout import build_layout
from pkm_pin.elastic.model import build_model, layout_loops
from pkm_pin.elastic.model_options import ModelOptions, resolve_model_options
from pkm_pin.errors import OptionError, SpecError
from pkm_pin.output.figures import pyplot, save

#: shares below this are left out of the JSON and the plot
SHARE_FLOOR = 1e-9
#: groups drawn per case in the bar plot (the rest summed as "other")
PLOT_GROUPS = 8


@dataclass(frozen=True)
class EnergyShares:
    """Energy shares of a set of cases (modes or load cases).

    Attributes:
        groups: body names, then ``joint <name>`` per non-locked joint.
        kinds: per group ``flexible link``, ``rigid body``, ``ground``, ``joint`` or
            ``loop joint``.
        cases: a label per case (``mode 1``, ``load case``).
        strain: (n_cases, n_groups) strain energy shares (each row sums to 1; zeros without
            strain).
        strain_energy: (n_cases,) total strain energy (J; modes: per unit modal amplitude).
        kinetic: (n_cases, n_groups) kinetic energy shares of modes, or None (statics).
        frequencies_hz: (n_cases,) for modes, else None.
    """

    groups: tuple
    kinds: tuple
    cases: tuple
    strain: np.ndarray
    strain_energy: np.ndarray
    kinetic: np.ndarray | None = None
    frequencies_hz: np.ndarray | None = None

    def to_dict(self) -> dict:
        """JSON-ready: per case the non-negligible shares, largest first, and the kinds."""
        rows = []
        for i, case in enumerate(self.cases):
            row = {"case": case, "strain_energy_j": float(self.strain_energy[i])}
            if self.frequencies_hz is not None:
                row["frequency_hz"] = float(self.frequencies_hz[i])
            row["strain"] = _named(self.groups, self.strain[i])
            if self.kinetic is not None:
                row["kinetic"] = _named(self.groups, self.kinetic[i])
            rows.append(row)
        return {"cases": rows, "kinds": dict(zip(self.groups, self.kinds))}

    def dominant(self, energy: str = "strain") -> list[str]:
        """The group with the largest share per case (``strain`` or ``kinetic``)."""
        share = self.strain if energy == "strain" else self.kinetic
        if share is None:
            raise OptionError("a static load case has no kinetic energy")
        return [self.groups[int(i)] for i in np.argmax(share, axis=1)]


def _named(groups, shares) -> dict:
    order = np.argsort(-shares, kind="stable")
    return {groups[j]: float(shares[j]) for j in order if shares[j] > SHARE_FLOOR}


def _groups(layout):
    names, group = group_names(layout)
    kinds = [
        {"flexible": "flexible link", "rigid": "rigid body"}.get(b.kind, b.kind)
        for b in layout.bodies
    ]
    kinds += [
        "loop joint" if c.kind == "loop" else "joint" for c in layout.connections if len(c.theta)
    ]
    return names, kinds, group


def _parts(A, X, group, n_groups) -> np.ndarray:
    """(n_groups, k) halves of ``x_g^T (A x)_g`` of the columns of X (n_raw, k)."""
    parts = np.zeros((n_groups, X.shape[1]))
    np.add.at(parts, group, 0.5 * X * np.asarray(A @ X))
    return parts


def _shares(parts) -> np.ndarray:
    total = parts.sum(axis=0)
    return (parts / np.where(np.abs(total) > 0, total, 1.0)).T


def mode_energy(modes: Modes) -> EnergyShares:
    """Strain and kinetic energy shares of each mode per link, joint and loop joint.

    Args:
        modes: from :func:`~pkm_pin.analysis.modal.compute_modes`.
    """
    model = modes.model
    names, kinds, group = _groups(model.layout)
    Kr, Mr = raw_matrices(model.structure, model.mass)
    X = np.asarray(model.expand(modes.shapes)).reshape(model.layout.n_raw, -1)
    U = _parts(Kr, X, group, len(names))
    T = _parts(Mr, X, group, len(names))
    k = X.shape[1]
    return EnergyShares(
        tuple(names),
        tuple(kinds),
        tuple(f"mode {i + 1}" for i in range(k)),
        _shares(U),
        U.sum(axis=0),
        _shares(T),
        np.asarray(modes.frequencies_hz),
    )


def deflection_energy(deflection: Deflection, label: str = "load case") -> EnergyShares:
    """Strain energy shares of a static deflection per link, joint and loop joint.

    Args:
        deflection: from :func:`~pkm_pin.analysis.statics.static_deflection`.
        label: name of the load case.
    """
    model = deflection.model
    names, kinds, group = _groups(model.layout)
    Kr = raw_matrices(model.structure, model.mass)[0]
    U = _parts(Kr, np.asarray(deflection.x)[:, None], group, len(names))
    return EnergyShares(tuple(names), tuple(kinds), (label,), _shares(U), U.sum(axis=0))


def plot_energy_shares(shares: EnergyShares, path=None, title: str | None = None):
    """Stacked bars of the strain (and kinetic) energy shares per case (needs matplotlib,
    ``pip install 'pkm_pin[plot]'``): the :data:`PLOT_GROUPS` largest groups over all cases,
    the rest as ``other``.

    Returns:
        The matplotlib figure (also written to ``path`` as a PNG when given).
    """
    plt = pyplot("energy share plots")
    panels = [("strain energy", shares.strain)]
    if shares.kinetic is not None:
        panels.append(("kinetic energy", shares.kinetic))
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 3.2 * len(panels)), squeeze=False)
    labels = list(shares.cases)
    if shares.frequencies_hz is not None:
        labels = [f"{c}\n{f:.4g} Hz" for c, f in zip(labels, shares.frequencies_hz)]
    tops = []
    for _, S in panels:
        top = np.argsort(-S.max(axis=0), kind="stable")[:PLOT_GROUPS]
        tops.append([int(j) for j in top if S[:, j].max() > SHARE_FLOOR])
    # one colour per group across the panels: a link is the same colour in both
    union = list(dict.fromkeys(j for top in tops for j in top))
    cmap = plt.get_cmap("tab20" if len(union) > 10 else "tab10")
    colour = {j: cmap(k % cmap.N) for k, j in enumerate(union)}
    x = np.arange(len(labels))
    for ax, (name, S), top in zip(axes[:, 0], panels, tops):
        rest = 1.0 - S[:, top].sum(axis=1) if top else np.ones(len(S))
        bottom = np.zeros(len(S))
        for j in top:
            ax.bar(x, S[:, j], bottom=bottom, color=colour[j], label=shares.groups[j])
            bottom += S[:, j]
        if np.any(rest > SHARE_FLOOR):
            ax.bar(x, np.clip(rest, 0, None), bottom=bottom, color="0.8", label="other")
        crowded = len(labels) > 6  # tilted so that neighbouring labels do not run together
        ax.set_xticks(
            x,
            labels,
            rotation=40 if crowded else 0,
            ha="right" if crowded else "center",
            fontsize=7 if crowded else 9,
        )
        ax.set_ylim(0, 1)
        ax.set_ylabel(f"share of {name}")
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.suptitle(title or "where the energy lives")
    fig.tight_layout()
    return save(fig, path, dpi=120)


#: the three models of :func:`compliance_sources`
SOURCES = ("both", "elastic links, locked joints", "rigid links, elastic joints")


def source_specs(layout) -> dict:
    """The spec of a layout and its two one-source variants (:data:`SOURCES`): every elastic
    joint locked (its mass kept), or every flexible link rigid (its URDF inertia); passive
    joints stay passive (mechanism joints, no compliance)."""
    spec = layout.spec
    locked = spec
    for c in layout.connections:
        if c.stiffness is None:
            continue
        for name in c.joints:
            js = resolved_joint(layout, name)
            locked = locked.replace_joint(
                name, dataclasses.replace(js, state="locked", stiffness=None)
            )
    rigid = spec.replace_defaults(flexible=False)
    for b in layout.bodies:
        if b.kind == "flexible":
            rigid = rigid.replace_link(b.name, flexible=False)
    return dict(zip(SOURCES, (spec, locked, rigid)))


@dataclass(frozen=True)
class ComplianceSources:
    """The modes of one pose with the compliance in the links, in the joints, or both.

    Attributes:
        sources: :data:`SOURCES`.
        frequencies_hz: (3, k) lowest frequencies (Hz) per source, NaN where a source has
            fewer modes (or none: rigid links and no elastic joint leave nothing to deflect).
        energy: per source the :class:`EnergyShares` of its modes, or None.
        notes: per source why it has no modes ("" otherwise).
    """

    sources: tuple
    frequencies_hz: np.ndarray
    energy: tuple
    notes: tuple

    def to_dict(self) -> dict:
        """JSON-ready: per source the frequencies (Hz; None for NaN), energies and note."""
        out = {}
        for i, src in enumerate(self.sources):
            f = [None if np.isnan(v) else float(v) for v in self.frequencies_hz[i]]
            e = self.energy[i]
            out[src] = {
                "frequencies_hz": f,
                "energy": None if e is None else e.to_dict(),
                "note": self.notes[i],
            }
        return out


def compliance_sources(
    layout,
    q=None,
    count: int = 6,
    *,
    model_options: ModelOptions | None = None,
    mass: str | None = None,
    condensation: str | None = None,
) -> ComplianceSources:
    """Side by side at one pose: the spec as given, its elastic joints locked, its flexible
    links rigid (:func:`source_specs`), each with its modes and energy shares.

    Args:
        layout: the layout of the robot and spec.
        q: configuration (default the reference posture).
        count: modes per source.
        model_options: the :class:`~pkm_pin.elastic.model_options.ModelOptions` of every
            source's model; default ``ModelOptions()``.
        mass, condensation: shorthand for ``model_options`` (not with it).
    """
    options = resolve_model_options(model_options, mass=mass, condensation=condensation)
    freqs = np.full((len(SOURCES), count), np.nan)
    energy, notes = [], []
    for i, spec in enumerate(source_specs(layout).values()):
        lay = layout if i == 0 else build_layout(layout.robot, spec, loops=layout_loops(layout))
        try:
            md = compute_modes(build_model(lay, q, options=options), count)
        except SpecError as exc:  # no degrees of freedom or no mass: nothing to compare
            energy.append(None)
            notes.append(str(exc))
            continue
        freqs[i, : md.count] = md.frequencies_hz
        energy.append(mode_energy(md))
        notes.append("")
    freqs.setflags(write=False)
    return ComplianceSources(SOURCES, freqs, tuple(energy), tuple(notes))
