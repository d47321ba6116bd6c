"""Skip marks for the optional extras, in one place.

The Panda tests need example-robot-data (the ``robots`` extra). The ``test`` extra installs it,
so ``.ci/run`` (the README's test line) runs them and skips none; elsewhere they are skipped with
the install hint when the package is missing.
"""

from __future__ import annotations

from importlib import metadata

import pytest


def _installed(distribution: str) -> bool:
    try:
        metadata.distribution(distribution)
    except metadata.PackageNotFoundError:
        return False
    return True


#: tests on the robots of example-robot-data (the Panda)
robot_data = pytest.mark.skipif(
    not _installed("example-robot-data"),
    reason="example-robot-data is not installed: pip install 'redundant_toc[robots]'",
)
