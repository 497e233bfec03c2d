"""A workspace explorer: the f1 map as a page where clicking a cell animates its first modes.

:func:`save_explorer` writes one self-contained HTML page (no network): the map's layers as
SVG grids (colour scale of the regular cells, unreachable cells grey, near-singular ones a red
cross, ``Omega_1`` and the cell counts stated), and, for the cells whose modes it computed
(every regular reachable cell up to ``max_cells``, else an even subsample: the page says
which), the robot's skeleton at that pose (beams and rigid arms, projected on a fixed oblique
view) with its first modes animated, ``x(t) = x0 + a sin(2 pi t / T) phi``. A cell's pose is
the IKP's from the previous computed cell (continuation, starting at the home posture); a
cell whose solution lands on another branch than the map's (its f1 differs from the map's) is
not shown, and said.
"""

from __future__ import annotations

import html
import json
import warnings

import numpy as np

from pkm_pin.analysis.linearity import SmallDisplacementWarning
from pkm_pin.analysis.modal import compute_modes
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import KinematicsError
from pkm_pin.files import atomic_write
from pkm_pin.kinematics.solver import solve_ik
from pkm_pin.output.mode_plots import skeleton_segments

__all__ = ["explorer_data", "explorer_html", "save_explorer"]

#: the oblique view the skeletons are drawn in: right and up directions (world axes)
_RIGHT = np.array([1.0, -1.0, 0.0]) / np.sqrt(2.0)
_UP = np.cross(np.array([1.0, 1.0, 0.9]) / np.linalg.norm([1.0, 1.0, 0.9]), _RIGHT)
#: the largest translation drawn, as a share of the skeleton's extent
SHARE = 0.08


def _project(p) -> np.ndarray:
    return np.stack([p @ _RIGHT, p @ _UP], axis=-1)


def _cell_views(model, modes, count):
    """(rest (s, 2, 2), [(f, moves (s, 2, 2))]) of a model's skeleton, projected and rounded."""
    node, off = skeleton_segments(model)
    rest = model.structure.nodes[node] + off
    flat = _project(rest)
    extent = float(np.ptp(flat.reshape(-1, 2), axis=0).max()) or 1.0
    out = []
    for k in range(min(count, modes.count)):
        shape = modes.nodal[k]
        move = shape[node, :3] + np.cross(shape[node, 3:], off)
        move2 = _project(move)
        peak = float(np.abs(move2).max()) or 1.0
        out.append((float(modes.frequencies_hz[k]), move2 * (SHARE * extent / peak)))
    return flat, out


def explorer_data(layout, fmap, *, q_home=None, max_cells: int = 60, modes: int = 3) -> dict:
    """The explorer's data: the map and, for up to ``max_cells`` regular cells, the skeleton
    and its first ``modes`` modes (see the module doc)."""
    robot, task = layout.robot, fmap.options.task
    regular = np.flatnonzero(fmap.reachable & ~fmap.singular)
    every = max(1, int(np.ceil(regular.size / max(1, max_cells))))
    picked = regular[::every]
    q = np.asarray(robot.q0 if q_home is None else q_home, float)
    cells, other_branch = {}, 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SmallDisplacementWarning)
        for c in picked:
            try:
                q = solve_ik(robot, fmap.targets[c], q0=q, task=task).q
            except KinematicsError:
                other_branch += 1
                continue
            model = build_model(layout, q, options=fmap.options.model_options)
            md = compute_modes(model, modes)
            if abs(md.frequencies_hz[0] - fmap.f1[c]) > 1e-6 * fmap.f1[c]:
                other_branch += 1  # the IKP found another branch than the map's
                continue
            rest, views = _cell_views(model, md, modes)
            cells[int(c)] = {
                "rest": np.round(rest, 5).tolist(),
                "modes": [{"f": f, "move": np.round(m, 5).tolist()} for f, m in views],
            }
    shape = fmap.shape
    return {
        "robot": robot.name,
        "axes": {k: np.asarray(v).tolist() for k, v in fmap.axes.items()},
        "shape": list(shape),
        "f1": [None if not np.isfinite(v) else float(v) for v in fmap.f1],
        "reachable": fmap.reachable.tolist(),
        "singular": fmap.singular.tolist(),
        "omega1": float(fmap.omega1),
        "cells": cells,
        "note": (
            f"modes of {len(cells)} of {regular.size} regular reachable cells"
            + (f" (one cell in {every})" if every > 1 else "")
            + (f"; {other_branch} not shown (another IK branch)" if other_branch else "")
        ),
    }


PAGE = """<!DOCTYPE html>
<html><head><meta charset=utf-8><title>@TITLE@</title>
<style>
body {font: 13px sans-serif; margin: 10px; color: #222;}
#maps {display: inline-block; vertical-align: top;}
#cell {display: inline-block; vertical-align: top; margin-left: 16px;}
.cell {cursor: pointer;} .picked {stroke: #000; stroke-width: 1.5;}
</style></head><body>
<h3 id="title">@TITLE@</h3>
<div id="legend"></div>
<div id="maps"></div>
<div id="cell"><div id="cell-title">click an outlined cell</div>
<div id="cell-modes"></div><svg id="skeleton" width="420" height="420"
 style="background: #f4f6fa"><path id="bones" fill="none" stroke="#1f77b4"
 stroke-width="2"></path><path id="ghost" fill="none" stroke="#bbb"></path></svg></div>
<script type="application/json" id="explorer-data">@DATA@</script>
<script>
(function () {
var d = JSON.parse(document.getElementById("explorer-data").textContent);
var names = Object.keys(d.axes), f = d.f1.filter(function (v, i) {
  return v !== null && !d.singular[i]; });
var lo = Math.min.apply(null, f), hi = Math.max.apply(null, f);
var stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function colour(v) {  // viridis, five stops
  var x = Math.max(0, Math.min(1, (v - lo) / ((hi - lo) || 1))) * 4, i = Math.min(3, Math.floor(x));
  var a = stops[i], b = stops[i + 1], t = x - i;
  return "rgb(" + a.map(function (c, k) { return Math.round(c + t * (b[k] - c)); }) + ")";
}
document.getElementById("legend").innerHTML = "Omega_1 = " + d.omega1.toFixed(3) +
  " Hz; f1 from " + lo.toFixed(3) + " to " + hi.toFixed(3) + " Hz on the regular cells " +
  "(colour, dark to bright); grey: unreachable; red x: near-singular; outlined: " + d.note;
var nx = d.shape[0], ny = d.shape[1] || 1, nz = d.shape[2] || 1, S = 22;
var maps = document.getElementById("maps"), NS = "http://www.w3.org/2000/svg";
for (var k = 0; k < nz; k++) {
  var svg = document.createElementNS(NS, "svg");
  svg.setAttribute("width", nx * S + 4); svg.setAttribute("height", ny * S + 22);
  var cap = document.createElementNS(NS, "text");
  cap.setAttribute("x", 2); cap.setAttribute("y", 12); cap.setAttribute("font-size", 11);
  cap.textContent = names.length > 2 ? names[2] + " = " + d.axes[names[2]][k].toFixed(3) + " m"
    : names.join(", ");
  svg.appendChild(cap);
  for (var i = 0; i < nx; i++) for (var j = 0; j < ny; j++) {
    var c = (i * ny + j) * nz + k, r = document.createElementNS(NS, "rect");
    r.setAttribute("x", 2 + i * S); r.setAttribute("y", 18 + (ny - 1 - j) * S);
    r.setAttribute("width", S - 1); r.setAttribute("height", S - 1);
    r.setAttribute("fill", !d.reachable[c] ? "#dddddd" : d.singular[c] ? "#fff" : colour(d.f1[c]));
    r.setAttribute("class", "cell" + (d.cells[c] ? " picked" : ""));
    r.setAttribute("data-cell", c);
    r.onclick = (function (c) { return function () { pick(c); }; })(c);
    svg.appendChild(r);
    if (d.singular[c]) {
      var x = document.createElementNS(NS, "text");
      x.setAttribute("x", 7 + i * S); x.setAttribute("y", 34 + (ny - 1 - j) * S);
      x.setAttribute("fill", "red"); x.textContent = "x"; svg.appendChild(x);
    }
  }
  maps.appendChild(svg);
}
var shown = null, mode = 0;
function pick(c) {
  if (!d.cells[c]) return;
  shown = d.cells[c]; mode = 0;
  document.getElementById("cell-title").textContent = "cell " + c + ": f1 = " +
    d.f1[c].toFixed(3) + " Hz at " + names.map(function (n, a) {
      var idx = [Math.floor(c / (ny * nz)), Math.floor(c / nz) % ny, c % nz][a];
      return n + " = " + d.axes[n][idx].toFixed(3); }).join(", ") + " m";
  var m = document.getElementById("cell-modes"); m.innerHTML = "";
  shown.modes.forEach(function (md, k) {
    var b = document.createElement("button"); b.textContent = "mode " + (k + 1) + " - " +
      md.f.toPrecision(4) + " Hz"; b.onclick = function () { mode = k; }; m.appendChild(b);
  });
  window.explorer_shown = c;
}
function frame(now) {
  if (shown) {
    var pts = shown.rest, mv = shown.modes[mode].move, s = Math.sin(2 * Math.PI * now / 2000);
    var all = pts.flat(), xs = all.map(function (p) { return p[0]; });
    var ys = all.map(function (p) { return p[1]; });
    var x0 = Math.min.apply(null, xs), x1 = Math.max.apply(null, xs);
    var y0 = Math.min.apply(null, ys), y1 = Math.max.apply(null, ys);
    var sc = 360 / Math.max(x1 - x0, y1 - y0, 1e-9);
    function P(p, q, w) {
      return ((p[0] + w * q[0] - x0) * sc + 30).toFixed(1) + " " +
        (390 - (p[1] + w * q[1] - y0) * sc).toFixed(1);
    }
    var bones = "", ghost = "";
    pts.forEach(function (seg, k) {
      bones += "M" + P(seg[0], mv[k][0], s) + "L" + P(seg[1], mv[k][1], s);
      ghost += "M" + P(seg[0], mv[k][0], 0) + "L" + P(seg[1], mv[k][1], 0);
    });
    document.getElementById("bones").setAttribute("d", bones);
    document.getElementById("ghost").setAttribute("d", ghost);
  }
  requestAnimationFrame(frame);
}
requestAnimationFrame(frame);
window.explorer_ready = true;
})();
</script></body></html>
"""


def explorer_html(data: dict) -> str:
    """The page of :func:`explorer_data`'s ``data``."""
    title = f"{data['robot']}: first natural frequency over the workspace"
    text = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return PAGE.replace("@TITLE@", html.escape(title)).replace("@DATA@", text)


def save_explorer(layout, fmap, path, **options):
    """Write the explorer page of ``fmap`` (computed on ``layout``) to ``path``, whole or not
    at all; ``options`` as :func:`explorer_data`."""
    text = explorer_html(explorer_data(layout, fmap, **options))
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))
