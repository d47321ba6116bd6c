"""The model's own visual assets, checked before anything opens them: every mesh, texture and
material under the URDF's folder or its package, of an expected type and content, a regular file,
within the size caps; foreign ones refused or drawn as primitives (:func:`visual_assets`).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from ...errors import RedundantTocError, UrdfError
from ...model.urdf_text import read_urdf_bytes
from ...resources import find_package, missing_package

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


def _resolve_reference(ref: str, base_dir: Path, urdf_dir: Path, roots: list[Path],
                       package_dirs: Sequence[Path] = ()) -> Path:
    """The file a URDF mesh (or OBJ ``mtllib``) reference names, resolved and under ``roots``.

    ``package://name/rest`` is ``urdf_dir/name/rest``, ``A/rest`` for the nearest folder A
    above the URDF that is named ``name`` and holds a ``package.xml``, or ``name/rest`` in one
    of ``package_dirs``, ``ROS_PACKAGE_PATH`` or ``AMENT_PREFIX_PATH``
    (:func:`~redundant_toc.resources.find_package`) (A, or in a collection of
    robots the URDF's robot folder ``A/robots/<robot>`` (:func:`_own_part`), is then added to
    ``roots``: it is one of the model's package roots); a plain or ``file://`` path is taken
    relative to ``base_dir``. Every other URI scheme is refused.
    """
    text = ref.strip()
    if text.startswith("package://"):
        name, _, rest = text[len("package://"):].partition("/")
        package = find_package(name, rest, urdf_dir, package_dirs)
        if package is None:
            raise _ForeignAsset(missing_package(name))
        # one above the (resolved) URDF folder or one given, resolved: a symlink is its target
        found = [package if package == urdf_dir / name else package.resolve()]
        own = _own_part(found[0], urdf_dir)
        if found[0] != urdf_dir / name and own not in roots:
            roots.append(own)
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
                         seen: dict[Path, int], package_dirs: Sequence[Path] = ()) -> Path:
    """Check one mesh reference and the textures or material libraries it names."""
    mesh = _resolve_reference(ref, base_dir, urdf_dir, roots, package_dirs)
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
                material = _resolve_reference(lib, mesh.parent, urdf_dir, roots, package_dirs)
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


def visual_assets(urdf_path: str | Path, foreign_assets: str = "refuse",
                  package_dirs: Sequence[str | Path] = ()) -> VisualAssets:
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
        package_dirs: folders holding the packages of ``package://`` URIs (``[robot]
            package_dirs``, ``--package-dir``); a package found there is one of the model's.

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
    data = read_urdf_bytes(urdf_path)  # its size and kind checked before the parser sees it
    try:  # an external entity (<!ENTITY e SYSTEM "...">) is refused by the parser, unread
        root = ElementTree.fromstring(data)
    except ElementTree.ParseError as exc:
        raise UrdfError(f"URDF {urdf_path} does not parse as XML: {exc}; fix the markup") from None
    seen: dict[Path, int] = {}
    replaced = []
    for link in root.iter("link"):
        name = link.get("name", "?")
        for visual in link.findall("visual"):
            geometry = visual.find("geometry")
            mesh = None if geometry is None else geometry.find("mesh")
            if mesh is None:
                continue
            ref = mesh.get("filename", "")
            try:
                path = _mesh_and_dependents(ref, urdf_dir, urdf_dir, roots, seen,
                                            [Path(d) for d in package_dirs])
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
    for material in root.iter("material"):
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
        urdf_xml=ElementTree.tostring(root, encoding="unicode"),
        files=tuple(seen), total_bytes=total, replaced=tuple(replaced),
    )
