"""The exported page's own panel, outside meshcat's control tree (plain HTML, no network).

It names the robot and the pose, lists every view of the page with what it is ("mode 2 -
59.8 Hz", "static deflection at tool0", "motion of tool0") in a selector that shows that view
alone, says the view's magnification and the largest translation drawn, has an amplitude slider
(every keyframe's motion from the rest pose, key 0, scaled: positions and scales linearly, each
rotation's angle about its axis) for modes and deflections, and play/pause and a speed slider
for the animation (meshcat's ``viewer.animator``). A motion also gets a
time slider and its deviation ``|u|`` against time (an SVG plot, at most :data:`PLOT_POINTS`
points) with a cursor at the time shown. The panel's data is a
JSON element of the page; its script waits for the page's loader
(``window.pkm_pin_times.commands``) before it touches the scene.
"""

from __future__ import annotations

import html
import json

import numpy as np

__all__ = [
    "PLOT_POINTS",
    "deviation_series",
    "live_url",
    "page_panel",
    "panel_data",
    "panel_html",
]

#: the most points of a motion's deviation plot
PLOT_POINTS = 400

#: the panel: styles, elements, its data (JSON) and its script
PANEL = """<style>
#pkm-pin-panel {position: absolute; top: 8px; left: 8px; z-index: 10; max-width: 340px;
  padding: 8px 10px; background: rgba(255, 255, 255, 0.9); border-radius: 6px;
  font: 13px/1.35 sans-serif; color: #222; box-shadow: 0 1px 4px rgba(0, 0, 0, 0.25);}
#pkm-pin-panel select, #pkm-pin-panel button {font: inherit; margin: 4px 0;}
#pkm-pin-panel .small {font-size: 11px; color: #555;}
</style>
<div id="pkm-pin-panel">
<b id="pkm-pin-robot">@ROBOT@</b> <span class="small" id="pkm-pin-pose">@POSE@</span><br>
<select id="pkm-pin-view" aria-label="view"></select><br>
<span id="pkm-pin-note"></span><br>
<label class="small" id="pkm-pin-amplitude">amplitude <input id="pkm-pin-amp" type="range" min="0"
max="3" step="0.05" value="1"> <span id="pkm-pin-amp-value">x 1</span> of the above</label><br>
<div id="pkm-pin-motion" style="display: none">
<input id="pkm-pin-time" type="range" min="0" max="1" step="0.001" value="0" aria-label="time">
<span class="small" id="pkm-pin-t"></span><br>
<svg id="pkm-pin-plot" width="300" height="80" style="background: #fff">
<polyline id="pkm-pin-curve" fill="none" stroke="#1f77b4" stroke-width="1.2"></polyline>
<line id="pkm-pin-cursor" y1="0" y2="80" stroke="#d62728"></line>
<text x="4" y="11" font-size="10" id="pkm-pin-plot-label"></text></svg>
</div>
<button id="pkm-pin-play" type="button">pause</button>
<label class="small">speed <input id="pkm-pin-speed" type="range" min="0" max="2" step="0.05"
value="1"></label>
</div>
<script type="application/json" id="pkm-pin-panel-data">@DATA@</script>
<script>
(function () {
var data = JSON.parse(document.getElementById("pkm-pin-panel-data").textContent);
var sel = document.getElementById("pkm-pin-view");
var note = document.getElementById("pkm-pin-note");
var play = document.getElementById("pkm-pin-play");
var speed = document.getElementById("pkm-pin-speed");
data.views.forEach(function (v, i) {
  var o = document.createElement("option");
  o.value = String(i); o.textContent = v.label; sel.appendChild(o);
});
function node(path) {
  return viewer.scene_tree.find(path.split("/").filter(function (s) { return s; }));
}
var motion = document.getElementById("pkm-pin-motion");
var slider = document.getElementById("pkm-pin-time");
var current = 0, W = 300, H = 80;
function plot(s) {  // |u| (mm) against t (s), scaled into the box
  var t0 = s.t[0], t1 = s.t[s.t.length - 1], top = Math.max.apply(null, s.u_mm) || 1;
  var pts = s.t.map(function (t, k) {
    var x = (t - t0) / (t1 - t0) * W, y = H - 4 - s.u_mm[k] / top * (H - 16);
    return x.toFixed(1) + "," + y.toFixed(1);
  });
  document.getElementById("pkm-pin-curve").setAttribute("points", pts.join(" "));
  document.getElementById("pkm-pin-plot-label").textContent =
    "|deviation| of " + s.frame + ", peak " + top.toPrecision(3) + " mm";
  slider.min = t0; slider.max = t1; slider.step = (t1 - t0) / 1000;
}
function show(i) {  // that view alone, and what it is
  data.views.forEach(function (v, k) { node(v.path).object.visible = (k === i); });
  note.textContent = data.views[i].note;
  current = i;
  var s = data.views[i].series;
  motion.style.display = s ? "block" : "none";
  // a motion's first keyframe is not a rest pose: no amplitude slider there
  document.getElementById("pkm-pin-amplitude").style.display = s ? "none" : "inline";
  if (s) plot(s);
  viewer.set_dirty();
}
function clock() {  // the animation's time, the cursor and the slider follow it
  var s = data.views[current].series, a = viewer.animator.actions;
  if (s && a.length) {
    var t = a[0].time, t0 = s.t[0], t1 = s.t[s.t.length - 1];
    var x = ((t - t0) / (t1 - t0) * W).toFixed(1);
    var c = document.getElementById("pkm-pin-cursor");
    c.setAttribute("x1", x); c.setAttribute("x2", x);
    document.getElementById("pkm-pin-t").textContent = "t = " + t.toFixed(3) + " s";
    if (document.activeElement !== slider) slider.value = t;
  }
  requestAnimationFrame(clock);
}
var originals = null, amp = document.getElementById("pkm-pin-amp");
function mul(a, b) {  // Hamilton product of [x y z w] quaternions
  return [a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
          a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
          a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
          a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]];
}
function amplitude(s) {  // every keyframe's motion from the rest pose (key 0) times s
  var acts = viewer.animator.actions;
  if (!originals) originals = acts.map(function (a) {
    return a.getClip().tracks.map(function (t) { return Float32Array.from(t.values); });
  });
  acts.forEach(function (a, i) {
    a.getClip().tracks.forEach(function (t, j) {
      var o = originals[i][j], v = t.values, n = t.getValueSize(), k;
      if (n === 4) {  // a quaternion: the rotation from the rest one, its angle times s
        var q0 = [o[0], o[1], o[2], o[3]], inv = [-o[0], -o[1], -o[2], o[3]];
        for (k = 0; k < o.length; k += 4) {
          var d = mul([o[k], o[k + 1], o[k + 2], o[k + 3]], inv);
          var len = Math.hypot(d[0], d[1], d[2]), h = s * Math.atan2(len, d[3]);
          var f = len > 0 ? Math.sin(h) / len : 0, r = mul([d[0] * f, d[1] * f, d[2] * f,
            Math.cos(h)], q0);
          v[k] = r[0]; v[k + 1] = r[1]; v[k + 2] = r[2]; v[k + 3] = r[3];
        }
      } else {
        for (k = 0; k < o.length; k++) v[k] = o[k % n] + s * (o[k] - o[k % n]);
      }
    });
  });
  viewer.animator.mixer.update(0);
  viewer.set_dirty();
}
amp.oninput = function () {
  amplitude(Number(amp.value));
  document.getElementById("pkm-pin-amp-value").textContent = "x " + amp.value;
};
slider.oninput = function () {
  viewer.animator.pause(); play.textContent = "play";
  viewer.animator.seek(Number(slider.value));
};
var wait = setInterval(function () {
  if (!(window.viewer && window.pkm_pin_times && window.pkm_pin_times.commands)) return;
  clearInterval(wait);
  show(0);
  requestAnimationFrame(clock);
  window.pkm_pin_panel = {show: show, views: data.views.length};
}, 50);
sel.onchange = function () { show(Number(sel.value)); };
play.onclick = function () {
  var a = viewer.animator;
  if (a.playing) { a.pause(); play.textContent = "play"; }
  else { a.play(); play.textContent = "pause"; }
};
speed.oninput = function () { viewer.animator.mixer.timeScale = Number(speed.value); };
})();
</script>
"""


def _label(view: dict) -> str:
    if view["kind"] == "mode":
        return f"mode {view['mode']} - {view['frequency_hz']:.4g} Hz"
    return view["folder"].split("/", 1)[-1].replace("_", "/")


def _note(view: dict) -> str:
    peak = view["peak_translation_m"]
    if view["kind"] == "mode":
        return (
            f"shape x a = {view['factor']:.4g} on the mass-normalised mode: largest "
            f"translation shown {peak:.3g} m"
        )
    if view["kind"] == "static":
        true = peak / view["factor"] if view["factor"] else 0.0
        loads = "; ".join(
            f"{x['frame']}: [{' '.join(f'{v:g}' for v in x['wrench'])}] N, N m"
            for x in view.get("loads", ())
        )
        return f"{loads}; magnified x {view['factor']:.4g} (true largest translation {true:.3g} m)"
    return f"deviation magnified x {view['factor']:.4g}; largest translation shown {peak:.3g} m"


def deviation_series(response) -> dict:
    """A motion's ``|u|`` (mm) against ``t`` (s), at most :data:`PLOT_POINTS` samples (the
    last one kept), and its frame."""
    t = np.asarray(response.t, float)
    keep = np.unique(np.r_[np.linspace(0, t.size - 1, min(t.size, PLOT_POINTS)).astype(int)])
    u = 1e3 * np.linalg.norm(np.asarray(response.deviation)[keep, :3], axis=1)
    return {"t": t[keep].tolist(), "u_mm": u.tolist(), "frame": response.frame}


def panel_data(robot: str, q, views: list[dict], paths: list[str], series=None) -> dict:
    """The panel's data: robot name, pose, and per view its label, note and scene path.

    Args:
        robot: the robot's name.
        q: the configuration shown (rad, m).
        views: :meth:`~pkm_pin.viewer.meshcat_viewer.Viewer.info` (one dict per view).
        paths: each view's meshcat path (``/meshcat/modes/mode 1 (56.23 Hz)``).
        series: per view a motion's :func:`deviation_series` or None.
    """
    series = series or [None] * len(views)
    return {
        "robot": robot,
        "pose": [float(v) for v in q],
        "views": [
            {"label": _label(v), "note": _note(v), "path": p, "kind": v["kind"], "series": s}
            for v, p, s in zip(views, paths, series)
        ],
    }


def panel_html(data: dict) -> str:
    """The panel's HTML for :func:`panel_data`'s ``data`` (escaped; the JSON cannot close its
    script element)."""
    q = data["pose"]
    shown = " ".join(f"{v:.3g}" for v in q[:8])
    pose = f"q = [{shown}]" if len(q) <= 8 else f"q = [{shown} ...] ({len(q)} values)"
    text = json.dumps(data).replace("</", "<\\/")
    return (
        PANEL.replace("@ROBOT@", html.escape(data["robot"]))
        .replace("@POSE@", html.escape(pose))
        .replace("@DATA@", text)
    )


def page_panel(viewer) -> str:
    """The panel of a :class:`~pkm_pin.viewer.meshcat_viewer.Viewer`'s views (HTML)."""
    views = viewer.info()
    paths = [viewer.vis[v["folder"]].path.lower() for v in views]
    series = []
    for v in views:
        response = getattr(viewer.views[v["folder"]], "response", None)
        series.append(None if response is None else deviation_series(response))
    data = panel_data(viewer.model.layout.robot.name, viewer.model.q, views, paths, series)
    return panel_html(data)


#: the live page: meshcat's viewer script from its server (same origin), connected to it, and
#: the panel, ready once the server's animation has arrived
LIVE = """<!DOCTYPE html>
<html><head><meta charset=utf-8><title>@TITLE@</title>
<style>body {margin: 0;} #meshcat-pane {width: 100vw; height: 100vh; overflow: hidden;}</style>
</head><body>
<div id="meshcat-pane"></div>
@PANEL@
<script src="/static/main.min.js"></script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
viewer.connect();
window.pkm_pin_times = {start: performance.now()};
var ready = setInterval(function () {
  if (viewer.animator.actions.length) {
    clearInterval(ready);
    window.pkm_pin_times.commands = performance.now();
  }
}, 50);
</script>
</body></html>
"""


def live_url(viewer) -> str:
    """The live page of a served :class:`~pkm_pin.viewer.meshcat_viewer.Viewer`, with the
    panel of its views as they are now: written to the folder its server serves, and its
    address ``http://127.0.0.1:<port>/pkm-pin/live.html``."""
    from pathlib import Path

    from pkm_pin.files import atomic_write

    title = html.escape(f"{viewer.model.layout.robot.name}: pkm_pin viewer")
    text = LIVE.replace("@TITLE@", title).replace("@PANEL@", page_panel(viewer))
    atomic_write(
        Path(viewer.vis.window.pages) / "live.html", lambda p: p.write_text(text, encoding="utf-8")
    )
    return viewer.vis.window.web_url.split("/static")[0] + "/pkm-pin/live.html"
