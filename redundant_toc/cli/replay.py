"""``replay``: the meshcat replay, live on 127.0.0.1 or written as a standalone page."""

from __future__ import annotations

import math

from ..errors import OptionError, RedundantTocError
from .outputs import _file_options, _outputs, _positive, _solve_for
from .text import _text, one_line


def _cmd_replay(args) -> int:
    import time

    from ..viz.replay import ReplayOptions, ReplayServer, export_replay

    if not (args.serve or args.html):
        raise OptionError("replay needs --serve (live viewer) or --html FILE (or both)")
    _positive("--fps", args.fps, " fps", maximum=1000.0)
    stop = args.stop_after
    if stop is not None and not (math.isfinite(stop) and stop >= 0.0):
        raise OptionError(f"--stop-after must be a finite number of seconds >= 0; got {stop}")
    if args.port is not None and not 1 <= args.port <= 65535:
        raise OptionError(f"--port must be in [1, 65535]; got {args.port}")
    def check(inputs, problem):
        files = _file_options(args, inputs, [("html", "--html", False)])
        # the model's meshes and textures are checked before the solve, not after it
        from ..resources import XACRO_SUFFIX, resolve_urdf
        from ..viz.replay import visual_assets

        if problem is not None and not problem.urdf.endswith(XACRO_SUFFIX):  # once it is read
            visual_assets(resolve_urdf(problem.urdf, problem.folder), args.foreign_assets,
                          problem.package_dirs)
        return files

    solution, out = _solve_for(args, check)
    options = ReplayOptions(fps=args.fps, foreign_assets=args.foreign_assets)
    name = _text(solution.parts.problem.name)
    if out["html"] is not None:
        with _outputs(out):
            path, info = export_replay(solution, out["html"].path, options)
        print(f"{name}: wrote {_text(args.html)} (standalone, {info['html_bytes'] / 1e6:.1f} MB, "
              f"plays offline: open {_text(path.as_uri())}){one_line(out['html'].note())}")
        if info["note"]:  # the frame rate lowered to the cap, meshes drawn as primitives
            print(f"  note: {one_line(info['note'])}")
    if args.serve:
        with ReplayServer(port=args.port) as server:
            info = server.show(solution, options)
            print(f"{name}: meshcat viewer at {server.web_url} (127.0.0.1 only; "
                  f"{info['frames']} frames at {info.get('fps', options.fps):g} fps, looping)")
            try:  # from the line on: a Ctrl-C right after it is read is the normal stop
                print("  press Ctrl-C to stop" if args.stop_after is None
                      else f"  stopping after {args.stop_after:g} s", flush=True)
                deadline = None if args.stop_after is None else time.monotonic() + args.stop_after
                while deadline is None or time.monotonic() < deadline:
                    if server.process.poll() is not None:
                        raise RedundantTocError("the meshcat server exited unexpectedly")
                    time.sleep(0.2)
            except KeyboardInterrupt:
                pass
        print("  viewer stopped")
    return 0
