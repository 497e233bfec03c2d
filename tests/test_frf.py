"""Receptance (pkm_pin.analysis.frequency_response): static limit, reciprocity, resonances,
refusals."""

import json

import numpy as np
import pytest
from tolerances import EPS, roundoff, w2_roundoff

import pkm_pin as pp
from pkm_pin.analysis.frequency_response import INPUTS, OUTPUTS, cross_compliance, frf
from pkm_pin.analysis.statics import cartesian_compliance
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec

Q = [0, -1.2, 1.5, 0, 0.7, 0]
#: frequencies (Hz) spanning below, between and above the UR5's lowest modes (73 ... 4000 Hz)
GRID = [0.0, 1.0, 10.0, 73.0, 150.0, 600.0, 2500.0, 8000.0]


@pytest.fixture(scope="module")
def ur5():
    return pp.elastic_model("ur5", q=Q)


@pytest.fixture(scope="module")
def ur5_modes(ur5):
    return pp.compute_modes(ur5, 20)


def modal_sum(modes, out_frame, in_frame, f_hz, zeta):
    """The receptance as written in the brief: modal sum plus the static correction."""
    pa, pb = modes.frame_shape(in_frame), modes.frame_shape(out_frame)
    wi = 2 * np.pi * modes.frequencies_hz
    R = np.einsum("ko,ki->koi", pb, pa)
    static = np.einsum("koi,k->oi", R, 1 / wi**2)
    w = 2 * np.pi * np.asarray(f_hz)[:, None]
    g = 1 / (wi**2 - w**2 + 2j * zeta * wi * w)
    return np.einsum("mk,koi->moi", g, R), static


@pytest.mark.parametrize("name, q, frame", [("ur5", Q, "tool0"), ("five_bar", None, "tcp")])
def test_static_limit_is_the_static_compliance(name, q, frame):
    m = pp.elastic_model(name, q=q)
    r = frf(m, input_frame=frame, frequencies_hz=[0.0, 1e-3])
    C = pp.cartesian_compliance(m, frame)
    np.testing.assert_array_equal(C, cartesian_compliance(m, frame))  # the same function
    scale = np.abs(C).max()
    # exact: at w = 0 every modal term is (0 - 0) / (...) = 0, so H = C + 0
    np.testing.assert_array_equal(r.H[0], C)
    # 1 mHz is quasi-static: off by the modal terms g_i r_i, |g_i| = |w^2 - 2 j zeta w_i w| /
    # (w_i^2 |D_i|) <= (w^2 + 2 zeta w_i w) / (w_i^2 (w_i^2 - w^2)) ~ 2 zeta f / f_i^3 (the
    # triangle inequality: ~1e-7 relative here), plus the round-off of the sum and of C + it.
    # The bound is attained to first order (mode 1 dominates: measured 0.9999 of it); the
    # margin left, 3e-4 (w / (2 zeta w_1)), is 1e5 x the round-off of H - C (eps |C|)
    modes = pp.compute_modes(m, 20)  # what frf computed (the same call)
    wi, w = 2 * np.pi * modes.frequencies_hz, 2 * np.pi * 1e-3
    g = (w**2 + 2 * 0.02 * wi * w) / (wi**2 * (wi**2 - w**2))
    res = np.abs(np.einsum("ko,ki->koi", modes.frame_shape(frame), modes.frame_shape(frame)))
    bound = np.einsum("k,koi->oi", g, res) * (1 + 4 * wi.size * EPS) + 4 * EPS * np.abs(C)
    assert np.all(np.abs(r.H[1] - C) <= bound)
    np.testing.assert_array_equal(r.static_compliance, r.H[0].real)
    # the static correction matters: the truncated modal sum alone misses H(0) (physics:
    # measured 0.25 and 0.21 of the scale)
    modal, static = modal_sum(modes, frame, frame, [0.0], 0.02)
    assert np.abs(modal[0].real - C).max() > 1e-4 * scale


def test_equals_modal_sum_plus_static_correction(ur5, ur5_modes):
    """The cancellation-free evaluation equals the brief's formula at every frequency."""
    r = frf(
        ur5,
        input_frame="tool0",
        output_frame="wrist_2_link",
        frequencies_hz=GRID,
        damping=0.03,
        modes=ur5_modes,
    )
    modal, static = modal_sum(ur5_modes, "wrist_2_link", "tool0", GRID, 0.03)
    C = cross_compliance(ur5, "tool0", "wrist_2_link")
    H = modal + (C - static)
    err = np.abs(r.H - H).max(axis=(1, 2)) / np.abs(H).max(axis=(1, 2))
    # the same modes and C on both sides: only the arithmetic's round-off, gamma_(k+2) of the
    # sum of the magnitudes |C| + sum_i |r_i| (1 / w_i^2 + 1 / |D_i|) the brief's form cancels
    wi = 2 * np.pi * ur5_modes.frequencies_hz
    w = 2 * np.pi * np.asarray(GRID)[:, None]
    D = np.abs(wi**2 - w**2 + 2j * 0.03 * wi * w)
    pb, pa = ur5_modes.frame_shape("wrist_2_link"), ur5_modes.frame_shape("tool0")
    res = np.abs(np.einsum("ko,ki->koi", pb, pa))
    mag = np.abs(C)[None] + np.einsum("mk,koi->moi", 1 / wi**2 + 1 / D, res)
    tol = 4 * (wi.size + 2) * EPS * mag.max(axis=(1, 2)) / np.abs(H).max(axis=(1, 2))
    assert np.all(err <= tol), err / tol  # measured <= 7e-3 of it


def test_without_condensation_all_modes_leave_no_static_correction():
    m = pp.elastic_model("ur5", q=Q, condensation="none")
    modes = pp.compute_modes(m, m.n_dofs)
    _, static = modal_sum(modes, "tool0", "tool0", [0.0], 0.02)
    C = cross_compliance(m, "tool0")
    # sum_i phi_i phi_i^T / w_i^2 = K^-1 for exact eigenpairs. Round-off: the M-orthonormality
    # defect |Phi^T M Phi - I|_2 times the sum's magnitudes, each term's relative error
    # w2_roundoff (that of w_i^2 and, through K^-1 r_i / w_i^2, of its residual), and the
    # solve's 10 eps cond(K_s) (~2e-7 relative here, the lowest modes'; measured 6e-12)
    S = modes.shapes
    defect = np.linalg.norm(S.T @ m.M @ S - np.eye(m.n_dofs), 2)
    pa = np.abs(modes.frame_shape("tool0"))
    terms = np.einsum("ko,ki,k->koi", pa, pa, 1 / modes.eigenvalues)
    mag = terms.sum(axis=0).max()
    b = w2_roundoff(modes)
    tol = (defect + roundoff(m.K)) * mag + np.einsum("k,koi->oi", 2 * b, terms).max()
    assert np.abs(C - static).max() <= tol


def test_cross_compliance_is_the_static_deflection_under_unit_wrenches(ur5):
    """Column i of C_AB: displacement of B (wrist_2_link) under a unit wrench i at A (tool0)."""
    C = cross_compliance(ur5, "tool0", "wrist_2_link")
    cols = [
        pp.static_deflection(ur5, [("tool0", e)]).displacement("wrist_2_link") for e in np.eye(6)
    ]
    # the same factors, one block of six right-hand sides against six solves: the solve's
    # round-off 10 eps cond(K_s) (5.5e-9; measured 8e-8 of it)
    tol = roundoff(ur5.K) * np.abs(C).max()
    np.testing.assert_allclose(C, np.column_stack(cols), rtol=0, atol=tol)


def test_reciprocity_between_two_frames(ur5, ur5_modes):
    ab = frf(
        ur5, input_frame="tool0", output_frame="wrist_2_link", frequencies_hz=GRID, modes=ur5_modes
    )
    ba = frf(
        ur5, input_frame="wrist_2_link", output_frame="tool0", frequencies_hz=GRID, modes=ur5_modes
    )
    scale = np.abs(ab.H).max(axis=(1, 2))
    err = np.abs(ab.H - ba.H.transpose(0, 2, 1)).max(axis=(1, 2)) / scale
    # the modal terms are the same products transposed (exact): C_AB against C_BA^T, two
    # solves, within 10 eps cond(K_s) each, and the sum's round-off on either side
    C = ab.static_compliance
    mag = np.abs(ab.H).max(axis=(1, 2)) + np.abs(ba.H).max(axis=(1, 2))
    tol = (2 * roundoff(ur5.K) * np.abs(C).max() + 4 * (ur5_modes.count + 1) * EPS * mag) / scale
    assert np.all(err <= tol), err / tol
    # not a trivial symmetry: the cross compliance itself is not symmetric (physics: 0.10)
    assert np.abs(C - C.T).max() > 1e-3 * np.abs(C).max()
    # and not the driving-point one (physics: 0.66)
    assert np.abs(C - cartesian_compliance(ur5, "tool0")).max() > 1e-2 * np.abs(C).max()


def test_small_damping_peaks_at_the_natural_frequencies(ur5, ur5_modes):
    zeta = 0.005
    fn = ur5_modes.frequencies_hz
    phi = ur5_modes.frame_shape("tool0")[:, 2]
    wi = 2 * np.pi * fn
    # well-excited modes: their resonant term |phi^2 / (2 zeta w^2)| dominates the rest 10x
    at = frf(ur5, input_frame="tool0", frequencies_hz=fn, damping=zeta, modes=ur5_modes)
    own = phi**2 / (2j * zeta * wi**2)
    # physics, far from the threshold 10: the selected ratios are 31, 27, 1063, 12.6, the
    # others below 1100 Hz at most 6.8
    strong = np.flatnonzero(np.abs(own) > 10 * np.abs(at.receptance - own))
    strong = strong[fn[strong] < 1100.0]
    assert strong.size >= 3, strong  # modes 1, 3, 5, 8
    grid = np.logspace(np.log10(0.5 * fn[0]), np.log10(1100.0), 4000)
    step = grid[1] / grid[0] - 1  # relative spacing of the grid, 8.5e-4
    mag = frf(
        ur5, input_frame="tool0", frequencies_hz=grid, damping=zeta, modes=ur5_modes
    ).magnitude
    peaks = grid[1:-1][(mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:])]
    for i in strong:
        nearest = peaks[np.argmin(np.abs(peaks - fn[i]))]
        # physics: a resonance that dominates peaks inside its half-power band w_i (1 +- zeta),
        # found to one grid step (measured <= 1.6e-4 relative)
        assert abs(nearest - fn[i]) <= (zeta + step) * fn[i], (i + 1, nearest, fn[i])


def test_default_grid_and_json(ur5, ur5_modes):
    r = frf(ur5, input_frame="tool0", input="Fx", output="rz", modes=ur5_modes)
    fn = ur5_modes.frequencies_hz
    assert r.frequencies_hz.size == 400 and r.H.shape == (400, 6, 6)
    ends = np.array([fn[0] / 10, 1.25 * fn[-1]])  # not past the modes used
    # logspace's 10 ** log10(f): each with a relative error eps |log10 f| of the exponent,
    # times ln 10, plus a few roundings (0.1 f against f / 10)
    tol = (2 * np.log(10) * np.abs(np.log10(ends)) + 4) * EPS
    assert np.all(np.abs(r.frequencies_hz[[0, -1]] - ends) <= tol * ends)
    assert r.modes_used == 20 and r.unit == "rad/N"
    np.testing.assert_array_equal(r.receptance, r.H[:, OUTPUTS.index("rz"), INPUTS.index("Fx")])
    d = json.loads(json.dumps(r.to_dict()))
    h = np.array(d["real"]) + 1j * np.array(d["imag"])
    np.testing.assert_array_equal(h, r.receptance)
    np.testing.assert_array_equal(d["magnitude"], np.abs(h))  # the same np.abs of h
    # radians(degrees(angle)) and exp: a few roundings of an angle <= pi, on unit numbers
    phase_tol = 8 * (1 + np.pi) * EPS
    np.testing.assert_allclose(
        np.exp(1j * np.radians(d["phase_deg"])), h / np.abs(h), rtol=0, atol=phase_tol
    )
    assert d["input"] == "Fx" and d["output"] == "rz" and len(d["natural_frequencies_hz"]) == 20
    full = r.to_dict(full=True)
    assert np.shape(full["H_real"]) == (400, 6, 6)


def test_mobility_and_accelerance_are_the_receptance_times_jw(ur5, ur5_modes, tmp_path):
    """``j w H`` and ``-w^2 H`` with their units; the CSV holds the selected response."""
    rec = frf(ur5, input_frame="tool0", modes=ur5_modes)
    jw = 2j * np.pi * rec.frequencies_hz
    for quantity, factor, unit in (
        ("mobility", jw, "m/(N s)"),
        ("accelerance", jw**2, "m/(N s^2)"),
    ):
        r = frf(ur5, input_frame="tool0", modes=ur5_modes, quantity=quantity)
        np.testing.assert_array_equal(r.receptance, rec.receptance)
        np.testing.assert_array_equal(r.response, rec.receptance * factor)
        assert r.unit == unit and r.to_dict()["quantity"] == quantity
    r.save_csv(tmp_path / "a.csv")
    rows = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=2)
    # the CSV's 10 significant digits
    np.testing.assert_allclose(rows[:, 1], np.abs(r.response), rtol=1e-9, atol=0)
    with pytest.raises(pp.OptionError, match="quantity"):
        frf(ur5, input_frame="tool0", modes=ur5_modes, quantity="velocity")


def test_cli_range_points_and_csv(capsys, tmp_path):
    from pkm_pin.cli import main

    csv = tmp_path / "h.csv"
    argv = [
        "frf",
        "ur5",
        "--frame",
        "tool0",
        "--range",
        "20..400",
        "--points",
        "50",
        "--quantity",
        "mobility",
        "--csv",
        str(csv),
        "--json",
    ]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["frequencies_hz"][0] == 20.0 and d["frequencies_hz"][-1] == 400.0
    assert len(d["frequencies_hz"]) == 50 and d["quantity"] == "mobility" and d["csv"] == str(csv)
    assert csv.read_text().splitlines()[1] == "f_hz,magnitude,phase_deg,real,imag"
    for bad in ("400..20", "a..b", "-1..5"):
        assert main(["frf", "ur5", "--frame", "tool0", "--range", bad]) == 2
        assert "F0..F1" in capsys.readouterr().err


def test_bad_arguments_are_refused(ur5, ur5_modes):
    with pytest.raises(pp.OptionError, match="Fx, Fy, Fz, Cx, Cy, Cz"):
        frf(ur5, input_frame="tool0", input="Fq", modes=ur5_modes)
    with pytest.raises(pp.OptionError, match="ux, uy, uz, rx, ry, rz"):
        frf(ur5, input_frame="tool0", output="Fz", modes=ur5_modes)
    with pytest.raises(pp.UnknownNameError, match="tool0"):
        frf(ur5, input_frame="tool1", modes=ur5_modes)
    for bad in (0.0, 1.0, -0.1, True):
        with pytest.raises(pp.OptionError, match="damping"):
            frf(ur5, input_frame="tool0", damping=bad, modes=ur5_modes)
    for bad in ([], [-1.0], [np.nan], [[1.0, 2.0]]):
        with pytest.raises(pp.OptionError, match="frequencies_hz"):
            frf(ur5, input_frame="tool0", frequencies_hz=bad, modes=ur5_modes)
    with pytest.raises(pp.OptionError, match="count"):
        frf(ur5, input_frame="tool0", count=0)
    other = pp.elastic_model("ur5", q=Q)
    with pytest.raises(pp.OptionError, match="another model"):
        frf(other, input_frame="tool0", modes=ur5_modes)


def test_a_mechanism_is_refused():
    robot = pp.load_robot("ur5", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(flexible=False), joints={"elbow_joint": JointSpec("passive")}
    )
    m = pp.build_model(pp.build_layout(robot, spec), Q, condensation="none")
    with pytest.raises(pp.MechanismError, match="unbounded") as e:
        frf(m, input_frame="tool0")
    assert e.value.shapes is not None and np.abs(e.value.shapes).max() > 0
    with pytest.raises(pp.MechanismError, match="unbounded"):
        cross_compliance(m, "tool0", "wrist_2_link")
