"""The standalone page: every scene command recorded and embedded with meshcat's own viewer in
one HTML file that plays offline (:func:`export_html`, :func:`export_replay`).
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from ...output import write_atomic
from ..plots import motion_of
from .options import ReplayOptions, _meshcat, viewer_js_path
from .scene import build_scene


# ------------------------------------------------------------------------------------ HTML
def _packb(obj) -> bytes:
    """MessagePack bytes of a meshcat command: msgpack's compiled packer when it is installed
    (the same bytes, 20 times faster on a long animation), else umsgpack, the one meshcat's
    window uses."""
    import umsgpack

    try:
        import msgpack
    except ImportError:
        return umsgpack.packb(obj)

    def ext(value):   # meshcat packs numpy arrays as umsgpack's extension objects
        if isinstance(value, umsgpack.Ext):
            return msgpack.ExtType(value.type, value.data)
        raise TypeError(f"cannot pack {type(value).__name__}")

    return msgpack.packb(obj, use_bin_type=True, default=ext)



class RecordingWindow:
    """A meshcat window that records the commands instead of sending them to a server.

    ``meshcat.Visualizer(window=RecordingWindow(...))`` takes every drawing command; its
    ``static_html()`` then returns a standalone page that replays them in meshcat's own viewer.
    """

    def __init__(self, title: str = "redundant_toc replay", caption: str = "") -> None:
        self.title = title
        self.caption = caption
        self.commands: list[bytes] = []
        #: the camera views (:func:`camera_views`) the page switches between, once drawn
        self.views: dict | None = None

    def send(self, command) -> None:
        self.commands.append(_packb(command.lower()))

    def get_scene(self) -> str:
        js = viewer_js_path().read_text(encoding="utf-8").replace("</script", "<\\/script")
        blobs = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in self.commands)
        views = json.dumps(self.views).replace("</", "<\\/")
        return _HTML_TEMPLATE.format(
            title=html.escape(self.title),
            caption=self.caption,
            viewer_js=js,
            commands=blobs,
            views=views,
        )


_HTML_TEMPLATE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
  body {{ margin: 0; }}
  #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
  #caption {{ position: absolute; left: 10px; top: 10px; max-width: 60vw; padding: 6px 10px;
             font: 13px sans-serif; color: #fff; background: rgba(0, 0, 0, 0.45);
             border-radius: 4px; pointer-events: none; }}
  #view-toggle {{ position: absolute; left: 10px; bottom: 10px; padding: 6px 10px;
                 font: 13px sans-serif; cursor: pointer; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="caption">{caption}</div>
<button id="view-toggle" type="button" hidden title="switch view (key V)"></button>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  // every scene command as meshcat msgpack, applied in order (synchronously, no fetch)
  var commands = [
{commands}
  ];
  commands.forEach(function (b64) {{
    var text = atob(b64);
    var bytes = new Uint8Array(text.length);
    for (var i = 0; i < text.length; i++) {{ bytes[i] = text.charCodeAt(i); }}
    viewer.handle_command_bytearray(bytes);
  }});
  // camera views: a planar arm opens in the "top" view (orthographic, down the joint axes),
  // the button or the V key switches to the "orbit" view (perspective) and back
  var views = {views};
  if (views) {{
    var T = MeshCat.THREE, current = null;
    var pane = viewer.dom_element, toggle = document.getElementById("view-toggle");
    var resize = viewer.set_3d_pane_size.bind(viewer);
    // meshcat keeps an orthographic camera's left edge and derives the right one from the
    // aspect: centre it, and fit the framed region whatever the window's shape
    viewer.set_3d_pane_size = function (w, h) {{
      var cam = viewer.camera, v = views[current];
      if (v && v.type === "orthographic" && cam.isOrthographicCamera) {{
        var aspect = (w === undefined ? pane.offsetWidth : w) /
                     (h === undefined ? window.innerHeight : h);
        var half = Math.max(v.half_height, v.half_width / aspect);
        cam.left = -half * aspect; cam.top = half; cam.bottom = -half;
      }}
      resize(w, h);
    }};
    var show = function (name) {{
      var v = views[name], aspect = pane.offsetWidth / window.innerHeight, cam;
      if (v.type === "orthographic") {{
        cam = new T.OrthographicCamera(-aspect, aspect, 1, -1, v.near, v.far);
      }} else {{
        cam = new T.PerspectiveCamera(v.fov, aspect, v.near, v.far);
      }}
      cam.position.set(v.position[0], v.position[1], v.position[2]);
      if (viewer.controls) {{ viewer.controls.dispose(); }}
      // meshcat 0.3.2's SceneNode never empties its list of GUI controllers, so replacing an
      // object a second time removes the first one's again and throws: empty it here
      var node = viewer.scene_tree.find(["Cameras", "default", "rotated", "<object>"]);
      node.controllers.forEach(function (c) {{ try {{ node.folder.remove(c); }} catch (e) {{}} }});
      node.controllers = [];
      viewer.set_object(["Cameras", "default", "rotated"], cam);
      viewer.set_camera(cam);
      current = name;
      viewer.set_3d_pane_size();
      var other = Object.keys(views).filter(function (k) {{
        return k !== "initial" && k !== name; }})[0];
      toggle.hidden = other === undefined;
      if (other !== undefined) {{ toggle.textContent = views[other].label + " (V)"; }}
      window.replayView = name;
    }};
    var next = function () {{
      var names = Object.keys(views).filter(function (k) {{ return k !== "initial"; }});
      show(names[(names.indexOf(current) + 1) % names.length]);
    }};
    toggle.addEventListener("click", next);
    document.addEventListener("keydown", function (e) {{
      if ((e.key === "v" || e.key === "V") && !e.ctrlKey && !e.metaKey && !e.altKey &&
          !(e.target && /INPUT|TEXTAREA|SELECT/.test(e.target.tagName))) {{ next(); }}
    }});
    show(views.initial);
  }}
  window.replayReady = true;
}})();
</script>
</body>
</html>
"""


def scene_html(solution, options: ReplayOptions = ReplayOptions()) -> str:
    """The standalone replay page of a solved problem, a time-optimal result, a trajectory or
    a :class:`~.plots.Motion` (meshcat's viewer and the animation)."""
    return _scene_page(solution, options)[0]


def _scene_page(solution, options: ReplayOptions) -> tuple[str, dict]:
    meshcat = _meshcat()
    motion = motion_of(solution)
    name = motion.name
    window = RecordingWindow(title=f"{name}: time-optimal motion (redundant_toc)")
    vis = meshcat.Visualizer(window=window)
    info = build_scene(vis, motion, options)
    views = info["views"]
    window.views = views
    view_hint = (
        "looking down the joint axes (V or the button: 3-D orbit)" if views["initial"] == "top"
        else "drag to orbit (V or the button: top view)"
    )
    window.caption = (
        f"{html.escape(name)}: {html.escape(motion.path_text)}, "
        f"t_f = {info['duration_s']:.4f} s, played at real time ({info['fps']:.4g} fps key "
        f"frames); {view_hint}; Open Controls &rarr; Animations to pause or scrub"
        + (f". Note: {html.escape(info['note'])}" if info["note"] else "")
    )
    return vis.static_html(), info


def export_replay(
    solution, path: str | Path, options: ReplayOptions = ReplayOptions()
) -> tuple[Path, dict]:
    """Write the standalone replay page to ``path`` (atomically).

    Args:
        solution: a :class:`~.pipeline.Solution`, a ``TimeOptimalResult``, a ``Trajectory``
            or a :class:`~.plots.Motion` (:func:`~.plots.motion_of`: give a bare trajectory
            its task path and name that way).
        path: the HTML file.
        options: frame rate, hold, camera, what to do with foreign meshes.

    Returns:
        The path, and what was drawn (:func:`build_scene`'s dict, with ``html_bytes``, the
        page's size; its ``note`` says when the frame rate was lowered to the cap or meshes
        were drawn as primitives: print it).

    Raises:
        UrdfError: a visual mesh or texture that is not the model's own (nothing is written).
    """
    text, info = _scene_page(solution, options)
    written = write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return written, {**info, "html_bytes": len(text.encode("utf-8"))}


def export_html(solution, path: str | Path, options: ReplayOptions = ReplayOptions()) -> Path:
    """Write the standalone replay page to ``path`` (atomically) and return the path."""
    return export_replay(solution, path, options)[0]
