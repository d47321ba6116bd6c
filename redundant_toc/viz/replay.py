r"""meshcat replay of a solved problem: live in a browser, or as one standalone HTML file.

The arm is Pinocchio's :class:`pinocchio.visualize.MeshcatVisualizer` on the URDF's visual
geometry; the task path is drawn as a line (with its start and end points), obstacles as vertical
cylinders, and the camera looks down on the task plane. The motion is a meshcat animation: the
plan is resampled at a uniform frame rate (``ReplayOptions.fps``; the last key frame is the exact
end t_f) and the browser plays it at real time, looping, with a short hold at the end.

* :func:`export_html` writes one HTML file that embeds meshcat's own viewer
  (``meshcat/viewer/dist/main.min.js`` from the installed package) and every scene command,
  so it plays offline in any browser; nothing is fetched from the network.
* :class:`ReplayServer` starts meshcat's server (its ZMQ/WebSocket bridge) in a subprocess
  bound to 127.0.0.1 only: meshcat 0.3.2 binds ZMQ to its ``host`` (127.0.0.1) but starts the
  HTTP/WebSocket server with ``app.listen(port)``, i.e. on every interface; here ``listen`` is
  given ``address="127.0.0.1"``.

meshcat and Pinocchio's visualizer are imported only in this module.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
import pinocchio as pin

from ..errors import RedundantTocError
from ..io.output import write_atomic

#: the only address the live server binds to
LOCAL_HOST = "127.0.0.1"

#: seconds to wait for the server subprocess to report its URLs, and for each reply over ZMQ
SERVER_TIMEOUT_S = 20.0


@dataclass(frozen=True)
class ReplayOptions:
    """How the motion is shown.

    Attributes:
        fps: frames per second of the resampled motion (the browser interpolates between them).
        hold_s: the arm rests at the end pose this long before the animation repeats, s.
        repetitions: how many times the browser plays the motion (it loops that often).
        camera_tilt_deg: the camera looks down on the plane, tilted this much from vertical
            (towards -y), deg; 0 is straight down.
        root_node: name of the robot's node in the meshcat scene.
    """

    fps: float = 60.0
    hold_s: float = 0.75
    repetitions: int = 10000
    camera_tilt_deg: float = 10.0
    root_node: str = "robot"


def _meshcat():
    import warnings

    try:
        with warnings.catch_warnings():
            # meshcat 0.3.2 imports zmq.eventloop.ioloop, deprecated since pyzmq 17
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.animation
            import meshcat.geometry
    except ImportError:
        raise RedundantTocError(
            "the replay needs meshcat; install it with: pip install 'redundant_toc[viewer]' "
            "(or pip install meshcat)"
        ) from None
    return meshcat


def viewer_js_path() -> Path:
    """meshcat's bundled viewer, ``meshcat/viewer/dist/main.min.js`` (no network needed)."""
    meshcat = _meshcat()
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise RedundantTocError(
            f"meshcat's viewer script is missing at {path}; reinstall meshcat (pip install "
            f"--force-reinstall meshcat)"
        )
    return path


# ------------------------------------------------------------------------------------ scene
def frame_times(duration_s: float, fps: float) -> np.ndarray:
    """Uniform frame times k/fps in [0, t_f), then t_f itself, s."""
    if not fps > 0.0:
        raise RedundantTocError(f"the replay frame rate must be positive; got {fps} fps")
    count = int(np.floor(duration_s * fps * (1.0 - 1e-12))) + 1
    return np.append(np.arange(count) / fps, duration_s)


class _Scene:
    """The arm's visual model and the node names of its geometries."""

    def __init__(self, robot, root_node: str) -> None:
        from pinocchio.visualize import MeshcatVisualizer

        self.robot = robot
        self.visual_model = pin.buildGeomFromUrdf(
            robot.model, str(robot.urdf_path), pin.GeometryType.VISUAL
        )
        self.visual_data = pin.GeometryData(self.visual_model)
        self.data = robot.model.createData()
        self.viz = MeshcatVisualizer(robot.model, None, self.visual_model)
        self.root_node = root_node

    def load(self, vis) -> None:
        with warnings_quiet():
            self.viz.initViewer(viewer=vis)
            self.viz.loadViewerModel(rootNodeName=self.root_node)

    def node_names(self) -> list[str]:
        return [
            self.viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
            for g in self.visual_model.geometryObjects
        ]

    def placements(self, q: np.ndarray) -> list[np.ndarray]:
        """4x4 world poses (m) of every visual geometry at q, in geometry order."""
        pin.forwardKinematics(self.robot.model, self.data, q)
        pin.updateGeometryPlacements(
            self.robot.model, self.data, self.visual_model, self.visual_data
        )
        out = []
        for k, g in enumerate(self.visual_model.geometryObjects):
            T = self.visual_data.oMg[k].homogeneous.copy()
            T[:3, :3] = T[:3, :3] @ np.diag(g.meshScale)
            out.append(T)
        return out


@contextlib.contextmanager
def warnings_quiet():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def _plane_point(robot, xy: np.ndarray) -> np.ndarray:
    """World point (3,) of task coordinates xy (m): the task axes get xy, the others 0."""
    p = np.zeros(3)
    for axis, value in zip(robot.task_axes, xy):
        p[axis] = value
    return p


def build_scene(vis, solution, options: ReplayOptions = ReplayOptions()) -> dict:
    """Draw the arm, path and obstacles into ``vis`` and attach the animation.

    Everything is drawn under ``/meshcat/replay``, shifted so that the middle of the motion
    sits at the world origin: meshcat's orbit controls always aim the camera at the origin.

    Args:
        vis: a ``meshcat.Visualizer`` (live or recording).
        solution: a :class:`~.pipeline.Solution`.
        options: frame rate, hold, camera.

    Returns:
        What was drawn: ``frames`` (count), ``fps``, ``duration_s``, ``clip_duration_s``,
        ``nodes`` (the arm's geometry nodes, relative to ``vis``), ``scene_offset_m``.
    """
    meshcat = _meshcat()
    mg = meshcat.geometry
    parts, traj = solution.parts, solution.trajectory
    robot, path = parts.robot, parts.task_path
    root = vis["replay"]
    scene = _Scene(robot, options.root_node)
    scene.load(root)
    names = ["replay/" + name for name in scene.node_names()]
    q0 = traj.sample(0.0).q[0]
    for name, T in zip(names, scene.placements(q0)):
        vis[name].set_transform(T)

    # the task path as a line, with its start and end points
    s = np.linspace(0.0, path.length, 200)
    pts = np.array([_plane_point(robot, r) for r in path.position(s)])
    root["task/path"].set_object(
        mg.Line(mg.PointsGeometry(pts.T.astype(np.float32)),
                mg.LineBasicMaterial(color=0xDC143C, linewidth=3))
    )
    for label, p, color in (("start", pts[0], 0xDC143C), ("end", pts[-1], 0x8B0000)):
        root[f"task/{label}"].set_object(mg.Sphere(0.012), mg.MeshLambertMaterial(color=color))
        root[f"task/{label}"].set_transform(_translation(p))

    # obstacles: vertical cylinders (three.js cylinders are along y: turn them onto z)
    upright = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    for k, ob in enumerate(parts.obstacles):
        radius = ob.radius if ob.radius > 0.0 else 0.015  # a point obstacle: a thin post
        node = root[f"obstacles/obstacle_{k}"]
        node.set_object(mg.Cylinder(0.1, radius),
                        mg.MeshLambertMaterial(color=0x404040, opacity=0.7, transparent=True))
        node.set_transform(_translation(_plane_point(robot, ob.center)) @ upright)

    # the motion, resampled at a uniform frame rate (key frames are in units of 1/fps)
    times = frame_times(traj.duration_s, options.fps)
    sample = traj.sample(times)
    anim = meshcat.animation.Animation(default_framerate=options.fps)
    keys = list(times * options.fps) + [(traj.duration_s + options.hold_s) * options.fps]
    qs = list(sample.q) + [sample.q[-1]]
    for frame, q in zip(keys, qs):
        with anim.at_frame(vis, frame) as f:
            for name, T in zip(names, scene.placements(q)):
                f[name].set_transform(T)

    # the middle of everything drawn goes to the origin, where the camera looks
    every = np.vstack(
        [robot.joint_positions(q) for q in traj.sample(np.linspace(0, traj.duration_s, 25)).q]
        + [pts]
        + [_plane_point(robot, ob.center)[None, :] for ob in parts.obstacles]
    )
    lo, hi = every.min(axis=0), every.max(axis=0)
    centre = 0.5 * (lo + hi)
    centre[2] = 0.0
    shift = _translation(-centre)
    for node in ("replay", "/Grid", "/Axes"):  # grid and axes stay on the robot's base
        vis[node].set_transform(shift)
    half = 0.5 * float(np.max(hi[:2] - lo[:2])) * 1.3 + 0.1
    distance = half / np.tan(np.radians(75.0 / 2.0))  # meshcat's default camera: 75 deg fov
    tilt = np.radians(options.camera_tilt_deg)
    # the camera's "rotated" frame has y along world z and z along world -y
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [0.0, float(distance * np.cos(tilt)), float(distance * np.sin(tilt))]
    )
    # a light background: the dark links and the grey obstacles stand out on it
    vis["/Background"].set_property("top_color", [0.97, 0.97, 0.97])
    vis["/Background"].set_property("bottom_color", [0.78, 0.80, 0.84])
    vis.set_animation(anim, play=True, repetitions=int(options.repetitions))
    return {
        "frames": len(keys),
        "fps": options.fps,
        "duration_s": traj.duration_s,
        "clip_duration_s": traj.duration_s + options.hold_s,
        "nodes": names,
        "scene_offset_m": (-centre).tolist(),
    }


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


# ------------------------------------------------------------------------------------ HTML
class RecordingWindow:
    """A meshcat window that records the commands instead of sending them to a server.

    ``meshcat.Visualizer(window=RecordingWindow(...))`` takes every drawing command; its
    ``static_html()`` then returns a standalone page that replays them in meshcat's own viewer.
    """

    def __init__(self, title: str = "redundant_toc replay", caption: str = "") -> None:
        self.title = title
        self.caption = caption
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack  # a meshcat dependency: the same packing meshcat's window uses

        self.commands.append(umsgpack.packb(command.lower()))

    def get_scene(self) -> str:
        js = viewer_js_path().read_text(encoding="utf-8").replace("</script", "<\\/script")
        blobs = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in self.commands)
        return _HTML_TEMPLATE.format(
            title=html.escape(self.title),
            caption=self.caption,
            viewer_js=js,
            commands=blobs,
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
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="caption">{caption}</div>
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
  window.replayReady = true;
}})();
</script>
</body>
</html>
"""


def scene_html(solution, options: ReplayOptions = ReplayOptions()) -> str:
    """The standalone replay page of a solved problem (meshcat's viewer and the animation)."""
    meshcat = _meshcat()
    name = solution.parts.problem.name
    t_f = solution.trajectory.duration_s
    caption = (
        f"{html.escape(name)}: {html.escape(solution.parts.task_path.describe())}, "
        f"t_f = {t_f:.4f} s, played at real time ({options.fps:g} fps key frames); "
        f"drag to orbit, Open Controls &rarr; Animations to pause or scrub"
    )
    window = RecordingWindow(title=f"{name}: time-optimal motion (redundant_toc)", caption=caption)
    vis = meshcat.Visualizer(window=window)
    build_scene(vis, solution, options)
    return vis.static_html()


def export_html(solution, path: str | Path, options: ReplayOptions = ReplayOptions()) -> Path:
    """Write the standalone replay page to ``path`` (atomically) and return the path."""
    text = scene_html(solution, options)
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


# ------------------------------------------------------------------------------------ live
def free_port(host: str = LOCAL_HOST) -> int:
    """A TCP port that is free on ``host`` right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


class ReplayServer:
    """meshcat's server in a subprocess on 127.0.0.1, and a visualizer connected to it.

    Use as a context manager, or call :meth:`close`.

    Args:
        port: HTTP/WebSocket port on 127.0.0.1 (None: meshcat's search from 7000).
        zmq_port: ZMQ port on 127.0.0.1 (None: meshcat's search from 6000).

    Attributes:
        web_url: where a browser opens the viewer.
        zmq_url: the command channel.
        visualizer: a ``meshcat.Visualizer`` connected to the server.

    Raises:
        RedundantTocError: meshcat is missing or the server does not start.
    """

    def __init__(self, port: Optional[int] = None, zmq_port: Optional[int] = None) -> None:
        meshcat = _meshcat()
        import zmq

        args = [sys.executable, "-u", "-m", "redundant_toc.viz.replay", "--bridge"]
        if port is not None:
            args += ["--port", str(int(port))]
        if zmq_port is not None:
            args += ["--zmq-port", str(int(zmq_port))]
        self.process = subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
            env=dict(os.environ),
        )
        self.visualizer = None
        try:
            self.zmq_url, self.web_url = self._read_urls()
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                self.visualizer = meshcat.Visualizer(zmq_url=self.zmq_url)
            self.visualizer.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(SERVER_TIMEOUT_S * 1e3))
            self.visualizer.window.zmq_socket.setsockopt(zmq.LINGER, 0)
        except BaseException:
            self.close()
            raise

    def _read_urls(self) -> tuple[str, str]:
        deadline = time.monotonic() + SERVER_TIMEOUT_S
        urls: dict[str, str] = {}
        while len(urls) < 2:
            if time.monotonic() > deadline:
                raise RedundantTocError("the meshcat server did not report its URLs in time")
            line = self.process.stdout.readline().decode("utf-8").strip()
            if not line and self.process.poll() is not None:
                err = self.process.stderr.read().decode("utf-8", "replace").strip()
                last = err.splitlines()[-1] if err else f"exit code {self.process.returncode}"
                raise RedundantTocError(f"the meshcat server did not start: {last}")
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
        return urls["zmq_url"], urls["web_url"]

    def show(self, solution, options: ReplayOptions = ReplayOptions()) -> dict:
        """Draw a solved problem and start its animation in the connected browsers."""
        import zmq

        try:
            return build_scene(self.visualizer, solution, options)
        except zmq.error.Again:
            raise RedundantTocError(
                f"the meshcat server at {self.web_url} stopped answering"
            ) from None

    def close(self) -> None:
        """Stop the server subprocess (it was started by this object) and drop the socket."""
        if self.visualizer is not None:
            with contextlib.suppress(Exception):
                self.visualizer.window.zmq_socket.close(linger=0)
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        for stream in (self.process.stdout, self.process.stderr):
            if stream is not None:
                stream.close()

    def __enter__(self) -> "ReplayServer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _run_bridge(port: Optional[int], zmq_port: Optional[int]) -> None:
    """Run meshcat's ZMQ/WebSocket bridge with both sockets on 127.0.0.1 (subprocess side)."""
    import functools

    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            # meshcat calls app.listen(port) without an address, i.e. on every interface
            app.listen = functools.partial(app.listen, address=LOCAL_HOST)
            return app

    zmq_url = None if zmq_port is None else f"tcp://{LOCAL_HOST}:{zmq_port}"
    bridge = LocalBridge(zmq_url=zmq_url, host=LOCAL_HOST, port=port)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="meshcat server bound to 127.0.0.1")
    parser.add_argument("--bridge", action="store_true", required=True)
    parser.add_argument("--port", type=int)
    parser.add_argument("--zmq-port", type=int)
    cli = parser.parse_args()
    _run_bridge(cli.port, cli.zmq_port)
