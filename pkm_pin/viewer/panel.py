"""The exported page's own panel, outside meshcat's control tree (plain HTML, no network).

It names the robot and the pose, lists every view of the page with what it is ("mode 2 -
59.8 Hz", "static deflection at tool0", "motion of tool0") in a selector that shows that view
alone, says the view's magnification and the largest translation drawn, and has play/pause
and a speed slider for the animation (meshcat's ``viewer.animator``). The panel's data is a
JSON element of the page; its script waits for the page's loader
(``window.pkm_pin_times.commands``) before it touches the scene.
"""

from __future__ import annotations

import html
import json

__all__ = ["page_panel", "panel_data", "panel_html"]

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
function show(i) {  // that view alone, and what it is
  data.views.forEach(function (v, k) { node(v.path).object.visible = (k === i); });
  note.textContent = data.views[i].note;
  viewer.set_dirty();
}
var wait = setInterval(function () {
  if (!(window.viewer && window.pkm_pin_times && window.pkm_pin_times.commands)) return;
  clearInterval(wait);
  show(0);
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


def panel_data(robot: str, q, views: list[dict], paths: list[str]) -> dict:
    """The panel's data: robot name, pose, and per view its label, note and scene path.

    Args:
        robot: the robot's name.
        q: the configuration shown (rad, m).
        views: :meth:`~pkm_pin.viewer.meshcat_viewer.Viewer.info` (one dict per view).
        paths: each view's meshcat path (``/meshcat/modes/mode 1 (56.23 Hz)``).
    """
    return {
        "robot": robot,
        "pose": [float(v) for v in q],
        "views": [
            {"label": _label(v), "note": _note(v), "path": p, "kind": v["kind"]}
            for v, p in zip(views, paths)
        ],
    }


def panel_html(data: dict) -> str:
    """The panel's HTML for :func:`panel_data`'s ``data`` (escaped; the JSON cannot close its
    script element)."""
    pose = "q = [" + " ".join(f"{v:.3g}" for v in data["pose"]) + "]"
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
    return panel_html(panel_data(viewer.model.layout.robot.name, viewer.model.q, views, paths))
