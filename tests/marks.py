"""Marks for the tests of the optional extras, in one place.

The Panda tests need example-robot-data (the ``robots`` extra). The ``test`` extra installs it,
so the README's test line (which ``.ci/run`` runs) has it: a missing package is an install
failure, and the tests fail with the install hint instead of being skipped.
"""

from __future__ import annotations

from importlib import metadata

import pytest


def installed(distribution: str) -> bool:
    try:
        metadata.distribution(distribution)
    except metadata.PackageNotFoundError:
        return False
    return True


#: tests on the robots of example-robot-data (the Panda)
robot_data = pytest.mark.robot_data  # conftest fails these when the package is missing


#: Debian's headless Chromium, which the browser tests drive through Playwright (never a
#: browser that Playwright downloads)
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox", "--headless", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run", "--disable-quic",
]


def default_signals() -> None:
    """``preexec_fn`` of a process a test signals: SIGINT and SIGHUP back to their default
    dispositions. A test run started in the background (``cmd &``) or under ``nohup`` ignores
    them, and ignored signals stay ignored across exec: the process would never see the signal
    the test sends it."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
