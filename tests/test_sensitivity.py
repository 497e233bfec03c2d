"""Analytic design sensitivities (issue 13) against outside truth.

* Central finite differences: every parameter is set in the spec to ``p +/- h`` and the whole
  model rebuilt (layout, model, modes, compliance); three step levels ``h, h/2, h/4`` with
  ``h = 2 %`` of p, Richardson-extrapolated twice (:func:`central_fd`). Each entry is checked
  against the difference's own error bound, from the problem: its truncation (estimated by the
  h^4 level's distance to the h^6 result) plus the round-off of the values differenced,
  amplified by ``6.6 / h``. The round-off of a value is bounded by ``10 eps cond``
  (tests/tolerances.py): :func:`~tolerances.w2_roundoff` for a frequency, ``roundoff(K)``
  for a deflection or a compliance. A parameter that barely moves the result (the forearm's G: 6 %
  of the gravity sag) therefore gets a looser bound than one that moves it (a diameter). The
  analytic derivative's own round-off is the values' round-off divided by p, ``h / 6.6 ~ 3e-3``
  of the difference's: inside the bound.
* Closed forms: an Euler-Bernoulli cantilever's bending frequencies scale exactly as
  ``sqrt(E I / (rho A))`` (continuum and finite elements alike), so for a tube
  ``df/dD = f (D + d) / (D^2 + d^2)`` (``d = D - 2 t``, t held) and 0 for the axial and
  torsion modes (``sqrt(E/rho)``, ``sqrt(G J / (rho Ip)) = sqrt(G/rho)``); a square w x w
  section has two equal bending frequencies per order, whose derivatives w.r.t. the width are
  ``f / w`` (the plane bending with ``Iz = h w^3 / 12``) and 0 (``Iy = w h^3 / 12``). The
  analytic derivative ``(phi^T dK phi - lambda phi^T dM phi) / (8 pi^2 f)`` then differs from
  them by round-off only: each of its two forms is off by at most the eigenvalue's relative
  round-off (:func:`~tolerances.w2_roundoff`; the forms ``dK = K_b d ln I`` and
  ``dM = M d ln A`` of one family of modes see no first-order error of the shapes).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
import pytest
from tolerances import roundoff, w2_roundoff
from ur5_frame import steel_frame_spec

import pkm_pin as pp
from pkm_pin.analysis.modal import compute_modes
from pkm_pin.analysis.statics import cartesian_compliance, static_deflection
from pkm_pin.cli import main
from pkm_pin.design.sensitivity import (
    compliance_sensitivity,
    deflection_sensitivity,
    frequency_sensitivity,
)
from pkm_pin.elastic.derivatives import parameter_paths, resolved_joint
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.params import parameter_value, parse_path, with_parameter
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.spec.sections import Rectangle, Tube
from pkm_pin.spec.toml_io import dump_spec, load_spec, spec_from_toml_string, spec_to_toml_string

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).parent / "data"
Q_UR5 = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
UR5_PARAMS = [
    "links.upper_arm_link.section.outer_diameter",
    "links.forearm_link.section.thickness",
    "defaults.section.outer_diameter",
    "defaults.material.E",
    "links.forearm_link.material.G",
    "links.shoulder_link.material.rho",
    "joints.elbow_joint.stiffness",
    "joints.elbow_joint.mass",
    "masses.0.mass",
]
PKM_PARAMS = [
    "links.leg1_proximal.section.outer_diameter",
    "links.leg2_distal.section.thickness",
    "links.leg1_coupler_top.section.thickness",
    "defaults.section.outer_diameter",
    "links.leg3_proximal.material.E",
    "defaults.material.rho",
    "joints.leg2_elbow.stiffness",
    "joints.leg1_platform.mass",
]


@functools.cache
def ur5_layout():
    """The UR5 steel frame of tests/test_opensees_ur5.py (tubes 60 x 4 mm, 4 elements), with an
    elastic elbow carrying a motor mass and a payload at tool0."""
    spec = steel_frame_spec()
    return pp.build_layout(pp.load_robot("ur5", geometry=False), spec)


@functools.cache
def pkm_layout():
    """The shipped 3T1R spec, one elbow made elastic and a loop joint given a mass."""
    spec = (
        load_spec(ROOT / "urdf" / "schoenflies_3t1r.toml")
        .replace_joint("leg2_elbow", JointSpec("elastic", 3e3))
        .replace_joint("leg1_platform", JointSpec("passive", mass=0.4))
    )
    return pp.build_layout(pp.load_robot("schoenflies_3t1r", geometry=False), spec)


def central_fd(layout, q, path, fn, noise, condensation="cammarata", rel=2e-2):
    """Richardson-extrapolated central differences of ``fn(model)`` and a bound of their error.

    ``D_s = (fn(p + h_s) - fn(p - h_s)) / (2 h_s)``, ``h_s = rel |p| / s`` (s = 1, 2, 4),
    extrapolated twice: ``D = (64 D_4 - 20 D_2 + D_1) / 45`` (truncation ~ h^6). The bound is
    * truncation: ``|D - D'|`` of the h^4 level ``D' = (4 D_4 - D_2) / 3``, which errs by more
      than D in the asymptotic range;
    * round-off: every value of fn is off by at most ``noise`` (a bound of its round-off, the
      shape of fn's value, at p), so each ``D_s`` by ``noise / h_s`` and D by
      ``(64 * 4 + 20 * 2 + 1) / 45 * noise / h = 6.6 noise / h``.

    Returns:
        (D, bound), both the shape of fn's value.
    """
    p = parse_path(path)
    js = resolved_joint(layout, p.name) if p.table == "joints" else None
    v = parameter_value(layout.spec, path, js)

    def at(x):
        lay = pp.build_layout(layout.robot, with_parameter(layout.spec, path, x, js))
        return np.asarray(fn(build_model(lay, q, condensation=condensation)), float)

    D = []
    for s in (1, 2, 4):
        h = rel * abs(v) / s
        D.append((at(v + h) - at(v - h)) / (2 * h))
    D1 = [(4 * D[1] - D[0]) / 3, (4 * D[2] - D[1]) / 3]
    ref = (16 * D1[1] - D1[0]) / 15
    return ref, np.abs(ref - D1[1]) + 297 / 45 * np.asarray(noise) / (rel * abs(v))


def frequency_noise(model, count):
    """Round-off bound of the ``count`` lowest frequencies (Hz): ``f = sqrt(lambda) / (2 pi)``
    errs by half the eigenvalue's relative round-off."""
    modes = compute_modes(model, count)
    return 0.5 * modes.frequencies_hz * w2_roundoff(modes)


def compliance_noise(model, frame):
    """Round-off bound of a compliance ``C = B^T K^-1 B`` (6, 6): a backward error E of K
    (``|E_s| <= eps |K_s|``, Jacobi-scaled) moves ``C_ij`` by ``z_i^T E z_j``, at most
    ``eps cond(K_s) sqrt(C_ii C_jj)`` (``z^T D z <= z^T K z / lambda_min(K_s)``)."""
    d = np.sqrt(np.abs(np.diag(cartesian_compliance(model, frame))))
    return roundoff(model.K) * np.outer(d, d)


def deflection_noise(model, x):
    """Round-off bound of a deflection x: ``roundoff(K) max |x|`` (the normwise bound)."""
    return np.full(np.shape(x), roundoff(model.K) * np.abs(x).max())


def form_roundoff(model, modes):
    """Relative round-off bound of a form ``phi^T dK phi`` or ``phi^T dM phi`` of each mode:
    its eigenvalue's (:func:`~tolerances.w2_roundoff`, module doc)."""
    return w2_roundoff(modes)


def assert_fd(analytic, ref, bound, what):
    """Every entry of the analytic derivative within the difference's error bound."""
    if not np.any(ref):  # the parameter leaves every value bitwise unchanged
        assert not np.any(analytic), what
        return
    err = np.abs(np.asarray(analytic) - ref)
    worst = int(np.argmax(err / bound))
    assert np.all(err <= bound), (
        f"{what}: entry {worst} off by {err[worst]:.2e}, bound {bound[worst]:.2e} "
        f"(derivative {ref[worst]:.4e})"
    )


def _freqs_and_compliance(frame):
    return lambda m: np.concatenate(
        [compute_modes(m, 10).frequencies_hz, cartesian_compliance(m, frame).ravel()]
    )


def _freqs_and_compliance_noise(m, frame):
    return np.concatenate([frequency_noise(m, 10), compliance_noise(m, frame).ravel()])


@pytest.mark.parametrize("condensation", ["cammarata", "none"])
def test_ur5_frequency_and_compliance_derivatives_match_fd(condensation):
    lay = ur5_layout()
    m = build_model(lay, Q_UR5, condensation=condensation)
    s = frequency_sensitivity(m, UR5_PARAMS, 10)
    cs = compliance_sensitivity(m, "tool0", UR5_PARAMS)
    assert s.d_frequencies_hz.shape == (10, len(UR5_PARAMS)) and not s.clusters
    noise = _freqs_and_compliance_noise(m, "tool0")
    for j, path in enumerate(UR5_PARAMS):
        fn = _freqs_and_compliance("tool0")
        ref, bound = central_fd(lay, Q_UR5, path, fn, noise, condensation)
        assert_fd(s.d_frequencies_hz[:, j], ref[:10], bound[:10], f"df/dp {path}")
        if condensation == "cammarata":
            assert_fd(cs.d_compliance[j].ravel(), ref[10:], bound[10:], f"dC/dp {path}")


def test_pkm_frequency_and_compliance_derivatives_match_fd():
    """The 3T1R condenses 28 joint coordinates: the condensation's dT_s term is exercised."""
    lay = pkm_layout()
    q = lay.robot.q0
    m = build_model(lay, q)
    assert m.condensation.cond.size > 0
    s = frequency_sensitivity(m, PKM_PARAMS, 10)
    cs = compliance_sensitivity(m, "platform", PKM_PARAMS)
    noise = _freqs_and_compliance_noise(m, "platform")
    for j, path in enumerate(PKM_PARAMS):
        ref, bound = central_fd(lay, q, path, _freqs_and_compliance("platform"), noise)
        assert_fd(s.d_frequencies_hz[:, j], ref[:10], bound[:10], f"df/dp {path}")
        assert_fd(cs.d_compliance[j].ravel(), ref[10:], bound[10:], f"dC/dp {path}")


def test_condensation_term_is_needed():
    """The dT_s term matters where a condensed coordinate couples several stiffnesses (the UR5's
    elastic elbow between two beams, seed case b): without it, 4 % off the FD. (On the 3T1R's
    passive pins it vanishes: each pin's condensed row holds one beam's stiffness only.)"""
    from pkm_pin.design.sensitivity import parameter_forms
    from pkm_pin.elastic.derivatives import raw_derivative

    lay = ur5_layout()
    m = build_model(lay, Q_UR5)
    path = "links.upper_arm_link.section.outer_diameter"
    s = frequency_sensitivity(m, [path], 10)
    x, w2 = m.expand(s.modes.shapes), s.modes.eigenvalues
    SK, SM = parameter_forms(m, [raw_derivative(lay, path)], x, x, mass=True)
    naive = (np.diag(SK[0]) - w2 * np.diag(SM[0])) / (8 * np.pi**2 * s.frequencies_hz)
    fn = lambda md: compute_modes(md, 10).frequencies_hz  # noqa: E731
    ref, bound = central_fd(lay, Q_UR5, path, fn, frequency_noise(m, 10))
    # 4 % off: far outside the difference's error bound
    assert np.abs(naive - ref).max() > max(1e-2 * np.abs(ref).max(), 100 * bound.max())
    assert_fd(s.d_frequencies_hz[:, 0], ref, bound, path)


@pytest.mark.parametrize("mass", ["consistent", "lumped"])
def test_rotary_inertia_and_lumped_mass_match_fd(mass):
    base = ur5_layout()
    spec = base.spec.replace_defaults(rotary_inertia=True)
    lay = pp.build_layout(base.robot, spec)
    params = ["links.forearm_link.section.outer_diameter", "defaults.material.rho"]
    m = build_model(lay, Q_UR5, mass=mass)
    s = frequency_sensitivity(m, params, 10)

    def freqs(md):
        return compute_modes(build_model(md.layout, Q_UR5, mass=mass), 10).frequencies_hz

    # the lumped model's modes 8 and 9 lie 2 % apart: their curvature in p needs a finer step
    # (2 % gives 1.4e-5 from truncation, 0.5 % 4e-9)
    noise = frequency_noise(m, 10)
    for j, path in enumerate(params):
        ref, bound = central_fd(lay, Q_UR5, path, freqs, noise, rel=5e-3)
        assert_fd(s.d_frequencies_hz[:, j], ref, bound, path)


def test_urdf_mass_mode_matches_fd():
    """mass = "urdf": the density follows the area (rho A held), rho itself has no effect."""
    base = ur5_layout()
    lay = pp.build_layout(base.robot, base.spec.replace_defaults(mass="urdf"))
    params = [
        "links.forearm_link.section.outer_diameter",
        "defaults.section.thickness",
        "defaults.material.rho",
    ]
    m = build_model(lay, Q_UR5)
    s = frequency_sensitivity(m, params, 10)
    fn = lambda md: compute_modes(md, 10).frequencies_hz  # noqa: E731
    noise = frequency_noise(m, 10)
    for j, path in enumerate(params):
        ref, bound = central_fd(lay, Q_UR5, path, fn, noise)
        assert_fd(s.d_frequencies_hz[:, j], ref, bound, path)
    assert not s.d_frequencies_hz[:, 2].any()  # exactly: rho enters no form


def test_ur5_deflection_derivatives_match_fd():
    lay = ur5_layout()
    m = build_model(lay, Q_UR5)
    loads = [("tool0", [10.0, -20.0, 30.0, 1.0, 2.0, 3.0]), ("forearm_link", [0, 0, -50, 0, 0, 0])]
    ds = deflection_sensitivity(m, loads, UR5_PARAMS)
    noise = deflection_noise(m, ds.deflection.x)
    for j, path in enumerate(UR5_PARAMS):
        fn = lambda md: static_deflection(md, loads).x  # noqa: E731
        ref, bound = central_fd(lay, Q_UR5, path, fn, noise)
        assert_fd(ds.dx[j], ref, bound, f"dx/dp {path}")
    frame = m.frame_map("tool0") @ ds.dx.T
    np.testing.assert_array_equal(ds.displacement("tool0"), frame.T)  # the same product


def test_gravity_sag_derivatives_match_fd():
    """Self-weight: the load follows the masses (beams, joint mass, payload)."""
    for lay, q in ((ur5_layout(), Q_UR5), (pkm_layout(), pkm_layout().robot.q0)):
        m = build_model(lay, q)
        params = UR5_PARAMS if lay is ur5_layout() else PKM_PARAMS
        ds = deflection_sensitivity(m, [], params, gravity=True)
        noise = deflection_noise(m, ds.deflection.x)
        for j, path in enumerate(params):
            fn = lambda md: static_deflection(md, gravity=True).x  # noqa: E731
            ref, bound = central_fd(lay, q, path, fn, noise)
            assert_fd(ds.dx[j], ref, bound, f"gravity dx/dp {path}")


# ------------------------------------------------------------------------- closed forms
def cantilever(section, elements=8):
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=Material.from_nu(2.1e11, 0.3, 7850.0),
            section=section,
            elements=elements,
            mass="material",
        ),
        links={"beam": {"tip": "tip_frame"}},
    )
    robot = pp.load_robot(DATA / "cantilever.urdf", geometry=False)
    return build_model(pp.build_layout(robot, spec), condensation="none")


def bending_share(modes):
    """Share of each mode's nodal amplitude in bending (beam along world x: uy uz ry rz)."""
    a = modes.nodal**2
    return a[:, :, [1, 2, 4, 5]].sum(axis=(1, 2)) / a.sum(axis=(1, 2))


def test_tube_cantilever_df_dD_closed_form():
    D, t = 0.05, 0.004
    m = cantilever(Tube(D, t))
    s = frequency_sensitivity(m, ["links.beam.section.outer_diameter"], 12)
    d = D - 2 * t
    bend = bending_share(s.modes) > 0.5
    f = s.frequencies_hz
    expect = np.where(bend, f * (D + d) / (D**2 + d**2), 0.0)
    assert bend.sum() >= 6 and (~bend).sum() >= 2
    # round-off (module doc): each form of mode k, at most f_k / 2 (d ln I + d ln A) / dD in
    # bending, f_k d ln I / dD in torsion, f_k d ln A / dD axially, is off by form_roundoff
    dlnI, dlnA = 4 * (D**3 - d**3) / (D**4 - d**4), 2 / (D + d)
    bound = form_roundoff(m, s.modes) * f * (dlnI + dlnA)
    err = np.abs(s.d_frequencies_hz[:, 0] - expect)
    assert np.all(err <= bound)
    # the first bending pair against the continuum beam (f1 = 3.516 / (2 pi L^2) sqrt(EI/rhoA)):
    # df1 / f1 is exact, so df1 errs as f1, by the Hermite cubics' (beta1 h)^4 / 1440 = 2.1e-6
    # to leading order (h = L / 8; consistent mass), a factor 4 left for the higher orders
    sec = Tube(D, t)
    beta1 = 1.875104068711961
    f1 = beta1**2 / (2 * np.pi) * np.sqrt(2.1e11 * sec.Iy / (7850.0 * sec.A))
    df1 = f1 * (D + d) / (D**2 + d**2)
    fe = (beta1 / 8) ** 4 / 1440
    np.testing.assert_allclose(s.d_frequencies_hz[:2, 0], df1, rtol=4 * fe, atol=0)


def test_square_section_repeated_eigenvalues():
    """Two equal bending frequencies per order: derivatives of the cluster (0, f / w)."""
    w = 0.03
    m = cantilever(Rectangle(w, w))
    s = frequency_sensitivity(m, ["links.beam.section.width", "links.beam.section.height"], 8)
    bend = bending_share(s.modes) > 0.5
    pairs = [c for c in s.clusters if bend[list(c)].all()]
    assert len(pairs) >= 2 and all(len(c) == 2 for c in pairs)
    f = s.frequencies_hz
    # round-off (module doc): the pair's 2 x 2 forms, entries at most f / 2 (d ln Iz + d ln A)
    # = 2 f / w, each off by form_roundoff; their eigenvalues by at most twice that (Weyl)
    er = form_roundoff(m, s.modes)
    for c in pairs:
        atol = 2 * er[list(c)].max() * 2 * f[c[0]] / w
        for j in (0, 1):
            got = s.d_frequencies_hz[list(c), j]
            np.testing.assert_allclose(got, [0.0, f[c[0]] / w], rtol=0, atol=atol)
    # one-sided differences of the sorted frequencies agree (the cluster's derivative for an
    # increasing width); central ones would average the split pair. The pair's frequencies are
    # exactly f (w + h) / w and f (exact scaling): no truncation, only the values' round-off,
    # 2 noise / h; the step keeps the pair's order
    h = 1e-3 * w
    up = compute_modes(cantilever(Rectangle(w + h, w)), 8).frequencies_hz
    c = list(pairs[0])
    bound = 2 * frequency_noise(m, 8)[c].max() / h + 2 * er[c].max() * 2 * f[c[0]] / w
    np.testing.assert_allclose((up[c] - f[c]) / h, s.d_frequencies_hz[c, 0], rtol=0, atol=bound)


def test_delta_repeated_eigenvalues_one_sided_fd():
    """The Delta's C3 symmetry gives pairs of equal frequencies; one leg's tube breaks it. The
    cluster's derivatives (ascending) are the one-sided derivatives of the sorted frequencies
    for an increase (forward differences, Richardson), the reversed pair for a decrease."""
    robot = pp.load_robot("delta", geometry=False)
    spec = load_spec(ROOT / "urdf" / "delta.toml")
    lay = pp.build_layout(robot, spec)
    path = "links.leg1_upper_arm.section.outer_diameter"
    s = frequency_sensitivity(build_model(lay), [path], 10)
    assert len(s.clusters) >= 2
    f0, v = s.frequencies_hz, s.values[0]

    def f(x):
        return compute_modes(build_model(pp.build_layout(robot, with_parameter(spec, path, x))), 10)

    # one-sided differences U_d at d = h, h/2 and their extrapolation F = 2 U_h/2 - U_h
    # (truncation ~ h^2); bound: |F - U_h/2| (the h level's error) plus the round-off of the
    # values, 2 noise / d per difference: (2 * 2 * 2 + 2) noise / h for F
    h = 1e-4 * v
    noise = frequency_noise(s.modes.model, 10)
    up = [(f(v + d).frequencies_hz - f0) / d for d in (h, h / 2)]
    down = [(f0 - f(v - d).frequencies_hz) / d for d in (h, h / 2)]
    fwd, bwd = 2 * up[1] - up[0], 2 * down[1] - down[0]
    assert_fd(s.d_frequencies_hz[:, 0], fwd, np.abs(fwd - up[1]) + 10 * noise / h, "forward")
    swapped = s.d_frequencies_hz[:, 0].copy()
    for c in s.clusters:
        swapped[list(c)] = swapped[list(c)][::-1]
    assert_fd(swapped, bwd, np.abs(bwd - down[1]) + 10 * noise / h, "backward")
    assert np.abs(swapped - s.d_frequencies_hz[:, 0]).max() > 0.1 * np.abs(fwd).max()


# ------------------------------------------------------------------------- paths, errors, CLI
def test_paths_create_overrides_and_round_trip_through_toml(tmp_path):
    lay = ur5_layout()
    spec = lay.spec
    assert "section" not in spec.overrides("upper_arm_link")
    new = with_parameter(spec, "links.upper_arm_link.section.outer_diameter", 0.07)
    assert new.overrides("upper_arm_link")["section"] == Tube(0.07, 0.004)
    assert new.link("forearm_link").section == Tube(0.06, 0.004)
    dump_spec(new, tmp_path / "s.toml")
    assert load_spec(tmp_path / "s.toml") == new
    k = with_parameter(spec, "joints.elbow_joint.stiffness", 3e5)
    assert k.joints["elbow_joint"].stiffness == (3e5,) and k.joints["elbow_joint"].mass == 1.5
    e = with_parameter(spec, "defaults.material.E", 2.0e11)
    # steel is given by nu (a preset, a TOML table with nu): E moves with nu held, as editing
    # E in its table does (G = E / (2 (1 + nu)): a few roundings)
    assert e.defaults.material.E == 2.0e11
    assert e.defaults.material.nu == pytest.approx(spec.defaults.material.nu, rel=0, abs=1e-15)
    assert spec_from_toml_string(spec_to_toml_string(e)) == e
    paths = parameter_paths(lay)
    assert set(UR5_PARAMS) <= set(paths)


def test_unknown_and_unsupported_paths():
    lay = ur5_layout()
    m = build_model(lay, Q_UR5)
    with pytest.raises(UnknownNameError, match="links.upper_arm_link.section.outer_diameter"):
        frequency_sensitivity(m, ["links.no_such_link.section.outer_diameter"])
    with pytest.raises(SpecError, match="is locked; a stiffness parameter needs an elastic"):
        frequency_sensitivity(m, ["joints.shoulder_pan_joint.stiffness"])
    with pytest.raises(UnknownNameError, match="joints.elbow_joint.stiffness"):
        frequency_sensitivity(m, ["joints.no_such_joint.mass"])
    with pytest.raises(SpecError, match="forms"):
        frequency_sensitivity(m, ["links.upper_arm_link.elements"])
    with pytest.raises(SpecError, match="keys: outer_diameter, thickness"):
        frequency_sensitivity(m, ["links.upper_arm_link.section.width"])
    with pytest.raises(SpecError, match="E, G, nu, rho"):
        frequency_sensitivity(m, ["defaults.material.poisson"])
    timo = lay.spec.replace_link("forearm_link", beam="timoshenko")
    mt = build_model(pp.build_layout(lay.robot, timo), Q_UR5)
    with pytest.raises(SpecError, match="Timoshenko"):
        frequency_sensitivity(mt, ["links.forearm_link.section.thickness"])


def test_cli_sensitivity_json(tmp_path, capsys):
    spec = tmp_path / "arm.toml"
    dump_spec(ur5_layout().spec, spec)
    params = ["links.upper_arm_link.section.outer_diameter", "joints.elbow_joint.stiffness"]
    argv = ["sensitivity", "ur5", "--spec", str(spec), "--q", "0.3 -1.2 1.5 -0.4 0.7 0.2"]
    argv += [a for p in params for a in ("--param", p)] + ["--count", "6", "--json"]
    assert main(argv + ["--frame", "tool0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameters"] == params
    assert np.shape(out["d_frequencies_hz"]) == (6, 2) and np.shape(out["d_compliance"]) == (
        2,
        6,
        6,
    )
    s = frequency_sensitivity(build_model(ur5_layout(), Q_UR5), params, 6)
    # the same functions on an equal spec and q (TOML and JSON carry floats exactly)
    np.testing.assert_array_equal(out["d_frequencies_hz"], s.d_frequencies_hz)
    np.testing.assert_array_equal(out["frequencies_hz"], s.frequencies_hz)
    assert main(["sensitivity", "ur5", "--spec", str(spec), "--param", "links.x.section.t"]) == 2
    assert "valid parameter names" in capsys.readouterr().err


def test_a_cluster_cut_by_the_count_is_differentiated_whole():
    """The Delta's modes 1-2 are a symmetric pair: asking for one mode must give the pair's
    lower derivative (the eigenvalues of the pair's form), not the derivative along whatever
    vector of the pair the eigensolver returned."""
    robot = pp.load_robot("delta", geometry=False)
    model = pp.build_model(pp.build_layout(robot, resolve_spec(robot)))
    path = "links.leg1_upper_arm.section.outer_diameter"
    one, two = (frequency_sensitivity(model, path, count=c) for c in (1, 2))
    assert two.clusters == ((0, 1),) and one.clusters == ()
    assert one.d_frequencies_hz.shape == (1, 1)
    # both from the pair's form (its eigenvalues are the two derivatives, norm max |d|), each
    # computed with the pair's relative round-off (module doc): far below the split (131 vs 621)
    tol = 2 * form_roundoff(model, two.modes).max() * np.abs(two.d_frequencies_hz).max()
    assert one.d_frequencies_hz[0, 0] == pytest.approx(two.d_frequencies_hz[0, 0], rel=0, abs=tol)
    assert two.d_frequencies_hz[0, 0] < two.d_frequencies_hz[1, 0]  # a split pair
