"""Driver of the generator: write a built mechanism's files and read them back with the
package, and the command line of ``urdf/make_pkms.py``."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pkm_pin.robot import load_robot

from .checks import check
from .delta import DL_WORKSPACE, delta
from .five_bar import F5_WORKSPACE, five_bar
from .model import Mechanism
from .pose_solver import build
from .schoenflies import S3_WORKSPACE, schoenflies
from .toml_writer import check_toml, toml_text
from .urdf_writer import urdf_text

URDF_DIR = Path(__file__).resolve().parents[1]  # the repository's urdf/ folder


def write(mech: Mechanism, out: Path) -> Path:
    """Write ``<out>/<name>.urdf`` and ``.toml``, then read them back with the package: the TOML
    with ``pkm_pin.spec``, the URDF with ``load_robot``, whose closed poses must match.

    Returns:
        The URDF path.
    """
    path, text = out / f"{mech.name}.urdf", toml_text(mech)
    path.write_text(urdf_text(mech), encoding="utf-8")
    check_toml(mech, text)
    path.with_suffix(".toml").write_text(text, encoding="utf-8")
    robot = load_robot(path, geometry=False)
    for name, q in mech.solved.items():
        assert np.allclose(robot.poses[name], q, rtol=0.0, atol=1e-9), (mech.name, name)
    return path


def main(argv=None, description: str | None = None) -> None:
    """Command line: write the robots (and with ``--variants`` the variants) into ``--out``.

    Args:
        argv: Arguments (None: ``sys.argv[1:]``).
        description: Help text of the command (``urdf/make_pkms.py`` gives its own).
    """
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--out", type=Path, default=URDF_DIR, help="output folder (default: urdf/)")
    ap.add_argument("--check", action="store_true", help="print closure and workspace checks")
    ap.add_argument(
        "--variants",
        action="store_true",
        help="also write the non-shipped variants (schoenflies_3t1r_pinwheel); use with --out",
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    samples = {
        "schoenflies_3t1r": S3_WORKSPACE,
        "schoenflies_3t1r_pinwheel": S3_WORKSPACE,
        "five_bar": F5_WORKSPACE,
        "delta": DL_WORKSPACE,
    }
    makers = [schoenflies, five_bar, delta]
    if args.variants:
        makers.append(lambda: schoenflies("pinwheel"))
    for make in makers:
        mech = build(make())
        path = write(mech, args.out)
        print(
            f"wrote {args.out / mech.name}.urdf/.toml: {len(mech.movable())} tree joints, "
            f"{len(mech.loops)} loop joints"
        )
        if args.check:
            check(path, mech, samples[mech.name])
