"""Tests of a motion in the meshcat viewer (``Viewer.add_motion``) and ``pkm-pin animate --motion``.

What is compared. The motion is a short UR5 move (0.1 s quintic + 0.05 s settle, dt 5 ms, the
forearm rigid so that a rigid body's CoM node is carried too); the viewer is built at a
configuration of the motion other than its first, so every keyframe carries the parts from
there. For keyframe ``f`` (sample ``i`` of the response, keyframe time ``t_i`` s) and a node
``k`` of joint ``j``, with ``a`` the view's factor and pinocchio's own forward kinematics at
``q_i`` (``oMi``, ``oMg``; nothing of the viewer's code):

* node marker: position ``= oMi[j](node_local[k]) + a u_ik``, rotation
  ``= exp([a r_ik]x) R_j(q_i) R_j(q_ref)^T`` (Rodrigues' formula), to round-off;
* mesh piece following node ``k``: each of its vertices, placed by the keyframe, equals the
  vertex carried rigidly by pinocchio's geometry placement (``oMg(q_i) oMg(q_ref)^-1``) then
  moved by the nodal deviation about ``c_k(q_i)``, to round-off;
* beams join their displaced nodes (midpoint, chord, scale);
* the rigid ghost: each whole mesh placed by the keyframe equals pinocchio's ``oMg(q_i)`` applied
  to the geometry's own triangles, to round-off, and its beams join the undeformed FK nodes;

Round-off (tests/tolerances.py): a placed point (m) is within :func:`point_tol`, two forward
kinematics' floors (``ik_floor``) and the rounding of the magnified deviation and of the
rotated offsets; a rotation's entries (<= 1) within :data:`ROT_TOL`. Measured <= 4.4e-16.
* the paths: the page's line vertices are the response's rigid / elastic positions (float32, as
  meshcat sends them), the magnified one ``rigid + a deviation``.

The CLI round trip writes ``pkm-pin dynamics ... --json`` to a file and replays it with
``pkm-pin animate ur5 --motion FILE --html``; the browser test opens that page in headless
Chromium (as ``tests/test_viewer_browser.py`` does): it renders, its clock runs at real time and
the picture changes between t = 0 and the end of the motion.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from headless_chromium import HeadlessPage, page_animation, page_commands
from test_viewer import clips, quat_matrix, rodrigues
from tolerances import EPS, FACTOR, ik_floor

import pkm_pin as pp
from pkm_pin.analysis.dynamics import elastic_response
from pkm_pin.cli import main
from pkm_pin.elastic.model import build_model
from pkm_pin.kinematics.trajectory import quintic
from pkm_pin.viewer import Viewer
from pkm_pin.viewer.amplitude import shape_extent
from pkm_pin.viewer.motion_view import MAX_KEYFRAMES, keyframe_samples
from pkm_pin.viewer.page import meshcat_commands
from pkm_pin.viewer.triangles import geometry_triangles

#: round-off of a rotation matrix's entries (<= 1) placed two ways: the nq joint rotations
#: composed, Rodrigues' formula, a quaternion conversion and the products of the check (~6),
#: each a few eps per entry
ROT_TOL = FACTOR * EPS * (6 + 6)
CHROMIUM = "/usr/bin/chromium"  # as tests/test_viewer_browser.py
Q_FROM, Q_TO = [0, -1.2, 1.5, 0, 0.7, 0], [0.5, -1.0, 1.3, 0.3, 0.9, 0.2]
DYNAMICS = "dynamics ur5 --duration 0.1 --settle 0.05 --dt 0.005 --frame tool0 --json".split() + [
    *("--from", " ".join(map(str, Q_FROM))),
    *("--to", " ".join(map(str, Q_TO))),
]
EVERY = 4  # 31 samples: keyframes 0, 4, ..., 28 and the last, 30
REF = 13  # the viewer's configuration: sample 13 of the motion


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def motion():
    robot = pp.load_robot("ur5")
    spec = pp.default_spec(robot).replace_link("forearm_link", flexible=False)
    layout = pp.build_layout(robot, spec)
    traj = quintic(robot, Q_FROM, Q_TO, 0.1, dt=0.005, settle=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # dt does not resolve the modes: fine for the viewer
        return layout, elastic_response(layout, traj, frame="tool0")


@pytest.fixture(scope="module")
def viewer(motion):
    layout, r = motion
    v = Viewer(build_model(layout, r.q[REF]))
    v.add_motion(r, every=EVERY)
    yield v
    v.close()


@pytest.fixture(scope="module")
def page(viewer, tmp_path_factory):
    return viewer.save_html(tmp_path_factory.mktemp("motion") / "motion.html")


def point_tol(robot, r, a) -> float:
    """Round-off (m) of a point placed by the viewer and by pinocchio over the motion r, its
    deviation magnified by a: both forward kinematics within ik_floor (the worst sample),
    a u rounded by eps |a u|, offsets (<= the reach R) rotated within ROT_TOL."""
    floor, reach = 0.0, 0.0
    for q in r.q:
        floor = max(floor, ik_floor(robot, q))
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, np.asarray(q))
        reach = max(reach, max(float(np.linalg.norm(f.translation)) for f in data.oMf))
    return 2 * floor + FACTOR * EPS * a * np.abs(r.nodal).max() + ROT_TOL * reach


def fk(robot, q):
    """pinocchio's joint and visual geometry placements at q."""
    data, vdata = robot.model.createData(), pin.GeometryData(robot.visual_model)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, vdata, np.asarray(q))
    return [pin.SE3(M) for M in data.oMi], [pin.SE3(M) for M in vdata.oMg]  # copies


def fk_nodes(layout, oMi) -> np.ndarray:
    """(n_nodes, 3) node positions from pinocchio's joint placements."""
    return np.array([oMi[j].act(p) for j, p in zip(layout.node_joint, layout.node_local)])


def view_of(viewer):
    (view,) = viewer.views.values()
    return view


def placed(tr, f, local):
    """Points ``local`` (n, 3) of a part placed by keyframe f of its clip."""
    return local @ quat_matrix(tr["quaternion"][1][f]).T + tr["position"][1][f]


def line_vertices(html, path):
    """(n, 3) float32 vertices of the last line drawn at ``path`` in a page."""
    objs = [c for c in page_commands(html) if c["type"] == "set_object" and c["path"] == path]
    attr = objs[-1]["object"]["geometries"][0]["data"]["attributes"]["position"]
    return np.frombuffer(attr["array"].data, dtype="<f4").reshape(-1, 3)


# ------------------------------------------------------------------------- keyframes
def test_keyframes_are_samples_at_real_time(viewer, motion):
    _, r = motion
    view = view_of(viewer)
    assert view.folder == "motion/tool0 (0.15 s)" and view.kind == "motion"
    assert list(view.samples) == [*range(0, 29, EVERY), 30]
    c = clips(viewer.animation())
    assert len(c) == len(view.parts(viewer.scene))
    for clip in viewer.animation().clips.values():
        assert clip.fps == 1.0  # frame numbers are times in s
        for track in clip.tracks.values():
            assert track.frames == list(r.t[view.samples])  # the response's times, exactly
    # exact: peak_translation is this same product of the view's shape (the nodal samples)
    assert view.factor * shape_extent(r.nodal.reshape(-1, 6))[0] == view.peak_translation


def test_default_keyframes():
    for n in (1, 2, 300, 301, 1001, 12345):
        keys = keyframe_samples(n)
        assert keys[0] == 0 and keys[-1] == n - 1 and len(keys) <= min(n, MAX_KEYFRAMES)
        assert len(set(np.diff(keys[:-1]))) <= 1  # uniform, the last one appended
    assert list(keyframe_samples(250)) == list(range(250))
    with pytest.raises(pp.OptionError, match="every"):
        keyframe_samples(10, 0)


def test_nodes_follow_rigid_fk_plus_deviation(viewer, motion):
    layout, r = motion
    robot, view = layout.robot, view_of(viewer)
    a = view.factor
    c = clips(viewer.animation())
    tol = point_tol(robot, r, a)
    ref_oMi, _ = fk(robot, r.q[REF])
    kinds = {layout.bodies[layout.node_body[k]].kind for k in range(layout.n_nodes)}
    assert kinds == {"ground", "flexible", "rigid"}
    checked = 0
    for f, i in enumerate(view.samples):
        oMi, _ = fk(robot, r.q[i])
        for k in range(layout.n_nodes):
            kind = layout.bodies[layout.node_body[k]].kind
            if kind == "ground":
                continue
            j, sub = layout.node_joint[k], "nodes" if kind == "flexible" else "com"
            tr = c[f"/meshcat/{view.folder}/skeleton/{sub}/{k}"]
            c_k = oMi[j].rotation @ layout.node_local[k] + oMi[j].translation
            u, rot = r.nodal[i, k, :3], r.nodal[i, k, 3:]
            assert np.abs(tr["position"][1][f] - (c_k + a * u)).max() <= tol
            want = rodrigues(a * rot) @ oMi[j].rotation @ ref_oMi[j].rotation.T
            assert np.abs(quat_matrix(tr["quaternion"][1][f]) - want).max() <= ROT_TOL
            checked += 1
    assert checked == len(view.samples) * (layout.n_nodes - 1)
    assert np.abs(r.nodal[view.samples]).max() * a > 1e-3  # a visible deviation was checked


def test_mesh_pieces_follow_geometry_placement_plus_deviation(viewer, motion):
    layout, r = motion
    robot, view = layout.robot, view_of(viewer)
    a, vm = view.factor, robot.visual_model
    c = clips(viewer.animation())
    tol = point_tol(robot, r, a)
    _, ref_oMg = fk(robot, r.q[REF])
    pieces = [p for p in viewer.scene.moving if p.shape == "mesh"]
    assert len(pieces) > len(vm.geometryObjects)  # flexible links' meshes are cut per node
    for f, i in enumerate(view.samples):
        oMi, oMg = fk(robot, r.q[i])
        for p in pieces:
            k, gid = p.node, vm.getGeometryId(p.name.split("/")[1])
            j = layout.node_joint[k]
            c_k = oMi[j].rotation @ layout.node_local[k] + oMi[j].translation
            M = oMg[gid] * ref_oMg[gid].inverse()  # rigid carry, by pinocchio
            x = (p.vertices + p.rest_t) @ M.rotation.T + M.translation
            u, rot = r.nodal[i, k, :3], r.nodal[i, k, 3:]
            want = c_k + a * u + (x - c_k) @ rodrigues(a * rot).T
            got = placed(c[f"/meshcat/{view.folder}/{p.name}"], f, p.vertices)
            assert np.abs(got - want).max() <= tol


def test_beams_join_their_displaced_nodes(viewer, motion):
    layout, r = motion
    view = view_of(viewer)
    a = view.factor
    c = clips(viewer.animation())
    f = len(view.samples) // 2
    i = view.samples[f]
    oMi, _ = fk(layout.robot, r.q[i])
    nodes = fk_nodes(layout, oMi)
    tol = point_tol(layout.robot, r, a)
    for e, (m, n) in enumerate(layout.elements):
        tr = c[f"/meshcat/{view.folder}/skeleton/beams/{e}"]
        Pm, Pn = nodes[m] + a * r.nodal[i, m, :3], nodes[n] + a * r.nodal[i, n, :3]
        L, L0 = np.linalg.norm(Pn - Pm), np.linalg.norm(nodes[n] - nodes[m])
        assert np.abs(tr["position"][1][f] - 0.5 * (Pm + Pn)).max() <= tol
        # the chord's direction: both ends' round-off over its length (>= 2 cm), rotated
        axis_tol = 2 * tol / L + ROT_TOL
        assert np.abs(quat_matrix(tr["quaternion"][1][f])[:, 1] - (Pn - Pm) / L).max() <= axis_tol
        assert abs(tr["scale"][1][f][1] * L0 - L) <= 4 * tol


def test_ghost_follows_the_rigid_motion(viewer, motion):
    layout, r = motion
    robot, view = layout.robot, view_of(viewer)
    c = clips(viewer.animation())
    ghosts = [p for p in view.parts(viewer.scene) if p.name.startswith("ghost/")]
    meshes = [p for p in ghosts if p.shape == "mesh"]
    moving = {g.name for g in robot.visual_model.geometryObjects if g.parentJoint > 0}
    assert {p.name.split("/")[-1] for p in meshes} == moving  # every moving mesh, whole
    assert all(p.opacity < 0.5 for p in meshes)
    tol = point_tol(robot, r, 0.0)  # rigid: no deviation
    for f, i in enumerate(view.samples):
        oMi, oMg = fk(robot, r.q[i])
        for p in meshes:
            gid = robot.visual_model.getGeometryId(p.name.split("/", 2)[2])
            V, _ = geometry_triangles(robot.visual_model.geometryObjects[gid].geometry)
            M = oMg[gid]
            want = V @ M.rotation.T + M.translation  # pinocchio's placement of the mesh at q_i
            got = placed(c[f"/meshcat/{view.folder}/{p.name}"], f, p.vertices)
            assert np.abs(got - want).max() <= tol
        nodes = fk_nodes(layout, oMi)
        for e, (m, n) in enumerate(layout.elements):
            tr = c[f"/meshcat/{view.folder}/ghost/skeleton/beams/{e}"]
            assert "scale" not in tr  # rigid: never stretched
            assert np.abs(tr["position"][1][f] - 0.5 * (nodes[m] + nodes[n])).max() <= tol
            L = np.linalg.norm(nodes[n] - nodes[m])
            axis = (nodes[n] - nodes[m]) / L
            axis_tol = 2 * tol / L + ROT_TOL  # both ends' round-off over the length
            assert np.abs(quat_matrix(tr["quaternion"][1][f])[:, 1] - axis).max() <= axis_tol


# ------------------------------------------------------------------------ paths, page
def test_paths_are_the_response_positions(viewer, motion, page):
    _, r = motion
    view = view_of(viewer)
    html = page.read_text(encoding="utf-8")
    base = f"/meshcat/{view.folder}/paths"
    parts = {p.name: p.vertices for p in view.decorations(viewer.scene)}
    want = {
        "rigid": r.rigid_position,
        "elastic": r.elastic_position,
        "magnified": r.rigid_position + view.factor * r.deviation[:, :3],
    }
    assert np.abs(r.elastic_position - r.rigid_position).max() > 1e-4  # they differ
    for name, P in want.items():
        assert np.array_equal(parts[f"paths/{name}"], P)  # every sample, exactly
        assert np.array_equal(line_vertices(html, f"{base}/{name}"), P.astype(np.float32))


def test_set_amplitude_redraws_the_magnified_path(motion):
    layout, r = motion
    with Viewer(build_model(layout, r.q[0]), meshes=False) as v:
        folder = v.add_motion(r, amplitude=0.05)
        # the factor is 0.05 / extent: the product gives 0.05 back to two roundings
        assert v.views[folder].peak_translation == pytest.approx(0.05, rel=4 * EPS, abs=0)
        ghost_before = clips(v.animation())[f"/meshcat/{folder}/ghost/skeleton/beams/3"]
        v.set_amplitude(factor=7.0)
        html = v.html()
        got = line_vertices(html, f"/meshcat/{folder}/paths/magnified")
        want = r.rigid_position + 7.0 * r.deviation[:, :3]
        assert np.array_equal(got, want.astype(np.float32))
        c = clips(v.animation())
        ghost = c[f"/meshcat/{folder}/ghost/skeleton/beams/3"]
        assert np.array_equal(ghost["position"][1], ghost_before["position"][1])
        k = layout.elements[5, 0]
        pos = c[f"/meshcat/{folder}/skeleton/nodes/{k}"]["position"][1][-1]  # the last sample
        rigid = fk_nodes(layout, fk(layout.robot, r.q[-1])[0])[k]
        assert np.abs(pos - (rigid + 7.0 * r.nodal[-1, k, :3])).max() <= point_tol(
            layout.robot, r, 7.0
        )
        sent = {a["path"]: a["clip"] for a in page_animation(html)["animations"]}
        assert sent == {a["path"]: a["clip"] for a in v.animation().lower()}


def test_page_self_contained_and_reasonable(viewer, page):
    html = page.read_text(encoding="utf-8")
    view = view_of(viewer)
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=", html)  # self-contained
    anim = page_animation(html)
    assert anim["options"] == {"play": True, "repetitions": float("inf")}
    assert {a["path"]: a["clip"] for a in anim["animations"]} == {
        a["path"]: a["clip"] for a in viewer.animation().lower()
    }
    n_clips, n_keys = len(anim["animations"]), len(view.samples)
    assert all(len(t["keys"]) == n_keys for a in anim["animations"] for t in a["clip"]["tracks"])
    per_key = len(umsgpack.packb(anim)) / (n_clips * n_keys)
    assert per_key < 200  # bytes per part and keyframe: position, quaternion (scale)
    # compact (pkm_pin.viewer.page), yet exactly meshcat's scene: 2.9 MB, meshcat's page 7.0 MB
    assert page_commands(html) == meshcat_commands(viewer.vis.static_html())
    size = page.stat().st_size  # the cut meshes and the ghost's are most of it
    assert size < 3.5e6, f"page of {size / 1e6:.1f} MB"
    visible = {
        c["path"]: c["value"]
        for c in page_commands(html)
        if c["type"] == "set_property" and c["property"] == "visible"
    }
    assert visible[f"/meshcat/{view.folder}"] is True
    assert visible["/meshcat/undeformed"] is False  # not at the motion's poses


@pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason=f"needs Chromium at {CHROMIUM}")
def test_the_motion_panel_plots_the_deviation_and_seeks(viewer, motion, page):
    """The page's panel (pkm_pin.viewer.panel) of a motion: its |u| against t as the response
    has it (mm, the panel's points), a time slider over the motion that seeks the animation,
    the cursor at the time shown."""
    _, r = motion
    with HeadlessPage(page, size=(640, 480), chromium=CHROMIUM, timeout=60) as b:
        b.wait_for_animation()
        b.wait_for("window.pkm_pin_panel !== undefined")
        assert b.eval("getComputedStyle(document.getElementById('pkm-pin-motion')).display") == (
            "block"
        )
        series = b.eval(
            "JSON.parse(document.getElementById('pkm-pin-panel-data').textContent).views[0].series"
        )
        np.testing.assert_array_equal(series["t"], r.t)  # 31 samples: every one kept
        np.testing.assert_allclose(
            series["u_mm"], 1e3 * np.linalg.norm(r.deviation[:, :3], axis=1), rtol=0, atol=0
        )
        n_points = b.eval(
            "document.getElementById('pkm-pin-curve').getAttribute('points').split(' ').length"
        )
        assert n_points == r.t.size
        assert float(b.eval("document.getElementById('pkm-pin-time').max")) == r.t[-1]
        t = float(r.t[12])
        b.eval(
            "var s = document.getElementById('pkm-pin-time'); "
            f"s.value = {t}; s.dispatchEvent(new Event('input')); true"
        )
        assert b.eval("viewer.animator.playing") is False
        assert b.eval("viewer.animator.actions[0].time") == t  # the slider's value, exactly
        b.wait_for(f"document.getElementById('pkm-pin-t').textContent === 't = {t:.3f} s'")


def test_show_switches_the_undeformed_skeleton(motion):
    layout, r = motion
    model = build_model(layout, r.q[0])
    with Viewer(model, meshes=False) as v:
        v.add_modes(pp.compute_modes(model, 1))
        folder = v.add_motion(r, ghost=False, paths=False)
        assert not [p for p in v.views[folder].parts(v.scene) if p.name.startswith("ghost/")]
        assert v.views[folder].decorations(v.scene) == []
        for target, shown in ((folder, False), (1, True)):
            v.show(target)
            last = {}
            for c in page_commands(v.html()):
                if c["type"] == "set_property" and c["property"] == "visible":
                    last[c["path"]] = c["value"]
            assert last["/meshcat/undeformed"] is shown
            assert last[f"/meshcat/{folder}"] is not shown


def test_response_of_another_layout(motion):
    layout, r = motion
    robot = layout.robot
    other = build_model(pp.build_layout(robot, pp.default_spec(robot)), r.q[0])
    with Viewer(other, meshes=False) as v:
        with pytest.raises(pp.OptionError, match="another layout"):
            v.add_motion(r)
    with Viewer(build_model(layout, r.q[0]), meshes=False) as v:
        with pytest.raises(pp.OptionError, match="nodal"):
            v.add_motion(replace(r, nodal=None))
        assert not v.views


# ---------------------------------------------------------------------------------- CLI
def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    """``pkm-pin dynamics ... --json > motion.json``, then ``animate --motion ... --html``."""
    tmp = tmp_path_factory.mktemp("cli")
    t0 = time.perf_counter()
    code, out, err = run(*DYNAMICS)
    assert code == 0, err
    path = tmp / "motion.json"
    path.write_text(out, encoding="utf-8")
    t1 = time.perf_counter()
    html = tmp / "motion.html"
    code, out, err = run("animate", "ur5", "--motion", path, "--html", html, "--json")
    assert code == 0, err
    print(f"dynamics {t1 - t0:.2f} s, animate --motion {time.perf_counter() - t1:.2f} s")
    return json.loads(path.read_text()), json.loads(out), html


def test_cli_animate_motion_round_trip(replay):
    data, info, html = replay
    (view,) = info["views"]
    assert view["folder"] == "motion/tool0 (0.15 s)" and view["kind"] == "motion"
    assert view["keyframes"] == data["n_samples"] == 31
    assert info["request"] == data["request"] and info["html"] == str(html)
    page = html.read_text(encoding="utf-8")
    for a in page_animation(page)["animations"]:
        assert [k["time"] for k in a["clip"]["tracks"][0]["keys"]] == data["t"]
    base = f"/meshcat/{view['folder']}/paths"
    for name in ("rigid", "elastic"):
        want = np.asarray(data[f"{name}_position"], np.float32)
        assert np.array_equal(line_vertices(page, f"{base}/{name}"), want)


@pytest.mark.parametrize(
    "content, robot, words",
    [
        ({"robot": "ur5"}, "ur5", 'no "request"'),
        ({"request": {"robot": "ur5", "frame": "tool0"}}, "ur5", "lacks spec, q_from"),
        (None, "schoenflies_3t1r", "computed for robot 'ur5', not 'schoenflies_3t1r'"),
        ("not json", "ur5", "not a JSON document"),
    ],
)
def test_cli_animate_motion_errors(replay, tmp_path, content, robot, words):
    data, _, _ = replay
    path = tmp_path / "motion.json"
    path.write_text(
        content if isinstance(content, str) else json.dumps(content or data), encoding="utf-8"
    )
    code, _, err = run("animate", robot, "--motion", path, "--html", tmp_path / "m.html")
    assert code == 2 and words in err, err


def test_cli_motion_option_conflicts(replay, tmp_path):
    _, _, html = replay
    motion = html.with_name("motion.json")
    code, _, err = run("animate", "ur5", "--motion", motion, "--mode", "1")
    assert code == 2 and "not allowed" in err
    code, _, err = run("animate", "ur5", "--every", "2", "--duration", "0", "--no-meshes")
    assert code == 2 and "--every goes with --motion" in err
    code, _, err = run("animate", "ur5", "--motion", tmp_path / "missing.json")
    assert code == 2 and "cannot read" in err


# ------------------------------------------------------------------------------ browser
@pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason=f"needs headless Chromium at {CHROMIUM}")
def test_motion_page_renders_and_plays_in_real_time(replay):
    pytest.importorskip("PIL.Image")
    from test_viewer_browser import changed, pixels

    data, _, html = replay
    t, t_stop = data["t"], data["t_stop_s"]
    n = len(page_animation(html.read_text(encoding="utf-8"))["animations"])
    with HeadlessPage(html, size=(640, 480), chromium=CHROMIUM, timeout=60) as browser:
        assert browser.eval("location.protocol") == "file:"
        assert browser.wait_for_animation() == n
        state = browser.animation_state()
        # three.js keeps keyframe times in a Float32Array: one float32 rounding (2^-24)
        assert state["playing"] and state["duration"] == pytest.approx(t[-1], rel=2**-23, abs=0)
        # the mixer advances by the wall time between two of its updates (performance.now, ms)
        stamp = "[viewer.animator.mixer.time, viewer.animator.clock.oldTime]"
        c0, w0 = browser.eval(stamp)
        time.sleep(1.0)
        c1, w1 = browser.eval(stamp)
        # the sum of the frames' clock steps (w_i - w_i-1) / 1000: each rounded by ~eps |w| (ms
        # since the page opened), relative to the 1 s: up to 1e3 frames (60 Hz is drawn)
        tick_tol = 1e3 * 4 * EPS * max(abs(w1), 1.0) / (w1 - w0)
        assert w1 - w0 > 500 and c1 - c0 == pytest.approx((w1 - w0) / 1000, rel=tick_tol, abs=0)

        browser.seek(0.0)  # the start pose
        start = pixels(browser.screenshot())
        browser.seek(t_stop)  # the end of the motion
        # seeking sets the time itself; the clip's times are float32 (2^-24)
        assert browser.animation_state()["time"] == pytest.approx(t_stop, rel=2**-23, abs=0)
        end = pixels(browser.screenshot())
        browser.seek(0.0)
        again = pixels(browser.screenshot())
        browser.eval(
            "viewer.scene_tree.find(['meshcat']).object.visible = false; viewer.set_dirty(); true"
        )
        empty = pixels(browser.screenshot())

    robot = changed(start, empty)
    assert robot > 0.05, f"robot covers only {robot:.1%} of the picture"
    motion = changed(start, end)
    assert motion > 0.02, f"only {motion:.2%} of the pixels change between t = 0 and t_stop"
    back = changed(start, again)
    assert back < 1e-3 * motion, f"{back:.2%} of the pixels differ between two views of t = 0"
