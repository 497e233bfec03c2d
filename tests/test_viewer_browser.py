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

What the page shows, against outside truth. A page of modes 1 and 2 of the UR5 at a bent
pose with a given factor ``a`` is opened offline (no network at all); the keyframe tracks that
three.js plays (read in the browser) must hold, for the marker of node ``k`` at keyframe
``f`` (time ``f T / N``, ``N = 32``), the position ``c_k + a sin(2 pi f / N) u_k`` and the
quaternion of the rotation vector ``a sin(2 pi f / N) r_k`` (``[sin(t/2) e, cos(t/2)]``), with
``c_k`` from pinocchio's forward kinematics here (``oMi[joint].act(local)``) and ``[u_k r_k]``
the mode's nodal shape; after seeking to ``T/4`` the markers' positions in the scene graph
must be ``c_k + a u_k``. Tolerance: three.js keeps keyframe values as float32
(``KeyframeTrack`` converts them to a ``Float32Array``), the float32 nearest the page's float64
value, so each component is within half a float32 spacing of it (``2^-24 |x|``: 0.03 um at
0.5 m), plus 1e-12 m for the float64 round-off between the package and this test (~1e-15 m).
"""

from __future__ import annotations

import io
import json
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from headless_chromium import HeadlessPage, find_chromium, page_animation

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.viewer import Viewer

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
        assert first["duration"] == pytest.approx(period, rel=1e-6, abs=0)  # JSON, float32 times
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


#: a bent UR5 pose (rad) and the factor of each mode shown (on the mass-normalised shapes)
BENT = [0.3, -1.0, 1.2, -0.5, 1.2, 0.2]
FACTORS = {1: 0.05, 2: 0.03}
#: the tracks three.js plays for each path of a JSON list: {track name: [times, values]}
TRACKS = """(paths => paths.map(p => {
  const o = viewer.scene_tree.find(p.split('/').filter(s => s)).object;
  const a = viewer.animator.actions.find(x => x.getRoot() === o), out = {};
  a.getClip().tracks.forEach(t => { out[t.name] = [Array.from(t.times), Array.from(t.values)]; });
  return out; }))(%s)"""
#: the position of the object under each path of a JSON list, in its parent's frame (m)
POSITIONS = """(paths => paths.map(p => viewer.scene_tree.find(p.split('/').filter(s => s))
  .object.position.toArray()))(%s)"""


def float32_tol(want) -> np.ndarray:
    """Half the float32 spacing at each |value|, plus 1e-12 (see the module docstring)."""
    return np.spacing(np.abs(np.asarray(want, np.float32))).astype(float) / 2 + 1e-12


@pytest.fixture(scope="module")
def bent(tmp_path_factory):
    robot = pp.load_robot("ur5")
    layout = pp.build_layout(robot, pp.default_spec(robot))
    model = pp.build_model(layout, BENT)
    modes = pp.compute_modes(model, 2)
    path = tmp_path_factory.mktemp("fk") / "ur5_bent.html"
    with Viewer(model) as v:
        for k, a in FACTORS.items():
            v.add_modes(modes, [k], factor=a)
        v.save_html(path)
        folders = {k: f for k, f in zip(FACTORS, v.views)}
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, np.array(BENT))
    rest = np.array(
        [
            data.oMi[int(j)].act(np.asarray(p, float))
            for j, p in zip(layout.node_joint, layout.node_local)
        ]
    )
    return path, folders, rest, modes


def test_the_page_shows_fk_plus_factor_times_mode_shape(bent):
    path, folders, rest, modes = bent
    anim = page_animation(path.read_text(encoding="utf-8"))
    marker = {k: f"/meshcat/{f}/skeleton/nodes/" for k, f in folders.items()}
    paths = [
        a["path"]
        for a in anim["animations"]
        if any(a["path"].startswith(m) for m in marker.values())
    ]
    assert len(paths) == 2 * len({p.rsplit("/", 1)[1] for p in paths}) > 20
    with HeadlessPage(path, size=(480, 360), chromium=CHROMIUM, timeout=60, offline=True) as b:
        b.wait_for_animation()
        tracks = b.eval(TRACKS % json.dumps(paths))
        b.seek(0.25 * 2.0)  # T/4: every mode at +a phi
        shown = b.eval(POSITIONS % json.dumps(paths))
    N, period = 32, 2.0
    f = np.arange(N + 1)
    s = np.sin(2 * np.pi * f / N)
    for p, tr, at_quarter in zip(paths, tracks, shown):
        mode = next(k for k, m in marker.items() if p.startswith(m))
        node = int(p.rsplit("/", 1)[1])
        a, (u, r) = FACTORS[mode], np.split(modes.nodal[mode - 1][node], 2)
        times, pos = np.array(tr[".position"][0]), np.array(tr[".position"][1]).reshape(-1, 3)
        assert np.array_equal(times, (f * period / N).astype(np.float32)), p
        want = rest[node] + a * s[:, None] * u
        assert (np.abs(pos - want) <= float32_tol(want)).all(), (p, np.abs(pos - want).max())
        theta = a * s[:, None] * r
        t = np.linalg.norm(theta, axis=1, keepdims=True)
        e = np.divide(theta, t, out=np.zeros_like(theta), where=t > 0)
        want_q = np.hstack([np.sin(t / 2) * e, np.cos(t / 2)])
        quat = np.array(tr[".quaternion"][1]).reshape(-1, 4)
        assert (np.abs(quat - want_q) <= float32_tol(want_q)).all(), (
            p,
            np.abs(quat - want_q).max(),
        )
        want = rest[node] + a * u  # the scene graph at T/4 (keyframe N/4 exactly)
        assert (np.abs(np.array(at_quarter) - want) <= float32_tol(want)).all(), p


def test_the_page_panel_names_the_modes_and_switches_them(page):
    """The page's own panel (pkm_pin.viewer.panel): the robot, its modes with their
    frequencies, the magnification; choosing mode 2 shows it alone and changes the picture;
    pause stops the clock."""
    anim = page_animation(page.read_text(encoding="utf-8"))
    clip = anim["animations"][0]["clip"]
    period = clip["tracks"][0]["keys"][-1]["time"] / clip["fps"]
    with HeadlessPage(page, size=(640, 480), chromium=CHROMIUM, timeout=60) as browser:
        browser.wait_for_animation()
        browser.wait_for("window.pkm_pin_panel !== undefined")
        text = browser.eval("document.getElementById('pkm-pin-panel').innerText")
        options = browser.eval(
            "Array.from(document.querySelectorAll('#pkm-pin-view option')).map(o => o.text)"
        )
        assert "ur5" in text and "shape x a" in text and "largest translation shown" in text
        assert options == ["mode 1 - 56.23 Hz", "mode 2 - 59.8 Hz"]
        visible = (
            "['modes/mode 1 (56.23 Hz)', 'modes/mode 2 (59.80 Hz)'].map(p => "
            "viewer.scene_tree.find(['meshcat'].concat(p.split('/'))).object.visible)"
        )
        assert browser.eval(visible) == [True, False]
        browser.seek(0.25 * period)  # mode 1 at +a phi_1
        before = pixels(browser.screenshot())
        browser.eval(
            "var s = document.getElementById('pkm-pin-view'); s.value = '1';"
            " s.dispatchEvent(new Event('change')); true"
        )
        assert browser.eval(visible) == [False, True]
        assert "59.8" not in browser.eval("document.getElementById('pkm-pin-note').innerText")
        browser.seek(0.25 * period)  # mode 2 at +a phi_2
        after = pixels(browser.screenshot())
        for _ in range(2):  # the button flips the clock and says what it will do next
            was = browser.eval("viewer.animator.playing")
            browser.eval("document.getElementById('pkm-pin-play').click(); true")
            assert browser.eval("viewer.animator.playing") is (not was)
            label = browser.eval("document.getElementById('pkm-pin-play').textContent")
            assert label == ("play" if was else "pause")
    switched = changed(before, after)
    assert switched > 0.005, f"only {switched:.2%} of the pixels change with the mode shown"


#: per action: its clip's position and quaternion tracks' values (the first of each)
TRACK_VALUES = """viewer.animator.actions.map(a => {
  const t = a.getClip().tracks, p = t.find(x => x.name.endsWith('.position')),
    q = t.find(x => x.name.endsWith('.quaternion'));
  return [Array.from(p.values), Array.from(q.values)]; })"""


def _angles(q, q0):
    """Rotation angles (rad) of the keyframe quaternions q (k, 4) [x y z w] from q0 (4,)."""
    from scipy.spatial.transform import Rotation

    return (Rotation.from_quat(q) * Rotation.from_quat(q0).inv()).magnitude()


def test_the_amplitude_slider_scales_every_keyframe(page):
    """Amplitude x2: each position's motion from the rest key doubles, each rotation's angle
    from the rest orientation doubles (float32 values: within a few float32 spacings)."""
    with HeadlessPage(page, size=(640, 480), chromium=CHROMIUM, timeout=60) as b:
        b.wait_for_animation()
        b.wait_for("window.pkm_pin_panel !== undefined")
        before = b.eval(TRACK_VALUES)
        b.eval(
            "var s = document.getElementById('pkm-pin-amp'); s.value = '2';"
            " s.dispatchEvent(new Event('input')); true"
        )
        after = b.eval(TRACK_VALUES)
        assert b.eval("document.getElementById('pkm-pin-amp-value').textContent") == "x 2"
    moved = 0
    for (p0, q0), (p1, q1) in zip(before, after):
        p0, p1 = np.array(p0).reshape(-1, 3), np.array(p1).reshape(-1, 3)
        tol = 4 * 2.0**-23 * (np.abs(p0).max() + 1e-30)  # float32 values
        np.testing.assert_allclose(p1 - p0[0], 2 * (p0 - p0[0]), rtol=0, atol=tol)
        q0, q1 = np.array(q0).reshape(-1, 4), np.array(q1).reshape(-1, 4)
        a0, a1 = _angles(q0, q0[0]), _angles(q1, q1[0])
        # each angle read from float32 quaternions: within ~4 float32 spacings (2^-24) of its
        # value; a1 - 2 a0 adds three of them and a1's own rounding when the page stored it
        np.testing.assert_allclose(a1, 2 * a0, rtol=0, atol=16 * 2.0**-24)
        moved += int(np.abs(p0 - p0[0]).max() > 0)
    assert moved > 10


def test_the_live_page_carries_the_panel(tmp_path):
    """The served viewer's live page (``panel.live_url``: the viewer's own server, same origin
    as its websocket) shows the panel of its views, and the panel switches the live scene."""
    from pkm_pin.viewer.panel import live_url

    model = pp.elastic_model("ur5")
    modes = pp.compute_modes(model, 2)
    with Viewer(model, meshes=False) as v:
        v.add_modes(modes, [1, 2])
        url = live_url(v)
        assert url.startswith("http://127.0.0.1:") and url.endswith("/pkm-pin/live.html")
        redirect = tmp_path / "live.html"
        redirect.write_text(f"<script>location.replace({json.dumps(url)})</script>")
        with HeadlessPage(redirect, size=(640, 480), chromium=CHROMIUM, timeout=60) as b:
            assert b.eval("location.href") == url
            b.wait_for("window.pkm_pin_panel !== undefined")
            options = b.eval(
                "Array.from(document.querySelectorAll('#pkm-pin-view option')).map(o => o.text)"
            )
            assert options == ["mode 1 - 56.23 Hz", "mode 2 - 59.8 Hz"]
            visible = (
                "['modes/mode 1 (56.23 Hz)', 'modes/mode 2 (59.80 Hz)'].map(p => "
                "viewer.scene_tree.find(['meshcat'].concat(p.split('/'))).object.visible)"
            )
            assert b.eval(visible) == [True, False]
            b.eval(
                "var s = document.getElementById('pkm-pin-view'); s.value = '1';"
                " s.dispatchEvent(new Event('change')); true"
            )
            assert b.eval(visible) == [False, True]
