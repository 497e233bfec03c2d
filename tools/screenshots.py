"""Documentation images of mode shapes: ``docs/img/<robot>_mode<k>.png``.

    python tools/screenshots.py                        # docs/img/ur5_mode1.png
    python tools/screenshots.py schoenflies_3t1r       # docs/img/schoenflies_3t1r_mode1.png
    python tools/screenshots.py ur5 --mode 2 --size 1200x800 --out /tmp

Each robot is built as ``pkm_pin.elastic_model(robot)`` (its shipped TOML beside the URDF if it
has one, else the embedded defaults) at its reference posture (UR5: a bent posture, its
reference one is a straight line). The mode is exported with
:class:`pkm_pin.viewer.Viewer` (no grid, light background) to a temporary HTML page, which
headless Chromium renders (``tools/headless_chromium.py``, WebGL on SwiftShader) with the
animation paused at a quarter period: the largest deflection, over the faint undeformed
skeleton. Needs Debian's ``chromium`` (``apt-get install chromium``) or ``PKM_PIN_CHROMIUM``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from headless_chromium import HeadlessPage, find_chromium  # noqa: E402

import pkm_pin as pp  # noqa: E402
from pkm_pin.viewer import Viewer  # noqa: E402

BACKGROUND = ((1.0, 1.0, 1.0), (0.82, 0.85, 0.9))
#: postures shown for robots whose reference posture is a straight line (UR5: all zeros)
POSTURES = {"ur5": [0.0, -1.2, 1.5, -0.3, 1.57, 0.0]}
HIDE_CONTROLS = "document.querySelectorAll('.dg.main').forEach(e => e.style.display = 'none'); true"


def screenshot(
    robot: str,
    mode: int = 1,
    out: Path = ROOT / "docs" / "img",
    size=(1200, 800),
    amplitude: float | None = None,
    q=None,
) -> Path:
    """Render mode ``mode`` of ``robot`` at its largest deflection to ``out/<robot>_mode<mode>.png``
    (at ``q``, default :data:`POSTURES` or the robot's reference posture)."""
    model = pp.elastic_model(robot, q=POSTURES.get(robot) if q is None else q)
    modes = pp.compute_modes(model, mode)
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{Path(robot).stem}_mode{mode}.png"
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "page.html"
        with Viewer(model, grid=False, background=BACKGROUND) as v:
            (folder,) = v.add_modes(modes, [mode], amplitude=amplitude)
            v.save_html(page)
            info = v.views[folder]
        with HeadlessPage(page, size=size) as p:
            p.wait_for_animation()
            p.eval(HIDE_CONTROLS)
            p.seek(0.25 * v.period)  # sin = 1: the largest deflection
            target.write_bytes(p.screenshot())
    print(f"{target}: {folder}, largest nodal translation shown {info.peak_translation:.3g} m")
    return target


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("robots", nargs="*", default=["ur5"], help="robot names (default: ur5)")
    ap.add_argument("--mode", type=int, default=1, help="mode number (default 1)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="output folder")
    ap.add_argument("--size", default="1200x800", help="image size WxH in px")
    ap.add_argument("--amplitude", type=float, help="largest nodal translation shown (m)")
    args = ap.parse_args(argv)
    if find_chromium() is None:
        print(
            "screenshots: no Chromium (apt-get install chromium, or set PKM_PIN_CHROMIUM)",
            file=sys.stderr,
        )
        return 2
    w, h = (int(x) for x in args.size.lower().split("x"))
    for robot in args.robots:
        screenshot(robot, args.mode, args.out, (w, h), args.amplitude)
    return 0


if __name__ == "__main__":
    sys.exit(main())
