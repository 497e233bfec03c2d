"""The exported page, compact and still self-contained (:func:`compact_page`).

meshcat's ``static_html()`` holds its viewer script (0.85 MB) and one base64 msgpack document
per command: every mesh once per view that draws it and the keyframes as msgpack maps (UR5, 6
modes: 25 MB). :func:`compact_page` writes the same commands, coded by
:func:`~pkm_pin.viewer.page_codec.encode_commands` (each geometry once, typed arrays and
keyframes laid out for gzip, losslessly), as one gzip stream, and meshcat's script gzipped:
both base64 in ``<script type="application/gzip+base64">`` elements that the browser does not
run. The page's own small script (:data:`LOADER_JS`) inflates them with the browser's
``DecompressionStream`` (no network: everything is in the file), runs meshcat's script, creates
the ``viewer`` and hands it the commands in page order, decoding each one
(:data:`DECODE_JS`) before meshcat's handler sees it. :func:`page_commands` reads meshcat's
commands back, exactly. UR5, 6 modes: 25 MB (meshcat) -> 5.7 MB (meshes once) -> 2.35 MB
(meshcat's script 0.85 -> 0.29 MB, meshes 1.95 -> 1.58, keyframes 2.20 -> 0.44, the other
commands 0.56 -> 0.03; base64 included). The live viewer (the server) is left alone.
"""

from __future__ import annotations

import base64
import functools
import gzip
import re

from pkm_pin.viewer.page_codec import (
    ANIMATION,
    CODED,
    SHARED,
    bundle,
    decode_commands,
    encode_commands,
    unbundle,
)

#: one meshcat command embedded in meshcat's own page by ``static_html()``
COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')
_LIBRARY = re.compile(r'<div id="meshcat-pane">\s*</div>\s*<script>(.*?)</script>', re.S)
#: the type of the page's data elements (gzip, then base64)
DATA_TYPE = "application/gzip+base64"
#: ids of the data elements: meshcat's script, the scene (the coded commands)
LIBRARY_ID, SCENE_ID = "pkm-pin-meshcat", "pkm-pin-scene"
_DATA = re.compile(
    rf'<script type="{re.escape(DATA_TYPE)}" id="([\w-]+)">([A-Za-z0-9+/=]*)</script>'
)

#: decodes one command of the page (:mod:`~pkm_pin.viewer.page_codec`) before meshcat sees it
DECODE_JS = (
    """
function unshuffle(u8, width) {
  var n = u8.length / width, out = new Uint8Array(u8.length);
  for (var b = 0; b < width; b++)
    for (var i = 0, at = b * n; i < n; i++) out[i * width + b] = u8[at + i];
  return out.buffer;
}
function undelta(u8, Type) {
  var z = new Uint32Array(unshuffle(u8, 4)), out = new Type(z.length), x = 0;
  for (var i = 0; i < z.length; i++) { x = (x + ((z[i] >>> 1) ^ -(z[i] & 1))) | 0; out[i] = x; }
  return out;
}
function typed(a) {  // [name, is_index, meta, code, type, coding, bytes]
  var Type = {Uint8Array: Uint8Array, Int32Array: Int32Array, Uint32Array: Uint32Array,
              Float32Array: Float32Array}[a[4]];
  if (a[5] === "shuffle") return new Type(unshuffle(a[6], 4));
  if (a[5] === "delta") return undelta(a[6], Type);
  return new Type(a[6].slice().buffer);
}
function geometry(g) {
  var data = {attributes: {}};
  g.layout.forEach(function (a) {
    var attr = Object.assign({}, a[2], {array: typed(a)});
    if (a[1]) data.index = attr; else data.attributes[a[0]] = attr;
  });
  return Object.assign({uuid: g.uuid, type: "BufferGeometry", data: data}, g.extra);
}
function animation(cmd) {  // three.js's tracks take times and values as arrays
  var T = new Float64Array(unshuffle(cmd.times, 8)), V = new Float64Array(unshuffle(cmd.values, 8));
  var at = 0, av = 0;
  cmd.animations.forEach(function (a) {
    a.clip.tracks = a.clip.tracks.map(function (t) {
      var out = {name: t.name, type: t.type, times: T.subarray(at, at + t.n),
                 values: V.subarray(av, av + t.n * t.w)};
      at += t.n; av += t.n * t.w;
      return out;
    });
  });
  delete cmd.times;
  delete cmd.values;
  cmd.type = "set_animation";
  return cmd;
}
function install(viewer) {
  var first = {}, handle = viewer.handle_command.bind(viewer);
  viewer.handle_command = function (cmd) {
    if (cmd && cmd.type === "@ANIMATION@") cmd = animation(cmd);
    var gs = (cmd && cmd.type === "set_object" && cmd.object && cmd.object.geometries) || [];
    for (var i = 0; i < gs.length; i++) {
      var g = gs[i];
      if (g && g.type === "@SHARED@") g = gs[i] = Object.assign({}, first[g.ref], {uuid: g.uuid});
      else if (g && g.type === "@CODED@") g = gs[i] = geometry(g);
      if (g && g.uuid !== undefined && first[g.uuid] === undefined) first[g.uuid] = g;
    }
    return handle(cmd);
  };
}
""".replace("@ANIMATION@", ANIMATION)
    .replace("@SHARED@", SHARED)
    .replace("@CODED@", CODED)
)

#: inflates meshcat's script and the scene, creates ``viewer``, runs the commands in order
LOADER_JS = (
    """
var viewer;  // meshcat's viewer, once its script has been inflated and run
(function () {
@DECODE@
function inflate(id) {
  var b64 = document.getElementById(id).textContent;
  return fetch("data:application/octet-stream;base64," + b64).then(function (r) {
    return new Response(r.body.pipeThrough(new DecompressionStream("gzip"))).arrayBuffer();
  });
}
function failed(e) {  // the first error is kept for tools/headless_chromium.py
  window.pkm_pin_error = window.pkm_pin_error || String((e && e.stack) || e);
  console.error(e);
}
var times = window.pkm_pin_times = {start: performance.now()};  // ms, for measurements
inflate("@LIBRARY@").then(function (lib) {
  times.inflated = performance.now();
  (0, eval)(new TextDecoder().decode(lib));  // global scope: defines MeshCat
  var v = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  install(v);
  times.viewer = performance.now();
  return inflate("@SCENE@").then(function (scene) {
    var view = new DataView(scene), at = 0;
    times.scene = performance.now();
    viewer = v;
    while (at < scene.byteLength) {  // one failing command does not stop the others
      var n = view.getUint32(at, true);
      try {
        v.handle_command_bytearray(new Uint8Array(scene.slice(at + 4, at + 4 + n)));
      } catch (e) { failed(e); }
      at += 4 + n;
    }
    times.commands = performance.now();
  });
}).catch(failed);
})();
""".replace("@DECODE@", DECODE_JS)
    .replace("@LIBRARY@", LIBRARY_ID)
    .replace("@SCENE@", SCENE_ID)
)

#: the compact page (:func:`compact_page` fills in the ``@...@`` fields)
PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset=utf-8>
<title>MeshCat</title>
<style>
body {margin: 0; }
#meshcat-pane {width: 100vw; height: 100vh; overflow: hidden;}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
@PANEL@
<script type="@TYPE@" id="@LIBRARY@">@LIBRARY_DATA@</script>
<script type="@TYPE@" id="@SCENE@">@SCENE_DATA@</script>
<script>@LOADER@</script>
</body>
</html>
"""


def _packed(data: bytes) -> str:
    """gzip (level 9, no timestamp: the same bytes each time), then base64."""
    return base64.b64encode(gzip.compress(data, 9, mtime=0)).decode("ascii")


@functools.lru_cache(maxsize=4)
def _library(script: str) -> str:
    return _packed(script.encode("utf-8"))


def meshcat_commands(html: str) -> list[dict]:
    """The commands of meshcat's own page (``static_html()``), decoded (msgpack -> dicts)."""
    import umsgpack

    return [umsgpack.unpackb(base64.b64decode(m)) for m in COMMAND.findall(html)]


def compact_page(html: str, panel: str = "") -> str:
    """``html`` (a meshcat ``static_html()`` page) rewritten compact (see the module docstring),
    with ``panel`` (HTML, :mod:`pkm_pin.viewer.panel`) beside the scene.

    A page that is not laid out as meshcat 0.3's is returned unchanged.
    """
    lib = _LIBRARY.search(html)
    if lib is None or "var viewer = new MeshCat.Viewer(" not in html:
        return html
    scene = _packed(bundle(encode_commands(meshcat_commands(html))))
    parts = {
        "@TYPE@": DATA_TYPE,
        "@LIBRARY@": LIBRARY_ID,
        "@SCENE@": SCENE_ID,
        "@LOADER@": LOADER_JS,
        "@LIBRARY_DATA@": _library(lib.group(1)),
        "@SCENE_DATA@": scene,
        "@PANEL@": panel,
    }
    return re.sub("|".join(parts), lambda m: parts[m.group(0)], PAGE)


def page_data(html: str) -> dict[str, bytes]:
    """The inflated data elements of a compact page, by id (``{}`` for meshcat's own page)."""
    return {k: gzip.decompress(base64.b64decode(v)) for k, v in _DATA.findall(html)}


def stored_commands(html: str) -> list[dict]:
    """The commands as a compact page stores them (shared, coded: :mod:`.page_codec`)."""
    return unbundle(page_data(html)[SCENE_ID])


def page_commands(html: str) -> list[dict]:
    """meshcat's commands of an exported page, in page order (a compact page's decoded, exactly
    as meshcat wrote them; meshcat's own page's as they are)."""
    data = page_data(html)
    if SCENE_ID not in data:
        return meshcat_commands(html)
    return decode_commands(unbundle(data[SCENE_ID]))
