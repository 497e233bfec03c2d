"""End to end in a real browser: the exported page, opened from disk, renders and plays.

How. ``pkm-pin animate ur5 --modes 1-2 --html`` writes the page. Debian's headless Chromium
(``/usr/bin/chromium``) opens it as ``file://`` with ``tools/headless_chromium.py (CHROMIUM_FLAGS)``
(``--headless --no-sandbox --disable-gpu --disable-background-networking
--disable-component-update --disable-sync --no-first-run --disable-quic
--use-angle=swiftshader --enable-unsafe-swiftshader``, a fresh ``--user-data-dir``, and a
DevTools port on 127.0.0.1). Over the DevTools protocol the test

1. waits until the page has run its embedded meshcat commands (the animation is loaded);
2. reads the animation clock twice, 0.4 s apart: it is playing and advancing on its own;
3. pauses it at t = T/4 and t = 3T/4 (mode 1 at +a phi and -a phi) and takes a screenshot of
   each, then hides the robot (``/meshcat`` invisible) for a background-only screenshot.

Asserted: the robot covers a good fraction of the picture (pixels differing from the
background-only one), the two animation times give different pictures, and seeking back to
T/4 gives the first picture again.
"""

from __future__ import annotations

import io
import time
from pathlib import Path

import numpy as np
import pytest
from headless_chromium import HeadlessPage, find_chromium, page_animation

from pkm_pin.cli import main

CHROMIUM = "/usr/bin/chromium"
pytestmark = pytest.mark.skipif(
    not Path(CHROMIUM).is_file(),
    reason=f"needs Debian's headless Chromium at {CHROMIUM} (apt-get install -y chromium)",
)
Image = pytest.importorskip("PIL.Image")


def pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def changed(a: np.ndarray, b: np.ndarray, tol: int = 24) -> float:
    """Fraction of pixels whose colour differs by more than ``tol`` (max over RGB)."""
    return float((np.abs(a - b).max(axis=2) > tol).mean())


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    path = tmp_path_factory.mktemp("browser") / "ur5_modes.html"
    assert main(["animate", "ur5", "--modes", "1-2", "--html", str(path)]) == 0
    return path


def test_page_renders_and_plays_from_disk(page):
    anim = page_animation(page.read_text(encoding="utf-8"))
    period = (
        anim["animations"][0]["clip"]["tracks"][0]["keys"][-1]["time"]
        / anim["animations"][0]["clip"]["fps"]
    )
    assert find_chromium() is not None
    with HeadlessPage(page, size=(640, 480), chromium=CHROMIUM, timeout=60) as browser:
        assert browser.eval("location.protocol") == "file:"
        n = browser.wait_for_animation()
        assert n == len(anim["animations"])
        first = browser.animation_state()
        time.sleep(0.4)
        second = browser.animation_state()
        assert first["playing"] and second["playing"]
        assert first["duration"] == pytest.approx(period)
        assert second["time"] != first["time"]  # the clock runs (it loops: the time may wrap)

        browser.seek(0.25 * period)  # mode 1 at +a phi
        up = pixels(browser.screenshot())
        browser.seek(0.75 * period)  # mode 1 at -a phi
        down = pixels(browser.screenshot())
        browser.seek(0.25 * period)  # back to +a phi: the picture depends on the time only
        again = pixels(browser.screenshot())
        browser.eval(
            "viewer.scene_tree.find(['meshcat']).object.visible = false; viewer.set_dirty(); true"
        )
        empty = pixels(browser.screenshot())

    assert up.shape == (480, 640, 3)
    robot = changed(up, empty)
    assert robot > 0.05, f"robot covers only {robot:.1%} of the picture"
    motion = changed(up, down)
    assert motion > 0.02, f"only {motion:.2%} of the pixels change between t = T/4 and 3T/4"
    back = changed(up, again)
    assert back < 1e-3 * motion, f"{back:.2%} of the pixels differ between two views of t = T/4"
