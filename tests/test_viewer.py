"""Tests of the meshcat mode viewer (pkm_pin.viewer: scene, animation, amplitude, server) and
``pkm-pin animate``.

What is compared. ``Viewer.animation()`` is the keyframed ``meshcat.animation.Animation`` sent
to the server (and embedded in the exported page, checked to be the same). For a mode with
factor ``a`` the keyframe ``f`` (time ``f T / N``) of the marker of node ``k`` (a sphere, or a
cube for a rigid body's CoM; rest orientation the identity) must hold

* position ``= c_k + a sin(2 pi f / N) u_k``  (``c_k`` = ``model.structure.nodes[k]``),
* quaternion ``[x y z w]`` whose rotation matrix ``= exp([s r_k]x)``, ``s = a sin(2 pi f/N)``,
  computed here with Rodrigues' formula ``I + sin t/t K + (1 - cos t)/t^2 K^2``,

to 1e-12, at the quarter period (``f = N/4``, ``sin = 1``: the placement is the undeformed one
plus ``a phi``) and at every other keyframe. Mesh pieces attached to a node carry the same
keyframes; beams join their displaced nodes.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from children import default_sigint
from headless_chromium import page_animation, page_commands
from scipy.spatial import cKDTree

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.errors import ViewerError
from pkm_pin.viewer import Viewer, mode_folder
from pkm_pin.viewer.amplitude import AUTO_FRACTION, MAX_ROTATION, shape_extent
from pkm_pin.viewer.scene import build_scene
from pkm_pin.viewer.server import start_server
from pkm_pin.viewer.triangles import geometry_triangles

psutil = pytest.importorskip("psutil")
ROOT = Path(__file__).resolve().parent.parent
#: a value of the scene takes a handful of float operations (no factorisation, no BLAS kernel):
#: 1e-12 of a metre-sized quantity is thousands of ulps on any CPU
TOL = 1e-12


# ---------------------------------------------------------------------------- helpers
def rodrigues(r):
    r = np.asarray(r, float)
    t = np.linalg.norm(r)
    K = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    if t < 1e-300:
        return np.eye(3)
    return np.eye(3) + math.sin(t) / t * K + (1 - math.cos(t)) / t**2 * K @ K


def quat_matrix(q):
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def clips(anim):
    """path string -> {track name: (frames, values)}."""
    out = {}
    for path, clip in anim.clips.items():
        out[path.lower()] = {
            k: (np.array(t.frames), np.array(t.values)) for k, t in clip.tracks.items()
        }
    return out


def alive(pid):
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def listening(pid):
    conns = psutil.Process(pid).net_connections(kind="inet")
    return [c.laddr for c in conns if c.status == psutil.CONN_LISTEN]


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def ur5():
    """UR5 with a rigid forearm (CoM node) and a rectangular upper arm, at a bent pose."""
    robot = pp.load_robot("ur5")
    spec = (
        pp.default_spec(robot)
        .replace_link("forearm_link", flexible=False)
        .replace_link("upper_arm_link", section=pp.Rectangle(0.08, 0.05))
    )
    model = pp.build_model(pp.build_layout(robot, spec), [0.3, -1.0, 1.2, -0.5, 1.2, 0.2])
    return model, pp.compute_modes(model, 4)


@pytest.fixture(scope="module")
def viewer(ur5):
    model, modes = ur5
    v = Viewer(model)
    v.add_modes(modes, [1, 2, 3])
    v.add_deflection(pp.static_deflection(model, [("tool0", [0, 0, -100, 0, 0, 0])]))
    yield v
    v.close()


@pytest.fixture(scope="module")
def page(viewer, tmp_path_factory):
    path = viewer.save_html(tmp_path_factory.mktemp("page") / "modes.html")
    return path.read_text(encoding="utf-8")


# ------------------------------------------------------------------------- keyframes
def test_node_keyframes_quarter_period(viewer, ur5):
    model, modes = ur5
    st, lay = model.structure, model.layout
    N = viewer.frames
    c = clips(viewer.animation())
    kinds = {b.kind for b in lay.bodies}
    assert {"rigid", "flexible", "ground"} <= kinds
    checked = 0
    for number in (1, 2, 3):
        view = viewer.views[mode_folder(number, modes.frequencies_hz[number - 1])]
        a, phi = view.factor, modes.nodal[number - 1]
        for k in range(lay.n_nodes):
            kind = lay.bodies[lay.node_body[k]].kind
            if kind == "ground":
                continue
            sub = "nodes" if kind == "flexible" else "com"
            tr = c[f"/meshcat/{view.folder}/skeleton/{sub}/{k}"]
            frames, pos = tr["position"]
            _, quat = tr["quaternion"]
            assert list(frames) == list(range(N + 1))
            q = N // 4  # t = T/4: sin = 1, the undeformed placement plus a phi
            assert np.abs(pos[q] - (st.nodes[k] + a * phi[k, :3])).max() < TOL
            assert np.abs(quat_matrix(quat[q]) - rodrigues(a * phi[k, 3:])).max() < TOL
            for f in range(N + 1):
                s = a * math.sin(2 * math.pi * f / N)
                assert np.abs(pos[f] - (st.nodes[k] + s * phi[k, :3])).max() < TOL
                assert np.abs(quat_matrix(quat[f]) - rodrigues(s * phi[k, 3:])).max() < TOL
            checked += 1
    assert checked == 3 * (lay.n_nodes - 1)


def test_meshes_follow_their_node(viewer, ur5):
    """Each visual piece has its node's keyframes; its vertices are pinocchio's placed mesh."""
    model, modes = ur5
    lay, robot = model.layout, model.layout.robot
    c = clips(viewer.animation())
    folder = mode_folder(1, modes.frequencies_hz[0])
    data, vdata = robot.model.createData(), pin.GeometryData(robot.visual_model)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, vdata, model.q)
    pieces = [p for p in viewer.scene.moving if p.shape == "mesh"]
    by_geom = {}
    for p in pieces:
        by_geom.setdefault(p.name.split("/")[1], []).append(p)
        tr, node = (
            c[f"/meshcat/{folder}/{p.name}"],
            c[
                f"/meshcat/{folder}/skeleton/"
                + ("nodes" if lay.bodies[lay.node_body[p.node]].kind == "flexible" else "com")
                + f"/{p.node}"
            ],
        )
        for key in ("position", "quaternion"):
            assert np.abs(tr[key][1] - node[key][1]).max() < TOL
    for gid, g in enumerate(robot.visual_model.geometryObjects):
        body = lay.body(robot.model.frames[g.parentFrame].name)
        V, F = geometry_triangles(g.geometry)
        M = vdata.oMg[gid]
        world = V @ M.rotation.T + M.translation
        if body.kind == "ground":
            assert g.name not in by_geom
            continue
        got = by_geom[g.name]
        assert {p.node for p in got} <= set(body.nodes)
        if body.kind == "flexible":
            assert len(got) > 1  # cut per node: the mesh bends with the beam
        # the pieces (long triangles bisected) cover the placed mesh exactly: same area, and
        # every vertex of the placed mesh (pinocchio oMg, its triangles) is a vertex of a piece
        placed = [(p.vertices + p.rest_t, p.faces) for p in got]
        assert sum(area(P, T) for P, T in placed) == pytest.approx(area(world, F), rel=1e-9, abs=0)
        d, _ = cKDTree(np.vstack([P for P, _ in placed])).query(world[np.unique(F)])
        assert d.max() < 1e-9


def area(V, F):
    return (
        0.5
        * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    )


def test_beams_join_their_nodes(viewer, ur5):
    model, modes = ur5
    st, lay = model.structure, model.layout
    c = clips(viewer.animation())
    view = viewer.views[mode_folder(2, modes.frequencies_hz[1])]
    a, phi = view.factor, modes.nodal[1]
    q = viewer.frames // 4
    for e, (i, j) in enumerate(lay.elements):
        tr = c[f"/meshcat/{view.folder}/skeleton/beams/{e}"]
        Pi, Pj = st.nodes[i] + a * phi[i, :3], st.nodes[j] + a * phi[j, :3]
        L, L0 = np.linalg.norm(Pj - Pi), np.linalg.norm(st.nodes[j] - st.nodes[i])
        R = quat_matrix(tr["quaternion"][1][q])
        assert np.abs(tr["position"][1][q] - 0.5 * (Pi + Pj)).max() < TOL
        assert np.abs(R[:, 1] - (Pj - Pi) / L).max() < 1e-10  # meshcat's cylinder axis: local +Y
        assert abs(tr["scale"][1][q][1] * L0 - L) < TOL
        assert np.allclose(tr["scale"][1][0], [1, 1, 1], rtol=0, atol=TOL)


def test_static_deflection_keyframes(viewer, ur5):
    model, _ = ur5
    st, lay = model.structure, model.layout
    view = next(v for v in viewer.views.values() if v.kind == "static")
    assert view.folder == "static/deflection at tool0"
    c = clips(viewer.animation())
    N = viewer.frames
    for k in lay.bodies[2].nodes:
        pos = c[f"/meshcat/{view.folder}/skeleton/nodes/{k}"]["position"][1]
        assert np.abs(pos[0] - st.nodes[k]).max() < TOL  # undeformed at t = 0
        assert np.abs(pos[N // 2] - (st.nodes[k] + view.factor * view.shape[k, :3])).max() < TOL


# --------------------------------------------------------------------- amplitude, folders
def test_folders_named_with_frequency(viewer, ur5, page):
    _, modes = ur5
    folders = list(viewer.views)
    assert folders[:3] == [
        f"modes/mode {k} ({modes.frequencies_hz[k - 1]:.2f} Hz)" for k in (1, 2, 3)
    ]
    assert all(re.fullmatch(r"modes/mode \d+ \(\d+\.\d\d Hz\)", f) for f in folders[:3])
    visible = {
        c["path"]: c["value"]
        for c in page_commands(page)
        if c["type"] == "set_property" and c["property"] == "visible" and "/meshcat/" in c["path"]
    }
    assert visible == {f"/meshcat/{f}": i == 0 for i, f in enumerate(folders)}  # only the first


def test_auto_amplitude(viewer, ur5):
    size = viewer.scene.size
    lo, hi = viewer.scene.points.min(axis=0), viewer.scene.points.max(axis=0)
    assert 0.9 * np.linalg.norm(hi - lo) <= size <= 1.0 + np.linalg.norm(hi - lo)
    for v in viewer.views.values():
        # largest nodal translation and rotation of the shape, computed here
        umax = max(np.linalg.norm(row[:3]) for row in v.shape)
        rmax = max(np.linalg.norm(row[3:]) for row in v.shape)
        assert shape_extent(v.shape) == pytest.approx((umax, rmax), rel=1e-15, abs=0)
        assert v.factor == pytest.approx(
            min(AUTO_FRACTION * size / umax, MAX_ROTATION / rmax), rel=1e-12
        )
        # the peaks shown: one of the two bounds is reached, neither is exceeded
        assert v.peak_translation == pytest.approx(v.factor * umax, rel=1e-12, abs=0)
        assert v.peak_rotation == pytest.approx(v.factor * rmax, rel=1e-12, abs=0)
        assert v.peak_translation <= AUTO_FRACTION * size * (1 + 1e-12)
        assert v.peak_rotation <= MAX_ROTATION * (1 + 1e-12)
        assert max(
            v.peak_translation / (AUTO_FRACTION * size), v.peak_rotation / MAX_ROTATION
        ) == pytest.approx(1.0, rel=1e-12, abs=0)
        assert v.peak_translation > 0.01 * size  # visible


def test_set_amplitude_and_show(ur5):
    model, modes = ur5
    with Viewer(model, meshes=False) as v:
        v.add_modes(modes, [1, 2])
        v.set_amplitude(0.05, view=2)
        view = v.views[mode_folder(2, modes.frequencies_hz[1])]
        assert view.peak_translation == pytest.approx(0.05, rel=1e-12, abs=0)
        v.set_amplitude(factor=0.3, view=1)
        assert v.views[mode_folder(1, modes.frequencies_hz[0])].factor == 0.3
        v.show(2)
        page = v.html()
        anim = page_animation(page)
        path = f"/meshcat/{view.folder}/skeleton/nodes/7"
        keys = next(a["clip"]["tracks"] for a in anim["animations"] if a["path"] == path)
        pos = np.array(
            next(t for t in keys if t["name"] == ".position")["keys"][v.frames // 4]["value"]
        )
        want = model.structure.nodes[7] + view.factor * view.shape[7, :3]
        assert np.abs(pos - want).max() < TOL  # the server holds the new amplitude
        last = {}
        for c in page_commands(page):
            if (
                c["type"] == "set_property"
                and c["property"] == "visible"
                and c["path"].startswith("/meshcat/modes")
            ):
                last[c["path"]] = c["value"]
        assert last == {f"/meshcat/{f}": f == view.folder for f in v.views}
        with pytest.raises(pp.OptionError):
            v.add_modes(modes, [9])
        with pytest.raises(pp.OptionError):
            v.show(4)


# ------------------------------------------------------------------------------- HTML
def test_html_contains_the_animation(viewer, page):
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=", page)  # self-contained
    anim = page_animation(page)
    assert anim["options"] == {"play": True, "repetitions": float("inf")}
    sent = {a["path"]: a["clip"] for a in viewer.animation().lower()}
    got = {a["path"]: a["clip"] for a in anim["animations"]}
    assert got.keys() == sent.keys()
    for f in viewer.views:
        assert f"/meshcat/{f}/skeleton/beams/0" in got
    assert got == sent  # every clip, not one of them
    for clip in got.values():
        assert clip["fps"] == pytest.approx(viewer.frames / viewer.period, rel=1e-15, abs=0)
    objects = {c["path"] for c in page_commands(page) if c["type"] == "set_object"}
    assert any(p.startswith("/meshcat/ground/visuals/") for p in objects)  # the base mesh
    assert any("/visuals/upper_arm_link" in p for p in objects)


# ----------------------------------------------------------------------------- server
def test_server_binds_localhost_and_dies_on_close(ur5):
    model, modes = ur5
    v = Viewer(model, meshes=False)
    proc = v.server_process
    try:
        assert v.url.startswith("http://127.0.0.1:")
        addrs = listening(proc.pid)
        assert len(addrs) >= 2 and {a.ip for a in addrs} == {"127.0.0.1"}  # web and zmq
        port = int(v.url.split(":")[2].split("/")[0])
        assert port in {a.port for a in addrs}
        with urllib.request.urlopen(v.url, timeout=10) as r:
            assert r.status == 200 and b"meshcat" in r.read().lower()
    finally:
        v.close()
    assert proc.poll() is not None and not alive(proc.pid)
    v.close()  # idempotent
    with pytest.raises(ViewerError, match="closed"):
        v.add_modes(modes, [1])


def test_server_dies_with_its_parent():
    code = (
        "import time; from pkm_pin.viewer.server import start_server\n"
        "p, _, _ = start_server(); print(p.pid, flush=True); time.sleep(60)"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    pid = int(child.stdout.readline())
    assert alive(pid)
    child.kill()
    child.wait()
    deadline = time.monotonic() + 5
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(pid)


def test_start_server_directly():
    proc, zmq_url, web_url = start_server()
    try:
        assert zmq_url.startswith("tcp://127.0.0.1:") and web_url.startswith("http://127.0.0.1:")
        # the server process is the one listening on both ports it reports, on 127.0.0.1 only
        ports = {int(u.split(":")[2].split("/")[0]) for u in (zmq_url, web_url)}
        assert alive(proc.pid) and len(ports) == 2
        addrs = listening(proc.pid)
        assert ports <= {a.port for a in addrs} and {a.ip for a in addrs} == {"127.0.0.1"}
    finally:
        proc.kill()
        proc.wait()


# -------------------------------------------------------------------------------- scene
@pytest.mark.parametrize(
    "make, extent",
    [
        (lambda c: c.Box(0.2, 0.4, 0.6), [0.1, 0.2, 0.3]),
        (lambda c: c.Sphere(0.3), [0.3, 0.3, 0.3]),
        (lambda c: c.Cylinder(0.1, 0.5), [0.1, 0.1, 0.25]),
        (lambda c: c.Capsule(0.1, 0.5), [0.1, 0.1, 0.35]),
        (lambda c: c.Cone(0.1, 0.5), [0.1, 0.1, 0.25]),
    ],
)
def test_primitive_triangles(make, extent):
    import coal

    V, F = geometry_triangles(make(coal))
    assert np.allclose(np.abs(V).max(axis=0), extent, rtol=1e-9, atol=0)
    assert F.min() >= 0 and F.max() < len(V) and len(F) >= 12
    # closed surface: every edge in exactly two triangles
    edges = np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert set(counts) == {2}


def test_skeleton_only_without_geometry():
    robot = pp.load_robot("ur5", geometry=False)
    model = pp.build_model(pp.build_layout(robot, pp.default_spec(pp.load_robot("ur5"))))
    sc = build_scene(model)
    assert not [p for p in sc.moving + sc.static if p.shape == "mesh"]
    assert len([p for p in sc.moving if p.motion == "beam"]) == len(model.layout.elements)


# ---------------------------------------------------------------------------------- CLI
def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_animate_serves_for_duration(capsys):
    code, out, err = run(
        capsys, "animate", "ur5", "--modes", "1-2", "--duration", "0.2", "--json", "--no-meshes"
    )
    assert code == 0, err
    info = json.loads(out)
    assert info["url"].startswith("http://127.0.0.1:")
    assert [v["folder"] for v in info["views"]][0].startswith("modes/mode 1 (")
    assert not alive(info["server_pid"])
    assert "serving on 127.0.0.1" in err


def test_cli_animate_html(capsys, tmp_path):
    path = tmp_path / "modes.html"
    code, out, err = run(
        capsys,
        "animate",
        "ur5",
        "--modes",
        "1,3",
        "--static",
        "tool0",
        "--wrench",
        "0 0 -100 0 0 0",
        "--html",
        path,
        "--amplitude",
        "0.05",
    )
    assert code == 0, err
    assert "modes/mode 3 (" in out and "static/deflection at tool0" in out and str(path) in out
    anim = page_animation(path.read_text(encoding="utf-8"))
    folders = {
        a["path"].split("/skeleton/")[0] for a in anim["animations"] if "/skeleton/" in a["path"]
    }
    assert len(folders) == 3 and "/meshcat/static/deflection at tool0" in folders


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--static", "tool0"], "--wrench"),
        (["--wrench", "0 0 1 0 0 0"], "--static"),
        (["--mode", "0"], "--mode"),
        (["--modes", "3-1"], "--modes"),
        (["--mode", "1", "--modes", "2"], "not allowed"),
        (["--mode", "100000"], "degrees of freedom"),
        (["--static", "nowhere", "--wrench", "0 0 1 0 0 0"], "nowhere"),
        (["--amplitude", "-1"], "--amplitude"),
    ],
)
def test_cli_animate_errors(capsys, argv, words):
    code, _, err = run(capsys, "animate", "ur5", "--no-meshes", "--duration", "0", *argv)
    assert code == 2 and words in err


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_cli_animate_ctrl_c_stops_the_server(stop):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.Popen(
        [sys.executable, "-m", "pkm_pin", "animate", "ur5", "--mode", "2", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
        preexec_fn=default_sigint,  # Ctrl-C reaches it even from a suite run in the background
    )
    try:
        lines = []
        for line in p.stdout:
            lines.append(line)
            if line.rstrip() == "}":
                break
        info = json.loads("".join(lines))
        pid = info["server_pid"]
        assert alive(pid) and {a.ip for a in listening(pid)} == {"127.0.0.1"}
        with urllib.request.urlopen(info["url"], timeout=10) as r:
            assert r.status == 200
        assert p.poll() is None  # still serving
        p.send_signal(stop)
        assert p.wait(timeout=20) == 0
        assert not alive(pid)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
