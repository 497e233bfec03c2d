"""The exported page is compact and holds exactly meshcat's scene (issue 10, target 6).

meshcat's own page of the UR5's 6 modes is 25 MB: every mesh once per mode, keyframes as
msgpack maps, its 0.85 MB script as text. :func:`pkm_pin.viewer.page.compact_page` stores each
mesh once, the typed arrays and keyframes laid out for gzip, everything gzipped
(:mod:`pkm_pin.viewer.page_codec`). Asserted:

* the UR5 6-mode page is at most 3 MB, and each mode beyond the first adds little;
* it holds meshcat's commands exactly: decoded, they equal the commands of meshcat's own
  ``static_html()`` of the same scene (every number bit for bit), and the codings invert
  exactly on hand-made inputs (wrap-around of the index differences, odd layouts kept as
  they are);
* every mesh piece's arrays appear once, the other modes refer to them; the keyframes are
  stored as two arrays;
* (headless Chromium) the compact page and meshcat's own page give the same pixels;
* (headless Chromium, cut off the network) the page renders (every mesh drawn and a frame;
  how long it takes is measured by ``benchmarks/bench_page.py``, not asserted here: the
  machine is shared), every mode draws its meshes, and the arrays the browser decoded equal
  meshcat's, byte for byte.
"""

from __future__ import annotations

import base64
import json
import time
from pathlib import Path

import numpy as np
import pytest
import umsgpack
from headless_chromium import HeadlessPage

import pkm_pin as pp
from pkm_pin.viewer import Viewer
from pkm_pin.viewer.page import compact_page, meshcat_commands, page_commands, stored_commands
from pkm_pin.viewer.page_codec import (
    ANIMATION,
    CODED,
    SHARED,
    decode_commands,
    delta,
    encode_commands,
    shuffle,
    undelta,
    unshuffle,
)

CHROMIUM = "/usr/bin/chromium"
#: the bound of issue 10, target 6 (bytes)
MAX_BYTES = 3_000_000
#: how long the test waits for the page to draw every mode (s; not a speed bound)
WAIT_S = 120
#: base64 of the position and index bytes of the mesh under each path of a JSON list
BYTES = """(paths => { const b64 = a => { const u = new Uint8Array(a.buffer, a.byteOffset,
  a.byteLength); let s = ''; for (let i = 0; i < u.length; i += 32768)
  s += String.fromCharCode.apply(null, u.subarray(i, i + 32768)); return btoa(s); };
  return paths.map(p => { let m = null;
    viewer.scene_tree.find(p.split('/').filter(s => s)).object
      .traverse(x => { if (x.isMesh) m = x; });
    return [b64(m.geometry.attributes.position.array), b64(m.geometry.index.array)]; }); })(%s)"""


@pytest.fixture(scope="module")
def ur5():
    robot = pp.load_robot("ur5")
    model = pp.build_model(pp.build_layout(robot, pp.default_spec(robot)))
    return model, pp.compute_modes(model, 6)


@pytest.fixture(scope="module")
def pages(ur5, tmp_path_factory):
    """1- and 6-mode pages, and meshcat's own page of the 6 modes (``"raw"``)."""
    model, modes = ur5
    out = {}
    for n in (1, 6):
        with Viewer(model) as v:
            v.add_modes(modes, list(range(1, n + 1)))
            out[n] = v.save_html(tmp_path_factory.mktemp("size") / f"ur5_{n}.html")
            raw = v.vis.static_html()
            out["raw" if n == 6 else "raw1"] = raw
    path = tmp_path_factory.mktemp("size") / "ur5_1_meshcat.html"
    path.write_text(out["raw1"], encoding="utf-8")
    out["meshcat1"] = path
    return out


def geometries(commands, piece: str) -> list[dict]:
    """The geometries of the ``set_object`` commands of ``.../visuals/<piece>``, in page order."""
    return [
        g
        for c in commands
        if c["type"] == "set_object" and c["path"].endswith(f"/visuals/{piece}")
        for g in c["object"]["geometries"]
    ]


def test_ur5_six_mode_page_is_at_most_3_mb(pages):
    one, six = (pages[n].stat().st_size for n in (1, 6))
    assert six <= MAX_BYTES, f"6 modes: {six / 1e6:.2f} MB"
    # each further mode adds its keyframes and references, not meshes (meshcat's page: 0.8)
    per_mode = (six - one) / 5
    assert per_mode < 0.25 * one, f"6 modes: {six / 1e6:.2f} MB, 1 mode: {one / 1e6:.2f} MB"


def test_the_page_holds_meshcats_commands_exactly(pages):
    html = pages[6].read_text(encoding="utf-8")
    raw = meshcat_commands(pages["raw"])
    assert len(raw) > 900 and sum(c["type"] == "set_animation" for c in raw) == 1
    assert page_commands(html) == raw  # every command, every array byte, every keyframe
    anim = next(c for c in page_commands(html) if c["type"] == "set_animation")
    first = anim["animations"][0]["clip"]["tracks"][0]["keys"]
    assert [type(k["time"]) for k in first] == [int] * len(first)  # frame numbers stay ints


def test_each_mesh_piece_is_stored_once(pages):
    stored = stored_commands(pages[6].read_text(encoding="utf-8"))
    pieces = {
        c["path"].split("/visuals/", 1)[1]
        for c in stored
        if c["type"] == "set_object" and "/modes/" in c["path"] and "/visuals/" in c["path"]
    }
    assert len(pieces) > 5
    for piece in pieces:
        gs = geometries(stored, piece)
        assert len(gs) == 6  # one object per mode, as before
        full = [g for g in gs if g["type"] == CODED]  # the first copy
        refs = [g for g in gs if g["type"] == SHARED]
        assert len(full) == 1 and len(refs) == 5, piece
        assert {g["ref"] for g in refs} == {full[0]["uuid"]}
        assert len({g["uuid"] for g in gs}) == 6  # each object keeps its own geometry uuid
        assert [a[0] for a in full[0]["layout"]] == ["position", "index"]
    anims = [c for c in stored if c["type"] in (ANIMATION, "set_animation")]
    assert [c["type"] for c in anims] == [ANIMATION]
    tracks = [t for a in anims[0]["animations"] for t in a["clip"]["tracks"]]
    assert "keys" not in tracks[0] and sum(t["n"] for t in tracks) * 8 == len(anims[0]["times"])


def test_codings_invert_exactly():
    rng = np.random.default_rng(7)
    x = rng.integers(0, 2**32, 1000, dtype=np.uint64).astype("<u4")
    x[:4] = [0, 2**32 - 1, 0, 2**31]  # differences that wrap around mod 2^32
    assert undelta(delta(x.tobytes())) == x.tobytes()
    faces = np.arange(300, dtype="<u4")  # a strip: differences 1 -> zigzag 2, one byte plane
    assert set(delta(faces.tobytes())[300:]) == {0}
    f = rng.standard_normal(99).astype("<f8").tobytes()
    assert unshuffle(shuffle(f, 8), 8) == f and shuffle(f, 8) != f
    ints = umsgpack.Ext(0x15, np.array([-5, 3, 2**31 - 1, -(2**31)], "<i4").tobytes())
    geom = {
        "uuid": "g",
        "type": "BufferGeometry",
        "data": {"attributes": {"position": {"itemSize": 1, "type": "Int32Array", "array": ints}}},
    }
    odd_anim = {  # an integer value: kept as it is
        "type": "set_animation",
        "path": "",
        "animations": [
            {
                "path": "/a",
                "clip": {
                    "fps": 1.0,
                    "tracks": [
                        {
                            "name": ".x",
                            "type": "vector3",
                            "keys": [{"time": 0.5, "value": [1, 2.0, 3.0]}],
                        }
                    ],
                },
            }  # fmt: skip
        ],
        "options": {},
    }
    commands = [
        {"type": "set_object", "path": "/p", "object": {"geometries": [geom]}},
        odd_anim,
        {"type": "set_property", "path": "/q", "property": "visible", "value": False},
    ]
    stored = encode_commands(commands)
    assert stored[0]["object"]["geometries"][0]["type"] == CODED and stored[1] == odd_anim
    assert decode_commands(stored) == commands


def test_a_page_without_meshes_holds_the_same_commands(ur5):
    model, modes = ur5
    with Viewer(model, meshes=False) as v:
        v.add_modes(modes, [1, 2])
        raw = v.vis.static_html()
    page = compact_page(raw)
    assert len(page) < 0.5 * len(raw) and page_commands(page) == meshcat_commands(raw)
    assert compact_page("<html><body>not meshcat</body></html>") == (
        "<html><body>not meshcat</body></html>"
    )


@pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason=f"needs Chromium at {CHROMIUM}")
def test_the_page_renders_offline_with_exactly_meshcats_arrays(pages):
    count = """(() => { const n = {};
      viewer.scene_tree.find(['meshcat', 'modes']).object.traverse(o => {
        if (!o.isMesh || o.geometry.attributes.position.count < 100) return;
        let p = o; while (p.parent && !(p.name || '').startsWith('mode ')) p = p.parent;
        n[p.name] = (n[p.name] || 0) + o.geometry.attributes.position.count; });
      return JSON.stringify(n); })()"""
    start = time.monotonic()
    with HeadlessPage(
        pages[6], size=(640, 480), chromium=CHROMIUM, timeout=WAIT_S, offline=True
    ) as browser:
        browser.wait_for_animation()
        while True:
            drawn = json.loads(browser.eval(count))
            if (
                len(drawn) == 6 and len(set(drawn.values())) == 1
            ) or time.monotonic() > start + WAIT_S:
                break
            time.sleep(0.2)
        browser.screenshot()  # a frame is drawn
        # the arrays the page's script decoded (modes 1 and 6: a first copy and a reference)
        raw = {c["path"]: c for c in meshcat_commands(pages["raw"]) if c["type"] == "set_object"}
        paths = [p for p in raw if "/visuals/" in p and ("/mode 1 (" in p or "/mode 6 (" in p)]
        got = browser.eval(BYTES % json.dumps(paths))
        error = browser.eval("window.pkm_pin_error || null")
    assert error is None
    assert len(drawn) == 6 and len(set(drawn.values())) == 1, drawn  # the same meshes in each
    assert len(paths) > 30
    for p, (position, index) in zip(paths, got):
        data = raw[p]["object"]["geometries"][0]["data"]
        assert base64.b64decode(position) == data["attributes"]["position"]["array"].data, p
        assert base64.b64decode(index) == data["index"]["array"].data, p


@pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason=f"needs Chromium at {CHROMIUM}")
def test_the_picture_is_meshcats(pages):
    """The compact 1-mode page and meshcat's own page of the same scene, side by side: the same
    pixels at t = 0, T/4 and 3T/4 (the period is 2 s)."""
    pictures = {}
    for name in ("meshcat1", 1):
        with HeadlessPage(pages[name], size=(480, 360), chromium=CHROMIUM, timeout=120) as b:
            b.wait_for_animation()
            # meshcat's controls and the page's own panel (pkm_pin.viewer.panel, not in
            # meshcat's page) are no part of the scene
            b.eval(
                "document.querySelectorAll('.dg.main, #pkm-pin-panel').forEach(e => e.remove());"
                " true"
            )
            pictures[name] = []
            for t in (0.0, 0.5, 1.5):
                b.seek(t)
                pictures[name].append(b.screenshot())
    assert pictures[1] == pictures["meshcat1"]  # PNG bytes: every pixel
    assert len(set(pictures[1])) == 3  # the three times differ
