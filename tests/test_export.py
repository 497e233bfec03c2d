"""Export of the model (``pkm-pin export``), modes with their modal quantities (``modes
--participation --npz``) and the mode-shape figure (``modes --plot``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io as sio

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
    nodal = (E @ all_modes.shapes).T.reshape(all_modes.count, -1, 6)
    np.testing.assert_allclose(nodal, all_modes.nodal, atol=1e-12)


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
    np.testing.assert_allclose(sio.mmread(tmp_path / "model_K.mtx"), model.K, rtol=1e-15)
    np.testing.assert_allclose(sio.mmread(tmp_path / "model_M.mtx"), model.M, rtol=1e-15)
    E = sio.mmread(tmp_path / "model_expand.mtx").toarray()
    np.testing.assert_allclose(E, model_arrays(model)["expand"], rtol=1e-15)
    labels = (tmp_path / "model_labels.txt").read_text().splitlines()
    assert labels == coordinate_labels(model)


def test_effective_mass_sum_over_all_modes_is_rTMr(model, all_modes):
    mq = modal_quantities(all_modes)
    r = influence_vectors(model)
    rTMr = np.einsum("ij,ij->j", r, model.M @ r)
    np.testing.assert_allclose(mq.modal_mass, 1.0, atol=1e-10)
    np.testing.assert_allclose(mq.effective_sum, rTMr, rtol=1e-10, atol=0)
    np.testing.assert_allclose(mq.effective_ratio, 1.0, atol=1e-10)
    # the translations move (nearly) all the mass of the moving bodies: kg, equal in x y z
    assert np.ptp(rTMr[:3]) < 0.05 * rTMr[0]
    np.testing.assert_allclose(mq.kinetic_share.sum(axis=1), 1.0, atol=1e-10)


def test_participation_of_a_known_mode(model, all_modes):
    """Participation factors are the projections ``phi^T M r``: mode 1 from the definition,
    and a mode built as the M-normalised rigid translation itself participates with
    ``sqrt(r^T M r)`` along it and nothing else (M-orthogonal directions)."""
    mq = modal_quantities(all_modes)
    r = influence_vectors(model)
    phi = all_modes.shapes[:, 0]
    np.testing.assert_allclose(mq.participation[0], phi @ model.M @ r, rtol=1e-12)
    np.testing.assert_allclose(mq.effective_mass[0], (phi @ model.M @ r) ** 2, rtol=1e-12)
    # a one-mode set whose shape is the rigid z translation, M-normalised
    rz = r[:, 2] / np.sqrt(r[:, 2] @ model.M @ r[:, 2])
    fake = pp.Modes(np.ones(1), np.ones(1), 0, "dense", model, rz[:, None])
    one = modal_quantities(fake)
    np.testing.assert_allclose(one.effective_mass[0, 2], mq.rigid_mass[2], rtol=1e-12)
    np.testing.assert_allclose(one.effective_ratio[2], 1.0, rtol=1e-12)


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
