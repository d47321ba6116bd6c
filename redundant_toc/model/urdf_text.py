"""What a URDF file must be as text before Pinocchio reads it: UTF-8."""

from __future__ import annotations

from pathlib import Path

from ..errors import UrdfError


def check_urdf_encoding(path: str | Path) -> None:
    """Refuse a URDF whose bytes are not UTF-8.

    urdfdom, which Pinocchio reads the URDF with, keeps the bytes of a joint, link or frame name
    as they are, whatever encoding the XML declaration states (``encoding="latin-1"`` parses
    as XML); a name that is not UTF-8 cannot then become a Python string.

    Raises:
        UrdfError: a byte sequence that is not UTF-8 (the first one's offset is named).
    """
    try:
        data = Path(path).read_bytes()
    except OSError:
        return  # the loader says what is wrong with the file
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UrdfError(
            f"URDF {path} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
            f"{exc.start}): Pinocchio would read its names as bytes; save it as UTF-8"
        ) from None
