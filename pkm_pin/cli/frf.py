"""``pkm-pin frf``: the frequency response between a wrench at one frame and a displacement at
another (receptance, mobility or accelerance), a Bode plot and a CSV.

Examples::

    pkm-pin frf ur5 --frame tool0 --input Fz --output uz --plot frf.png --json
    pkm-pin frf ur5 --frame tool0 --range 20..400 --points 800 --quantity accelerance --csv a.csv
"""

from __future__ import annotations

import argparse
import re

import numpy as np

from pkm_pin.cli.options import emit, load_model, positive
from pkm_pin.cli.outputs import output_path, write_safely
from pkm_pin.errors import OptionError

__all__ = ["register"]

#: the most frequencies a response is evaluated at
MAX_POINTS = 100_000


def frequency_range(text: str) -> tuple[float, float]:
    """``"F0..F1"`` (Hz): 0 <= F0 < F1, both finite."""
    m = re.fullmatch(r"\s*([^.\s][^\s]*?)\s*\.\.\s*([^\s]+)\s*", text)
    try:
        lo, hi = (float(v) for v in m.groups()) if m else (None, None)
    except ValueError:
        lo = hi = None
    if lo is None or not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
        raise argparse.ArgumentTypeError(f"expected F0..F1 in Hz with 0 <= F0 < F1, got {text!r}")
    return lo, hi


def register(sub, add) -> None:
    """Add the ``frf`` sub-command (``add``: the model-options helper)."""
    p = add(
        "frf",
        cmd_frf,
        "frequency response (receptance, mobility or accelerance) between a wrench component "
        "at one frame and a displacement component at another, from the modes with modal "
        "damping and the static correction of the truncated modes (H(0) = the static "
        "compliance)",
    )
    p.add_argument("--frame", required=True, help="frame where the wrench is applied (input)")
    p.add_argument("--output-frame", help="frame whose displacement is measured (default --frame)")
    p.add_argument("--input", default="Fz", help="Fx Fy Fz Cx Cy Cz (default Fz)")
    p.add_argument("--output", default="uz", help="ux uy uz rx ry rz (default uz)")
    p.add_argument(
        "--quantity",
        choices=("receptance", "mobility", "accelerance"),
        default="receptance",
        help="displacement (default), velocity (j w H) or acceleration (-w^2 H) per unit input",
    )
    p.add_argument("--damping", type=float, default=0.02, help="modal damping ratio")
    p.add_argument("--count", type=positive(int), default=20, help="modes used (default 20)")
    p.add_argument(
        "--range",
        type=frequency_range,
        metavar="F0..F1",
        help="frequencies (Hz), log-spaced (linear from 0 Hz); default f1/10 to 1.25 x the "
        "highest mode used (the modal sum holds nothing above it)",
    )
    p.add_argument(
        "--points",
        type=positive(int),
        default=400,
        help=f"number of frequencies (default %(default)s, at most {MAX_POINTS})",
    )
    p.add_argument("--plot", metavar="PNG", help="write the Bode plot there")
    p.add_argument("--csv", metavar="CSV", help="f_hz, magnitude, phase_deg, real, imag there")


def _grid(args, natural_hz):
    from pkm_pin.analysis.frequency_response import default_frequencies

    if args.points > MAX_POINTS or args.points < 2:
        raise OptionError(f"--points must be in 2..{MAX_POINTS}, got {args.points}")
    if args.range is None:
        return default_frequencies(natural_hz, args.points)
    lo, hi = args.range
    if lo == 0:
        return np.linspace(0.0, hi, args.points)
    f = np.logspace(np.log10(lo), np.log10(hi), args.points)
    f[0], f[-1] = lo, hi  # the ends as given (logspace rounds them)
    return f


def cmd_frf(args) -> int:
    """``pkm-pin frf``: a frequency response between two frames, Bode plot and CSV."""
    from pkm_pin.analysis.frequency_response import frf
    from pkm_pin.analysis.modal import compute_modes

    plot = output_path(args.plot, (".png",), "--plot")
    csv_path = output_path(args.csv, (".csv",), "--csv")
    model, info = load_model(args)
    modes = compute_modes(model, args.count)
    h = frf(
        model,
        input_frame=args.frame,
        output_frame=args.output_frame,
        input=args.input,
        output=args.output,
        damping=args.damping,
        modes=modes,
        frequencies_hz=_grid(args, modes.frequencies_hz) if modes.n_zero == 0 else None,
        quantity=args.quantity,
    )
    if plot is not None:
        from pkm_pin.output.plots import plot_frf

        plot = write_safely(plot, lambda p: plot_frf(h, p), "--plot")
    if csv_path is not None:
        csv_path = write_safely(csv_path, h.save_csv, "--csv")
    info.update(h.to_dict())
    info["plot"] = None if plot is None else str(plot)
    info["csv"] = None if csv_path is None else str(csv_path)
    mag, f = h.magnitude, h.frequencies_hz
    peak = int(np.argmax(mag))
    text = "\n".join(
        [
            f"robot {info['robot']}: {h.quantity} {args.output} at "
            f"{args.output_frame or args.frame} / {args.input} at {args.frame} ({h.unit}), "
            f"zeta {args.damping}, {h.modes_used} modes up to "
            f"{h.natural_frequencies_hz.max():.4g} Hz",
            f"  {mag.size} frequencies {f[0]:.4g}..{f[-1]:.4g} Hz; static receptance "
            f"{info['static']:.4g}; largest |{h.quantity}| {mag[peak]:.4g} {h.unit} at "
            f"{f[peak]:.4g} Hz",
            *([f"  plot: {plot}"] if plot else []),
            *([f"  csv: {csv_path}"] if csv_path else []),
        ]
    )
    return emit(args, info, text)
