"""Receptance (pkm_pin.analysis.frf): static limit, reciprocity, resonances, refusals."""

import json

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.analysis.frf import INPUTS, OUTPUTS, cross_compliance, frf
from pkm_pin.analysis.statics import compliance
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
    np.testing.assert_allclose(C, compliance(m, frame), rtol=0, atol=0)
    scale = np.abs(C).max()
    assert np.abs(r.H[0] - C).max() <= 1e-10 * scale  # measured 0 (same solve, no cancellation)
    # 1 mHz is quasi-static: off by the damping term, ~ 2 zeta f / f_1 (~1e-7 here)
    assert np.abs(r.H[1] - C).max() <= 1e-5 * scale
    np.testing.assert_array_equal(r.static_compliance, r.H[0].real)
    # the static correction matters: the truncated modal sum alone misses H(0)
    modal, static = modal_sum(pp.compute_modes(m, 20), frame, frame, [0.0], 0.02)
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
    assert err.max() < 1e-10, err  # measured 5e-15


def test_without_condensation_all_modes_leave_no_static_correction():
    m = pp.elastic_model("ur5", q=Q, condensation="none")
    modes = pp.compute_modes(m, m.n_dofs)
    _, static = modal_sum(modes, "tool0", "tool0", [0.0], 0.02)
    C = cross_compliance(m, "tool0")
    assert np.abs(C - static).max() < 1e-8 * np.abs(C).max()  # measured 1.1e-11


def test_cross_compliance_is_the_static_deflection_under_unit_wrenches(ur5):
    """Column i of C_AB: displacement of B (wrist_2_link) under a unit wrench i at A (tool0)."""
    C = cross_compliance(ur5, "tool0", "wrist_2_link")
    cols = [
        pp.static_deflection(ur5, [("tool0", e)]).displacement("wrist_2_link") for e in np.eye(6)
    ]
    np.testing.assert_allclose(C, np.column_stack(cols), rtol=0, atol=1e-12 * np.abs(C).max())


def test_reciprocity_between_two_frames(ur5, ur5_modes):
    ab = frf(
        ur5, input_frame="tool0", output_frame="wrist_2_link", frequencies_hz=GRID, modes=ur5_modes
    )
    ba = frf(
        ur5, input_frame="wrist_2_link", output_frame="tool0", frequencies_hz=GRID, modes=ur5_modes
    )
    scale = np.abs(ab.H).max(axis=(1, 2))
    err = np.abs(ab.H - ba.H.transpose(0, 2, 1)).max(axis=(1, 2)) / scale
    assert err.max() < 1e-10, err  # measured 1.0e-14
    # not a trivial symmetry: the cross compliance itself is not symmetric
    C = ab.static_compliance
    assert np.abs(C - C.T).max() > 1e-3 * np.abs(C).max()
    # and not the driving-point one
    assert np.abs(C - compliance(ur5, "tool0")).max() > 1e-2 * np.abs(C).max()


def test_small_damping_peaks_at_the_natural_frequencies(ur5, ur5_modes):
    zeta = 0.005
    fn = ur5_modes.frequencies_hz
    phi = ur5_modes.frame_shape("tool0")[:, 2]
    wi = 2 * np.pi * fn
    # well-excited modes: their resonant term |phi^2 / (2 zeta w^2)| dominates the rest 10x
    at = frf(ur5, input_frame="tool0", frequencies_hz=fn, damping=zeta, modes=ur5_modes)
    own = phi**2 / (2j * zeta * wi**2)
    strong = np.flatnonzero(np.abs(own) > 10 * np.abs(at.receptance - own))
    strong = strong[fn[strong] < 1100.0]
    assert strong.size >= 3, strong  # modes 1, 3, 5, 8
    grid = np.logspace(np.log10(0.5 * fn[0]), np.log10(1100.0), 4000)
    mag = frf(
        ur5, input_frame="tool0", frequencies_hz=grid, damping=zeta, modes=ur5_modes
    ).magnitude
    peaks = grid[1:-1][(mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:])]
    for i in strong:
        nearest = peaks[np.argmin(np.abs(peaks - fn[i]))]
        assert abs(nearest - fn[i]) < 0.01 * fn[i], (i + 1, nearest, fn[i])  # measured <= 1.6e-4


def test_default_grid_and_json(ur5, ur5_modes):
    r = frf(ur5, input_frame="tool0", input="Fx", output="rz", modes=ur5_modes)
    fn = ur5_modes.frequencies_hz
    assert r.frequencies_hz.size == 400 and r.H.shape == (400, 6, 6)
    np.testing.assert_allclose(r.frequencies_hz[[0, -1]], [fn[0] / 10, 2 * fn[-1]], rtol=1e-12)
    assert r.modes_used == 20 and r.unit == "rad/N"
    np.testing.assert_array_equal(r.receptance, r.H[:, OUTPUTS.index("rz"), INPUTS.index("Fx")])
    d = json.loads(json.dumps(r.to_dict()))
    h = np.array(d["real"]) + 1j * np.array(d["imag"])
    np.testing.assert_array_equal(h, r.receptance)
    np.testing.assert_allclose(d["magnitude"], np.abs(h), rtol=1e-15)
    np.testing.assert_allclose(np.exp(1j * np.radians(d["phase_deg"])), h / np.abs(h), atol=1e-12)
    assert d["input"] == "Fx" and d["output"] == "rz" and len(d["natural_frequencies_hz"]) == 20
    full = r.to_dict(full=True)
    assert np.shape(full["H_real"]) == (400, 6, 6)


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
