"""The replay's scene: the arm's visuals, the task path, the obstacles, the animation at a uniform
frame rate (:func:`build_scene`), and the cameras framed on what the motion sweeps
(:func:`camera_views`).
"""

from __future__ import annotations

import contextlib

import numpy as np
import pinocchio as pin

from ...errors import RedundantTocError, UrdfError
from ..plots import SWEEP_SAMPLES, motion_of, path_points, plane_normal
from .assets import visual_assets
from .options import ReplayOptions, _meshcat

# ------------------------------------------------------------------------------------ scene
#: most key frames in one replay: a motion whose duration x fps needs more is shown at the
#: frame rate that fits (the browser interpolates between key frames; 20000 frames of the
#: reference arm are about 25 MB of HTML)
MAX_REPLAY_FRAMES = 20_000


def replay_frame_rate(duration_s: float, fps: float) -> float:
    """The key-frame rate of a replay: ``fps``, or lower so that at most
    :data:`MAX_REPLAY_FRAMES` key frames (:func:`frame_times` and the end hold) carry the
    motion, in 1/s."""
    if not (np.isfinite(fps) and fps > 0.0):
        raise RedundantTocError(f"the replay frame rate must be positive; got {fps} fps")
    return float(min(fps, (MAX_REPLAY_FRAMES - 3) / max(duration_s, 1e-300)))


def frame_times(duration_s: float, fps: float) -> np.ndarray:
    """Uniform frame times k/fps in [0, t_f), then t_f itself, s."""
    if not fps > 0.0:
        raise RedundantTocError(f"the replay frame rate must be positive; got {fps} fps")
    count = int(np.floor(duration_s * fps * (1.0 - 1e-12))) + 1
    return np.append(np.arange(count) / fps, duration_s)


class _Scene:
    """The arm's visual model and the node names of its geometries.

    Only the files :func:`visual_assets` checked are read: Pinocchio builds the visual model
    from the checked copy of the URDF.
    """

    def __init__(self, robot, root_node: str, foreign_assets: str = "refuse") -> None:
        from pinocchio.visualize import MeshcatVisualizer

        from ...model.native_output import captured_stderr_fd

        self.robot = robot
        if robot.urdf_path is None:
            raise UrdfError(f"{robot.source}: a replay draws the visual meshes of a URDF file; "
                            f"write the URDF to a file and give its path")
        self.assets = visual_assets(robot.urdf_path, foreign_assets, robot.given_package_dirs)
        error = None
        with captured_stderr_fd() as printed:  # urdfdom and the mesh loader print on fd 2
            try:
                self.visual_model = pin.buildGeomFromUrdfString(
                    robot.model, self.assets.urdf_xml, pin.GeometryType.VISUAL
                )
            except Exception as exc:  # the mesh loader's errors are ValueErrors with hints
                error = " ".join(str(exc).split())
        if error is not None:
            said = " ".join(printed)
            raise UrdfError(
                f"URDF {robot.urdf_path}: its visual meshes cannot be loaded: {error}"
                + (f" ({said})" if said else "")
            )
        self.visual_data = pin.GeometryData(self.visual_model)
        self.data = robot.model.createData()
        self.viz = MeshcatVisualizer(robot.model, None, self.visual_model)
        self.root_node = root_node
        #: (G, 8, 3) corners of each geometry's box in its own frame, m (the mesh loader has
        #: applied the mesh scale to the vertices already)
        self.local_corners = np.array([_box_corners(g.geometry) for g in
                                       self.visual_model.geometryObjects]).reshape(-1, 8, 3)

    def load(self, vis) -> None:
        with warnings_quiet():
            self.viz.initViewer(viewer=vis)
            self.viz.loadViewerModel(rootNodeName=self.root_node)

    def node_names(self) -> list[str]:
        return [
            self.viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
            for g in self.visual_model.geometryObjects
        ]

    def corners(self, q: np.ndarray) -> np.ndarray:
        """World points (8 G, 3) of every visual geometry's box corners at q, m: what the
        camera must show of the arm there."""
        self.placements(q)
        out = [box @ self.visual_data.oMg[k].rotation.T + self.visual_data.oMg[k].translation
               for k, box in enumerate(self.local_corners)]
        return np.vstack(out) if out else np.zeros((0, 3))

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


def _box_corners(geometry) -> np.ndarray:
    """(8, 3) corners of a collision geometry's local axis-aligned box, m (its origin for a
    geometry without one)."""
    try:
        geometry.computeLocalAABB()
        lo, hi = np.array(geometry.aabb_local.min_), np.array(geometry.aabb_local.max_)
    except (AttributeError, RuntimeError):
        return np.zeros((8, 3))
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return np.zeros((8, 3))
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])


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


#: points of the path line drawn in the scene
PATH_POINTS = 200

#: colour of the path line: a task path, and the tip's own path on a joint path (0xRRGGBB)
TASK_PATH_COLOR, TIP_PATH_COLOR = 0xDC143C, 0x1F6FB4


def _animate(anim, path, keys: list, placements: np.ndarray, fps: float) -> None:
    """The key frames of one node: its positions and orientations (placements (K, 4, 4)) at
    ``keys`` (in frames), as meshcat's ``set_transform`` in ``anim.at_frame`` records them, at
    once (the quaternions of all frames in one call: meshcat's own takes an eigendecomposition
    per matrix, 30 s for the 20000 frames of a long motion; equal to 1e-15, w >= 0 as meshcat's)."""
    from scipy.spatial.transform import Rotation

    meshcat = _meshcat()
    quat = Rotation.from_matrix(placements[:, :3, :3]).as_quat()   # x, y, z, w
    quat *= np.where(quat[:, 3:] < 0.0, -1.0, 1.0)
    Track = meshcat.animation.AnimationTrack
    tracks = {
        "position": Track("position", "vector3", list(keys), placements[:, :3, 3].tolist()),
        "quaternion": Track("quaternion", "quaternion", list(keys), quat.tolist()),
    }
    anim.clips[path] = meshcat.animation.AnimationClip(tracks=tracks, fps=fps)


def build_scene(vis, solution, options: ReplayOptions = ReplayOptions()) -> dict:
    """Draw the arm, path and obstacles into ``vis`` and attach the animation.

    Everything is drawn under ``/meshcat/replay``, shifted so that the middle of the motion
    sits at the world origin: meshcat's orbit controls always aim the camera at the origin.
    A planar arm (two task axes, every joint staying in their plane) is seen straight down its
    joint axes through an orthographic camera framed on the region the arm sweeps, the path
    and the obstacles; a spatial one through a perspective camera tilted
    ``options.camera_tilt_deg`` from vertical, from azimuth ``options.camera_azimuth_deg``,
    framed on everything the arm's geometry sweeps and the path (:func:`camera_views`). The
    path is drawn in 3-D: a task path on its task axes (the tip's own coordinates on the
    others), or on a joint path the tip's own path.

    Args:
        vis: a ``meshcat.Visualizer`` (live or recording).
        solution: a :class:`~.pipeline.Solution`, a ``TimeOptimalResult``, a ``Trajectory``
            or a :class:`~.plots.Motion` (:func:`~.plots.motion_of`).
        options: frame rate, hold, camera, what to do with foreign meshes.

    Returns:
        What was drawn: ``frames`` (key frames), ``fps`` (their rate, 1/s: ``options.fps``, or
        lower when the motion would need more than :data:`MAX_REPLAY_FRAMES`),
        ``requested_fps``, ``note`` (a sentence when the rate was lowered or meshes were drawn
        as primitives, else None), ``duration_s``, ``clip_duration_s``, ``nodes`` (the arm's
        geometry nodes, relative to ``vis``), ``scene_offset_m``, ``views`` (the camera views,
        see :func:`camera_views`), ``replaced`` (meshes drawn as primitives), ``assets_bytes``
        (the size of the mesh and texture files embedded).

    Raises:
        UrdfError: a visual mesh or texture that is not the model's own (:func:`visual_assets`).
    """
    meshcat = _meshcat()
    mg = meshcat.geometry
    motion = motion_of(solution)
    traj, robot = motion.trajectory, motion.robot
    fps = replay_frame_rate(traj.duration_s, options.fps)  # before any mesh is read
    root = vis["replay"]
    scene = _Scene(robot, options.root_node, options.foreign_assets)
    scene.load(root)
    names = ["replay/" + name for name in scene.node_names()]
    q0 = traj.sample(0.0).q[0]
    for name, T in zip(names, scene.placements(q0)):
        vis[name].set_transform(T)

    # the path as a line in 3-D, with its start and end points
    pts = path_points(motion, np.linspace(0.0, traj.path.length, PATH_POINTS))
    color = TASK_PATH_COLOR if motion.task_path is not None else TIP_PATH_COLOR
    root["task/path"].set_object(
        mg.Line(mg.PointsGeometry(pts.T.astype(np.float32)),
                mg.LineBasicMaterial(color=color, linewidth=3))
    )
    for label, p, c in (("start", pts[0], color), ("end", pts[-1], 0x8B0000)):
        root[f"task/{label}"].set_object(mg.Sphere(0.012), mg.MeshLambertMaterial(color=c))
        root[f"task/{label}"].set_transform(_translation(p))

    # where the arm goes: its joints and geometry at SWEEP_SAMPLES instants, the path, the
    # obstacles
    sweep = traj.sample(np.linspace(0.0, traj.duration_s, SWEEP_SAMPLES)).q
    centres = [_plane_point(robot, ob.center)[None, :] for ob in motion.obstacles]
    joints = np.vstack([robot.joint_positions(q) for q in sweep])
    normal = plane_normal(robot, np.vstack([joints, pts, *centres]))
    every = np.vstack([joints, pts, *centres, *(scene.corners(q) for q in sweep)])

    # obstacles: cylinders along the plane's normal (three.js cylinders are along y)
    upright = _y_onto(np.array([0.0, 0.0, 1.0]) if normal is None else normal)
    for k, ob in enumerate(motion.obstacles):
        radius = ob.radius if ob.radius > 0.0 else 0.015  # a point obstacle: a thin post
        node = root[f"obstacles/obstacle_{k}"]
        node.set_object(mg.Cylinder(0.1, radius),
                        mg.MeshLambertMaterial(color=0x404040, opacity=0.7, transparent=True))
        node.set_transform(_translation(_plane_point(robot, ob.center)) @ upright)

    # the motion, resampled at a uniform frame rate (key frames are in units of 1/fps)
    times = frame_times(traj.duration_s, fps)
    sample = traj.sample(times)
    anim = meshcat.animation.Animation(default_framerate=fps)
    keys = list(times * fps) + [(traj.duration_s + options.hold_s) * fps]
    qs = list(sample.q) + [sample.q[-1]]
    placements = np.array([scene.placements(q) for q in qs])   # (frames, links, 4, 4)
    for k, name in enumerate(names):
        _animate(anim, vis[name].path, keys, placements[:, k], fps)

    # the middle of everything drawn goes to the origin, where the camera looks; the grid
    # and the axes move with it, so that they stay on the robot's base
    lo, hi = every.min(axis=0), every.max(axis=0)
    for ob, oc in zip(motion.obstacles, centres):  # (oc: c is a colour above)
        lo, hi = np.minimum(lo, oc[0] - ob.radius), np.maximum(hi, oc[0] + ob.radius)
    centre = 0.5 * (lo + hi)
    if normal is not None:
        centre[np.argmax(np.abs(normal))] = 0.0  # a planar arm: keep the plane where it is
    shift = _translation(-centre)
    for node in ("replay", "/Grid", "/Axes"):
        vis[node].set_transform(shift)
    views = camera_views(robot, lo - centre, hi - centre, normal, options, every - centre)
    first = views[views["initial"]]
    if first["type"] == "orthographic":
        half = max(first["half_height"], first["half_width"] / _LIVE_ASPECT)
        vis["/Cameras/default/rotated"].set_object(mg.OrthographicCamera(
            -half * _LIVE_ASPECT, half * _LIVE_ASPECT, half, -half, first["near"], first["far"]))
    else:  # meshcat's default camera has a wider field of view
        vis["/Cameras/default/rotated"].set_object(mg.PerspectiveCamera(
            fov=first["fov"], aspect=_LIVE_ASPECT, near=first["near"], far=first["far"]))
    vis["/Cameras/default/rotated/<object>"].set_property("position", first["position"])
    # a light background: the dark links and the grey obstacles stand out on it
    vis["/Background"].set_property("top_color", [0.97, 0.97, 0.97])
    vis["/Background"].set_property("bottom_color", [0.78, 0.80, 0.84])
    vis.set_animation(anim, play=True, repetitions=int(options.repetitions))
    notes = []
    if fps < options.fps:
        notes.append(
            f"{options.fps:g} fps would take {traj.duration_s * options.fps + 2:.0f} key frames "
            f"for the {traj.duration_s:.4g} s motion, above the cap of {MAX_REPLAY_FRAMES}: "
            f"shown at {fps:.4g} fps (the browser interpolates between key frames)"
        )
    if scene.assets.replaced:
        notes.append(f"{len(scene.assets.replaced)} mesh(es) drawn as primitives: "
                     + "; ".join(scene.assets.replaced))
    return {
        "frames": len(keys),
        "fps": fps,
        "requested_fps": options.fps,
        "note": "; ".join(notes) or None,
        "duration_s": traj.duration_s,
        "clip_duration_s": traj.duration_s + options.hold_s,
        "nodes": names,
        "scene_offset_m": (-centre).tolist(),
        "views": views,
        "replaced": list(scene.assets.replaced),
        "assets_bytes": scene.assets.total_bytes,
    }


#: aspect ratio (width / height) the live viewer's camera is framed for; the standalone page
#: frames an orthographic view on the window's own aspect
_LIVE_ASPECT = 1.6

#: a spatial arm's perspective view is framed for windows at least this wide for their height
#: (narrower ones cut its sides)
_MIN_ASPECT = 4.0 / 3.0

#: the framed points fill at most 1 / this of the perspective view's height and width
_FRAME_MARGIN = 1.3

#: vertical field of view of a spatial arm's perspective view, deg: narrower than meshcat's
#: 75 deg, so that the camera stands back and the arm is not distorted by a close perspective
SPATIAL_FOV_DEG = 40.0


def _y_onto(direction: np.ndarray) -> np.ndarray:
    """A 4x4 rotation taking +y (three.js's cylinder axis) onto the unit ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, direction)
    c, s = float(y @ direction), float(np.linalg.norm(axis))
    T = np.eye(4)
    if s < 1e-12:
        T[:3, :3] = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
        return T
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    T[:3, :3] = np.eye(3) + s * K + (1 - c) * K @ K  # Rodrigues
    return T


def _rotated(p) -> list[float]:
    """World (x, y, z) -> meshcat's camera frame ``/Cameras/default/rotated``: (x, z, -y)."""
    return [float(p[0]), float(p[2]), float(-p[1])]


def _framed_distance(points: np.ndarray, direction: np.ndarray, fov_deg: float) -> float:
    r"""The distance D (m) from the origin along the unit ``direction`` at which a perspective
    camera looking at the origin sees every point (N, 3), m, inside its view.

    With forward f = -d, right r = f x z / |f x z| and up u = r x f, a point p is at depth
    D - p.d, and inside the view when |p.u| <= tan(fov/2) (D - p.d) and |p.r| <= a tan(fov/2)
    (D - p.d), with a = :data:`_MIN_ASPECT` and the margin :data:`_FRAME_MARGIN`.
    """
    forward = -direction
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_v = np.tan(np.radians(fov_deg) / 2.0) / _FRAME_MARGIN
    depth = points @ direction
    need = np.maximum(np.abs(points @ up) / tan_v, np.abs(points @ right) / (_MIN_ASPECT * tan_v))
    return float(np.max(depth + need))


def camera_views(robot, lo: np.ndarray, hi: np.ndarray, normal: np.ndarray | None,
                 options: ReplayOptions = ReplayOptions(),
                 points: np.ndarray | None = None) -> dict:
    r"""The camera views of a replay, as the page's script and the live viewer take them.

    Positions are in meshcat's camera frame ``/Cameras/default/rotated`` (x, y, z) =
    world (x, z, -y), aimed at the origin (the middle of the scene).

    Args:
        robot: the arm (its task axes).
        lo, hi: (3,) corners of the box around the scene after its shift, m.
        normal: the plane's normal a1 x a2 of a planar arm, or None.
        options: the tilts and the azimuth.
        points: (N, 3) what a spatial arm's perspective view must show (the arm's geometry
            over the motion, the path), after the shift, m; default the box's corners.

    Returns:
        ``{"initial": name, name: view, ...}``: for a planar arm ``"top"`` (orthographic,
        straight down the joint axes with task axis a1 to the right and a2 up; keys
        ``half_width``, ``half_height`` in m of the region to frame) and ``"orbit"``
        (perspective, tilted ``options.orbit_tilt_deg``); for a spatial arm ``"orbit"``
        (perspective, :data:`SPATIAL_FOV_DEG`, tilted ``options.camera_tilt_deg`` from world
        z towards azimuth ``options.camera_azimuth_deg``, at the distance that shows every
        point: :func:`_framed_distance`) and ``"top"`` (orthographic, straight down world z,
        x to the right). Every view has ``type``, ``position``, ``near``, ``far`` (m) and
        ``label``; a perspective one ``fov`` (deg).
    """
    fov = 75.0  # meshcat's default camera, a planar arm's 3-D view
    size = float(np.max(hi - lo))
    e = np.eye(3)

    def orthographic(n: np.ndarray, a1: int, a2: int, label: str) -> dict:
        # straight down n, a hair towards -a2 so that a2 is up on the screen (looking exactly
        # along the orbit controls' up axis leaves the roll undefined)
        far_off = 4.0 * size + 2.0
        eps = 1e-4
        top = far_off * (np.cos(eps) * n - np.sin(eps) * e[a2])
        return {"type": "orthographic", "label": label, "position": _rotated(top),
                "half_width": 0.5 * float(hi[a1] - lo[a1]) * 1.1 + 0.08,
                "half_height": 0.5 * float(hi[a2] - lo[a2]) * 1.1 + 0.08,
                "near": 0.01, "far": 2.0 * far_off + size}

    if normal is None:
        if points is None:
            points = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                               for z in (lo[2], hi[2])])
        tilt = np.radians(min(max(options.camera_tilt_deg, 0.01), 179.99))
        azimuth = np.radians(options.camera_azimuth_deg)
        d = np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth),
                      np.cos(tilt)])
        distance = _framed_distance(np.asarray(points, dtype=float), d, SPATIAL_FOV_DEG)
        return {
            "initial": "orbit",
            "orbit": {"type": "perspective", "label": "3-D view", "fov": SPATIAL_FOV_DEG,
                      "position": _rotated(distance * d), "near": 0.01,
                      "far": 100.0 + 4.0 * distance},
            "top": orthographic(e[2], 0, 1, "top view"),
        }
    a1, a2 = robot.task_axes
    top = orthographic(normal, a1, a2, "plane view")
    tilt = np.radians(options.orbit_tilt_deg)
    half = max(top["half_width"], top["half_height"])
    distance = 1.5 * half / np.tan(np.radians(fov / 2.0))
    orbit = distance * (np.cos(tilt) * normal - np.sin(tilt) * e[a2])
    return {
        "initial": "top",
        "top": top,
        "orbit": {"type": "perspective", "label": "3-D view", "fov": fov,
                  "position": _rotated(orbit), "near": 0.01, "far": 100.0 + size},
    }


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T
