"""The exported page stores every mesh geometry once, not once per view (issue 10, item 6).

Each mode folder draws the UR5's cut meshes; meshcat's own page held one copy per mode (6 modes:
25 MB, 5x the 1-mode page). :func:`pkm_pin.viewer.page.share_geometries` keeps the first copy and
turns the others into references that the page's script resolves. Asserted: each mode beyond
the first adds under a quarter of the 1-mode page; every mesh piece's vertex data appears once
in the page (gzipped), the other modes' ``set_object`` commands of that piece hold a reference
to it; and (headless Chromium) every mode of the page is drawn with its full meshes.
"""

from __future__ import annotations

import gzip
import json
import time
from pathlib import Path

import pytest
from headless_chromium import HeadlessPage, page_commands

import pkm_pin as pp
from pkm_pin.viewer import Viewer
from pkm_pin.viewer.page import GZIP, SHARED, share_geometries

CHROMIUM = "/usr/bin/chromium"


@pytest.fixture(scope="module")
def ur5():
    robot = pp.load_robot("ur5")
    model = pp.build_model(pp.build_layout(robot, pp.default_spec(robot)))
    return model, pp.compute_modes(model, 6)


@pytest.fixture(scope="module")
def pages(ur5, tmp_path_factory):
    model, modes = ur5
    out = {}
    for n in (1, 6):
        with Viewer(model) as v:
            v.add_modes(modes, list(range(1, n + 1)))
            out[n] = v.save_html(tmp_path_factory.mktemp("size") / f"ur5_{n}.html")
    return out


def geometries(html: str, piece: str) -> list[dict]:
    """The geometries of the ``set_object`` commands of ``.../visuals/<piece>``, in page order."""
    return [
        g
        for c in page_commands(html)
        if c["type"] == "set_object" and c["path"].endswith(f"/visuals/{piece}")
        for g in c["object"]["geometries"]
    ]


def test_six_modes_are_not_six_pages(pages):
    one, six = (pages[n].stat().st_size for n in (1, 6))
    # each further mode adds its keyframes and references, not meshes (meshcat's page: 0.8)
    per_mode = (six - one) / 5
    assert per_mode < 0.25 * one, f"6 modes: {six / 1e6:.1f} MB, 1 mode: {one / 1e6:.1f} MB"


def test_each_mesh_piece_is_stored_once(pages, ur5):
    html = pages[6].read_text(encoding="utf-8")
    pieces = {
        c["path"].split("/visuals/", 1)[1]
        for c in page_commands(html)
        if c["type"] == "set_object" and "/modes/" in c["path"] and "/visuals/" in c["path"]
    }
    assert len(pieces) > 5
    for piece in pieces:
        gs = geometries(html, piece)
        assert len(gs) == 6  # one object per mode, as before
        full = [g for g in gs if g["type"] == GZIP]  # the first copy, gzipped
        refs = [g for g in gs if g["type"] == SHARED]
        assert len(full) == 1 and len(refs) == 5, piece
        assert {g["ref"] for g in refs} == {full[0]["uuid"]}
        assert len({g["uuid"] for g in gs}) == 6  # each object keeps its own geometry uuid


def test_the_meshes_are_gzipped(pages):
    html = pages[1].read_text(encoding="utf-8")
    gs = [
        g
        for c in page_commands(html)
        if c["type"] == "set_object"
        for g in c["object"]["geometries"]
    ]
    packed = [g for g in gs if g["type"] == GZIP]
    assert len(packed) > 5 and not [g for g in gs if g["type"] == SHARED]
    for g in packed:
        raw = gzip.decompress(g["z"])
        assert len(raw) == sum(a[4] for a in g["layout"])
        assert [a[0] for a in g["layout"]] == ["position", "index"]


def test_a_page_without_meshes_is_unchanged(ur5):
    model, modes = ur5
    with Viewer(model, meshes=False) as v:
        v.add_modes(modes, [1, 2])
        html = v.vis.static_html()
    assert share_geometries(html) == html


@pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason=f"needs Chromium at {CHROMIUM}")
def test_every_mode_draws_its_meshes(pages):
    count = """(() => { const n = {};
      viewer.scene_tree.find(['meshcat', 'modes']).object.traverse(o => {
        if (!o.isMesh || o.geometry.attributes.position.count < 100) return;
        let p = o; while (p.parent && !(p.name || '').startsWith('mode ')) p = p.parent;
        n[p.name] = (n[p.name] || 0) + o.geometry.attributes.position.count; });
      return JSON.stringify(n); })()"""
    start = time.monotonic()
    with HeadlessPage(pages[6], size=(640, 480), chromium=CHROMIUM, timeout=60) as browser:
        browser.wait_for_animation()
        while True:
            drawn = json.loads(browser.eval(count))
            if (len(drawn) == 6 and len(set(drawn.values())) == 1) or time.monotonic() > start + 30:
                break
            time.sleep(0.2)
    assert len(drawn) == 6 and len(set(drawn.values())) == 1, drawn  # the same meshes in each
    assert time.monotonic() - start < 30
