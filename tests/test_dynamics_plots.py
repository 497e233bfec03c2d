"""Plots of a receptance and of an elastic response along a motion (pkm_pin.output.plots)."""

import dataclasses
import warnings

import numpy as np
import pytest
from tolerances import EPS

import pkm_pin as pp
from pkm_pin.analysis.dynamics import elastic_response
from pkm_pin.analysis.frequency_response import frf
from pkm_pin.kinematics.trajectory import quintic
from pkm_pin.output.plots import (
    PATH_DEVIATION_SHARE,
    plot_deviation,
    plot_frf,
    plot_tool_path,
    plot_torques,
)
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.sections import Tube

plt = pytest.importorskip("matplotlib.pyplot")

Q0 = np.array([0, -1.2, 1.5, 0, 0.7, 0.0])
Q1 = Q0 + [0.3, 0.2, -0.2, 0.1, 0.1, 0.1]


@pytest.fixture(scope="module")
def response():
    """0.1 s quintic plus 0.05 s at rest of a steel-tube UR5 (76 samples, ~0.2 s to compute)."""
    robot = pp.load_robot("ur5", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=pp.MATERIALS["steel"], section=Tube(0.06, 0.004), elements=2, mass="material"
        ),
        links={"wrist_3_link": {"tip": "tool0"}},
    )
    layout = pp.build_layout(robot, spec)
    trajectory = quintic(robot, Q0, Q1, 0.1, dt=0.002, settle=0.05)
    with warnings.catch_warnings():  # dt resolves the first modes only: said, and fine here
        warnings.simplefilter("ignore", UserWarning)
        return elastic_response(layout, trajectory, frame="tool0")


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def written(path) -> bool:
    data = path.read_bytes()
    return data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def data_lines(ax):
    """Lines that carry a time series or a path (not axhline/axvline markers)."""
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]


def test_plot_frf(tmp_path):
    m = pp.elastic_model("ur5", q=Q0)
    r = frf(m, input_frame="tool0", count=8)
    fig = plot_frf(r, tmp_path / "frf.png")
    assert written(tmp_path / "frf.png")
    am, ap = fig.axes
    assert len(fig.axes) == 2 and am.get_xscale() == am.get_yscale() == "log"
    (mag,) = data_lines(am)
    (phase,) = data_lines(ap)
    np.testing.assert_array_equal(mag.get_ydata(), r.magnitude)
    np.testing.assert_array_equal(phase.get_ydata(), r.phase_deg)  # the same degrees(angle(h))
    marks = [ln.get_xdata()[0] for ln in am.get_lines() if ln not in (mag,)]
    # the frequencies themselves; all 8 inside the default grid
    np.testing.assert_array_equal(marks, r.natural_frequencies_hz)
    assert len(ap.get_lines()) == 1 + r.modes_used
    with pytest.raises(pp.OptionError, match="> 0 Hz"):
        plot_frf(frf(m, input_frame="tool0", count=8, frequencies_hz=[0.0]))


def test_plot_deviation(response, tmp_path):
    fig = plot_deviation(response, tmp_path / "deviation.png")
    assert written(tmp_path / "deviation.png")
    a1, ar, a2 = fig.axes
    assert len(fig.axes) == 3
    # the rotations beside the translations (mrad)
    rots = data_lines(ar)
    assert [ln.get_label() for ln in rots] == ["rx", "ry", "rz"]
    np.testing.assert_array_equal(rots[1].get_ydata(), 1e3 * response.deviation[:, 4])
    assert ar.get_ylabel() == "rotation [mrad]"
    comps = data_lines(a1)
    assert [ln.get_label() for ln in comps] == ["ux", "uy", "uz"]
    np.testing.assert_array_equal(comps[2].get_ydata(), 1e3 * response.deviation[:, 2])
    assert len(a1.get_lines()) == 6  # three components and their static values (dashed)
    norm, residual = data_lines(a2)
    # the norm of the scaled vector against the scaled norm: a few roundings
    ref = 1e3 * np.linalg.norm(response.deviation[:, :3], axis=1)
    np.testing.assert_allclose(norm.get_ydata(), ref, rtol=8 * EPS, atol=0)
    assert len(residual.get_xdata()) == int((~response.moving).sum())
    # motion phase shaded in both panels, settling band in the lower one
    assert len(a1.patches) == 1 and len(a2.patches) == 2
    patch = a2.patches[1]
    band = patch.get_patch_transform().transform(patch.get_path().vertices)[:, 1]
    # through matplotlib's affine transform of the unit patch: a few roundings
    ref = 1e3 * 0.05 * response.peak_deviation_m
    np.testing.assert_allclose(band.max(), ref, rtol=8 * EPS, atol=0)
    assert response.settling_time_s is None  # the record ends before the band: no marker
    assert len(a2.get_lines()) == 2
    settled = dataclasses.replace(response, settling_time_s=0.02)
    lines = plot_deviation(settled).axes[2].get_lines()
    # t_stop + 0.02 s: one rounding
    assert len(lines) == 3 and lines[2].get_xdata()[0] == pytest.approx(0.12, rel=2 * EPS, abs=0)
    # a response within the band from the stop on says so, not "settles 0.0 ms"
    at_once = plot_deviation(dataclasses.replace(response, settling_time_s=0.0))
    assert "within the settling band from the stop on" in at_once.get_suptitle()


def test_plot_torques(response, tmp_path):
    fig = plot_torques(response, tmp_path / "torques.png")
    assert written(tmp_path / "torques.png")
    n = len(response.joints)
    panels = [ax for ax in fig.axes if ax.get_title()]
    twins = [ax for ax in fig.axes if not ax.get_title()]
    assert n == 6 and len(panels) == n and len(twins) == n
    for k, (ax, twin) in enumerate(zip(panels, twins)):
        rigid, elastic = data_lines(ax)
        np.testing.assert_array_equal(rigid.get_ydata(), response.rigid_torque[:, k])
        np.testing.assert_array_equal(elastic.get_ydata(), response.elastic_torque[:, k])
        assert ax.get_title() == response.joints[k] and ax.get_ylabel() == "[N m]"
        assert len(ax.patches) == 1  # the motion phase
        # the difference on its own axis: a few N m are invisible beside the torques
        (diff,) = twin.get_lines()
        np.testing.assert_array_equal(
            diff.get_ydata(), response.elastic_torque[:, k] - response.rigid_torque[:, k]
        )
        assert twin.get_ylabel() == "elastic - rigid [N m]"
    # four actuators (a PKM): the panels above the two empty cells show their time ticks
    four = dataclasses.replace(
        response,
        joints=response.joints[:4],
        rigid_torque=response.rigid_torque[:, :4],
        elastic_torque=response.elastic_torque[:, :4],
    )
    fig = plot_torques(four)
    fig.canvas.draw()
    panels = [ax for ax in fig.axes if ax.get_title()]
    for ax in panels[1:]:  # the top row's last two, and the one below the first
        assert any(t.get_text() for t in ax.get_xticklabels()), ax.get_title()


def test_plot_tool_path(response, tmp_path):
    fig = plot_tool_path(response, tmp_path / "path.png")
    assert written(tmp_path / "path.png")
    assert len(fig.axes) == 3
    rigid = response.rigid_position
    dev = response.deviation[:, :3]
    # default factor: the magnified peak deviation is 0.4 .. 1 x the share of the path extent
    # (the factor read back to 9 digits from the drawn path: its rounding, not its choice)
    elastic = data_lines(fig.axes[0])[1]
    factor = float(f"{(elastic.get_xdata()[-1] - rigid[-1, 0]) / dev[-1, 0]:.9g}")
    share = factor * np.linalg.norm(dev, axis=1).max() / np.ptp(rigid, axis=0).max()
    assert 0.4 * PATH_DEVIATION_SHARE <= share <= PATH_DEVIATION_SHARE
    assert f"magnified x{factor:g}" in fig.get_suptitle()
    fig = plot_tool_path(response, magnify=100)
    assert fig.get_suptitle().endswith("magnified x100")
    for ax, (i, j) in zip(fig.axes, ((0, 1), (0, 2), (1, 2))):
        r, e = data_lines(ax)
        np.testing.assert_array_equal(r.get_xydata(), rigid[:, [i, j]])
        np.testing.assert_array_equal(e.get_xydata(), (rigid + 100 * dev)[:, [i, j]])  # that sum
    with pytest.raises(pp.OptionError, match="magnify"):
        plot_tool_path(response, magnify=-1.0)
