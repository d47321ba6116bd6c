"""Where the shipped URDF models and example problem files are, in one place.

In a wheel (non-editable install) they are package data under ``redundant_toc/_data``; in a source
checkout or an editable install they are the top-level ``models/`` and ``examples/`` folders.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import UrdfError

_PACKAGE_DIR = Path(__file__).resolve().parent.parent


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
        name_or_path: a shipped model name (``"three_link_planar"``) or a file path.
        relative_to: folder against which a relative path is resolved (the problem file's).

    Raises:
        UrdfError: neither a shipped model nor an existing file.
    """
    text = str(name_or_path)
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
