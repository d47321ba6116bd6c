"""Where the URDF models and example problem files are, and where a URDF's packages are.

In a wheel (non-editable install) the shipped ones are package data under ``redundant_toc/_data``;
in a source checkout or an editable install they are the top-level ``models/`` and ``examples/``
folders. A robot of the optional ``example-robot-data`` package (the ``robots`` extra) is named
``"example-robot-data:NAME"``: NAME is one of its loader names (``ur5``, ``panda``, ``kinova``:
what ``example_robot_data.load(NAME)`` loads), else the stem of one of its URDF files (``panda``
is ``robots/panda_description/urdf/panda.urdf``), qualified by its folder where two share a stem
(``anymal_c_simple_description/anymal``) or where a loader name hides it
(``ur_description/ur3``).

A ``package://NAME/...`` URI resolves (:func:`find_package`) to ``NAME/`` beside the URDF, to
the nearest folder ``NAME`` above it holding a ``package.xml``, or to ``NAME/`` in one of the
package folders given (``[robot] package_dirs``, ``--package-dir``, ``package_dirs=``), of
``ROS_PACKAGE_PATH`` or of ``AMENT_PREFIX_PATH`` (``PREFIX/share/NAME``), in that order.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from .errors import UrdfError
from .user_path import expand_user

#: the prefix of a robot of the example-robot-data package in ``robot.urdf``
ROBOT_DATA_PREFIX = "example-robot-data:"
#: the suffix of a xacro file (``arm.urdf.xacro``), expanded by xacro (the ``robots`` extra)
XACRO_SUFFIX = ".xacro"
#: what to install when example-robot-data is missing
ROBOT_DATA_HINT = "pip install 'redundant_toc[robots]'"

#: the environment variables that name folders of ROS packages: ROS 1's (folders holding
#: packages) and ROS 2's (install prefixes, packages under ``share/``)
PACKAGE_PATH_VARIABLES = ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH")

#: example-robot-data's loader names (``example_robot_data.load(NAME)``) and the URDF each loads,
#: relative to the package's ``robots`` folder: its Python loaders (``robots_loader.ROBOTS``)
#: are read when they are installed, this table otherwise (the 6.0 wheel ships the data only).
#: Left out: the loaders that build no URDF (``cassie``, an SDF; ``talos_legs``, cut in code).
ROBOT_DATA_LOADERS = {
    "a1": "a1_description/urdf/a1.urdf",
    "allegro_left_hand": "allegro_hand_description/urdf/allegro_left_hand.urdf",
    "allegro_right_hand": "allegro_hand_description/urdf/allegro_right_hand.urdf",
    "anymal": "anymal_b_simple_description/robots/anymal.urdf",
    "anymal_c": "anymal_c_simple_description/urdf/anymal.urdf",
    "anymal_kinova": "anymal_b_simple_description/robots/anymal-kinova.urdf",
    "asr_twodof": "asr_twodof_description/urdf/TwoDofs.urdf",
    "b1": "b1_description/urdf/b1.urdf",
    "baxter": "baxter_description/urdf/baxter.urdf",
    "bolt": "bolt_description/robots/bolt.urdf",
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
    "double_pendulum_continuous": "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    "double_pendulum_simple": "double_pendulum_description/urdf/double_pendulum_simple.urdf",
    "finger_edu": "finger_edu_description/robots/finger_edu.urdf",
    "go1": "go1_description/urdf/go1.urdf",
    "hector": "hector_description/robots/quadrotor_base.urdf",
    "hyq": "hyq_description/robots/hyq_no_sensors.urdf",
    "icub": "icub_description/robots/icub.urdf",
    "icub_reduced": "icub_description/robots/icub_reduced.urdf",
    "iris": "iris_description/robots/iris_simple.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "laikago": "laikago_description/urdf/laikago.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "romeo": "romeo_description/urdf/romeo.urdf",
    "simple_humanoid": "simple_humanoid_description/urdf/simple_humanoid.urdf",
    "simple_humanoid_classical": "simple_humanoid_description/urdf/simple_humanoid_classical.urdf",
    "solo8": "solo_description/robots/solo.urdf",
    "solo12": "solo_description/robots/solo12.urdf",
    "talos": "talos_data/robots/talos_reduced.urdf",
    "talos_arm": "talos_data/robots/talos_left_arm.urdf",
    "talos_box": "talos_data/robots/talos_reduced_box.urdf",
    "talos_full": "talos_data/robots/talos_full_v2.urdf",
    "talos_full_box": "talos_data/robots/talos_full_v2_box.urdf",
    "tiago": "tiago_description/robots/tiago.urdf",
    "tiago_dual": "tiago_description/robots/tiago_dual.urdf",
    "tiago_no_hand": "tiago_description/robots/tiago_no_hand.urdf",
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur3_gripper": "ur_description/urdf/ur3_gripper.urdf",
    "ur3_limited": "ur_description/urdf/ur3_joint_limited_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur5_gripper": "ur_description/urdf/ur5_gripper.urdf",
    "ur5_limited": "ur_description/urdf/ur5_joint_limited_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "ur10_limited": "ur_description/urdf/ur10_joint_limited_robot.urdf",
}

_PACKAGE_DIR = Path(__file__).resolve().parent


def _data_dir(name: str) -> Path:
    installed = _PACKAGE_DIR / "_data" / name
    if installed.is_dir():
        return installed
    return _PACKAGE_DIR.parent / name


def models_dir() -> Path:
    """Folder holding the shipped URDF models."""
    return _data_dir("models")


def examples_dir() -> Path:
    """Folder holding the shipped example problem files."""
    return _data_dir("examples")


def model_names() -> list[str]:
    """Names of the shipped URDF models (file stems)."""
    return sorted(p.stem for p in models_dir().glob("*.urdf"))


def resolve_urdf(name_or_path: str | Path, relative_to: Path | None = None) -> Path:
    """Turn a model name from ``models/`` or a path to a URDF file into an existing path.

    Args:
        name_or_path: a shipped model name (``"three_link_planar"``), a robot of
            example-robot-data (``"example-robot-data:panda"``) or a file path.
        relative_to: folder against which a relative path is resolved (the problem file's).

    Raises:
        UrdfError: neither a shipped model, a robot of example-robot-data nor an existing file;
            example-robot-data named but not installed (with the install hint).
    """
    text = str(name_or_path)
    if text.startswith(ROBOT_DATA_PREFIX):
        return robot_data_urdf(text[len(ROBOT_DATA_PREFIX):])
    shipped = models_dir() / f"{text}.urdf"
    if "/" not in text and not text.endswith(".urdf") and shipped.is_file():
        return shipped
    path = expand_user(text)
    if not path.is_absolute() and relative_to is not None:
        path = relative_to / path
    if path.is_file():
        return path
    raise UrdfError(
        f"URDF {text!r} is neither a shipped model ({', '.join(model_names()) or 'none found'}) "
        f"nor an existing file; give a model name or a path to a .urdf (or .xacro) file"
    )


def limits_names() -> list[str]:
    """Names of the shipped joint-limits files (``models/limits/*.yaml`` stems)."""
    return sorted(p.stem for p in (models_dir() / "limits").glob("*.yaml"))


def resolve_limits(name_or_path: str | Path, relative_to: Path | None = None) -> Path:
    """A shipped joint-limits file by name (``"franka_panda"`` is
    ``models/limits/franka_panda.yaml``), or a path (relative to ``relative_to``) as given:
    whether it exists is for the reader to say."""
    text = str(name_or_path)
    shipped = models_dir() / "limits" / f"{text}.yaml"
    if "/" not in text and "." not in text and shipped.is_file():
        return shipped
    path = expand_user(text)
    if not path.is_absolute() and relative_to is not None:
        path = relative_to / path
    return path


def robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data package.

    Raises:
        UrdfError: the package is not installed (with the install hint).
    """
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        dist = None
    folder = None
    if dist is not None:  # a cmeel wheel: the data sit under <site-packages>/cmeel.prefix/share
        # typeshed: locate_file gives a SimplePath; an installed distribution's is a pathlib.Path
        folder = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))  # type: ignore[arg-type]
    if folder is None or not folder.is_dir():
        raise UrdfError(
            "the robots of example-robot-data need the package example-robot-data, which is not "
            f"installed; install it with: {ROBOT_DATA_HINT}"
        )
    return folder


def _loader_urdfs(root: Path) -> dict[str, Path]:
    """example-robot-data's loader names and their URDF files: from its Python loaders when they
    are installed, else from :data:`ROBOT_DATA_LOADERS`; loaders without a URDF are left out."""
    try:
        from example_robot_data.robots_loader import ROBOTS
    except Exception:  # the data-only wheel, or loaders that fail to import
        return {name: root / rel for name, rel in ROBOT_DATA_LOADERS.items()}
    out = {}
    for name, loader in ROBOTS.items():
        filename = getattr(loader, "urdf_filename", "")
        if filename:
            out[name] = root / loader.path / getattr(loader, "urdf_subpath", "robots") / filename
    return out


def _loads(path: Path) -> bool:
    """Whether a file of example-robot-data is a robot description (a ``<robot name=...>``
    root): a few are stubs that xacro left empty (``ur3.urdf``)."""
    from xml.etree import ElementTree

    try:
        root = ElementTree.parse(str(path)).getroot()
    except (ElementTree.ParseError, OSError):
        return False
    return root.tag == "robot" and bool(root.get("name"))


def robot_data_names() -> dict[str, Path]:
    """Every robot of example-robot-data by name: its loader names (``ur5``, as
    ``example_robot_data.load`` takes them), then the stems of its URDF files, qualified as
    ``folder/stem`` where two description folders hold a URDF of the same stem or a loader
    name hides the stem; every file is also named ``folder/stem``."""
    root = robot_data_dir()
    out = {name: f for name, f in _loader_urdfs(root).items() if f.is_file()}
    files = sorted(root.glob("*/urdf/*.urdf")) + sorted(root.glob("*/robots/*.urdf"))
    stems: dict[str, list[Path]] = {}
    for f in files:
        stems.setdefault(f.stem, []).append(f)
    for stem, found in stems.items():
        if len(found) == 1 and (stem not in out or out[stem] == found[0]):
            out[stem] = found[0]
        out.update({f"{f.parent.parent.name}/{stem}": f for f in found})
    return dict(sorted(out.items()))


def robot_data_urdf(name: str) -> Path:
    """The URDF file of the example-robot-data robot ``name`` (``"ur5"``, ``"panda"``).

    Raises:
        UrdfError: the package is missing (install hint), or no robot description has that
            name (the names that load are listed, the closest first).
    """
    names = robot_data_names()
    if name in names and _loads(names[name]):
        return names[name]
    import difflib

    loading = [n for n, f in names.items() if "/" not in n and _loads(f)]
    close = difflib.get_close_matches(name.rpartition("/")[2], loading, n=3, cutoff=0.5)
    shown = [repr(c) for c in close]
    hint = (f"did you mean {', '.join(shown[:-1])} or {shown[-1]}? " if len(shown) > 1
            else f"did you mean {shown[0]}? " if shown else "")
    what = ("is not a robot description (its <robot> has no name)" if name in names
            else "is not a robot of example-robot-data")
    raise UrdfError(
        f"{ROBOT_DATA_PREFIX}{name} {what}; {hint}the robots that load are: "
        f"{', '.join(loading)} (give robot.urdf = \"{ROBOT_DATA_PREFIX}NAME\")"
    )


def _path_variable(variable: str) -> list[Path]:
    return [expand_user(p) for p in os.environ.get(variable, "").split(os.pathsep) if p]


def _holders(folders: Iterable[str | Path]) -> list[Path]:
    """The folders that may hold packages, from folders given by a user: each one, and the
    folder above it when it is a package itself (``package_dirs = ["/src/my_robot"]``)."""
    out = []
    for given in folders:
        folder = expand_user(given)
        out.append(folder)
        if (folder / "package.xml").is_file():
            out.append(folder.parent)
    return out


def package_search_dirs(given: Sequence[str | Path] = ()) -> list[Path]:
    """The folders a ``package://NAME/...`` URI is looked for in beyond the URDF's own package,
    as folders that hold ``NAME/``: the ``given`` ones, ``ROS_PACKAGE_PATH``'s and
    ``PREFIX/share`` of every ``AMENT_PREFIX_PATH`` prefix."""
    ament = [p / "share" for p in _path_variable("AMENT_PREFIX_PATH")]
    return _holders([*given, *_path_variable("ROS_PACKAGE_PATH")]) + ament


def find_package(name: str, rest: str, urdf_dir: Path,
                 given: Sequence[str | Path] = ()) -> Path | None:
    """The folder of the ROS package ``name`` that holds ``rest`` (``package://name/rest``), or
    None: ``name/`` beside the URDF, the nearest folder ``name`` above it that holds a
    ``package.xml``, then ``name/`` in a folder of :func:`package_search_dirs` (a given folder
    may be the package itself), the first where ``rest`` exists."""
    if not name or not rest:
        return None
    above = [f for f in (urdf_dir, *urdf_dir.parents)
             if f.name == name and (f / "package.xml").is_file()]
    candidates = [urdf_dir / name, *above[:1]]
    candidates += [d / name for d in package_search_dirs(given)]
    candidates += [expand_user(d) for d in given if expand_user(d).name == name]
    return next((c for c in candidates if os.path.lexists(c / rest)), None)


def missing_package(name: str) -> str:
    """What to say of a ``package://`` URI whose package is not found: the three ways to point
    at it."""
    return (
        f"package {name!r} is not found (neither a folder {name}/ beside the URDF nor a folder "
        f"{name}/ above it holding a package.xml); point at the folder holding {name}/ with "
        f"robot.package_dirs in the problem file (--package-dir, package_dirs=), "
        f"ROS_PACKAGE_PATH, or AMENT_PREFIX_PATH (a prefix with share/{name}/)"
    )


def package_dirs(urdf_path: Path, given: Sequence[str | Path] = ()) -> list[Path]:
    """Folders against which the URDF's ``package://NAME/...`` URIs resolve (as Pinocchio's
    ``package_dirs``): the folder holding the ROS package the URDF belongs to (the nearest
    folder at or above it with a ``package.xml``: ``cmeel.prefix/share`` for
    example-robot-data), the URDF's own folder, then :func:`package_search_dirs`."""
    urdf_dir = Path(urdf_path).resolve().parent
    out = []
    for folder in (urdf_dir, *urdf_dir.parents):
        if (folder / "package.xml").is_file():
            out.append(folder.parent)
            break
    for folder in (urdf_dir, *package_search_dirs(given)):
        if folder not in out:
            out.append(folder)
    return out
