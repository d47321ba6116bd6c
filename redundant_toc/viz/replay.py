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

meshcat and Pinocchio's visualizer are imported only in this module.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import json
import os
import signal
import socket
import stat
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from ..errors import RedundantTocError, UrdfError
from ..output import signals_held, write_atomic
from .plots import SWEEP_SAMPLES, motion_of, path_points, plane_normal

#: the only address the live server binds to
LOCAL_HOST = "127.0.0.1"

#: seconds to wait for the server subprocess to report its URLs, and for each reply over ZMQ
SERVER_TIMEOUT_S = 20.0

#: how often the server subprocess checks that the process that started it still runs, s
PARENT_CHECK_S = 0.5


@dataclass(frozen=True)
class ReplayOptions:
    """How the motion is shown.

    Attributes:
        fps: frames per second of the resampled motion (the browser interpolates between them).
        hold_s: the arm rests at the end pose this long before the animation repeats, s.
        repetitions: how many times the browser plays the motion (it loops that often).
        camera_tilt_deg: a spatial arm's camera looks at the middle of the scene tilted this
            much from vertical, deg (0 is straight down, 90 level), from the side
            ``camera_azimuth_deg``, framed on the arm's geometry over the motion and the path.
            A planar arm opens looking straight down its joint axes (orthographic), and its 3-D
            view is tilted ``orbit_tilt_deg``.
        camera_azimuth_deg: the side a spatial arm's camera looks from: the direction of its
            horizontal offset from the scene's middle, counter-clockwise from world +x, deg
            (-90 is from -y; -60, the default, from -y and a little +x).
        orbit_tilt_deg: tilt of a planar arm's 3-D (perspective) view from the joint axes, deg.
        root_node: name of the robot's node in the meshcat scene.
        foreign_assets: what to do with a visual mesh (or a COLLADA texture) that is not one of
            the model's own assets (:func:`visual_assets`): ``"refuse"`` (a UrdfError naming
            it) or ``"primitive"`` (draw the link's collision primitive, or a 2 cm sphere,
            instead).
    """

    fps: float = 60.0
    hold_s: float = 0.75
    repetitions: int = 10000
    camera_tilt_deg: float = 62.0
    camera_azimuth_deg: float = -60.0
    orbit_tilt_deg: float = 40.0
    root_node: str = "robot"
    foreign_assets: str = "refuse"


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


# ------------------------------------------------------------------------------------ assets
#: mesh files a replay embeds (what Pinocchio's meshcat visualizer draws), by suffix
MESH_SUFFIXES = (".stl", ".dae", ".obj")
#: texture images a COLLADA mesh may name (its library_images init_from)
TEXTURE_SUFFIXES = (".png", ".jpg", ".jpeg")
#: material libraries an OBJ mesh may name (``mtllib``: the mesh loader reads them)
MATERIAL_SUFFIXES = (".mtl",)
#: largest asset file a replay reads, bytes (a detailed arm link is a few MB)
MAX_ASSET_BYTES = 32 * 2**20
#: largest sum of all asset files of one replay, bytes (the HTML carries them in base64, 4/3 larger)
MAX_ASSETS_TOTAL_BYTES = 64 * 2**20
#: what ``ReplayOptions.foreign_assets`` may be
FOREIGN_ASSET_POLICIES = ("refuse", "primitive")
#: radius of the sphere drawn for a refused mesh of a link without a collision primitive, m
PLACEHOLDER_RADIUS_M = 0.02


@dataclass(frozen=True)
class VisualAssets:
    """The URDF's visual geometry as the replay will read it.

    Attributes:
        urdf_xml: the URDF text with every visual mesh filename replaced by the checked absolute
            path (refused ones by a primitive, with ``foreign_assets="primitive"``), without
            collision elements and material textures (the replay uses neither).
        files: every asset file the replay reads (meshes, textures, OBJ material libraries),
            resolved.
        total_bytes: their summed size.
        replaced: one line per mesh drawn as a primitive instead (what and why).
    """

    urdf_xml: str
    files: tuple[Path, ...]
    total_bytes: int
    replaced: tuple[str, ...]


class _ForeignAsset(Exception):
    """An asset reference the replay will not read (internal: becomes a UrdfError or a
    primitive)."""


#: a package that gathers many robots keeps each one's URDF and meshes in a folder of its own
#: under this folder (example-robot-data: ``robots/panda_description/{urdf,meshes}``)
ROBOT_COLLECTION_FOLDER = "robots"


def _own_part(package: Path, urdf_dir: Path) -> Path:
    """The part of ``package`` that is the model's own: the package, or, when the URDF lies in
    a robot's folder of a collection (``package/robots/<robot>/...``), that robot's folder."""
    robots = package / ROBOT_COLLECTION_FOLDER
    if urdf_dir.is_relative_to(robots) and urdf_dir != robots:
        return robots / urdf_dir.relative_to(robots).parts[0]
    return package


def _package_root(urdf_dir: Path) -> Path | None:
    """The nearest folder at or above ``urdf_dir`` holding a ``package.xml`` (its ROS package),
    narrowed to the robot's own folder in a collection of robots (:func:`_own_part`)."""
    for folder in (urdf_dir, *urdf_dir.parents):
        if (folder / "package.xml").is_file():
            return _own_part(folder, urdf_dir)
    return None


def _inside(path: Path, roots: list[Path]) -> Path:
    """``path`` with symlinks followed, refused unless it exists under one of ``roots``."""
    if not os.path.lexists(path):
        raise _ForeignAsset("the file does not exist")
    real = path.resolve()
    if not any(real.is_relative_to(root) for root in roots):
        shown = " or ".join(str(r) for r in roots)
        raise _ForeignAsset(f"it is {real}, outside the model's folder {shown}")
    return real


def _resolve_reference(ref: str, base_dir: Path, urdf_dir: Path, roots: list[Path]) -> Path:
    """The file a URDF mesh (or OBJ ``mtllib``) reference names, resolved and under ``roots``.

    ``package://name/rest`` is ``urdf_dir/name/rest``, or ``A/rest`` for the nearest folder A
    above the URDF that is named ``name`` and holds a ``package.xml`` (A, or in a collection of
    robots the URDF's robot folder ``A/robots/<robot>`` (:func:`_own_part`), is then added to
    ``roots``: it is one of the model's package roots); a plain or ``file://`` path is taken
    relative to ``base_dir``. Every other URI scheme is refused.
    """
    text = ref.strip()
    if text.startswith("package://"):
        name, _, rest = text[len("package://"):].partition("/")
        above = [f for f in (urdf_dir, *urdf_dir.parents)
                 if f.name == name and (f / "package.xml").is_file()]
        found = [r for r in [urdf_dir / name, *above[:1]]
                 if name and rest and os.path.lexists(r / rest)]
        if not found:
            raise _ForeignAsset(
                f"package {name!r} is not found (neither a folder {name}/ beside the URDF nor a "
                f"folder {name}/ above it holding a package.xml)"
            )
        own = _own_part(found[0], urdf_dir)
        if found[0] != urdf_dir / name and own not in roots:
            roots.append(own)  # an ancestor of the (resolved) URDF folder: no symlink
        return _inside(found[0] / rest, roots)
    if "://" in text:
        if not text.startswith("file://"):
            raise _ForeignAsset(f"it is a {text.split('://')[0]}:// URI, not a local file")
        text = text[len("file://"):]
    path = Path(text)
    return _inside(path if path.is_absolute() else base_dir / path, roots)


def _resolve_texture(ref: str, dae_dir: Path, roots: list[Path]) -> Path:
    """The image a COLLADA ``init_from`` names, as Pinocchio's loader reads it: ``Path(text)``
    as written, relative to the mesh's folder; a URI is refused (that loader cannot read one,
    and would drop the mesh)."""
    if "://" in ref:
        raise _ForeignAsset("it is a URI; name the image by a path relative to the mesh")
    path = Path(ref)
    return _inside(path if path.is_absolute() else dae_dir / path, roots)


def _check_asset_file(path: Path, suffixes: tuple[str, ...]) -> int:
    """Refuse an asset that is not a regular file of an expected type and size; its size, bytes.

    The type is ``stat``'s before anything opens the file: a FIFO blocks a reader and a device
    never ends.
    """
    if path.suffix.lower() not in suffixes:
        raise _ForeignAsset(
            f"{path.name} is not one of the file types a replay embeds ({', '.join(suffixes)})"
        )
    try:
        info = os.stat(path)
    except OSError as exc:
        raise _ForeignAsset(f"it cannot be read: {exc.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise _ForeignAsset(f"{path} is not a regular file (a device, FIFO or folder)")
    if info.st_size > MAX_ASSET_BYTES:
        raise _ForeignAsset(
            f"{path} is {info.st_size / 2**20:.1f} MiB, above the {MAX_ASSET_BYTES // 2**20} MiB "
            f"a replay embeds per file; decimate the mesh"
        )
    try:
        with open(path, "rb") as f:
            head = f.read(84)
    except OSError as exc:
        raise _ForeignAsset(f"it cannot be read: {exc.strerror}") from None
    suffix = path.suffix.lower()
    if suffix == ".stl":
        binary = len(head) == 84 and 84 + 50 * int.from_bytes(head[80:84], "little") == info.st_size
        if not binary and not head.lstrip().lower().startswith(b"solid"):
            raise _ForeignAsset(f"{path} is not an STL mesh (neither binary nor ASCII STL)")
    elif suffix == ".png" and not head.startswith(b"\x89PNG\r\n\x1a\n"):
        raise _ForeignAsset(f"{path} is not a PNG image")
    elif suffix in (".jpg", ".jpeg") and not head.startswith(b"\xff\xd8\xff"):
        raise _ForeignAsset(f"{path} is not a JPEG image")
    elif suffix in (".obj", ".mtl", ".dae") and b"\0" in head:
        raise _ForeignAsset(f"{path} is not a text file, as a {suffix[1:].upper()} file is")
    return int(info.st_size)


def _collada_textures(path: Path) -> list[str]:
    """The image files a COLLADA mesh names: ``init_from`` (and 1.5's ``ref``) texts under every
    ``library_images``, whatever the namespace."""
    try:
        root = ElementTree.parse(str(path)).getroot()
    except (ElementTree.ParseError, OSError) as exc:
        raise _ForeignAsset(f"{path} does not parse as COLLADA XML: {exc}") from None
    if not root.tag.rpartition("}")[2] == "COLLADA":
        raise _ForeignAsset(f"{path} is not a COLLADA file (its root element is {root.tag!r})")
    refs = []
    for library in root.iter():
        if library.tag.rpartition("}")[2] != "library_images":
            continue
        for element in library.iter():
            if element.tag.rpartition("}")[2] in ("init_from", "ref") and (element.text or "").strip():
                assert element.text is not None  # non-empty, checked just above
                refs.append(element.text)
    return refs


def _obj_materials(path: Path) -> list[str]:
    """The material libraries (``mtllib`` lines) an OBJ mesh names."""
    refs = []
    with open(path, "rb") as f:
        for line in f:
            words = line.decode("utf-8", "replace").split(maxsplit=1)
            if len(words) == 2 and words[0] == "mtllib":
                refs.append(words[1].strip())
    return refs


def _mesh_and_dependents(ref: str, base_dir: Path, urdf_dir: Path, roots: list[Path],
                         seen: dict[Path, int]) -> Path:
    """Check one mesh reference and the textures or material libraries it names."""
    mesh = _resolve_reference(ref, base_dir, urdf_dir, roots)
    seen.setdefault(mesh, _check_asset_file(mesh, MESH_SUFFIXES))
    suffix = mesh.suffix.lower()
    if suffix == ".dae":
        for tex in _collada_textures(mesh):
            try:
                image = _resolve_texture(tex, mesh.parent, roots)
                seen.setdefault(image, _check_asset_file(image, TEXTURE_SUFFIXES))
            except _ForeignAsset as exc:
                raise _ForeignAsset(f"its texture {tex.strip()!r}: {exc}") from None
    elif suffix == ".obj":
        for lib in _obj_materials(mesh):
            try:
                material = _resolve_reference(lib, mesh.parent, urdf_dir, roots)
                seen.setdefault(material, _check_asset_file(material, MATERIAL_SUFFIXES))
            except _ForeignAsset as exc:
                raise _ForeignAsset(f"its material library {lib!r}: {exc}") from None
    return mesh


def _primitive_for(link) -> ElementTree.Element:
    """A copy of the link's first collision primitive, or a small sphere."""
    for collision in link.findall("collision"):
        geometry = collision.find("geometry")
        if geometry is None:
            continue
        for shape in geometry:
            if shape.tag in ("box", "cylinder", "sphere"):
                return ElementTree.fromstring(ElementTree.tostring(shape))
    return ElementTree.Element("sphere", radius=f"{PLACEHOLDER_RADIUS_M:g}")


def visual_assets(urdf_path: str | Path, foreign_assets: str = "refuse") -> VisualAssets:
    r"""Check every file the replay of this URDF would read, before anything reads it.

    A replay is shared: it must carry the model's own meshes and nothing else. A visual mesh
    (and each texture its COLLADA file names, and each material library its OBJ file names) is
    read only if it

    * resolves (relative to the URDF, ``file://``, or ``package://name/...`` to ``name/`` beside
      the URDF or to the nearest folder ``name`` above it holding a ``package.xml``), after
      following symlinks, to a file under the URDF's folder, the URDF's own package (the
      nearest folder above it with a ``package.xml``) or such a ``package://`` root; in a
      package that gathers many robots under ``robots/`` (example-robot-data), only the URDF's
      own robot folder counts: the Panda's ``package://example-robot-data/robots/
      panda_description/meshes/...`` are its own, another robot's meshes there are not;
    * has an expected suffix (:data:`MESH_SUFFIXES`, :data:`TEXTURE_SUFFIXES`,
      :data:`MATERIAL_SUFFIXES`) and content (STL, PNG and JPEG signatures, COLLADA XML);
    * is a regular file by ``stat`` (never a device or FIFO) of at most
      :data:`MAX_ASSET_BYTES`, and all of them together at most
      :data:`MAX_ASSETS_TOTAL_BYTES`.

    Args:
        urdf_path: the URDF file.
        foreign_assets: ``"refuse"``, or ``"primitive"`` to draw a refused mesh as the link's
            collision primitive (or a :data:`PLACEHOLDER_RADIUS_M` sphere).

    Raises:
        UrdfError: naming the link and the file, and why; also a total above the cap.
    """
    if foreign_assets not in FOREIGN_ASSET_POLICIES:
        raise RedundantTocError(
            f"foreign_assets must be one of {', '.join(FOREIGN_ASSET_POLICIES)}; got "
            f"{foreign_assets!r}"
        )
    urdf_path = Path(urdf_path)
    urdf_dir = urdf_path.resolve().parent
    roots = [urdf_dir]
    package = _package_root(urdf_dir)
    if package is not None and package != urdf_dir:
        roots.append(package)
    tree = ElementTree.parse(str(urdf_path))
    seen: dict[Path, int] = {}
    replaced = []
    for link in tree.getroot().iter("link"):
        name = link.get("name", "?")
        for visual in link.findall("visual"):
            geometry = visual.find("geometry")
            mesh = None if geometry is None else geometry.find("mesh")
            if mesh is None:
                continue
            ref = mesh.get("filename", "")
            try:
                path = _mesh_and_dependents(ref, urdf_dir, urdf_dir, roots, seen)
            except _ForeignAsset as exc:
                if foreign_assets == "refuse":
                    raise UrdfError(
                        f"URDF {urdf_path}: link {name!r} visual mesh {ref!r} is not drawn: "
                        f"{exc}; a replay reads only the model's own meshes "
                        f"({', '.join(MESH_SUFFIXES)}) and textures, under its folder or "
                        f"package: fix the filename or give the link a primitive geometry"
                    ) from None
                assert geometry is not None  # the mesh was found in it
                geometry.remove(mesh)
                geometry.append(_primitive_for(link))
                replaced.append(f"link {name!r}: mesh {ref!r} drawn as a primitive ({exc})")
                continue
            mesh.set("filename", str(path))
        for collision in link.findall("collision"):
            link.remove(collision)
    for material in tree.getroot().iter("material"):
        for texture in material.findall("texture"):
            material.remove(texture)
    total = sum(seen.values())
    if total > MAX_ASSETS_TOTAL_BYTES:
        raise UrdfError(
            f"URDF {urdf_path}: its visual meshes and textures add up to {total / 2**20:.1f} "
            f"MiB, above the {MAX_ASSETS_TOTAL_BYTES // 2**20} MiB a replay embeds; decimate "
            f"the meshes"
        )
    return VisualAssets(
        urdf_xml=ElementTree.tostring(tree.getroot(), encoding="unicode"),
        files=tuple(seen), total_bytes=total, replaced=tuple(replaced),
    )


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

        from ..model.native_output import captured_stderr_fd

        self.robot = robot
        self.assets = visual_assets(robot.urdf_path, foreign_assets)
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

    def __init__(self, port: int | None = None, zmq_port: int | None = None) -> None:
        meshcat = _meshcat()
        import zmq

        args = [sys.executable, "-u", "-m", "redundant_toc.viz.replay", "--bridge"]
        if port is not None:
            args += ["--port", str(int(port))]
        if zmq_port is not None:
            args += ["--zmq-port", str(int(zmq_port))]
        self.visualizer = None
        # a SIGTERM between the start and the assignment would leave a server that nothing
        # stops; the child inherits the held signals and lets them through first (_run_bridge)
        with signals_held():
            self.process = subprocess.Popen(
                args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                env=dict(os.environ),
            )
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
            # both piped (Popen in __init__)
            assert self.process.stdout is not None and self.process.stderr is not None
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
        """Draw a solved problem (or a result, trajectory or Motion: :func:`build_scene`) and
        start its animation in the connected browsers."""
        import zmq

        try:
            return build_scene(self.visualizer, solution, options)
        except zmq.error.Again:
            raise RedundantTocError(
                f"the meshcat server at {self.web_url} stopped answering"
            ) from None

    def close(self) -> None:
        """Stop the server subprocess and its process group, and drop the socket.

        The server runs in a session of its own (no Ctrl-C or hangup of the terminal reaches
        it), so this is what stops it: SIGTERM to its process group, SIGKILL after 5 s.
        SIGINT, SIGTERM and SIGHUP are held off meanwhile, so that a second signal cannot
        leave it running. (If this process is killed outright, the server notices that its
        parent is gone and exits within a second.)
        """
        with signals_held():
            if self.visualizer is not None:
                with contextlib.suppress(Exception):
                    self.visualizer.window.zmq_socket.close(linger=0)
            if self.process.poll() is None:
                self._signal_group(signal.SIGTERM)
                try:
                    self.process.wait(timeout=5.0)
                except subprocess.TimeoutExpired:
                    self._signal_group(signal.SIGKILL)
                    self.process.wait()
            for stream in (self.process.stdout, self.process.stderr):
                if stream is not None:
                    stream.close()

    def _signal_group(self, signum: int) -> None:
        """Send ``signum`` to the server's process group (its session; the group id is its pid,
        valid until it is reaped)."""
        try:
            os.killpg(self.process.pid, signum)
        except (ProcessLookupError, PermissionError):
            with contextlib.suppress(OSError):
                self.process.send_signal(signum)

    def __enter__(self) -> ReplayServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _run_bridge(port: int | None, zmq_port: int | None) -> None:
    """Run meshcat's ZMQ/WebSocket bridge with both sockets on 127.0.0.1 (subprocess side)."""
    import functools

    # started with SIGINT, SIGTERM and SIGHUP held (ReplayServer); one sent meanwhile acts now
    signal.pthread_sigmask(signal.SIG_UNBLOCK, (signal.SIGINT, signal.SIGTERM, signal.SIGHUP))

    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            # meshcat calls app.listen(port) without an address, i.e. on every interface
            app.listen = functools.partial(app.listen, address=LOCAL_HOST)
            return app

    from tornado.ioloop import PeriodicCallback

    parent = os.getppid()
    zmq_url = None if zmq_port is None else f"tcp://{LOCAL_HOST}:{zmq_port}"
    bridge = LocalBridge(zmq_url=zmq_url, host=LOCAL_HOST, port=port)

    def orphaned() -> None:  # the process that started it died without stopping it (SIGKILL)
        if os.getppid() != parent:
            bridge.ioloop.stop()

    PeriodicCallback(orphaned, PARENT_CHECK_S * 1e3).start()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    os._exit(0)  # at once: no ZMQ context teardown that could wait on the closed sockets


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="meshcat server bound to 127.0.0.1")
    parser.add_argument("--bridge", action="store_true", required=True)
    parser.add_argument("--port", type=int)
    parser.add_argument("--zmq-port", type=int)
    cli = parser.parse_args()
    _run_bridge(cli.port, cli.zmq_port)
