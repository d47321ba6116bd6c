"""Where the URDF models and example problem files are, in one place.

In a wheel (non-editable install) the shipped ones are package data under ``redundant_toc/_data``;
in a source checkout or an editable install they are the top-level ``models/`` and ``examples/``
folders. A robot of the optional ``example-robot-data`` package (the ``robots`` extra) is named
``"example-robot-data:NAME"``: NAME is the stem of one of its URDF files (``panda`` is
``robots/panda_description/urdf/panda.urdf``), qualified by its folder where two share a stem
(``anymal_c_simple_description/anymal``). Its meshes are ``package://example-robot-data/...``
URIs, resolved against :func:`package_dirs`.
"""

from __future__ import annotations

from pathlib import Path

from .errors import UrdfError

#: the prefix of a robot of the example-robot-data package in ``robot.urdf``
ROBOT_DATA_PREFIX = "example-robot-data:"
#: what to install when example-robot-data is missing
ROBOT_DATA_HINT = "pip install 'redundant_toc[robots]'"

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
    path = Path(text).expanduser()
    if not path.is_absolute() and relative_to is not None:
        path = relative_to / path
    if path.is_file():
        return path
    raise UrdfError(
        f"URDF {text!r} is neither a shipped model ({', '.join(model_names()) or 'none found'}) "
        f"nor an existing file; give a model name or a path to a .urdf file"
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
    path = Path(text).expanduser()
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


def robot_data_names() -> dict[str, Path]:
    """Every URDF of example-robot-data by name: its stem, or ``folder/stem`` where two
    description folders hold a URDF of the same stem."""
    root = robot_data_dir()
    files = sorted(root.glob("*/urdf/*.urdf")) + sorted(root.glob("*/robots/*.urdf"))
    stems: dict[str, list[Path]] = {}
    for f in files:
        stems.setdefault(f.stem, []).append(f)
    out = {}
    for stem, found in stems.items():
        if len(found) == 1:
            out[stem] = found[0]
        else:
            out.update({f"{f.parent.parent.name}/{stem}": f for f in found})
    return dict(sorted(out.items()))


def robot_data_urdf(name: str) -> Path:
    """The URDF file of the example-robot-data robot ``name`` (``"panda"``).

    Raises:
        UrdfError: the package is missing (install hint), or no URDF has that name (the names
            are listed).
    """
    names = robot_data_names()
    if name in names:
        return names[name]
    import difflib

    close = difflib.get_close_matches(name, list(names), n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    raise UrdfError(
        f"example-robot-data has no robot {name!r}; {hint}its robots are: {', '.join(names)} "
        f"(give robot.urdf = \"{ROBOT_DATA_PREFIX}NAME\")"
    )


def package_dirs(urdf_path: Path) -> list[Path]:
    """Folders against which the URDF's ``package://NAME/...`` URIs resolve (as Pinocchio's
    ``package_dirs``): the folder holding the ROS package the URDF belongs to (the nearest
    folder at or above it with a ``package.xml``: ``cmeel.prefix/share`` for
    example-robot-data), and the URDF's own folder."""
    urdf_dir = Path(urdf_path).resolve().parent
    out = []
    for folder in (urdf_dir, *urdf_dir.parents):
        if (folder / "package.xml").is_file():
            out.append(folder.parent)
            break
    if urdf_dir not in out:
        out.append(urdf_dir)
    return out
