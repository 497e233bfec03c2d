"""The viewer at the robot's scale: markers sized from the robot, the live page framed as the
exported one.

Markers (``pkm_pin.viewer.markers``). The scene of the UR5 (1 m, 31 nodes) and of Talos (2 m,
121 nodes, 43 rigid bodies: hands of many small links) is built with the robot's meshes. For
every node ``k`` the test recomputes, from the layout alone, its local section ``D_k`` (largest
outer size of the beams ending at it; without beams, of the beams at the nodes it is joined
to; else the median section) and its spacing ``s_k`` (distance to the nearest node at another
place, brute force), and checks the drawn parts against these stated bounds (``L`` = the
robot's size, the diagonal of its bounding box):

* a node sphere inside a beam rings its tube: visible (its 20-segment tessellation clears the
  tube: ``r cos(pi/20) > D/2``), ``r <= 0.55 D``, bulging out by at most ``max(0.005 L,
  0.011 D)``, its band outside the tube at most ``max(0.41 s, 0.21 D)`` long;
* a node sphere at a beam's end: ``r <= 0.55 D``, ``r <= 0.016 L``, ``r <= 0.41 s`` (or the
  floor ``0.002 L``);
* a centre-of-mass or clamp cube: half side ``<= 0.61 D``, ``<= 0.0125 L``, ``<= 0.31 s`` (or
  the floor), ``>= 0.0019 L``;
* an arm: radius ``<= 0.0041 L``, ``<= 0.16 D`` and ``<= 0.51`` of its node's marker;
* in total, the markers' volume outside the beams (Monte Carlo, fixed seed) is at most 3 % of
  the meshes' bounding volume (the sum of each mesh's bounding box), the whole markers' volume
  at most 40 % (the old sizes gave 41 % and 100 % on Talos).

Live page. ``pkm-pin animate ur5 --mode 1`` serves (a child process); headless Chromium opens
its URL (through a local page that redirects to it), and the exported ``--html`` page of the
same command. The camera must be aimed when the first robot part arrives (the server replays
its scene folder by folder: the camera first), and once both pages hold every object, paused at
the same time, the robot must cover more than 5 % of the picture in both, the two coverages
within 10 % of each other, and the pictures nearly equal.
"""

from __future__ import annotations

import io
import json
import math
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.viewer.scene import build_scene

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"  # as tests/test_viewer_browser.py
SAMPLES = 1500  # Monte Carlo points per marker


# ------------------------------------------------------------------------------- markers
def _scene(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # stubby segments become rigid offsets (Talos)
        robot = pp.load_robot(name)
        model = pp.build_model(pp.build_layout(robot, pp.default_spec(robot)))
    return model, build_scene(model)


@pytest.fixture(scope="module", params=["ur5", "talos"])
def robot_scene(request):
    return (request.param, *_scene(request.param))


def local_sections(layout):
    """D_k of the module docstring, in plain loops."""
    sec = [
        float(layout.bodies[layout.node_body[a]].spec.section.outer_size)
        for a, _ in layout.elements
    ]
    D = np.zeros(layout.n_nodes)
    for (a, b), d in zip(layout.elements, sec):
        D[a], D[b] = max(D[a], d), max(D[b], d)
    out = D.copy()
    for c in layout.connections:
        for k, other in ((c.node_a, c.node_b), (c.node_b, c.node_a)):
            if D[k] == 0:
                out[k] = max(out[k], D[other])
    return np.where(out > 0, out, np.median(sec)), np.bincount(
        np.asarray(layout.elements).ravel(), minlength=layout.n_nodes
    )


def spacing(nodes, size):
    d = np.linalg.norm(nodes[:, None] - nodes[None], axis=2)
    d[d <= 1e-6 * size] = np.inf
    return np.minimum(d.min(axis=1), size)


def markers(scene):
    return [
        p
        for p in scene.moving + scene.static
        if p.name.startswith("skeleton/") and p.name.split("/")[1] != "beams"
    ]


def arm_node(p, layout, nodes):
    """The node an arm starts at: its part's node, or the ground node at one of its ends."""
    if p.node >= 0:
        return p.node
    ground = [
        k for k in range(layout.n_nodes) if layout.bodies[layout.node_body[k]].kind == "ground"
    ]
    ends = p.rest_t + np.outer([-0.5, 0.5], p.size[0] * p.rest_R[:, 1])
    d = np.linalg.norm(nodes[ground][None] - ends[:, None], axis=2)
    return ground[int(np.unravel_index(d.argmin(), d.shape)[1])]


def test_marker_sizes_within_bounds(robot_scene):
    name, model, sc = robot_scene
    lay, nodes, L = model.layout, model.structure.nodes, sc.size
    D, degree = local_sections(lay)
    s = spacing(nodes, L)
    parts = markers(sc)
    kinds = {lay.bodies[lay.node_body[k]].kind for k in range(lay.n_nodes)}
    assert len([p for p in parts if "/arms/" not in p.name]) == lay.n_nodes
    floor = 0.002 * L * (1 + 1e-9)
    marker = np.zeros(lay.n_nodes)
    for p in parts:
        sub, k = p.name.split("/")[1], int(p.name.split("/")[2])
        if sub == "arms":
            continue
        marker[k] = p.size[0] if p.shape == "sphere" else 0.5 * p.size[0]
        r = marker[k]
        if sub == "nodes" and degree[k] == 2:  # rings its tube
            assert r * math.cos(math.pi / 20) > 0.5 * D[k], (name, k, r, D[k])
            assert r <= 0.55 * D[k]
            assert r - 0.5 * D[k] <= max(0.005 * L, 0.011 * D[k])
            band = 2 * math.sqrt(r * r - 0.25 * D[k] ** 2)
            assert band <= max(0.41 * s[k], 0.21 * D[k]) * (1 + 1e-9), (name, k, band, s[k])
        elif sub == "nodes":  # a dome on the beam's end
            assert r <= 0.55 * D[k] and r <= 0.016 * L
            assert r <= 0.41 * s[k] or r <= floor, (name, k, r, s[k])
        else:  # centre-of-mass or clamp cube
            assert p.shape == "box" and len(set(p.size)) == 1
            assert r <= 0.61 * D[k] and r <= 0.0125 * L and r >= 0.0019 * L, (name, k, r, D[k])
            assert r <= 0.31 * s[k] or r <= floor, (name, k, r, s[k])
    for p in (p for p in parts if "/arms/" in p.name):
        k, rho = arm_node(p, lay, nodes), p.size[1]
        assert rho <= 0.0041 * L and rho <= 0.16 * D[k] and rho <= 0.51 * marker[k], (name, p.name)
    assert {"flexible", "ground"} <= kinds and (name != "talos" or "rigid" in kinds)


def sample(p, rng, n=SAMPLES):
    """(m, 3) world points uniform in a marker, and its volume."""
    if p.shape == "sphere":
        r = p.size[0]
        X, vol = rng.uniform(-r, r, (n, 3)), 4 / 3 * math.pi * r**3
        X = X[np.linalg.norm(X, axis=1) <= r]
    elif p.shape == "box":
        X, vol = rng.uniform(-0.5, 0.5, (n, 3)) * np.asarray(p.size), float(np.prod(p.size))
    else:  # cylinder along local +Y
        length, r = p.size
        X, vol = rng.uniform(-1, 1, (n, 3)) * [r, 0.5 * length, r], math.pi * r * r * length
        X = X[X[:, 0] ** 2 + X[:, 2] ** 2 <= r * r]
    return X @ p.rest_R.T + p.rest_t, vol


def inside(P, beam) -> np.ndarray:
    loc = (P - beam.rest_t) @ beam.rest_R
    if beam.shape == "cylinder":
        length, r = beam.size
        return (np.abs(loc[:, 1]) <= 0.5 * length) & (loc[:, 0] ** 2 + loc[:, 2] ** 2 <= r * r)
    return np.all(np.abs(loc) <= 0.5 * np.asarray(beam.size), axis=1)


def test_marker_volume_is_small(robot_scene):
    name, _, sc = robot_scene
    rng = np.random.default_rng(1)
    beams = [p for p in sc.moving if p.name.startswith("skeleton/beams/")]
    total = outside = 0.0
    for p in markers(sc):
        P, vol = sample(p, rng)
        hidden = np.zeros(len(P), bool)
        for b in beams:
            hidden |= inside(P, b)
        total += vol
        outside += vol * float((~hidden).mean())
    meshes = [p for p in sc.whole + sc.static if p.shape == "mesh"]
    assert meshes, "the robot was loaded with its meshes"
    bounding = sum(float(np.prod(np.ptp(p.vertices, axis=0))) for p in meshes)
    print(f"{name}: markers {total / bounding:.3f}, outside the beams {outside / bounding:.4f}")
    assert outside <= 0.03 * bounding, f"{name}: {outside / bounding:.1%} outside the beams"
    assert total <= 0.40 * bounding, f"{name}: {total / bounding:.1%}"


# ----------------------------------------------------------------------------- live page
def _chromium():
    if not Path(CHROMIUM).is_file():
        pytest.skip(f"needs Debian's headless Chromium at {CHROMIUM} (apt-get install chromium)")
    return pytest.importorskip("PIL.Image")


def pixels(Image, png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def changed(a: np.ndarray, b: np.ndarray, tol: int = 24) -> float:
    """Fraction of pixels whose colour differs by more than ``tol`` (max over RGB)."""
    return float((np.abs(a - b).max(axis=2) > tol).mean())


#: JavaScript: drawn objects (meshes, lines) under /meshcat, and the camera's position
COUNT = (
    "(() => { let n = 0; viewer.scene_tree.find(['meshcat']).object.traverse("
    "o => { if (o.isMesh || o.isLine) n++; }); return n; })()"
)
CAMERA = "viewer.camera.position.toArray()"


@pytest.fixture(scope="module")
def served():
    """``pkm-pin animate ur5 --mode 1 --json`` serving: its info (url, ...)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.Popen(
        [sys.executable, "-m", "pkm_pin", "animate", "ur5", "--mode", "1", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
        cwd=ROOT,
    )
    try:
        lines = []
        for line in p.stdout:
            lines.append(line)
            if line.rstrip() == "}":
                break
        yield json.loads("".join(lines))
    finally:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def _page_count(browser, timeout=120.0) -> int:
    """The object count of an exported page once its loader ran every command (its explicit
    readiness signal: ``pkm_pin_times.commands``, pkm_pin.viewer.page)."""
    browser.wait_for("window.pkm_pin_times && window.pkm_pin_times.commands > 0", timeout=timeout)
    return int(browser.eval(COUNT))


def _live_count(browser, expected: int, timeout=120.0) -> int:
    """The object count of a live page once it holds the ``expected`` objects of the exported
    page of the same scene (the server sends them over a websocket in its own order: there is
    no end-of-scene signal; a count that never gets there fails after ``timeout``)."""
    from headless_chromium import BrowserError

    try:
        browser.wait_for(f"{COUNT} >= {int(expected)}", timeout=timeout)
    except BrowserError as exc:
        raise AssertionError(
            f"the live page holds {browser.eval(COUNT)} of the exported page's {expected} objects"
        ) from exc
    return int(browser.eval(COUNT))


def _pictures(Image, browser, t):
    """(robot picture at animation time t, background-only picture)."""
    browser.seek(t)
    robot = pixels(Image, browser.screenshot())
    browser.eval(
        "viewer.scene_tree.find(['meshcat']).object.visible = false; viewer.set_dirty(); true"
    )
    empty = pixels(Image, browser.screenshot())
    return robot, empty


def test_live_page_frames_the_robot_as_the_exported_page(served, tmp_path):
    Image = _chromium()
    from headless_chromium import HeadlessPage

    from pkm_pin.cli import main

    html = tmp_path / "ur5_mode1.html"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["animate", "ur5", "--mode", "1", "--html", str(html)]) == 0
    url = served["url"]
    assert url.startswith("http://127.0.0.1:")
    redirect = tmp_path / "live.html"
    redirect.write_text(f"<script>location.replace({json.dumps(url)})</script>", encoding="utf-8")
    size, t = (640, 480), 0.5  # t = T/4 of the 2 s period: mode 1 at +a phi

    with HeadlessPage(html, size=size, chromium=CHROMIUM, timeout=120) as browser:
        browser.wait_for_animation()
        # the exported page's own panel (pkm_pin.viewer.panel; the live page has none) is no
        # part of the scene compared
        browser.eval("document.getElementById('pkm-pin-panel').remove(); true")
        n_page = _page_count(browser)
        cam_page = browser.eval(CAMERA)
        page_robot, page_empty = _pictures(Image, browser, t)

    with HeadlessPage(redirect, size=size, chromium=CHROMIUM, timeout=120) as browser:
        assert browser.eval("location.href") == url
        browser.wait_for(f"{COUNT} > 0", timeout=120)  # the first robot part has arrived ...
        cam_first = browser.eval(CAMERA)  # ... and the camera is aimed already
        browser.wait_for_animation()
        n_live = _live_count(browser, n_page)
        cam_live = browser.eval(CAMERA)
        live_robot, live_empty = _pictures(Image, browser, t)
        assert int(browser.eval(COUNT)) == n_live  # nothing arrived after the pictures

    assert n_live == n_page
    assert np.allclose(cam_first, cam_page, rtol=0, atol=1e-9), (cam_first, cam_page)
    assert np.allclose(cam_live, cam_page, rtol=0, atol=1e-9)
    page_cover, live_cover = changed(page_robot, page_empty), changed(live_robot, live_empty)
    print(f"robot covers {page_cover:.1%} (exported page), {live_cover:.1%} (live page)")
    assert page_cover > 0.05 and live_cover > 0.05, (page_cover, live_cover)
    assert abs(live_cover - page_cover) <= 0.1 * page_cover
    assert changed(live_robot, page_robot) < 0.01
