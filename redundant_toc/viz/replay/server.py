"""The live replay: meshcat's server in a subprocess bound to 127.0.0.1 only, and a visualizer
connected to it (:class:`ReplayServer`); the bridge it runs (``python -m
redundant_toc.viz.replay --bridge``).
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import socket
import subprocess
import time

from ...errors import RedundantTocError
from ...output import signals_held
from ...subprocesses import python_module_command
from .options import LOCAL_HOST, PARENT_CHECK_S, SERVER_TIMEOUT_S, ReplayOptions, _meshcat
from .scene import build_scene


# ------------------------------------------------------------------------------------ live
def free_port(host: str = LOCAL_HOST) -> int:
    """A TCP port that is free on ``host`` right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


class ReplayServer:
    """meshcat's server in a subprocess on 127.0.0.1, and a visualizer connected to it.

    Use as a context manager, or call :meth:`close`.

    Args:
        port: HTTP/WebSocket port on 127.0.0.1 (None: meshcat's search from 7000).
        zmq_port: ZMQ port on 127.0.0.1 (None: meshcat's search from 6000).

    Attributes:
        web_url: where a browser opens the viewer.
        zmq_url: the command channel.
        visualizer: a ``meshcat.Visualizer`` connected to the server.

    Raises:
        RedundantTocError: meshcat is missing or the server does not start.
    """

    def __init__(self, port: int | None = None, zmq_port: int | None = None) -> None:
        meshcat = _meshcat()
        import zmq

        # isolated: a tornado.py or zmq.py in the working folder is never imported
        args = python_module_command("redundant_toc.viz.replay", "--bridge", unbuffered=True)
        if port is not None:
            args += ["--port", str(int(port))]
        if zmq_port is not None:
            args += ["--zmq-port", str(int(zmq_port))]
        self.visualizer = None
        # a SIGTERM between the start and the assignment would leave a server that nothing
        # stops; the child inherits the held signals and lets them through first (_run_bridge)
        with signals_held():
            self.process = subprocess.Popen(
                args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                env=dict(os.environ),
            )
        try:
            self.zmq_url, self.web_url = self._read_urls()
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                self.visualizer = meshcat.Visualizer(zmq_url=self.zmq_url)
            self.visualizer.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(SERVER_TIMEOUT_S * 1e3))
            self.visualizer.window.zmq_socket.setsockopt(zmq.LINGER, 0)
        except BaseException:
            self.close()
            raise

    def _read_urls(self) -> tuple[str, str]:
        deadline = time.monotonic() + SERVER_TIMEOUT_S
        urls: dict[str, str] = {}
        while len(urls) < 2:
            if time.monotonic() > deadline:
                raise RedundantTocError("the meshcat server did not report its URLs in time")
            # both piped (Popen in __init__)
            assert self.process.stdout is not None and self.process.stderr is not None
            line = self.process.stdout.readline().decode("utf-8").strip()
            if not line and self.process.poll() is not None:
                err = self.process.stderr.read().decode("utf-8", "replace").strip()
                last = err.splitlines()[-1] if err else f"exit code {self.process.returncode}"
                raise RedundantTocError(f"the meshcat server did not start: {last}")
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
        return urls["zmq_url"], urls["web_url"]

    def show(self, solution, options: ReplayOptions = ReplayOptions()) -> dict:
        """Draw a solved problem (or a result, trajectory or Motion: :func:`build_scene`) and
        start its animation in the connected browsers."""
        import zmq

        try:
            return build_scene(self.visualizer, solution, options)
        except zmq.error.Again:
            raise RedundantTocError(
                f"the meshcat server at {self.web_url} stopped answering"
            ) from None

    def close(self) -> None:
        """Stop the server subprocess and its process group, and drop the socket.

        The server runs in a session of its own (no Ctrl-C or hangup of the terminal reaches
        it), so this is what stops it: SIGTERM to its process group, SIGKILL after 5 s.
        SIGINT, SIGTERM and SIGHUP are held off meanwhile, so that a second signal cannot
        leave it running. (If this process is killed outright, the server notices that its
        parent is gone and exits within a second.)
        """
        with signals_held():
            if self.visualizer is not None:
                with contextlib.suppress(Exception):
                    self.visualizer.window.zmq_socket.close(linger=0)
            if self.process.poll() is None:
                self._signal_group(signal.SIGTERM)
                try:
                    self.process.wait(timeout=5.0)
                except subprocess.TimeoutExpired:
                    self._signal_group(signal.SIGKILL)
                    self.process.wait()
            for stream in (self.process.stdout, self.process.stderr):
                if stream is not None:
                    stream.close()

    def _signal_group(self, signum: int) -> None:
        """Send ``signum`` to the server's process group (its session; the group id is its pid,
        valid until it is reaped)."""
        try:
            os.killpg(self.process.pid, signum)
        except (ProcessLookupError, PermissionError):
            with contextlib.suppress(OSError):
                self.process.send_signal(signum)

    def __enter__(self) -> ReplayServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _run_bridge(port: int | None, zmq_port: int | None) -> None:
    """Run meshcat's ZMQ/WebSocket bridge with both sockets on 127.0.0.1 (subprocess side)."""
    import functools

    # started with SIGINT, SIGTERM and SIGHUP held (ReplayServer); one sent meanwhile acts now
    signal.pthread_sigmask(signal.SIG_UNBLOCK, (signal.SIGINT, signal.SIGTERM, signal.SIGHUP))

    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            # meshcat calls app.listen(port) without an address, i.e. on every interface
            app.listen = functools.partial(app.listen, address=LOCAL_HOST)
            return app

    from tornado.ioloop import PeriodicCallback

    parent = os.getppid()
    zmq_url = None if zmq_port is None else f"tcp://{LOCAL_HOST}:{zmq_port}"
    bridge = LocalBridge(zmq_url=zmq_url, host=LOCAL_HOST, port=port)

    def orphaned() -> None:  # the process that started it died without stopping it (SIGKILL)
        if os.getppid() != parent:
            bridge.ioloop.stop()

    PeriodicCallback(orphaned, PARENT_CHECK_S * 1e3).start()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    os._exit(0)  # at once: no ZMQ context teardown that could wait on the closed sockets
