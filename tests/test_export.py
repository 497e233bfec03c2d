"""Export of the model (``pkm-pin export``), modes with their modal quantities (``modes
--participation --npz``) and the mode-shape figure (``modes --plot``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io as sio
from tolerances import EPS

import pkm_pin as pp
from pkm_pin.analysis.modal_quantities import influence_vectors, modal_quantities
from pkm_pin.cli import main
from pkm_pin.output.export import coordinate_labels, model_arrays, save_model, save_modes
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec
from pkm_pin.spec.sections import Tube

Q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
SPEC = """
[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850.0
[defaults]
flexible = true
material = "steel"
section = { shape = "tube", outer_diameter = 0.06, thickness = 0.004 }
elements = 2
mass = "material"
[links.wrist_3_link]
tip = "tool0"
[joints]
default = "locked"
"""


def steel(**kw):
    d = dict(material=pp.MATERIALS["steel"], section=Tube(0.06, 0.004), elements=2, mass="material")
    d.update(kw)
    return ElasticSpec(defaults=LinkSpec(**d), links={"wrist_3_link": {"tip": "tool0"}})


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


@pytest.fixture(scope="module", params=["none", "cammarata"])
def model(request, ur5):
    spec = steel()
    spec = ElasticSpec(
        defaults=spec.defaults,
        links=spec.links,
        joints={"elbow_joint": JointSpec(state="elastic", stiffness=2e5)},
    )
    return pp.build_model(pp.build_layout(ur5, spec), Q, condensation=request.param)


@pytest.fixture(scope="module")
def all_modes(model):
    return pp.compute_modes(model, model.n_dofs)


def test_npz_round_trip(model, all_modes, tmp_path):
    (path,) = save_model(model, tmp_path / "model.npz")
    with np.load(path) as z:  # no pickle needed
        assert np.array_equal(z["K"], model.K) and np.array_equal(z["M"], model.M)
        assert list(z["labels"]) == coordinate_labels(model)
        assert z["labels"].size == model.n_dofs
        assert np.array_equal(z["nodes"], model.structure.nodes)
        assert np.array_equal(z["coordinate_dofs"], model.coordinate_dofs)
        E = z["expand"]
    assert E.shape == (6 * model.layout.n_nodes, model.n_dofs)
    S = all_modes.shapes
    nodal = (E @ S).T.reshape(all_modes.count, -1, 6)
    # round-off: E y against T (T_s y), two orders of the same products, each within
    # n eps |E| |y| (Higham's gamma_n; |T| |T_s| = |E|: no cancellation in the product)
    bound = 2 * model.n_dofs * EPS * (np.abs(E) @ np.abs(S)).T.reshape(nodal.shape)
    assert np.all(np.abs(nodal - all_modes.nodal) <= bound)


def test_labels_name_the_coordinates(model):
    labels = coordinate_labels(model)
    dofs = model.coordinate_dofs
    n6 = 6 * model.layout.n_nodes
    for lab, d in zip(labels, dofs):
        if d < n6:
            assert lab.startswith(f"node {d // 6} ") and lab.endswith(
                ("ux", "uy", "uz", "rx", "ry", "rz")[d % 6]
            )
        else:
            assert lab.startswith("joint ")


def test_matrix_market_files(model, tmp_path):
    files = save_model(model, tmp_path / "model.mtx")
    names = sorted(p.name for p in files)
    assert names == sorted(
        ["model_K.mtx", "model_M.mtx", "model_expand.mtx", "model_labels.txt", "model_nodes.txt"]
    )
    # exact: mmwrite writes float64 to round-trip precision (17 significant digits)
    np.testing.assert_array_equal(sio.mmread(tmp_path / "model_K.mtx"), model.K)
    np.testing.assert_array_equal(sio.mmread(tmp_path / "model_M.mtx"), model.M)
    E = sio.mmread(tmp_path / "model_expand.mtx").toarray()
    np.testing.assert_array_equal(E, model_arrays(model)["expand"])
    labels = (tmp_path / "model_labels.txt").read_text().splitlines()
    assert labels == coordinate_labels(model)


def test_effective_mass_sum_over_all_modes_is_rTMr(model, all_modes):
    """``sum_i (phi_i^T M r)^2 = r^T M r`` with all modes. Its round-off: with
    ``Phi^T M Phi = I + D`` (the eigensolver's M-orthonormality defect, measured here),
    ``r^T M r = L^T (I + D)^-1 L``, so the sum of ``L^2`` is off by ``|D|_2 r^T M r`` to first
    order, plus the round-off of ``L = (M Phi)^T r`` (gamma_n) and of the sum."""
    mq = modal_quantities(all_modes)
    r = influence_vectors(model)
    M, S, n = model.M, all_modes.shapes, model.n_dofs
    rTMr = np.einsum("ij,ij->j", r, M @ r)
    # m_normalise scaled each shape to phi^T M phi = 1: recomputing that quadratic form
    # differs by its round-off, gamma_n |phi|^T |M| |phi| (twice: before and after scaling)
    quad = np.einsum("ik,ik->k", np.abs(S), np.abs(M) @ np.abs(S))
    assert np.all(np.abs(mq.modal_mass - 1.0) <= 2 * n * EPS * quad)
    D = np.linalg.norm(S.T @ M @ S - np.eye(n), 2)
    L = (M @ S).T @ r
    dL = n * EPS * (np.abs(M @ S).T @ np.abs(r))  # round-off of L
    tol = D * rTMr + 2 * np.sum(np.abs(L) * dL, axis=0) + n * EPS * np.sum(L**2, axis=0)
    assert np.all(np.abs(mq.effective_sum - rTMr) <= 2 * tol), (mq.effective_sum - rTMr, tol)
    assert np.all(np.abs(mq.effective_ratio - 1.0) <= 2 * tol / rTMr)
    # the translations move (nearly) all the mass of the moving bodies: kg, equal in x y z.
    # Physics: only the elements at the clamp keep a direction-dependent share of their
    # consistent mass (their free node's diagonal: 1/3 axial, 13/35 transverse plus rotary
    # terms), a few % of those elements' mass, a small part of the total (measured 0.2 %)
    assert np.ptp(rTMr[:3]) < 0.05 * rTMr[0]
    # the shares are parts / their sum: 1 to the round-off of a sum of n_groups terms >= 0
    share_tol = 4 * len(mq.groups) * EPS
    np.testing.assert_allclose(mq.kinetic_share.sum(axis=1), 1.0, rtol=0, atol=share_tol)


def test_participation_of_a_known_mode(model, all_modes):
    """Participation factors are the projections ``phi^T M r``: mode 1 from the definition,
    and a mode built as the M-normalised rigid translation itself participates with
    ``sqrt(r^T M r)`` along it and nothing else (M-orthogonal directions)."""
    mq = modal_quantities(all_modes)
    r = influence_vectors(model)
    M, n = model.M, model.n_dofs
    phi = all_modes.shapes[:, 0]
    L = phi @ M @ r
    # round-off: (M Phi)^T r against phi^T M r, two orders of the same sums, each within
    # gamma_n |phi|^T |M| |r| (an absolute bound: small L_j are cancellations)
    dL = 2 * n * EPS * (np.abs(phi) @ np.abs(M) @ np.abs(r))
    assert np.all(np.abs(mq.participation[0] - L) <= dL), (mq.participation[0] - L, dL)
    assert np.all(np.abs(mq.effective_mass[0] - L**2) <= 2.5 * np.abs(L) * dL)
    # a one-mode set whose shape is the rigid z translation, M-normalised
    rz = r[:, 2] / np.sqrt(r[:, 2] @ M @ r[:, 2])
    fake = pp.Modes(np.ones(1), np.ones(1), 0, "dense", model, rz[:, None])
    one = modal_quantities(fake)
    # (rz^T M r_z)^2 against r_z^T M r_z: the round-off of a few quadratic forms gamma_n
    # |r|^T |M| |r| relative to r^T M r (a rigid translation: no cancellation, ratio ~ 1)
    rz_tol = 8 * n * EPS * (np.abs(r[:, 2]) @ np.abs(M) @ np.abs(r[:, 2])) / mq.rigid_mass[2]
    np.testing.assert_allclose(one.effective_mass[0, 2], mq.rigid_mass[2], rtol=rz_tol, atol=0)
    np.testing.assert_allclose(one.effective_ratio[2], 1.0, rtol=rz_tol, atol=0)


def test_dominant_joint_in_strain_of_a_soft_joint(ur5):
    spec = steel()
    spec = ElasticSpec(
        defaults=spec.defaults,
        links=spec.links,
        joints={"elbow_joint": JointSpec(state="elastic", stiffness=50.0)},
    )
    m = pp.build_model(pp.build_layout(ur5, spec), Q, condensation="none")
    mq = modal_quantities(pp.compute_modes(m, 3))
    assert mq.dominant("strain")[0] == "joint elbow_joint"
    # physics: the 50 N m/rad joint is ~1e3 x softer than the links (measured share 0.9993)
    assert mq.strain_share[0, mq.groups.index("joint elbow_joint")] > 0.9


def test_to_frame(all_modes):
    pytest.importorskip("pandas")
    frame = modal_quantities(all_modes).to_frame()
    assert len(frame) == all_modes.count and "meff_z" in frame.columns


def test_save_modes(all_modes, tmp_path):
    mq = modal_quantities(all_modes)
    path = save_modes(all_modes, tmp_path / "shapes.npz", mq)
    with np.load(path) as z:
        np.testing.assert_array_equal(z["frequencies_hz"], all_modes.frequencies_hz)
        np.testing.assert_array_equal(z["nodal"], all_modes.nodal)
        np.testing.assert_array_equal(z["effective_mass"], mq.effective_mass)
        assert z["labels"].size == all_modes.model.n_dofs


def test_plot_mode_shapes(all_modes, tmp_path):
    pytest.importorskip("matplotlib")
    from pkm_pin.output.mode_plots import plot_mode_shapes

    path = tmp_path / "modes.png"
    fig = plot_mode_shapes(all_modes, path, count=2)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(fig.axes) == 6
    # every panel states the magnification and the largest translation it draws
    for ax in fig.axes:
        assert "largest translation drawn" in ax.get_title() and "(x " in ax.get_title()
    assert "scaled to a largest translation of" in fig.get_suptitle()
    fig = plot_mode_shapes(all_modes, count=1, scale=2.0)
    assert "magnified x 2" in fig.get_suptitle() and "(x 2)" in fig.axes[0].get_title()


def run_json(capsys, *argv):
    code = main([str(a) for a in argv] + ["--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def test_cli_export_and_modes(capsys, tmp_path):
    spec = tmp_path / "arm.toml"
    spec.write_text(SPEC)
    info = run_json(capsys, "export", "ur5", "--spec", spec, "--out", tmp_path / "m.npz")
    assert info["files"] == [str(tmp_path / "m.npz")]
    with np.load(tmp_path / "m.npz") as z:
        assert z["K"].shape == (info["n_dofs"],) * 2
    out = run_json(
        capsys,
        *("modes", "ur5", "--spec", spec, "--count", "3", "--participation"),
        *("--npz", tmp_path / "s.npz", "--plot", tmp_path / "s.png"),
    )
    assert len(out["modal"]["modes"]) == 3 and (tmp_path / "s.png").is_file()
    assert out["modal"]["units"]["effective_mass"]["z"] == "kg"
    with np.load(tmp_path / "s.npz") as z:
        assert z["shapes"].shape == (info["n_dofs"], 3)


def test_cli_export_refuses_other_suffixes(capsys, tmp_path):
    assert main(["export", "ur5", "--out", str(tmp_path / "m.csv")]) == 2
    assert "must end in .npz or .mtx" in capsys.readouterr().err


def test_modes_and_deflection_to_frame_or_the_extra_named():
    model = pp.elastic_model("ur5")
    modes = pp.compute_modes(model, 3)
    deflection = pp.static_deflection(model, [("tool0", [0, 0, -10, 0, 0, 0])])
    try:
        import pandas  # noqa: F401
    except ImportError:
        for obj in (modes, deflection):
            with pytest.raises(pp.MissingDependency, match=r"pkm_pin\[pandas\]"):
                obj.to_frame()
        return
    frame = modes.to_frame()
    assert list(frame["frequency_hz"]) == list(modes.frequencies_hz)
    table = deflection.to_frame()
    assert len(table) == model.layout.n_nodes and list(table.columns[-6:]) == [
        "ux",
        "uy",
        "uz",
        "rx",
        "ry",
        "rz",
    ]
