"""Plots a person would rather look at than read: frequency maps by layers, spectra,
receptances (Bode) and elastic responses along a motion (deviation, torques, tool path).

matplotlib is imported lazily (an optional dependency: ``pip install 'pkm_pin[plot]'``).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.errors import OptionError
from pkm_pin.options import check_positive
from pkm_pin.output.figures import pyplot, save, shade_motion

#: default magnification of the tool-path plot: the largest magnified deviation is about this
#: fraction of the path's largest extent (rounded down to 1, 2 or 5 times a power of ten)
PATH_DEVIATION_SHARE = 0.15
#: deviations are drawn in mm (a scale factor of the plots only; results stay in m)
_MM = 1e3


def plot_spectrum(freqs: dict, path=None, title: str = "natural frequencies"):
    """Bar chart comparing spectra: ``{label: (k,) frequencies in Hz}``."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    labels = list(freqs)
    k = max(len(v) for v in freqs.values())
    w = 0.8 / len(labels)
    for i, lab in enumerate(labels):
        v = np.asarray(freqs[lab])
        ax.bar(np.arange(1, v.size + 1) + (i - (len(labels) - 1) / 2) * w, v, w, label=lab)
    ax.set_xlabel("mode")
    ax.set_ylabel("f [Hz]")
    ax.set_xticks(np.arange(1, k + 1))
    ax.legend()
    ax.set_title(title)
    fig.tight_layout()
    if path is not None:
        save(fig, path)
    return fig


def plot_frf(frf, path=None, title: str | None = None):
    """Bode plot of a receptance: ``|H|`` log-log above, phase (degrees) below, the natural
    frequencies of the modes used marked by dotted vertical lines.

    Args:
        frf: a :class:`~pkm_pin.analysis.frequency_response.FRF` (its selected
            ``output``/``input`` entry).
        path: write a PNG there (else only return the figure).
        title: figure title (default: the pair, the frames and the damping).

    Returns:
        The matplotlib figure (two axes).
    """
    plt = pyplot()
    f = np.asarray(frf.frequencies_hz)
    keep = f > 0  # a log axis cannot show f = 0 (H(0) is frf.static_compliance)
    if not keep.any():
        raise OptionError("a Bode plot needs frequencies > 0 Hz")
    f, h = f[keep], frf.response[keep]
    fig, (am, ap) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.5), layout="constrained")
    am.loglog(f, np.abs(h), color="C0", label=f"{frf.output}/{frf.input}")
    top = float(np.max(frf.natural_frequencies_hz))
    if f.max() > top:  # the modal sum holds no mode above the highest one used
        for ax in (am, ap):
            label = "above the modes used" if ax is am else None
            ax.axvspan(top, f.max(), color="0.93", zorder=0, label=label)
    ap.semilogx(f, np.degrees(np.angle(h)), color="C0")
    inside = [fi for fi in frf.natural_frequencies_hz if f.min() <= fi <= f.max()]
    for k, fi in enumerate(inside):
        for ax in (am, ap):
            ax.axvline(
                fi,
                color="0.5",
                ls=":",
                lw=0.8,
                label="natural frequencies" if (k == 0 and ax is am) else None,
            )
    am.set_ylabel(f"|{frf.quantity}| [{frf.unit}]")
    ap.set_ylabel("phase [deg]")
    ap.set_yticks([-180, -90, 0, 90, 180])
    ap.set_ylim(-190, 190)
    ap.set_xlabel("f [Hz]")
    am.legend(loc="best", fontsize=8)
    for ax in (am, ap):
        ax.grid(True, which="both", alpha=0.3)
    same = frf.input_frame == frf.output_frame
    where = frf.input_frame if same else f"{frf.output_frame} / {frf.input_frame}"
    fig.suptitle(
        title
        or f"{frf.quantity} {frf.output}/{frf.input} at {where}  (zeta = "
        f"{frf.damping:g}, {frf.modes_used} modes up to {top:.4g} Hz + static correction)",
        fontsize=10,
    )
    return save(fig, path)


def _band(response) -> float:
    """Settling band ratio of the response (its options', else the default 0.05)."""
    return float(getattr(response.options, "band", 0.05))


def plot_deviation(response, path=None, title: str | None = None):
    """Deviation of the response's frame from its rigid motion against time.

    Above: ``ux, uy, uz`` (mm), dashed at the static deviation of the final pose; then the
    rotations ``rx, ry, rz`` (mrad); below: ``|u|`` and, after the stop, ``|u - u_static|``
    with the settling band (``band x peak_deviation_m``) and the settling time. The motion
    phase is shaded.

    Args:
        response: a :class:`~pkm_pin.analysis.response.Response`.
        path: write a PNG there (else only return the figure).
        title: figure title (default: the frame, the peak and the settling time).

    Returns:
        The matplotlib figure (three axes).
    """
    plt = pyplot()
    t, u = response.t, response.deviation[:, :3] * _MM
    rot = response.deviation[:, 3:] * 1e3
    stat = np.asarray(response.static_deviation)[:3] * _MM
    fig, (a1, ar, a2) = plt.subplots(3, 1, sharex=True, figsize=(7.5, 7.5), layout="constrained")
    for ax in (a1, ar, a2):
        shade_motion(ax, response)
    for i, c in enumerate("xyz"):
        ar.plot(t, rot[:, i], color=f"C{i}", label=f"r{c}")
    ar.set_ylabel("rotation [mrad]")
    ar.legend(loc="best", fontsize=8, ncols=3)
    for i, c in enumerate("xyz"):
        a1.plot(t, u[:, i], color=f"C{i}", label=f"u{c}")
        a1.axhline(
            stat[i], color=f"C{i}", ls="--", lw=0.8, label="static (final pose)" if i == 0 else None
        )
    a1.set_ylabel("deviation [mm]")
    a1.legend(loc="best", fontsize=8, ncols=2)
    a2.plot(t, np.linalg.norm(u, axis=1), color="k", label="|u|")
    after = ~response.moving
    band = _band(response) * response.peak_deviation_m * _MM
    if after.any():
        a2.plot(
            t[after],
            np.linalg.norm(u[after] - stat, axis=1),
            color="C3",
            label="|u - u_static| after the stop",
        )
        a2.add_patch(
            plt.Rectangle(
                (response.t_stop, 0.0),
                t[-1] - response.t_stop,
                band,
                color="C2",
                alpha=0.2,
                label=f"settling band ({_band(response):g} x peak)",
            )
        )
    if response.settling_time_s is not None:
        a2.axvline(response.t_stop + response.settling_time_s, color="C2", ls="--", label="settled")
    a2.set_ylabel("|deviation| [mm]")
    a2.set_xlabel("t [s]")
    a2.legend(loc="best", fontsize=8)
    ts = response.settling_time_s
    settle = (
        "not settled in the record"
        if ts is None
        else "within the settling band from the stop on"
        if ts == 0
        else f"settles {ts * 1e3:.1f} ms after the stop"
    )
    fig.suptitle(
        title
        or f"deviation of {response.frame}: peak "
        f"{response.peak_deviation_m * _MM:.3g} mm, {settle}",
        fontsize=10,
    )
    return save(fig, path)


def _torque_unit(response, joint: str) -> str:
    """``N`` for a prismatic joint, ``N m`` for a revolute one, ``N m | N`` if unknown."""
    robot = getattr(response.layout, "robot", None)
    if robot is None or not robot.model.existJointName(joint):
        return "N m | N"
    short = robot.model.joints[robot.model.getJointId(joint)].shortname()
    prismatic = "Prismatic" in short or short in ("JointModelPX", "JointModelPY", "JointModelPZ")
    return "N" if prismatic else "N m"


def plot_torques(response, path=None, title: str | None = None):
    """Actuator torques (forces) along the motion, rigid (solid) vs elastic (dashed), and
    their difference on a second axis (its own scale: a few N m beside hundreds), one panel
    per actuated joint, the motion phase shaded.

    Args:
        response: a :class:`~pkm_pin.analysis.response.Response`.
        path: write a PNG there (else only return the figure).
        title: figure title.

    Returns:
        The matplotlib figure (one axes per actuated joint; unused grid cells are removed).
    """
    plt = pyplot()
    names = list(response.joints)
    if not names:
        raise OptionError("the response has no actuated joints: no torques to plot")
    n = len(names)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig, axs = plt.subplots(
        rows,
        cols,
        sharex=True,
        squeeze=False,
        layout="constrained",
        figsize=(3.6 * cols + 0.8, 2.6 * rows + 0.6),
    )
    for k, name in enumerate(names):
        ax = axs[k // cols][k % cols]
        shade_motion(ax, response)
        unit = _torque_unit(response, name)
        ax.plot(response.t, response.rigid_torque[:, k], color="C0", label="rigid")
        ax.plot(response.t, response.elastic_torque[:, k], color="C3", ls="--", label="elastic")
        diff = ax.twinx()  # the difference, invisible at the torques' scale, on its own axis
        diff.plot(
            response.t,
            response.elastic_torque[:, k] - response.rigid_torque[:, k],
            color="C2",
            lw=0.9,
            label="elastic - rigid",
        )
        diff.set_ylabel(f"elastic - rigid [{unit}]", color="C2", fontsize=8)
        diff.tick_params(axis="y", colors="C2", labelsize=7)
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(f"[{unit}]")
        if k // cols == rows - 1 or k + cols >= n:
            ax.set_xlabel("t [s]")
            ax.xaxis.set_tick_params(labelbottom=True)  # the cell below it is empty
    for k in range(n, rows * cols):
        fig.delaxes(axs[k // cols][k % cols])
    lines = axs[0][0].get_lines() + diff.get_lines()[:1]
    axs[0][0].legend(lines, [x.get_label() for x in lines], loc="best", fontsize=7)
    fig.suptitle(title or "actuator torques: rigid vs elastic", fontsize=10)
    return save(fig, path)


def _nice_factor(x: float) -> float:
    """Largest 1, 2 or 5 times a power of ten that is <= x (at least 1)."""
    if not np.isfinite(x) or x <= 1:
        return 1.0
    e = 10.0 ** np.floor(np.log10(x))
    return float(max(m for m in (1, 2, 5) if m * e <= x) * e)


def plot_tool_path(response, path=None, magnify: float | None = None, title: str | None = None):
    """Rigid vs elastic path of the response's frame in three views (x-y, x-z, y-z).

    The elastic path is drawn as ``rigid + magnify * u`` so that the deviation is visible.

    Args:
        response: a :class:`~pkm_pin.analysis.response.Response`.
        path: write a PNG there (else only return the figure).
        magnify: deviation magnification (> 0); default such that the largest magnified
            deviation is about ``PATH_DEVIATION_SHARE`` of the path's largest extent.
        title: figure title (default names the frame and the magnification).

    Returns:
        The matplotlib figure (three axes).
    """
    plt = pyplot()
    rigid = np.asarray(response.rigid_position)
    dev = np.asarray(response.deviation)[:, :3]
    if magnify is None:
        extent = float(np.ptp(rigid, axis=0).max())
        peak = float(np.linalg.norm(dev, axis=1).max())
        magnify = _nice_factor(PATH_DEVIATION_SHARE * extent / peak) if peak > 0 else 1.0
    else:
        magnify = check_positive("magnify", magnify)
    elastic = rigid + magnify * dev
    fig, axs = plt.subplots(1, 3, figsize=(12, 4.2), layout="constrained")
    for ax, (i, j) in zip(axs, ((0, 1), (0, 2), (1, 2))):
        a, b = "xyz"[i], "xyz"[j]
        ax.plot(rigid[:, i], rigid[:, j], color="C0", label="rigid")
        ax.plot(
            elastic[:, i],
            elastic[:, j],
            color="C3",
            lw=0.9,
            label=f"elastic (deviation x{magnify:g})",
        )
        ax.scatter(rigid[:1, i], rigid[:1, j], color="k", s=12, zorder=3, label="start")
        ax.set_xlabel(f"{a} [m]")
        ax.set_ylabel(f"{b} [m]")
        ax.set_title(f"{a}-{b}", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
    axs[0].legend(loc="best", fontsize=8)
    fig.suptitle(
        title or f"path of {response.frame}: rigid vs elastic, deviation magnified x{magnify:g}",
        fontsize=10,
    )
    return save(fig, path)
