"""What a URDF file must be before any parser sees it: a regular file of at most
:data:`MAX_URDF_BYTES`, UTF-8 text.

Every reader of a URDF (the model, ``inspect``, the replay's asset list) takes its text from
:func:`read_urdf_text`, so that a sparse 1 GB file or a FIFO is refused from its ``stat``
before Pinocchio, urdfdom or yourdfpy reads a byte.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import UrdfError
from ..input_file import read_file_bytes

#: the largest URDF (or xacro, or URDF string) read, bytes: the largest robot descriptions in
#: use are a few MB (meshes are separate files); a larger file is refused before it is read
MAX_URDF_BYTES = 16 * 2**20


def _too_large(where: str, size: int) -> UrdfError:
    return UrdfError(
        f"{where} is {size / 2**20:.1f} MiB, above the {MAX_URDF_BYTES // 2**20} MiB a robot "
        f"description may have (meshes go in files of their own); check that it is a URDF")


def check_urdf_size(text: str, where: str) -> None:
    """Refuse URDF text (a string, an expanded xacro) longer than :data:`MAX_URDF_BYTES`.

    Raises:
        UrdfError: it is longer.
    """
    if len(text) > MAX_URDF_BYTES:
        raise _too_large(where, len(text))


def read_urdf_bytes(path: str | Path, what: str = "URDF") -> bytes:
    """The bytes of a URDF (or xacro) file, checked on its ``stat`` before it is read
    (:func:`~redundant_toc.input_file.read_file_bytes`).

    Raises:
        UrdfError: it cannot be read, it is not a regular file (a FIFO, a device, a folder),
            or it is larger than :data:`MAX_URDF_BYTES` (from its size, or from what it
            yields while read: a file that grows).
    """
    return read_file_bytes(path, what, MAX_URDF_BYTES, UrdfError,
                           too_large=lambda size: _too_large(f"{what} {path}", size))


def read_urdf_text(path: str | Path, what: str = "URDF") -> str:
    """The text of a URDF file (:func:`read_urdf_bytes`), which must be UTF-8.

    urdfdom, which Pinocchio reads the URDF with, keeps the bytes of a joint, link or frame name
    as they are, whatever encoding the XML declaration states (``encoding="latin-1"`` parses
    as XML); a name that is not UTF-8 cannot then become a Python string.

    Raises:
        UrdfError: as :func:`read_urdf_bytes`, or a byte sequence that is not UTF-8 (the first
            one's offset is named).
    """
    data = read_urdf_bytes(path, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UrdfError(
            f"{what} {path} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
            f"{exc.start}): Pinocchio would read its names as bytes; save it as UTF-8"
        ) from None
