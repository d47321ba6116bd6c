"""redundant_toc: time-optimal motion of kinematically redundant arms along Cartesian paths.

Pipeline (one module per stage, in the order data flows):
``robot_model`` -> ``task_path`` -> ``redundancy`` (a ``joint_path``) -> ``path_dynamics`` ->
``torque_limits`` / ``phase_plane`` -> ``bobrow`` (time-optimal solver; ``toppra_adapter`` is the
independent check) -> ``trajectory``; ``problem``, ``pipeline`` and ``cli`` at the edge.
"""

from .errors import RedundantTocError

__version__ = "0.1.0"

__all__ = ["RedundantTocError", "__version__"]
