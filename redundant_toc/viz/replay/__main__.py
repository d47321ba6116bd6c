"""The live replay's bridge: ``python -m redundant_toc.viz.replay --bridge`` (started by
:class:`~.server.ReplayServer`)."""

from __future__ import annotations

import argparse

from .server import _run_bridge

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="meshcat server bound to 127.0.0.1")
    parser.add_argument("--bridge", action="store_true", required=True)
    parser.add_argument("--port", type=int)
    parser.add_argument("--zmq-port", type=int)
    cli = parser.parse_args()
    _run_bridge(cli.port, cli.zmq_port)
