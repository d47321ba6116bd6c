"""The replay's options and the pieces every part of it shares: the live server's address and
timeouts, meshcat imported on demand, and the path of meshcat's own viewer script.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ...errors import RedundantTocError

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
