r"""Robot model: a URDF arm on Pinocchio, seen through the task coordinates.

The task is what the end effector (the frame ``tip_frame``, ``tip`` by default) must follow:

- a *position* task: the frame's origin along some world axes, ``task_axes=(0, 1)`` the planar
  (x, y) task of the reference arm, ``(0, 1, 2)`` (``task="position"``) the full 3-D position of a
  spatial arm;
- a *pose* task (``task="pose"``): the 3-D position and the orientation, six rows.

Frames and conventions (docs/theory.md §3.6): every Jacobian is Pinocchio's frame Jacobian in
the LOCAL_WORLD_ALIGNED frame, so its linear rows are d(origin)/dq in world axes and its angular
rows the tip's angular velocity in world axes per unit joint rate. The orientation error of a
pose task is the rotation vector e_R = log3(R_d R^T) in world axes (R the tip's rotation, R_d the
desired one): exp(e_R) R = R_d, so a correction omega = K e_R turns the tip toward R_d.

Joints that are not part of the arm (a gripper's fingers) are *locked*: Pinocchio's
``buildReducedModel`` turns them into fixed joints at their neutral value (0, clipped into the
joint's range), so the reduced model carries their masses and frames but not their degrees of
freedom. Gravity is Pinocchio's default, -9.81 m/s^2 along world z: the holding torque g(q) is
part of every torque. Everything here is Pinocchio; the model is never modified after loading,
and the algorithms write into this object's own ``pin.Data``.

Notation: q (n,) joint angles in rad, qd (n,) rad/s, qdd (n,) rad/s^2, tau (n,) N*m;
m = number of task rows (position axes, plus three orientation rows for a pose task).
"""

from __future__ import annotations

import contextlib
import copy
import functools
import logging
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from pinocchio.robot_wrapper import RobotWrapper

from ..errors import UrdfError, fmt_q
from ..user_path import expand_user
from .urdf_text import read_urdf_bytes

_FRAME = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: relative slack of the inertia checks (principal moments >= 0, triangle inequality), of the
#: tensor's trace: a thin rod (ixx = 0, iyy = izz) sits exactly on both bounds
INERTIA_RTOL = 1e-9

#: M(q) counts as positive definite when its smallest eigenvalue exceeds this fraction of its
#: largest (a singular M from rounding sits near 1e-16; the reference arm's ratio is about 1e-2)
MASS_MATRIX_RTOL = 1e-10

#: configurations at which M(q) is checked after loading: the middle of the joint ranges and
#: this many seeded draws inside them
MASS_MATRIX_DRAWS = 4

#: the task kinds besides axis letters ("xy", "xz", ...: a position task on those world axes)
TASKS = ("position", "pose")
_AXIS_LETTERS = {"x": 0, "y": 1, "z": 2}


def task_from_spec(task: str | None, task_axes: Sequence[int] | None) -> tuple[str, tuple[int, ...]]:
    """The task kind ("position" or "pose") and its position axes from the two ways of naming it.

    ``task`` is "position" (world x, y, z), "pose" (x, y, z and the orientation) or axis letters
    ("xy": a position task on those axes); ``task_axes`` (integers 0..2) is the older spelling of
    a position task on some axes. Both may be given if they agree; neither means (x, y).

    Raises:
        UrdfError: an unknown task, bad axes, or the two disagreeing.
    """
    axes = None if task_axes is None else tuple(int(a) for a in task_axes)
    if axes is not None and (not axes or len(set(axes)) != len(axes)
                             or any(a not in (0, 1, 2) for a in axes)):
        raise UrdfError(f"task_axes must be distinct values among 0, 1, 2; got {task_axes}")
    if task is None:
        return "position", axes if axes is not None else (0, 1)
    from_task: tuple[int, ...]
    if task in TASKS:
        kind, from_task = task, (0, 1, 2)
    elif (isinstance(task, str) and task and all(ch in _AXIS_LETTERS for ch in task)
          and len(set(task)) == len(task)):
        kind, from_task = "position", tuple(_AXIS_LETTERS[ch] for ch in task)
    else:
        raise UrdfError(
            f"task must be \"position\", \"pose\" or distinct axis letters among x, y, z "
            f"(\"xy\"); got {task!r}"
        )
    if axes is not None and axes != from_task:
        raise UrdfError(
            f"task {task!r} and task_axes {list(axes)} disagree; give one of them (task_axes is "
            f"the older spelling of task = \"xy\")"
        )
    return kind, from_task


@dataclass(frozen=True)
class JointInfo:
    """What the URDF says about the actuated joints, in Pinocchio's joint order.

    Attributes:
        names: joint names, length n.
        lower_rad: (n,) lower position limits in rad.
        upper_rad: (n,) upper position limits in rad.
        effort_nm: (n,) effort limits in N*m.
        velocity_rad_s: (n,) velocity limits in rad/s (the URDF's ``velocity`` attribute).
    """

    names: tuple[str, ...]
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    effort_nm: np.ndarray
    velocity_rad_s: np.ndarray


def validate_urdf(path: Path) -> None:
    """Parse and validate a URDF file: strict XML, the link inertias
    (:func:`check_link_inertias`), then yourdfpy's parser and validation.

    Raises:
        UrdfError: the file cannot be read, does not parse as URDF, has an impossible link
            inertia, or fails yourdfpy's validation.
    """
    validate_urdf_xml(read_urdf_bytes(path), f"URDF {path}")


def validate_urdf_xml(data: bytes | str, where: str) -> None:
    """:func:`validate_urdf` of URDF text; ``where`` starts every message (``"URDF file.urdf"``).

    Raises:
        UrdfError: as :func:`validate_urdf`.
    """
    import io
    import xml.etree.ElementTree as ElementTree

    data = data.encode("utf-8") if isinstance(data, str) else data
    try:  # strict XML first: yourdfpy's parser silently recovers from broken markup
        root = ElementTree.fromstring(data)
    except ElementTree.ParseError as exc:
        raise UrdfError(f"{where} does not parse as XML: {exc}; fix the markup") from None
    if root.tag != "robot" or not root.get("name"):
        raise UrdfError(f"{where}: its root element is <{root.tag}> without a name, not "
                        f"<robot name=\"...\">; it is not a robot description")
    _check_link_inertias(root, where)  # before yourdfpy, whose messages do not name the link
    key = _validation_key(data)
    if key is not None and key in _validated_keys():
        return  # this very content passed yourdfpy's validation before
    import yourdfpy  # imported here: only loading needs it (and it takes 0.6 s to import)

    logger = logging.getLogger("yourdfpy")  # it logs its parser's retries on standard error
    level = logger.level
    logger.setLevel(logging.CRITICAL + 1)  # the level of its modules' loggers too
    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(data), build_scene_graph=False, load_meshes=False,
            build_collision_scene_graph=False,
        )
    except Exception as exc:  # yourdfpy raises lxml, ValueError, KeyError, ... on bad files
        raise UrdfError(f"{where} does not parse: {type(exc).__name__}: {exc}") from None
    else:
        valid = urdf.validate()
    finally:
        logger.setLevel(level)
    if not valid:
        raise UrdfError(
            f"{where} fails validation (yourdfpy); check that every joint names existing "
            f"parent/child links and that the links form one tree"
        )
    if key is not None:
        _remember_validated(key)


def _cache_file() -> Path | None:
    """Where the hashes of URDFs that passed yourdfpy's validation are kept:
    ``$REDUNDANT_TOC_CACHE`` or ``$XDG_CACHE_HOME/redundant_toc`` (``~/.cache/redundant_toc``;
    None without a home folder: no cache, rather than a ``~`` folder in the working one)."""
    home = expand_user("~")
    cache = os.environ.get("XDG_CACHE_HOME") or (str(home / ".cache") if home.is_absolute() else "")
    root = os.environ.get("REDUNDANT_TOC_CACHE") or (cache and os.path.join(cache, "redundant_toc"))
    return Path(root) / "validated_urdfs.txt" if root else None


def _validation_key(data: bytes) -> str | None:
    """sha256 of the URDF's bytes with the identity of the installed yourdfpy (its parser
    module's size and modification time: found without importing it, and without the scan of
    every installed distribution that ``importlib.metadata.version`` makes, 30 ms): a URDF is
    validated once per content and yourdfpy."""
    import hashlib
    import importlib.util

    spec = importlib.util.find_spec("yourdfpy")
    if spec is None or not spec.origin:
        return None
    try:
        st = os.stat(Path(spec.origin).with_name("urdf.py"))
    except OSError:
        return None
    return f"{hashlib.sha256(data).hexdigest()} yourdfpy-{st.st_size}-{st.st_mtime_ns}"


def _validated_keys() -> set[str]:
    cache = _cache_file()
    if cache is None:
        return set()
    try:
        return set(cache.read_text(encoding="utf-8").split("\n"))
    except (OSError, UnicodeDecodeError):
        return set()


def _remember_validated(key: str) -> None:
    """Add the key to the cache (atomically); a cache that cannot be written is not used."""
    from ..errors import RedundantTocError
    from ..output import OutputSet

    cache = _cache_file()
    if cache is None:
        return
    keys = sorted((_validated_keys() | {key}) - {""})
    text = "\n".join(keys[-1000:]) + "\n"  # bounded: the newest thousand
    # a set of its own: the cache is no output of the command and never joins the command's
    with contextlib.suppress(OSError, RedundantTocError), OutputSet() as cache_file:
        cache_file.write_text(cache, text)


def _urdfdom_errors(lines: list[str]) -> str:
    """urdfdom's error lines folded into one sentence (its "at line N in file.cpp" dropped)."""
    errors = [line.removeprefix("Error:").strip() for line in lines
              if line.startswith("Error:")]
    return "; ".join(errors)


def _float_attr(element, name: str, where: str, unit: str) -> float:
    text = element.get(name)
    shown = f"<{element.tag} {name}={text!r}>" if text is not None else f"<{element.tag}>"
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise UrdfError(f"{where}: {shown} is not a number; give one in {unit}") from None
    if not np.isfinite(value):
        raise UrdfError(f"{where}: {shown} is not finite; give a finite number in {unit}")
    return value


def check_link_inertias(path: Path) -> None:
    r"""Refuse link inertias no rigid body can have, naming the link.

    Each ``<inertial>`` needs a finite mass >= 0 kg and a finite rotational inertia about its
    centre of mass whose principal moments I1 <= I2 <= I3 are >= 0 and satisfy the triangle
    inequality I1 + I2 >= I3 (both within ``INERTIA_RTOL`` of the trace: a thin rod, (0, I, I),
    is on both bounds). urdfdom does not check these, and turns a ``nan`` mass into a massless
    link.

    Raises:
        UrdfError: naming the link, the value and what to change.
    """
    from xml.etree import ElementTree

    _check_link_inertias(ElementTree.parse(str(path)).getroot(), f"URDF {path}")


def _check_link_inertias(root, source: str) -> None:
    """:func:`check_link_inertias` of a parsed URDF; ``source`` starts the messages."""
    for link in root.iter("link"):
        name = link.get("name", "?")
        inertial = link.find("inertial")
        if inertial is None:
            continue
        where = f"{source}: link {name!r}"
        mass_el = inertial.find("mass")
        if mass_el is None:
            raise UrdfError(f"{where} has an <inertial> without <mass>; add <mass value=...> (kg)")
        mass = _float_attr(mass_el, "value", where, "kg")
        if mass < 0.0:
            raise UrdfError(f"{where} has a negative mass ({mass:g} kg); a mass must be >= 0 kg")
        tensor_el = inertial.find("inertia")
        if tensor_el is None:
            continue  # urdfdom reads a missing tensor as zero: a point mass
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ixx, ixy, ixz, iyy, iyz, izz = (
            _float_attr(tensor_el, k, where, "kg*m^2") for k in keys)
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        moments = np.linalg.eigvalsh(tensor)  # ascending
        slack = INERTIA_RTOL * max(float(np.abs(moments).sum()), 1e-300)
        shown = ", ".join(f"{m:.6g}" for m in moments)
        if moments[0] < -slack:
            raise UrdfError(
                f"{where}: its inertia tensor has a negative principal moment (principal "
                f"moments {shown} kg*m^2); a rigid body's are all >= 0: fix ixx ... izz"
            )
        if moments[0] + moments[1] < moments[2] - slack:
            raise UrdfError(
                f"{where}: its inertia tensor breaks the triangle inequality (principal "
                f"moments {shown} kg*m^2: {moments[0]:.6g} + {moments[1]:.6g} < "
                f"{moments[2]:.6g}), which no rigid body does; fix ixx ... izz"
            )


def _joint_children(xml: str) -> dict[str, str]:
    """The child link of every URDF joint, by joint name."""
    from xml.etree import ElementTree

    root = ElementTree.fromstring(xml)
    out = {}
    for joint in root.iter("joint"):
        child = joint.find("child")
        if child is not None:
            out[joint.get("name", "?")] = child.get("link", "?")
    return out


def _index(rows: list[int]):
    """``rows`` as a slice when they are consecutive (indexing by a slice is a view), else as an
    index array."""
    if rows and rows == list(range(rows[0], rows[-1] + 1)):
        return slice(rows[0], rows[-1] + 1)
    return np.array(rows, dtype=int)


class RobotModel:
    """A fixed-base serial arm loaded from a URDF (or a Pinocchio model), with its task-space
    kinematics.

    Args:
        urdf: where the arm comes from (:func:`~redundant_toc.model.sources.load_source`): a
            shipped model name (``"three_link_planar"``), a robot of example-robot-data by its
            loader name or file stem (``"example-robot-data:ur5"``, the ``robots`` extra), a
            path to a URDF file or to a xacro file (``.xacro``, the ``robots`` extra), URDF
            text (a string starting with ``<``), a ``pin.Model`` or a
            ``pinocchio.RobotWrapper``.
        tip_frame: name of the end-effector frame (a link or joint of the URDF).
        task_axes: world axes (0 = x, 1 = y, 2 = z) that a position task constrains (default
            (0, 1) when ``task`` is not given either).
        task: "position" (x, y, z), "pose" (x, y, z and the orientation) or axis letters
            ("xy"); see :func:`task_from_spec`.
        locked_joints: names of joints held fixed at their neutral value (0, clipped into the
            joint's range), e.g. a gripper's fingers; or a mapping name -> value (rad or m).
        link_radii: the radius (m) of the capsule about each link's segment that obstacle
            clearance is measured from: None (0, the segments themselves), numbers (one per
            link of the chain), or "collision" (the capsules enclosing the URDF's collision
            geometry, :func:`~redundant_toc.model.collision.collision_capsule_radii`).
        package_dirs: folders holding the packages that ``package://`` URIs name (or the
            packages themselves), searched after the URDF's own folder and package and before
            ``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH`` (:func:`~redundant_toc.resources.
            find_package`).
        xacro_args: a xacro file's arguments, name -> value.
        visual_model, collision_model: the geometry models (``pin.GeometryModel``) of a ``pin.Model`` (a
            RobotWrapper's are taken from it).

    Attributes:
        source: what the arm was made from, as messages name it (``"URDF arm.urdf"``,
            ``"xacro arm.urdf.xacro"``, ``"URDF string"``, ``"pin.Model 'arm'"``).
        urdf_path: the URDF file, or None when the arm is not one (a string, a xacro, a model).
        urdf_xml: the URDF text, or None for a ``pin.Model``.
        package_dirs: every folder that ``package://`` URIs resolve against
            (:func:`~redundant_toc.resources.package_dirs`).
        given_package_dirs: the ``package_dirs`` argument, as paths.
        visual_model, collision_model: the geometry models given with a ``pin.Model``, or None.
        full_model: the model of every URDF joint.   model: the arm (``full_model`` with the
            locked joints fixed).   locked_joints: {name: value held}.
        task: "position" or "pose".   task_axes: the position axes.
        link_radii: (n,) capsule radii of the links, m, or None (0).

    Raises:
        UrdfError: the URDF is missing, malformed, a xacro that does not expand, has no
            ``tip_frame``, has joints that are
            not single-degree-of-freedom (revolute/prismatic) ones once the locked joints are
            fixed, names an unknown locked joint, or describes an arm no physical one can be
            (:meth:`check_physical`); an unknown task.
    """

    def __init__(
        self,
        urdf: str | Path | pin.Model | RobotWrapper = "three_link_planar",
        tip_frame: str = "tip",
        task_axes: Sequence[int] | None = None,
        *,
        task: str | None = None,
        locked_joints: Sequence[str] | dict = (),
        link_radii: str | Sequence[float] | None = None,
        package_dirs: Sequence[str | Path] = (),
        xacro_args: Mapping[str, object] | None = None,
        visual_model: pin.GeometryModel | None = None,
        collision_model: pin.GeometryModel | None = None,
    ) -> None:
        from .sources import load_source

        source = load_source(urdf, package_dirs_given=package_dirs, xacro_args=xacro_args,
                             visual_model=visual_model, collision_model=collision_model)
        self.source = source.where
        self.urdf_path = source.urdf_path
        self.urdf_xml = source.urdf_xml
        self.package_dirs = list(source.package_dirs)
        self.given_package_dirs = tuple(expand_user(d) for d in package_dirs)
        self.visual_model = source.visual_model
        self.collision_model = source.collision_model
        self.full_model = source.model
        self.model, self.locked_joints = self._reduce(locked_joints)
        if self.model.nq != self.model.nv:
            raise UrdfError(
                f"{self.source}: only revolute/prismatic joints are supported "
                f"(nq={self.model.nq}, nv={self.model.nv}); lock the others (robot.locked_joints)"
            )
        if self.model.nq == 0:
            raise UrdfError(f"{self.source} has no actuated joints")
        if not self.model.existFrame(tip_frame):
            names = [f.name for f in self.model.frames]
            raise UrdfError(
                f"{self.source} has no frame {tip_frame!r}; frames are {', '.join(names)}"
            )
        self.task, axes = task_from_spec(task, task_axes)
        self.data = self.model.createData()
        self.tip_frame = tip_frame
        self.tip_id = self.model.getFrameId(tip_frame)
        self.task_axes = axes
        self._rows = list(axes) + ([3, 4, 5] if self.task == "pose" else [])
        # slices where the rows are contiguous (x, y, z; the pose): no copy by fancy indexing
        self._row_index = _index(self._rows)
        self._axis_index = _index(list(axes))
        self._upper = np.triu(np.ones((self.model.nv, self.model.nv), dtype=bool))
        self.joints = JointInfo(
            names=tuple(self.model.names[1:]),
            lower_rad=np.array(self.model.lowerPositionLimit, dtype=float),
            upper_rad=np.array(self.model.upperPositionLimit, dtype=float),
            effort_nm=np.array(self.model.effortLimit, dtype=float),
            velocity_rad_s=np.array(self.model.velocityLimit, dtype=float),
        )
        self.check_physical()
        self.link_radii = self._link_radii(link_radii)

    def _link_radii(self, given) -> np.ndarray | None:
        """The capsule radius of every link for obstacle clearance (None: 0, the segments).

        Raises:
            UrdfError: not "collision", None or finite numbers >= 0; the collision geometry
                cannot be bounded.
        """
        if given is None:
            return None
        if isinstance(given, str):
            if given != "collision":
                raise UrdfError(
                    f"link_radii must be \"collision\" (capsules enclosing each link's collision "
                    f"geometry) or numbers (m, one per link); got {given!r}"
                )
            from .collision import collision_capsule_radii

            return collision_capsule_radii(self)
        radii = np.asarray(given, dtype=float).ravel()
        if not np.all(np.isfinite(radii)) or np.any(radii < 0.0):
            raise UrdfError(f"link_radii must be finite numbers >= 0 m; got {list(given)!r}")
        return radii

    def _reduce(self, locked) -> tuple[pin.Model, dict[str, float]]:
        """The model with the ``locked`` joints fixed, and the values they are held at.

        Raises:
            UrdfError: an unknown joint name, a joint named twice, a value outside its range,
                or a joint that is not single-degree-of-freedom with a mapping value.
        """
        full = self.full_model
        if isinstance(locked, str):
            locked = [locked]
        given = dict(locked) if isinstance(locked, dict) else {name: None for name in locked}
        if not isinstance(locked, dict) and len(given) != len(list(locked)):
            raise UrdfError(f"locked_joints names a joint twice: {list(locked)}")
        if not given:
            return full, {}
        movable = list(full.names[1:])
        q_ref = np.array(pin.neutral(full), dtype=float)
        ids, held = [], {}
        for name, value in given.items():
            if not isinstance(name, str) or not full.existJointName(name) or name == "universe":
                raise UrdfError(
                    f"{self.source} has no joint {name!r} to lock; its joints are "
                    f"{', '.join(movable)}"
                )
            j = full.getJointId(name)
            i, nq = full.joints[j].idx_q, full.joints[j].nq
            lo, hi = full.lowerPositionLimit[i:i + nq], full.upperPositionLimit[i:i + nq]
            if value is None:
                if nq == 1:
                    q_ref[i] = float(np.clip(q_ref[i], lo[0], hi[0]))
            else:
                v = float(value)
                if nq != 1 or not np.isfinite(v) or not lo[0] <= v <= hi[0]:
                    raise UrdfError(
                        f"locked joint {name!r} cannot be held at {value!r}: give a value in its "
                        f"range [{lo[0]:.6g}, {hi[0]:.6g}] (a single-degree-of-freedom joint)"
                    )
                q_ref[i] = v
            ids.append(j)
            held[name] = float(q_ref[i]) if nq == 1 else float("nan")
        try:
            reduced = pin.buildReducedModel(full, sorted(ids), q_ref)
        except Exception as exc:  # Pinocchio refuses, e.g., every joint locked
            raise UrdfError(f"{self.source}: cannot lock {list(given)}: {exc}") from None
        return reduced, held

    def _children(self) -> dict[str, str]:
        """The child link of every joint, by joint name: the URDF's, or for a ``pin.Model`` the
        first body frame of each joint."""
        if self.urdf_xml is not None:
            return _joint_children(self.urdf_xml)
        out: dict[str, str] = {}
        for frame in self.full_model.frames:
            if frame.type == pin.FrameType.BODY and frame.parentJoint > 0:
                out.setdefault(self.full_model.names[frame.parentJoint], frame.name)
        return out

    def check_physical(self) -> None:
        r"""Refuse an arm whose dynamics no physical arm has, naming the link.

        Every body a joint moves (its child link with the links fixed to it) needs a mass
        > 0 kg, and M(q) must be positive definite (smallest eigenvalue above
        ``MASS_MATRIX_RTOL`` times the largest) at the middle of the joint ranges and at
        ``MASS_MATRIX_DRAWS`` seeded configurations inside them (ranges clipped to +/-pi rad
        or +/-1 m where they are unbounded). Link tensors are checked by
        :func:`check_link_inertias` before Pinocchio reads the file.

        Raises:
            UrdfError: a massless moving body, or M(q) not positive definite somewhere.
        """
        children = self._children()
        for j in range(1, self.model.njoints):
            mass = float(self.model.inertias[j].mass)
            joint = self.model.names[j]
            if not mass > 0.0:
                link = children.get(joint, "?")
                raise UrdfError(
                    f"{self.source}: link {link!r}, moved by {joint}, has no mass "
                    f"({mass:g} kg with the links fixed to it); every link a joint moves needs "
                    f"a mass > 0 kg: give it an <inertial> with a positive <mass>"
                )
        for q in self._inertia_check_configurations():
            self.check_mass_matrix(q)

    def _inertia_check_configurations(self) -> list[np.ndarray]:
        lower, upper = self.joints.lower_rad, self.joints.upper_rad
        bound = np.array([np.pi if self.model.joints[j].shortname().startswith("JointModelR")
                          else 1.0 for j in range(1, self.model.njoints)])
        lo = np.where(np.isfinite(lower), lower, -bound)
        hi = np.where(np.isfinite(upper), upper, bound)
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
        rng = np.random.default_rng(0)
        return [0.5 * (lo + hi)] + [rng.uniform(lo, hi) for _ in range(MASS_MATRIX_DRAWS)]

    def check_mass_matrix(self, q: np.ndarray) -> None:
        """Refuse an M(q) (kg*m^2) that is not positive definite at q (n,), rad.

        Raises:
            UrdfError: naming q, the smallest eigenvalue and the joint (and its child link)
                that dominates the eigenvector.
        """
        q = np.asarray(q, dtype=float)
        M = self.mass_matrix(q)
        if not np.all(np.isfinite(M)):
            raise UrdfError(f"{self.source}: M(q) is not finite at q = {fmt_q(q)}",
                            q_rad=q)
        values, vectors = np.linalg.eigh(M)
        if values[0] > MASS_MATRIX_RTOL * max(values[-1], 0.0):
            return
        k = int(np.argmax(np.abs(vectors[:, 0])))
        joint = self.joints.names[k]
        link = self._children().get(joint, "?")
        raise UrdfError(
            f"{self.source}: the joint-space inertia M(q) is not positive definite at "
            f"q = {fmt_q(q)} (eigenvalues {values[0]:.3g} ... {values[-1]:.3g} kg*m^2; the "
            f"weakest direction is mostly {joint}): a joint motion that moves no mass or inertia "
            f"makes the dynamics singular; check the <inertial> of {link!r} and of the links "
            f"beyond it", q_rad=q, joint=joint,
        )

    # ----------------------------------------------------------------- sizes and geometry
    @property
    def nq(self) -> int:
        """Number of joints n."""
        return self.model.nq

    @property
    def task_dim(self) -> int:
        """Number of task rows m: the position axes, and three orientation rows for a pose."""
        return len(self._rows)

    @property
    def position_dim(self) -> int:
        """Number of position coordinates of the task (``len(task_axes)``)."""
        return len(self.task_axes)

    @property
    def cache_key(self) -> tuple:
        """What identifies this arm and task (URDF file and its mtime, tip, task, locked joints,
        and the joint limits when a limits file overrode them)."""
        if self.urdf_path is not None:
            made_from: tuple = (str(self.urdf_path), self.urdf_path.stat().st_mtime_ns)
        elif self.urdf_xml is not None:
            import hashlib

            made_from = (self.source, hashlib.sha256(self.urdf_xml.encode()).hexdigest())
        else:  # a pin.Model: this very object (a copy made at loading, never modified)
            made_from = (self.source, id(self.full_model))
        return (*made_from, self.tip_frame,
                self.task, tuple(self.task_axes), tuple(sorted(self.locked_joints.items())),
                getattr(self, "limits_key", ()))

    #: the joint-limits file's table when one overrode the URDF's limits (see with_joint_limits)
    joint_limits_table = None
    #: the limits file and its values, set by with_joint_limits only (part of cache_key)
    limits_key: tuple[str, tuple[float, ...]]

    def with_joint_limits(self, joints: JointInfo, source: str, table=None) -> RobotModel:
        """This arm with other joint ranges, effort and velocity limits (a limits file's, where
        it gives them; the URDF's elsewhere): a shallow copy sharing the Pinocchio model.

        Args:
            joints: the joint information to use, same names in the same order.
            source: where it comes from (for the cache key and messages).
            table: the limits file's table (kept as ``joint_limits_table``), or None.

        Raises:
            UrdfError: the names differ, or a range is empty.
        """
        if tuple(joints.names) != tuple(self.joints.names):
            raise UrdfError(f"{source}: the joint limits are for joints {joints.names}, not "
                            f"{self.joints.names}")
        bad = np.flatnonzero(~(joints.lower_rad < joints.upper_rad))
        if bad.size:
            j = int(bad[0])
            raise UrdfError(f"{source}: {joints.names[j]} would have the empty range "
                            f"[{joints.lower_rad[j]:.6g}, {joints.upper_rad[j]:.6g}] rad",
                            joint=joints.names[j])
        other = copy.copy(self)
        other.joints = joints
        other.joint_limits_table = table
        other.limits_key = (source, tuple(np.concatenate(
            (joints.lower_rad, joints.upper_rad, joints.effort_nm, joints.velocity_rad_s))))
        return other

    @property
    def name(self) -> str:
        """The URDF's robot name."""
        return self.model.name

    def base_position(self) -> np.ndarray:
        """Task coordinates (m,) of the first joint's origin, in m."""
        oMj = self.model.jointPlacements[1]
        return np.array(oMj.translation)[list(self.task_axes)]

    def reach_radius(self) -> float:
        r"""Upper bound of the tip's distance from the first joint's origin, in m.

        The sum of the offsets between consecutive joints along the chain to the tip frame, of
        the tip frame's offset from its joint, and of the largest travel max(|lower|, |upper|)
        of every prismatic joint on the chain (a joint moves after its placement, so its travel
        adds to the chain; inf for an unbounded one). For a planar arm of revolute joints with
        axes normal to the plane it is exactly the stretched-out reach.
        """
        frame = self.model.frames[self.tip_id]
        total = float(np.linalg.norm(frame.placement.translation))
        joint = frame.parentJoint
        while joint > 0:
            if not self.model.joints[joint].shortname().startswith("JointModelR"):
                i = self.model.joints[joint].idx_q
                total += max(abs(float(self.joints.lower_rad[i])),
                             abs(float(self.joints.upper_rad[i])))
            if self.model.parents[joint] > 0:
                total += float(np.linalg.norm(self.model.jointPlacements[joint].translation))
            joint = self.model.parents[joint]
        return total

    # ----------------------------------------------------------------- kinematics
    def fk(self, q: np.ndarray) -> np.ndarray:
        """Task position (m,) of the tip frame in m at joint angles q (n,)."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        oMf = pin.updateFramePlacement(self.model, self.data, self.tip_id)  # the tip's frame only
        return oMf.translation[self._axis_index].copy()

    def fk_many(self, q: np.ndarray) -> np.ndarray:
        """Task positions (N, m) in m for joint angles q (N, n)."""
        q = np.atleast_2d(q)
        return np.array([self.fk(qi) for qi in q])

    def tip_rotation(self, q: np.ndarray) -> np.ndarray:
        """World rotation matrix (3, 3) of the tip frame at joint angles q (n,)."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        pin.updateFramePlacement(self.model, self.data, self.tip_id)
        return np.array(self.data.oMf[self.tip_id].rotation)

    def task_error(self, task_path, s: float, q: np.ndarray,
                   fk: np.ndarray | None = None) -> np.ndarray:
        r"""Task error e (m,) of the tip at q (n,) against the path at s: r(s) - fk(q) in m, and
        for a pose task the orientation error log3(R_d(s) R(q)^T) in rad (world axes).

        Args:
            task_path: the task path (a pose path, with ``rotation(s)``, for a pose task).
            s: path parameter, m.   q: joint angles, rad.
            fk: fk(q) when already computed.
        """
        fk = self.fk(q) if fk is None else fk
        e = task_path.position(s) - fk
        if self.task != "pose":
            return e
        R = self.tip_rotation(q)
        return np.concatenate((e, pin.log3(task_path.rotation(s) @ R.T)))

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        r"""Task Jacobian (m, n): the position rows in m/rad (dr = J dq), then for a pose task the
        angular rows (world axes, rad/rad); LOCAL_WORLD_ALIGNED."""
        q = np.asarray(q, dtype=float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, self.tip_id)  # the tip only: 3x faster
        J = pin.getFrameJacobian(self.model, self.data, self.tip_id, _FRAME)
        return J[self._row_index]

    def kinematics(
        self, q: np.ndarray, dq: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        r"""Tip position, Jacobian and (optionally) the Jacobian's derivative along dq.

        Args:
            q: (n,) joint angles in rad.
            dq: (n,) direction in joint space; with dq = q'(s) the derivative is dJ/ds, with
                dq = qd it is dJ/dt.

        Returns:
            r (position axes,) in m, J (m, n) (the rows of :meth:`jacobian`), and dJ (m, n) =
            sum_k dJ/dq_k dq_k, or None.
        """
        q = np.asarray(q, dtype=float)
        if dq is None:
            pin.computeJointJacobians(self.model, self.data, q)
        else:
            pin.computeJointJacobiansTimeVariation(
                self.model, self.data, q, np.asarray(dq, dtype=float)
            )
        oMf = pin.updateFramePlacement(self.model, self.data, self.tip_id)  # the tip only
        rows = self._row_index
        r = oMf.translation[self._axis_index].copy()
        J = pin.getFrameJacobian(self.model, self.data, self.tip_id, _FRAME)[rows]
        dJ = None
        if dq is not None:
            dJ = pin.getFrameJacobianTimeVariation(self.model, self.data, self.tip_id, _FRAME)
            dJ = dJ[rows]
        return r, J, dJ

    def joint_positions(self, q: np.ndarray) -> np.ndarray:
        """World positions (n + 1, 3) in m of every joint origin and then the tip frame."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        pts = [np.array(self.data.oMi[j].translation) for j in range(1, self.model.njoints)]
        pts.append(np.array(self.data.oMf[self.tip_id].translation))
        return np.array(pts)

    # ----------------------------------------------------------------- dynamics
    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        r"""Inverse dynamics tau = M(q) qdd + C(q, qd) qd + g(q), (n,) in N*m."""
        return np.array(
            pin.rnea(
                self.model,
                self.data,
                np.asarray(q, dtype=float),
                np.asarray(qd, dtype=float),
                np.asarray(qdd, dtype=float),
            )
        )

    @property
    def rnea_direct(self):
        """Pinocchio's ``rnea(model, data, q, qd, qdd)`` bound to this arm, without conversions:
        what a toppra user passes to ``JointTorqueConstraint`` (arrays (n,) in, (n,) out)."""
        return functools.partial(pin.rnea, self.model, self.data)

    def rnea_many(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Inverse dynamics over N samples: arrays (N, n) in, (N, n) N*m out."""
        q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
        model, data = self.model, self.data
        return np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd)])

    def torque_rate_many(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                         qddd: np.ndarray) -> np.ndarray:
        r"""d tau / dt along a motion, (N, n) in N*m/s, from Pinocchio's RNEA derivatives:
        dtau/dt = (dtau/dq) qd + (dtau/dv) qdd + M(q) qddd, at N samples of (N, n) arrays
        (rad, rad/s, rad/s^2, rad/s^3)."""
        q, qd, qdd, qddd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd, qddd))
        model, data = self.model, self.data
        out = np.empty_like(q)
        upper = self._upper
        for k in range(q.shape[0]):
            pin.computeRNEADerivatives(model, data, q[k], qd[k], qdd[k])
            M = data.M
            out[k] = data.dtau_dq @ qd[k] + data.dtau_dv @ qdd[k] + np.where(upper, M, M.T) @ qddd[k]
        return out

    def coefficient_rates(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                          dddq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""The derivatives along s of the path coefficients a = M q', b = M q'' + C(q, q') q',
        c = g(q) (:mod:`redundant_toc.dynamics`), exact, from Pinocchio's RNEA derivatives:

        .. math::
            c' = \partial_q \tau(q, 0, 0)\, q',\quad
            a' = \partial_q \tau(q, 0, q')\, q' - c' + M q'',\quad
            b' = \partial_q \tau(q, q', q'')\, q' + \partial_v \tau(q, q', q'')\, q''
                 + M q''' - c'.

        Args:
            q, dq, ddq, dddq: (N, n) q, q', q'', q''' on the grid (rad, rad/[s], ...).

        Returns:
            (a', b', c'), each (N, n).
        """
        q, dq, ddq, dddq = (np.atleast_2d(np.asarray(x, dtype=float))
                            for x in (q, dq, ddq, dddq))
        model, data = self.model, self.data
        da, db, dc = (np.empty_like(q) for _ in range(3))
        zero = np.zeros(q.shape[1])
        upper = self._upper
        for k in range(q.shape[0]):
            dc[k] = pin.computeGeneralizedGravityDerivatives(model, data, q[k]) @ dq[k]
            pin.computeRNEADerivatives(model, data, q[k], zero, dq[k])
            M = np.where(upper, data.M, data.M.T)   # Pinocchio fills the upper triangle
            da[k] = data.dtau_dq @ dq[k] - dc[k] + M @ ddq[k]
            pin.computeRNEADerivatives(model, data, q[k], dq[k], ddq[k])
            db[k] = data.dtau_dq @ dq[k] + data.dtau_dv @ ddq[k] + M @ dddq[k] - dc[k]
        return da, db, dc

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Generalized gravity g(q), (n,) in N*m."""
        return np.array(
            pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float))
        )

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q), (n, n) in kg*m^2 (CRBA, symmetrized)."""
        M = pin.crba(self.model, self.data, np.asarray(q, dtype=float))
        return np.triu(M) + np.triu(M, 1).T

    def aba(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        r"""Forward dynamics qdd = M^{-1}(tau - h(q, qd)), (n,) in rad/s^2 (ABA)."""
        return np.array(
            pin.aba(
                self.model,
                self.data,
                np.asarray(q, dtype=float),
                np.asarray(qd, dtype=float),
                np.asarray(tau, dtype=float),
            )
        )
