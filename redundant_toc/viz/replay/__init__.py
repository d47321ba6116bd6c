r"""meshcat replay of a solved problem: live in a browser, or as one standalone HTML file.

The arm is Pinocchio's :class:`pinocchio.visualize.MeshcatVisualizer` on the URDF's visual
geometry; the task path is drawn as a line (with its start and end points), obstacles as
cylinders along the joint axes. A planar arm is seen straight down its joint axes through an
orthographic camera framed on the arm, the path and the obstacles (the standalone page switches
to a 3-D perspective orbit with a button or the V key); a spatial arm (a Panda, with its
COLLADA or STL meshes) through a perspective camera from the side and above, framed on
everything its geometry sweeps and on the path, drawn in 3-D (V: a top view). A joint path
without a task path shows the tip's own path. The motion is a meshcat animation: the plan is
resampled at a uniform frame rate (``ReplayOptions.fps``, lowered to keep at most
:data:`MAX_REPLAY_FRAMES` key frames; the last key frame is the exact end t_f) and the browser
plays it at real time, looping, with a short hold at the end.

A replay is meant to be shared, so it reads only the model's own assets: every visual mesh, and
every texture or material library a mesh names, is checked by :func:`visual_assets` (under the
URDF's folder or its package, of an expected type and content, a regular file by ``stat``, within
a size cap) before Pinocchio or meshcat opens anything, and the visual model is built from the
checked copy of the URDF.

* :func:`export_html` writes one HTML file that embeds meshcat's own viewer
  (``meshcat/viewer/dist/main.min.js`` from the installed package) and every scene command,
  so it plays offline in any browser; nothing is fetched from the network.
* :class:`ReplayServer` starts meshcat's server (its ZMQ/WebSocket bridge) in a subprocess
  bound to 127.0.0.1 only: meshcat 0.3.2 binds ZMQ to its ``host`` (127.0.0.1) but starts the
  HTTP/WebSocket server with ``app.listen(port)``, i.e. on every interface; here ``listen`` is
  given ``address="127.0.0.1"``.

meshcat and Pinocchio's visualizer are imported only in this package.
"""

from __future__ import annotations

from .assets import (
    FOREIGN_ASSET_POLICIES,
    MATERIAL_SUFFIXES,
    MAX_ASSET_BYTES,
    MAX_ASSETS_TOTAL_BYTES,
    MESH_SUFFIXES,
    PLACEHOLDER_RADIUS_M,
    ROBOT_COLLECTION_FOLDER,
    TEXTURE_SUFFIXES,
    VisualAssets,
    visual_assets,
)
from .options import LOCAL_HOST, PARENT_CHECK_S, SERVER_TIMEOUT_S, ReplayOptions, viewer_js_path
from .page import RecordingWindow, export_html, export_replay, scene_html
from .scene import (
    MAX_REPLAY_FRAMES,
    PATH_POINTS,
    SPATIAL_FOV_DEG,
    build_scene,
    camera_views,
    frame_times,
    replay_frame_rate,
    warnings_quiet,
)
from .server import ReplayServer, free_port

__all__ = [
    "FOREIGN_ASSET_POLICIES",
    "LOCAL_HOST",
    "MATERIAL_SUFFIXES",
    "MAX_ASSETS_TOTAL_BYTES",
    "MAX_ASSET_BYTES",
    "MAX_REPLAY_FRAMES",
    "MESH_SUFFIXES",
    "PARENT_CHECK_S",
    "PATH_POINTS",
    "PLACEHOLDER_RADIUS_M",
    "ROBOT_COLLECTION_FOLDER",
    "RecordingWindow",
    "ReplayOptions",
    "ReplayServer",
    "SERVER_TIMEOUT_S",
    "SPATIAL_FOV_DEG",
    "TEXTURE_SUFFIXES",
    "VisualAssets",
    "build_scene",
    "camera_views",
    "export_html",
    "export_replay",
    "frame_times",
    "free_port",
    "replay_frame_rate",
    "scene_html",
    "viewer_js_path",
    "visual_assets",
    "warnings_quiet",
]
