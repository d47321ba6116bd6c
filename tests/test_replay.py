"""The meshcat replay: the standalone HTML in headless Chromium, and the live server on 127.0.0.1.

Chromium is Debian's ``chromium`` package, driven by Playwright for Python (never ``playwright
install``). Both are required: CI installs them, so a missing one fails these tests.
"""

from __future__ import annotations

import io
import re
import socket
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from redundant_toc.cli import main
from redundant_toc.pipeline import solve
from redundant_toc.viz.replay import (
    LOCAL_HOST,
    ReplayOptions,
    ReplayServer,
    export_html,
    free_port,
)

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
ARM_NODES = {"base_link_0", "link1_0", "link1_1", "link2_0", "link2_1", "link3_0", "link3_1",
             "tip_0"}
VISUALS = "viewer.scene_tree.children.meshcat.children.replay.children.robot.children.visuals"


@pytest.fixture(scope="module")
def solution(example_problems):
    return solve(example_problems["example1"], grid_points=300)


@pytest.fixture(scope="module")
def html_file(solution, tmp_path_factory):
    return export_html(solution, tmp_path_factory.mktemp("replay") / "example1.html",
                       ReplayOptions(fps=30.0))


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image  # a meshcat dependency

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _arm_nodes(page) -> dict:
    return page.evaluate(f"""() => {{
        const v = {VISUALS}.children;
        const out = {{}};
        for (const k of Object.keys(v)) {{
            const o = v[k].children['<object>'];
            out[k] = o ? o.object.type : null;
        }}
        return out;
    }}""")


def _seek(page, t: float):
    """Pause the animation at t (s), render, return the tip node's position (m, robot frame)."""
    return page.evaluate(f"""() => {{
        viewer.animator.pause();
        viewer.animator.seek({t});
        viewer.render();
        return {VISUALS}.children['tip_0'].object.position.toArray();
    }}""")


def test_html_plays_offline_in_chromium(browser, html_file, solution, robot):
    text = html_file.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=", text)  # nothing to fetch
    page = browser.new_page(viewport={"width": 800, "height": 600})
    requests, errors = [], []
    page.on("request", lambda r: requests.append(r.url))
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(html_file.as_uri())
    page.wait_for_selector("canvas")
    page.wait_for_function("window.replayReady === true")
    assert not errors
    assert all(u.startswith(("file:", "data:")) for u in requests), requests

    nodes = _arm_nodes(page)
    assert ARM_NODES <= set(nodes) and all(nodes[k] == "Mesh" for k in ARM_NODES), nodes
    traj = solution.trajectory
    actions, duration = page.evaluate(
        "() => [viewer.animator.actions.length, viewer.animator.duration]")
    assert actions == len(ARM_NODES)
    assert duration == pytest.approx(traj.duration_s + ReplayOptions().hold_s, abs=1e-6)

    shots, tips = [], []
    for t in (0.0, traj.duration_s):
        tips.append(_seek(page, t))
        shots.append(_pixels(page.locator("canvas").screenshot()))
    # where the animation puts the tip agrees with Pinocchio's fk (three.js stores float32)
    for tip, q in zip(tips, (traj.path.q_start, traj.path.q_end)):
        np.testing.assert_allclose(tip[:2], robot.fk(q), atol=1e-5)
    for img in shots:
        assert img.std() > 10.0 and len(np.unique(img.reshape(-1, 3), axis=0)) > 100  # not blank
    changed = (np.abs(shots[0] - shots[1]).sum(axis=2) > 30).mean()
    assert changed > 0.01, f"only {changed:.2%} of the pixels changed between t = 0 and t_f"
    page.close()


def _listening_addresses(port: int) -> set[str]:
    """Local addresses of the IPv4/IPv6 sockets listening on ``port`` (from /proc/net)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, hexport = local.split(":")
            if state == "0A" and int(hexport, 16) == port:  # 0A = LISTEN
                found.add(addr)
    return found


def test_live_server_on_localhost(browser, solution):
    port, zmq_port = free_port(), free_port()
    with ReplayServer(port=port, zmq_port=zmq_port) as server:
        assert server.web_url == f"http://{LOCAL_HOST}:{port}/static/"
        assert server.zmq_url == f"tcp://{LOCAL_HOST}:{zmq_port}"
        with urllib.request.urlopen(server.web_url, timeout=10) as reply:
            assert reply.status == 200 and b"MeshCat" in reply.read()
        with urllib.request.urlopen(server.web_url + "main.min.js", timeout=10) as reply:
            assert reply.status == 200
        # bound to 127.0.0.1 only (0100007F), never to every interface
        for p in (port, zmq_port):
            assert _listening_addresses(p) == {"0100007F"}, p
        info = server.show(solution, ReplayOptions(fps=30.0))
        assert info["frames"] > 30
        page = browser.new_page(viewport={"width": 640, "height": 480})
        page.goto(server.web_url)
        page.wait_for_selector("canvas")
        page.wait_for_function(f"() => {{ try {{ return Object.keys({VISUALS}.children).length "
                               f">= {len(ARM_NODES)}; }} catch (e) {{ return false; }} }}",
                               timeout=15000)
        assert ARM_NODES <= set(_arm_nodes(page))
        page.close()
        process = server.process
    assert process.poll() is not None  # stopped
    with pytest.raises(OSError):
        socket.create_connection((LOCAL_HOST, port), timeout=2).close()


def test_replay_command(tmp_path, capsys):
    out = tmp_path / "replay" / "example1.html"
    port = free_port()
    code = main(["replay", str(EXAMPLES / "example1.toml"), "--html", str(out), "--serve",
                 "--port", str(port), "--stop-after", "0.5", "--grid-points", "300",
                 "--fps", "30"])
    assert code == 0, capsys.readouterr().err
    text = out.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    assert not list(out.parent.glob(".*.tmp"))
    printed = capsys.readouterr().out
    assert f"http://{LOCAL_HOST}:{port}/static/" in printed


def test_replay_command_needs_an_output(capsys):
    assert main(["replay", str(EXAMPLES / "example1.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "--serve" in err and "--html" in err


def test_key_frames_and_packing_equal_meshcats_own():
    """The replay's key frames, set at once, are what meshcat's ``set_transform`` in
    ``at_frame`` records (to 1e-15); its packing of the commands is umsgpack's, to the byte."""
    import meshcat
    import meshcat.animation as ma
    import meshcat.geometry as mg
    import umsgpack
    from scipy.spatial.transform import Rotation

    from redundant_toc.viz.replay.page import RecordingWindow, _packb
    from redundant_toc.viz.replay.scene import _animate

    vis = meshcat.Visualizer(window=RecordingWindow())
    T = np.tile(np.eye(4), (60, 1, 1))
    T[:, :3, :3] = Rotation.random(60, random_state=3).as_matrix()
    T[:, :3, 3] = np.random.default_rng(3).random((60, 3))
    keys = [0.5 * k for k in range(60)]
    theirs, ours = ma.Animation(default_framerate=30), ma.Animation(default_framerate=30)
    for frame, placement in zip(keys, T):
        with theirs.at_frame(vis, frame) as f:
            f["replay/link"].set_transform(placement)
    _animate(ours, vis["replay/link"].path, keys, T, 30)
    a, b = theirs.lower()[0], ours.lower()[0]
    assert a["path"] == b["path"] and a["clip"]["fps"] == b["clip"]["fps"]
    for ta, tb in zip(a["clip"]["tracks"], b["clip"]["tracks"]):
        assert ta["name"] == tb["name"] and ta["type"] == tb["type"]
        np.testing.assert_allclose([k["value"] for k in ta["keys"]],
                                   [k["value"] for k in tb["keys"]], atol=1e-15)
        assert [k["time"] for k in ta["keys"]] == [k["time"] for k in tb["keys"]]
    mesh = mg.TriangularMeshGeometry(np.random.default_rng(4).random((12, 3)),
                                     np.arange(12).reshape(4, 3))
    for command in (meshcat.commands.SetAnimation(theirs),
                    meshcat.commands.SetObject(mesh, path=vis["replay/link"].path)):
        assert _packb(command.lower()) == umsgpack.packb(command.lower())
