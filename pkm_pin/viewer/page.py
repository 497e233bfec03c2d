"""The exported page with every mesh geometry stored once (:func:`share_geometries`).

Each view (mode, deflection) draws the robot's cut meshes in its own folder, so meshcat's
``static_html()`` holds one copy of every mesh per view: 6 modes of the UR5 took 25 MB. The
page is rewritten so that a geometry sent again (same vertices and faces) is replaced by a
reference to its first copy, ``{"uuid", "type": "_pkm_pin_shared", "ref": <first uuid>}``, and
a small script in the page puts the first copy back before meshcat parses the command (commands
whose first copy has not arrived yet wait for it: the page's ``fetch`` calls resolve in any
order). A mesh's first copy is gzipped (:data:`GZIP`: its arrays in one stream, which the
script inflates with the browser's ``DecompressionStream``), half the size. UR5, 6 modes: 25 MB
-> 5.7 MB, of which 2.2 MB is the keyframes and 0.85 MB meshcat's script. The live viewer (the
server) is left alone: it still sends every copy.
"""

from __future__ import annotations

import base64
import gzip
import hashlib
import re

#: one meshcat command embedded in a page by ``static_html()``
COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')
#: geometry type of a reference to a geometry sent earlier in the page
SHARED = "_pkm_pin_shared"
#: geometry type of a mesh's arrays, gzipped (``layout``: name, itemSize, type, normalized, bytes)
GZIP = "_pkm_pin_gzip"
#: geometries smaller than this (bytes of msgpack) are left as they are
MIN_BYTES = 1024
_VIEWER = re.compile(r"var viewer = new MeshCat\.Viewer\([^;]*\);")

#: restores the shared geometries before meshcat's handler sees the command
RESTORE_JS = """
(function (viewer) {
  var shared = {}, pending = {}, handle = viewer.handle_command.bind(viewer);
  function unpack(g) {
    var stream = new Blob([g.z]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).arrayBuffer().then(function (buf) {
      var data = {attributes: {}}, at = 0;
      g.layout.forEach(function (a) {
        var attr = {itemSize: a[1], type: a[2], normalized: a[3],
                    array: new window[a[2]](buf.slice(at, at + a[4]))};
        at += a[4];
        if (a[0] === "index") data.index = attr; else data.attributes[a[0]] = attr;
      });
      return {uuid: g.uuid, type: "BufferGeometry", data: data};
    });
  }
  function run(cmd) {
    var gs = (cmd.object && cmd.object.geometries) || [];
    if (gs.some(function (g) { return g.type === "@GZIP@"; })) {
      Promise.all(gs.map(function (g) { return g.type === "@GZIP@" ? unpack(g) : g; }))
        .then(function (all) { cmd.object.geometries = all; run(cmd); });
      return;
    }
    for (var i = 0; i < gs.length; i++) {
      if (gs[i].type !== "@SHARED@") continue;
      var src = shared[gs[i].ref];
      if (src === undefined) { (pending[gs[i].ref] = pending[gs[i].ref] || []).push(cmd); return; }
      gs[i] = Object.assign({}, src, {uuid: gs[i].uuid});
    }
    handle(cmd);
    gs.forEach(function (g) {
      if (shared[g.uuid] !== undefined) return;
      shared[g.uuid] = g;
      var waiting = pending[g.uuid] || [];
      delete pending[g.uuid];
      waiting.forEach(run);
    });
  }
  viewer.handle_command = function (cmd) {
    return cmd && cmd.type === "set_object" ? run(cmd) : handle(cmd);
  };
})(viewer);
""".replace("@GZIP@", GZIP).replace("@SHARED@", SHARED)


def _gzipped(g: dict) -> dict | None:
    """A mesh's geometry with its arrays in one gzip stream (:data:`GZIP`), or None."""
    import umsgpack

    data = g.get("data")
    if g.get("type") != "BufferGeometry" or not isinstance(data, dict):
        return None
    if set(data) - {"attributes", "index"}:
        return None
    arrays = list((data.get("attributes") or {}).items())
    arrays += [("index", data["index"])] if "index" in data else []
    if not all(isinstance(a, dict) and isinstance(a.get("array"), umsgpack.Ext) for _, a in arrays):
        return None
    layout = [
        [k, a["itemSize"], a["type"], bool(a.get("normalized", False)), len(a["array"].data)]
        for k, a in arrays
    ]
    z = gzip.compress(b"".join(a["array"].data for _, a in arrays), 9, mtime=0)
    return {"uuid": g["uuid"], "type": GZIP, "layout": layout, "z": z}


def _fetch(cmd: dict) -> str:
    import umsgpack  # meshcat's msgpack

    data = base64.b64encode(umsgpack.packb(cmd)).decode("ascii")
    return f'fetch("data:application/octet-binary;base64,{data}")'


def share_geometries(html: str) -> str:
    """``html`` (a meshcat ``static_html()`` page) with every repeated geometry stored once.

    A geometry of a ``set_object`` command whose content (everything but its uuid) was sent
    by an earlier command becomes a :data:`SHARED` reference, a mesh's first copy is gzipped
    (:data:`GZIP`); :data:`RESTORE_JS` is inserted after the page creates its viewer. A page
    without meshes is returned unchanged.
    """
    import umsgpack

    seen: dict[bytes, str] = {}
    changed = False

    def one(m: re.Match) -> str:
        nonlocal changed
        cmd = umsgpack.unpackb(base64.b64decode(m.group(1)))
        if not isinstance(cmd, dict) or cmd.get("type") != "set_object":
            return m.group(0)
        geoms = (cmd.get("object") or {}).get("geometries") or []
        hit = False
        mesh = (cmd["object"].get("object") or {}).get("type") == "Mesh"
        for i, g in enumerate(geoms):
            if not isinstance(g, dict) or "data" not in g:
                continue
            body = umsgpack.packb({k: v for k, v in g.items() if k != "uuid"})
            if len(body) < MIN_BYTES:
                continue
            key = hashlib.sha256(body).digest()
            if key in seen:
                geoms[i] = {"uuid": g["uuid"], "type": SHARED, "ref": seen[key]}
                hit = True
            else:
                seen[key] = g["uuid"]
                packed = _gzipped(g) if mesh else None
                if packed is not None:
                    geoms[i] = packed
                    hit = True
        if not hit:
            return m.group(0)
        changed = True
        return _fetch(cmd)

    out = COMMAND.sub(one, html)
    if not changed:
        return html
    where = _VIEWER.search(out)
    if where is None:  # not a page this module knows: keep meshcat's own
        return html
    return out[: where.end()] + RESTORE_JS + out[where.end() :]  # in the page's own script
