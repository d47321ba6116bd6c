"""Where an arm comes from: a URDF file, a URDF string, a xacro file, a ``pin.Model`` or a
``pinocchio.RobotWrapper`` (:func:`load_source`), turned into one :class:`RobotSource` that
:class:`~redundant_toc.model.robot.RobotModel` reads.

A URDF (file, string or expanded xacro) is validated (:func:`~redundant_toc.model.robot.
validate_urdf_xml`) and built by Pinocchio from its text, so the three give the same model for
the same text. A ``pin.Model`` is taken as it is (a copy): it has no URDF to validate, and the
checks of :class:`~redundant_toc.model.robot.RobotModel` (single-degree-of-freedom joints, masses,
M(q)) are the ones that apply to it.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin

from ..errors import UrdfError
from ..resources import (
    ROBOT_DATA_HINT,
    XACRO_SUFFIX,
    package_dirs,
    package_search_dirs,
    resolve_urdf,
)
from ..user_path import expand_user
from .native_output import captured_stderr_fd
from .urdf_text import check_urdf_size, read_urdf_bytes, read_urdf_text


@dataclass(frozen=True)
class RobotSource:
    """An arm as loaded, before any joint is locked.

    Attributes:
        model: the model of every joint (Pinocchio's; a copy of a given one).
        where: what it was made from, to start messages: ``"URDF arm.urdf"``,
            ``"xacro arm.urdf.xacro"``, ``"URDF string"``, ``"pin.Model 'name'"``.
        urdf_xml: the URDF text (the file's, the string, the expanded xacro), None for a model.
        urdf_path: the URDF file when the arm is one, else None.
        package_dirs: folders that ``package://`` URIs resolve against (Pinocchio's
            ``package_dirs``).
        visual_model, collision_model: the geometry models given with a ``pin.Model`` or held
            by a ``RobotWrapper``, else None.
    """

    model: pin.Model
    where: str
    urdf_xml: str | None = None
    urdf_path: Path | None = None
    package_dirs: tuple[Path, ...] = ()
    visual_model: pin.GeometryModel | None = None
    collision_model: pin.GeometryModel | None = None


def is_urdf_text(value) -> bool:
    """Whether ``value`` is URDF text rather than a name or a path (it starts with ``<``)."""
    return isinstance(value, str) and value.lstrip().startswith("<")


def load_source(urdf, *, package_dirs_given: Sequence[str | Path] = (),
                xacro_args: Mapping[str, object] | None = None,
                visual_model: pin.GeometryModel | None = None,
                collision_model: pin.GeometryModel | None = None,
                relative_to: Path | None = None) -> RobotSource:
    """The arm ``urdf`` names or holds.

    Args:
        urdf: a shipped model name, ``"example-robot-data:NAME"``, a path to a URDF or xacro
            file (``.xacro``), URDF text, a ``pin.Model`` or a ``pinocchio.RobotWrapper``.
        package_dirs_given: folders holding the packages of ``package://`` URIs (or the
            packages themselves), searched before ``ROS_PACKAGE_PATH`` and
            ``AMENT_PREFIX_PATH``.
        xacro_args: the xacro file's arguments (``<xacro:arg>``), name -> value (as text).
        visual_model, collision_model: geometry models of a ``pin.Model`` (a RobotWrapper's
            own are used when not given).
        relative_to: folder against which a relative path is resolved.

    Raises:
        UrdfError: the file is not found, the URDF or xacro is refused, xacro_args given for
            something that is not a xacro file, or a geometry model that is not one.
    """
    from pinocchio.robot_wrapper import RobotWrapper

    for name, given in (("visual_model", visual_model), ("collision_model", collision_model)):
        if given is not None and not isinstance(given, pin.GeometryModel):
            raise UrdfError(f"{name} must be a pin.GeometryModel; got {type(given).__name__}")
    if isinstance(urdf, RobotWrapper):
        visual_model = urdf.visual_model if visual_model is None else visual_model
        collision_model = urdf.collision_model if collision_model is None else collision_model
        urdf = urdf.model
    is_xacro = isinstance(urdf, (str, Path)) and not is_urdf_text(urdf) \
        and str(urdf).endswith(XACRO_SUFFIX)
    if xacro_args and not is_xacro:
        raise UrdfError(f"xacro_args are the arguments of a xacro file ({XACRO_SUFFIX}); the "
                        f"robot is not one: drop xacro_args or give the xacro file")
    given_dirs = tuple(expand_user(d) for d in package_dirs_given)
    if isinstance(urdf, pin.Model):
        return RobotSource(pin.Model(urdf), f"pin.Model {urdf.name!r}",
                           package_dirs=tuple(package_search_dirs(given_dirs)),
                           visual_model=visual_model, collision_model=collision_model)
    if visual_model is not None or collision_model is not None:
        raise UrdfError("visual_model and collision_model go with a pin.Model; a URDF's "
                        "geometry is read from the URDF")
    if not isinstance(urdf, (str, Path)):
        raise UrdfError(
            f"the robot must be a model name, a URDF or xacro path, URDF text, a pin.Model or "
            f"a pinocchio.RobotWrapper; got {type(urdf).__name__}")
    if is_urdf_text(urdf):
        check_urdf_size(str(urdf), "the URDF string")
        return _from_xml(str(urdf), "URDF string", None, tuple(package_search_dirs(given_dirs)))
    path = resolve_urdf(urdf, relative_to)
    dirs = tuple(package_dirs(path, given_dirs))
    if is_xacro:
        return _from_xml(expand_xacro(path, xacro_args or {}), f"xacro {path}",
                         None, dirs)
    return _from_xml(read_urdf_text(path), f"URDF {path}", path, dirs)


def _from_xml(xml: str, where: str, path: Path | None,
              dirs: tuple[Path, ...]) -> RobotSource:
    """Validate URDF text and build its model (urdfdom's complaints folded into the message)."""
    from .robot import _urdfdom_errors, validate_urdf_xml

    validate_urdf_xml(xml, where)
    build_error = None
    with captured_stderr_fd() as printed:  # urdfdom prints on fd 2 (C++ std::cerr)
        try:
            model = pin.buildModelFromXML(xml)
        except Exception as exc:
            build_error = str(exc)
    said = _urdfdom_errors(printed)
    shown = where.removeprefix("URDF ")
    if build_error is not None:
        why = (f"{where} does not contain a valid URDF model."
               if "does not contain a valid URDF model" in build_error  # Pinocchio's "XML stream"
               else f"Pinocchio cannot build {shown}: {build_error}")
        raise UrdfError(why + (f" (urdfdom: {said})" if said else ""))
    if said:  # built, but urdfdom dropped something it could not parse
        raise UrdfError(f"{where}: urdfdom cannot read all of it: {said}")
    return RobotSource(model, where, xml, path, dirs)


def expand_xacro(path: Path, args: Mapping[str, object]) -> str:
    """The URDF text of a xacro file with its arguments set. xacro resolves ``$(find pkg)``
    through a ROS 2 install (``ament_index_python``); ``package://`` URIs in the output resolve
    as a URDF's do.

    Raises:
        UrdfError: xacro is not installed (with the install hint), or the xacro fails (its
            error in one line).
    """
    try:
        import xacro
    except ImportError:
        raise UrdfError(
            f"xacro {path}: expanding a xacro file needs the package xacro, which is not "
            f"installed; install it with: {ROBOT_DATA_HINT}") from None
    read_urdf_bytes(path, "xacro")  # a regular file of a robot description's size
    mappings = {str(k): _arg_text(v) for k, v in args.items()}
    told = io.StringIO()
    try:
        with contextlib.redirect_stderr(told):
            doc = xacro.process_file(str(path), mappings=mappings)
    except Exception as exc:  # XacroException, substitution errors, XML errors, OSError
        said = " ".join(str(exc).split()) or type(exc).__name__
        raise UrdfError(f"xacro {path} does not expand: {said}; fix the file or the "
                        f"xacro_args") from None
    xml = doc.toprettyxml(indent="  ")
    check_urdf_size(xml, f"the expansion of xacro {path}")
    return xml


def _arg_text(value) -> str:
    """A xacro argument as xacro reads it: text (``true``/``false`` for booleans)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)
