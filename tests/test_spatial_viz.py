"""Replay and figures of a spatial arm (issue 11): the Franka Panda of example-robot-data.

* The standalone replay of a Panda motion plays offline in headless Chromium (Debian's
  ``chromium``, driven by Playwright, as in ``test_replay.py``): nothing outside the page is
  requested, every link is its own COLLADA mesh (tens of thousands of vertices, not a
  primitive), the animation puts the links where Pinocchio does, the perspective camera frames
  the arm and the path, and a screenshot differs from one with the arm hidden where the arm is.
* The replay embeds the Panda's own meshes (found through ``package://example-robot-data/...``
  and the package's ``robots/panda_description`` folder) and refuses another robot's meshes of
  the same collection.
* The figures fit a spatial arm (3-D strobe with the x-y and x-z projections, nine joints in
  columns) for a 3-D task path and for a joint path with no task path; a planar joint path,
  which crashed the strobe and the replay, is drawn too.

The Panda needs example-robot-data (the ``robots`` extra, not part of ``test``): without it the
Panda tests are skipped, saying so.
"""

from __future__ import annotations

import base64
import io
import re
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import redundant_toc as rt
from redundant_toc.cli import main
from redundant_toc.errors import UrdfError
from redundant_toc.model.robot import RobotModel
from redundant_toc.resources import models_dir
from redundant_toc.viz.plots import (
    DPI,
    FIGURE_SIZES_IN,
    is_planar,
    motion_of,
    plot_solution,
    strobe_figure,
)
from redundant_toc.viz.replay import (
    MAX_ASSETS_TOTAL_BYTES,
    MAX_REPLAY_FRAMES,
    ReplayOptions,
    ReplayServer,
    export_replay,
    free_port,
    visual_assets,
)

VISUALS = "viewer.scene_tree.children.meshcat.children.replay.children.robot.children.visuals"
#: the Panda's visual geometries (one COLLADA mesh each), as Pinocchio names them
PANDA_NODES = {f"panda_link{k}_0" for k in range(8)} | {
    "panda_hand_0", "panda_leftfinger_0", "panda_rightfinger_0"}
#: fewest vertices of a Panda link mesh in three.js (the fingers have 1872; a meshcat primitive
#: has at most a few hundred)
MIN_MESH_VERTICES = 1500
#: Panda configurations, rad (7 arm joints) and m (2 fingers): "ready", then two reaches
PANDA_WAYPOINTS = np.array([
    [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02, 0.02],
    [0.6, -0.3, 0.2, -1.9, 0.3, 1.8, 0.9, 0.02, 0.02],
    [1.2, 0.2, -0.1, -1.5, -0.2, 2.0, 0.5, 0.02, 0.02],
])
#: a 3-D line from the ready pose's tool point: 0.3 m towards +y and down
LINE_DIRECTION, LINE_LENGTH_M = (0.0, 0.6, -0.8), 0.3


def _panda_urdf() -> Path | None:
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    path = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots/"
                                 "panda_description/urdf/panda.urdf"))
    return path if path.is_file() else None


PANDA_URDF = _panda_urdf()
needs_panda = pytest.mark.robot_data  # fails (never skips) without example-robot-data


@pytest.fixture(scope="module")
def panda():
    if PANDA_URDF is None:
        pytest.fail("example-robot-data is not installed: pip install -e '.[test]'")
    return RobotModel(PANDA_URDF, tip_frame="panda_hand_tcp", task_axes=(0, 1, 2))


def _constraints(robot):
    return [rt.ConstantTorqueLimits(robot.joints.effort_nm),
            rt.JointVelocityLimits.from_robot(robot)]


@pytest.fixture(scope="module")
def joint_result(panda):
    """A time-optimal motion along a spline through three Panda configurations (no task path)."""
    return rt.time_optimal(panda, rt.WaypointJointPath(PANDA_WAYPOINTS), _constraints(panda),
                           grid_points=200)


@pytest.fixture(scope="module")
def line_motion(panda):
    """A time-optimal motion of the Panda's tool point along a 3-D line, as a Motion."""
    q0 = PANDA_WAYPOINTS[0]
    line = rt.LinePath(panda.fk(q0), LINE_DIRECTION, LINE_LENGTH_M)
    result = rt.time_optimal(panda, rt.resolve(panda, line, q0), _constraints(panda),
                             grid_points=200)
    return motion_of(result, task_path=line, name="Panda line")


@pytest.fixture(scope="module")
def panda_replay(line_motion, tmp_path_factory):
    return export_replay(line_motion, tmp_path_factory.mktemp("panda") / "panda.html",
                         ReplayOptions(fps=30.0))


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image  # a meshcat dependency

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _meshes(page) -> dict:
    """Per visual node: the type of its object, its meshes and their vertices in three.js."""
    return page.evaluate(f"""() => {{
        const v = {VISUALS}.children, out = {{}};
        for (const k of Object.keys(v)) {{
            const o = v[k].children['<object>'];
            let meshes = 0, vertices = 0;
            if (o) o.object.traverse(c => {{
                if (c.isMesh) {{ meshes++; vertices += c.geometry.attributes.position.count; }}
            }});
            out[k] = [o ? o.object.type : null, meshes, vertices];
        }}
        return out;
    }}""")


def _geometry_placements(robot, q) -> dict[str, np.ndarray]:
    """Pinocchio's world position (3,) in m of every visual geometry at q."""
    assets = visual_assets(robot.urdf_path)
    model = pin.buildGeomFromUrdfString(robot.model, assets.urdf_xml, pin.GeometryType.VISUAL)
    data, gdata = robot.model.createData(), pin.GeometryData(model)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, model, gdata)
    return {g.name: np.array(gdata.oMg[k].translation)
            for k, g in enumerate(model.geometryObjects)}


def _embedded(page: str) -> bytes:
    """The page's text and the msgpack scene commands inside it (base64)."""
    out = [page.encode("utf-8")]
    for blob in re.findall(r'"([A-Za-z0-9+/]{16,}={0,2})"', page):
        try:
            out.append(base64.b64decode(blob, validate=True))
        except ValueError:
            continue
    return b"\n".join(out)


# ------------------------------------------------------------------------------ assets
@needs_panda
def test_panda_meshes_are_its_own():
    """The ten COLLADA meshes under robots/panda_description, no texture, all accepted."""
    assets = visual_assets(PANDA_URDF)
    own = PANDA_URDF.resolve().parent.parent  # robots/panda_description
    assert len(assets.files) == 10 and not assets.replaced
    assert all(f.suffix == ".dae" and f.is_relative_to(own / "meshes" / "visual")
               for f in assets.files)
    assert assets.total_bytes == sum(f.stat().st_size for f in assets.files)
    assert 5 * 2**20 < assets.total_bytes < MAX_ASSETS_TOTAL_BYTES  # 10.0 MiB
    assert "package://" not in assets.urdf_xml and "<collision" not in assets.urdf_xml


def _stl(marker: bytes) -> bytes:
    return (b"solid " + marker + b"\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n"
            b"  vertex 0.1 0 0\n  vertex 0 0.1 0\n endloop\nendfacet\nendsolid\n")


def test_a_robot_collection_counts_only_the_robots_own_folder(tmp_path):
    """In a package that gathers robots under robots/ (as example-robot-data), a URDF reads
    the meshes of its own robot folder, by package:// or by path, and not another robot's."""
    package = tmp_path / "share" / "robot-data"
    (package / "robots").mkdir(parents=True)
    (package / "package.xml").write_text("<package><name>robot-data</name></package>")
    mine = package / "robots" / "arm_description"
    other = package / "robots" / "other_description" / "meshes"
    (mine / "urdf").mkdir(parents=True)
    (mine / "meshes").mkdir()
    other.mkdir(parents=True)
    (mine / "meshes" / "base.stl").write_bytes(_stl(b"own"))
    (other / "base.stl").write_bytes(_stl(b"foreign"))
    reference = (models_dir() / "three_link_planar.urdf").read_text()
    cylinder = '<cylinder radius="0.06" length="0.06"/>'
    assert cylinder in reference

    def arm(ref: str) -> Path:
        path = mine / "urdf" / "arm.urdf"
        path.write_text(reference.replace(cylinder, f'<mesh filename="{ref}"/>'))
        return path

    for ref in ("package://robot-data/robots/arm_description/meshes/base.stl",
                "../meshes/base.stl"):
        assert visual_assets(arm(ref)).files == ((mine / "meshes" / "base.stl").resolve(),)
    for ref in ("package://robot-data/robots/other_description/meshes/base.stl",
                "../../other_description/meshes/base.stl"):
        with pytest.raises(UrdfError, match=r"link 'base_link' visual mesh .* is not drawn: it "
                                            r"is .*other_description/meshes/base\.stl, outside "
                                            r"the model's folder"):
            visual_assets(arm(ref))


# ------------------------------------------------------------------------------ replay
@needs_panda
def test_panda_replay_embeds_its_meshes_within_the_caps(panda_replay, line_motion):
    path, info = panda_replay
    text = path.read_text(encoding="utf-8")
    assert info["html_bytes"] == path.stat().st_size
    # the ten meshes, base64 in msgpack (4/3), and meshcat's viewer: about 15 MB
    assert info["assets_bytes"] * 4 / 3 < info["html_bytes"] < 25e6
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=", text)  # nothing to fetch
    inside = _embedded(text)
    for dae in visual_assets(PANDA_URDF).files:
        raw = dae.read_bytes()
        start = raw.index(b"<library_geometries")
        assert raw[start:start + 4000] in inside, dae.name
    assert info["frames"] <= MAX_REPLAY_FRAMES and info["note"] is None
    assert info["views"]["initial"] == "orbit" and set(info["views"]) == {
        "initial", "orbit", "top"}
    assert info["duration_s"] == pytest.approx(line_motion.trajectory.duration_s)


@needs_panda
def test_panda_replay_shows_the_arm_in_chromium(browser, panda_replay, line_motion, panda):
    path, info = panda_replay
    page = browser.new_page(viewport={"width": 800, "height": 600})
    requests, errors = [], []
    page.on("request", lambda r: requests.append(r.url))
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(path.as_uri(), timeout=120_000)
    page.wait_for_selector("canvas")
    page.wait_for_function("window.replayReady === true", timeout=120_000)
    assert not errors, errors
    assert all(u.startswith(("file:", "data:")) for u in requests), requests

    # every link is its COLLADA mesh, not a primitive
    meshes = _meshes(page)
    assert set(meshes) == PANDA_NODES, meshes
    for name, (kind, count, vertices) in meshes.items():
        assert kind == "Mesh" and count >= 1 and vertices >= MIN_MESH_VERTICES, (name, meshes)
    camera = page.evaluate("() => [window.replayView, viewer.camera.type, viewer.camera.fov]")
    assert camera == ["orbit", "PerspectiveCamera", info["views"]["orbit"]["fov"]]

    traj = line_motion.trajectory
    offset = np.array(info["scene_offset_m"])
    for t, q in ((0.0, traj.path.q_start), (traj.duration_s, traj.path.q_end)):
        positions = page.evaluate(f"""() => {{
            viewer.animator.pause(); viewer.animator.seek({t}); viewer.render();
            const v = {VISUALS}.children, out = {{}};
            for (const k of Object.keys(v)) {{ out[k] = v[k].object.position.toArray(); }}
            return out;
        }}""")
        # the animation puts every link where Pinocchio does (three.js stores float32)
        for name, p in _geometry_placements(panda, q).items():
            np.testing.assert_allclose(positions[name], p, atol=1e-5, err_msg=name)
        # the perspective camera frames the arm: every link origin and both path ends on screen
        ends = [[float(x) for x in np.atleast_2d(line_motion.task_path.position(np.array([s])))[0]
                 + offset] for s in (0.0, LINE_LENGTH_M)]
        ndc = page.evaluate(f"""() => {{
            const T = MeshCat.THREE, v = {VISUALS}.children, out = [];
            const root = viewer.scene_tree.children.meshcat.children.replay.object;
            for (const k of Object.keys(v)) {{
                out.push(v[k].object.getWorldPosition(new T.Vector3()).project(viewer.camera)
                         .toArray());
            }}
            for (const p of {ends}) {{
                // a world point (meshcat's z up) in three.js's world (y up): root's parent frame
                const w = root.parent.localToWorld(new T.Vector3(p[0], p[1], p[2]));
                out.push(w.project(viewer.camera).toArray());
            }}
            return out;
        }}""")
        assert all(-0.95 < x < 0.95 and -0.95 < y < 0.95 for x, y, _ in ndc), ndc

    # the arm is what the screenshot shows: hiding it changes the pixels where it is
    page.evaluate("() => { viewer.animator.seek(0); viewer.render(); }")
    shot = _pixels(page.locator("canvas").screenshot())
    assert shot.std() > 10.0 and len(np.unique(shot.reshape(-1, 3), axis=0)) > 100  # not blank
    page.evaluate("""() => {
        viewer.scene_tree.children.meshcat.children.replay.children.robot.object.visible = false;
        viewer.render(); }""")
    bare = _pixels(page.locator("canvas").screenshot())
    arm = np.abs(shot - bare).sum(axis=2) > 30
    assert arm.mean() > 0.05, f"the arm covers only {arm.mean():.2%} of the view"
    rows, cols = np.nonzero(arm)
    h, w = arm.shape
    # framed: the arm is in the view, not cut at its edges and not a speck in a corner
    assert rows.min() > 0 and cols.min() > 0 and rows.max() < h - 1 and cols.max() < w - 1
    assert np.ptp(rows) > 0.4 * h
    page.evaluate("""() => {
        viewer.scene_tree.children.meshcat.children.replay.children.robot.object.visible = true;
        }""")

    page.keyboard.press("v")  # the top view, and back
    assert page.evaluate("() => [window.replayView, viewer.camera.type]") == [
        "top", "OrthographicCamera"]
    page.keyboard.press("v")
    assert page.evaluate("() => window.replayView") == "orbit"
    assert not errors, errors
    page.close()


@needs_panda
def test_panda_live_viewer_loads_the_meshes(browser, panda, joint_result):
    """The live viewer (meshcat's server on 127.0.0.1) gets the same meshes, for a joint path."""
    with ReplayServer(port=free_port()) as server:
        info = server.show(joint_result, ReplayOptions(fps=30.0))
        assert info["views"]["initial"] == "orbit"
        page = browser.new_page(viewport={"width": 640, "height": 480})
        page.goto(server.web_url)
        page.wait_for_function(
            f"() => {{ try {{ const v = {VISUALS}.children; return Object.keys(v).length >= "
            f"{len(PANDA_NODES)} && Object.values(v).every(n => n.children['<object>']); }} "
            f"catch (e) {{ return false; }} }}", timeout=60_000)
        meshes = _meshes(page)
        assert set(meshes) == PANDA_NODES
        assert all(v >= MIN_MESH_VERTICES for _, _, v in meshes.values()), meshes
        page.close()


# ------------------------------------------------------------------------------ figures
def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR", path
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def _check_written(files: list[Path], prefix: str) -> None:
    names = {"strobe", "phase_plane", "joints", "torques", "rates"}
    assert {f.name for f in files} == {f"{prefix}_{n}.{x}" for n in names for x in ("png", "svg")}
    for f in files:
        if f.suffix == ".png":
            name = f.stem[len(prefix) + 1:]
            w, h = FIGURE_SIZES_IN[name]
            assert _png_size(f) == (w * DPI, h * DPI), f
            assert f.stat().st_size > 20_000, f
        else:
            assert f.read_text(encoding="utf-8").rstrip().endswith("</svg>")


@pytest.fixture(scope="module")
def plt():
    from redundant_toc.viz.plots import _pyplot

    return _pyplot()


@needs_panda
def test_spatial_figures_of_a_panda_task_path(plt, line_motion, tmp_path):
    files = plot_solution(line_motion, tmp_path / "line")
    _check_written(files, "panda_line")
    assert not is_planar(line_motion)
    fig = strobe_figure(plt, line_motion)
    try:
        kinds = {ax.name for ax in fig.axes}
        titles = {ax.get_title() for ax in fig.axes}
        assert "3d" in kinds and {"top view (x-y)", "side view (x-z)"} <= titles
        labels = {t.get_text() for legend in fig.legends for t in legend.get_texts()}
        assert {"task path (0.3 m)", "tip trace (plan)", "start", "end"} <= labels
        # the side view draws the task path's z: it falls 0.24 m
        side = next(ax for ax in fig.axes if ax.get_title() == "side view (x-z)")
        task = next(line for line in side.get_lines() if line.get_color() == "crimson"
                    and len(line.get_ydata()) > 2)
        z = task.get_ydata()
        assert z[0] - z[-1] == pytest.approx(0.8 * LINE_LENGTH_M, abs=1e-9)
    finally:
        plt.close(fig)


@needs_panda
def test_spatial_figures_of_a_joint_path_without_a_task_path(plt, joint_result, panda,
                                                             tmp_path):
    from redundant_toc.viz.plots import (
        joints_figure,
        phase_plane_figure,
        torques_figure,
    )

    _check_written(plot_solution(joint_result, tmp_path / "result"), "panda")
    _check_written(plot_solution(joint_result.trajectory, tmp_path / "trajectory",
                                 prefix="bare"), "bare")
    n = panda.nq
    assert n == 9
    fig = torques_figure(plt, joint_result)
    try:
        assert len(fig.axes) == n
        columns = {round(ax.get_position().x0, 3) for ax in fig.axes}
        assert len(columns) == 3  # nine joints in three columns
        assert [ax.get_title() for ax in fig.axes] == [
            f"τ{j + 1}: {name}" for j, name in enumerate(panda.joints.names)]
        assert all(ax.collections for ax in fig.axes)  # every joint's bound band
    finally:
        plt.close(fig)
    fig = joints_figure(plt, joint_result)
    try:
        lines = [line for line in fig.axes[0].get_lines() if line.get_label() in
                 panda.joints.names]
        assert len(lines) == n and len({line.get_color() for line in lines}) == n
        assert len(fig.legends) == 1  # below the panels, not over the curves
    finally:
        plt.close(fig)
    fig = phase_plane_figure(plt, joint_result)
    try:  # s on a joint path is in rad
        assert fig.axes[0].get_xlabel() == "path position s (rad)"
        assert re.search(r"phase plane \(bobrow, \d+ grid points, t_f = ",
                         fig.axes[0].get_title())
    finally:
        plt.close(fig)


def test_planar_joint_path_plots_and_replays(tmp_path, capsys):
    """A planar joint-waypoint problem has no task path: its strobe shows the tip's trace, its
    replay the tip's path, and ``plot`` skips the tracking figure (the simulation measures the
    tip against a task path), saying so; all three ended in an internal error before."""
    out = tmp_path / "figures"
    assert main(["plot", "joint_waypoints", "--out", str(out), "--grid-points", "300"]) == 0, \
        capsys.readouterr().err
    _check_written(sorted(out.iterdir()), "joint_waypoints")  # no tracking figure ...
    assert "no tracking figure: the path is a joint path" in capsys.readouterr().out  # ... said
    html = tmp_path / "replay.html"
    assert main(["replay", "joint_waypoints", "--html", str(html), "--grid-points", "300",
                 "--fps", "20"]) == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    assert re.search(r"wrote .*replay\.html \(standalone, \d+\.\d MB, plays offline", printed)
    assert "joint-space spline through 4 waypoints" in html.read_text(encoding="utf-8")
