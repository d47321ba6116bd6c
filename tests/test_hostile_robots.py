"""Hostile input (issue 13, items 2, 4, 5, 7; issue 14, item 8).

* A replay carries only the model's own meshes and textures: a URDF whose visual mesh (or a
  COLLADA texture) names a file outside the model's folder, a device, a FIFO, a missing package
  or a file of the wrong type is refused with exit 2 and one line naming the file, and no byte of
  the foreign file reaches the HTML (checked by a marker string, through every base64 layer of the
  page; a marker in the model's own mesh shows that the check finds what is embedded).
* A robot no physical arm can be (non-finite, zero or negative masses, inertia tensors that are
  not positive semidefinite or break the triangle inequality, a singular M(q)) is refused at
  load with exit 2 naming the link; urdfdom's own stderr lines are folded into the one line.
* Work is bounded: at most 20 obstacles in a problem file, at most MAX_REPLAY_FRAMES key frames.
* A prismatic joint's travel counts in the reach: a small arm with one solves.
* A planar arm's standalone replay opens looking straight down its joint axes (orthographic),
  framed on the arm and the path, and the V key or the button switches to the 3-D orbit.

The CLI cases run ``python -m redundant_toc.cli`` as a subprocess, with URDFs written into
tmp_path.
"""

from __future__ import annotations

import base64
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from problem_files import (
    write_problem,  # tests/ is on sys.path (pytest's prepend import mode)
)

from redundant_toc.errors import ProblemFileError, UrdfError
from redundant_toc.io.problem import load_problem
from redundant_toc.model.robot import RobotModel
from redundant_toc.resources import models_dir
from redundant_toc.viz.replay import (
    MAX_ASSET_BYTES,
    MAX_REPLAY_FRAMES,
    ReplayOptions,
    export_replay,
    frame_times,
    replay_frame_rate,
)

#: in a file outside the model's folder that a hostile URDF names: must never reach the HTML
FOREIGN = b"FOREIGN_MARKER_c0ffee_5d1c"
#: in the model's own mesh: must reach the HTML (so the search would find FOREIGN if it were there)
OWN = b"OWN_MESH_MARKER_5eed_a7b2"
REFERENCE = (models_dir() / "three_link_planar.urdf").read_text()
BASE_CYLINDER = '<cylinder radius="0.06" length="0.06"/>'
CLI_TIMEOUT_S = 300


def ascii_stl(name: bytes) -> bytes:
    return (b"solid " + name + b"\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n"
            b"  vertex 0.1 0 0\n  vertex 0 0.1 0\n endloop\nendfacet\nendsolid " + name + b"\n")


def png_bytes(extra: bytes = b"") -> bytes:
    """A 1x1 PNG, with ``extra`` after its end (a viewer ignores it; the search does not)."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\x00\xff\x00\x00")) + chunk(b"IEND", b"") + extra)


def collada(texture: str) -> str:
    """One textured triangle (COLLADA 1.4.1) whose image is ``texture``."""
    return f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_images><image id="skin"><init_from>{texture}</init_from></image></library_images>
  <library_effects><effect id="fx"><profile_COMMON>
    <newparam sid="surf"><surface type="2D"><init_from>skin</init_from></surface></newparam>
    <newparam sid="samp"><sampler2D><source>surf</source></sampler2D></newparam>
    <technique sid="common"><lambert><diffuse><texture texture="samp" texcoord="uv"/></diffuse>
    </lambert></technique></profile_COMMON></effect></library_effects>
  <library_materials><material id="mat"><instance_effect url="#fx"/></material></library_materials>
  <library_geometries><geometry id="tri"><mesh>
    <source id="pos"><float_array id="pos-a" count="9">0 0 0 0.1 0 0 0 0.1 0</float_array>
      <technique_common><accessor source="#pos-a" count="3" stride="3"><param name="X" type="float"/>
      <param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common>
    </source>
    <vertices id="vtx"><input semantic="POSITION" source="#pos"/></vertices>
    <triangles material="m" count="1"><input semantic="VERTEX" source="#vtx" offset="0"/>
      <p>0 1 2</p></triangles></mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#tri">
    <bind_material><technique_common><instance_material symbol="m" target="#mat"/>
    </technique_common></bind_material></instance_geometry></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


@pytest.fixture
def layout(tmp_path):
    """tmp_path/model/ (the model's folder: own meshes, a texture) and tmp_path/outside/ (files
    that are not the model's, each carrying FOREIGN)."""
    meshes, outside = tmp_path / "model" / "meshes", tmp_path / "outside"
    meshes.mkdir(parents=True)
    outside.mkdir()
    (meshes / "own.stl").write_bytes(ascii_stl(OWN))
    (meshes / "skin.png").write_bytes(png_bytes())
    (meshes / "own.dae").write_text(collada("skin.png"))
    (outside / "foreign.stl").write_bytes(ascii_stl(FOREIGN))
    (outside / "secret.png").write_bytes(png_bytes(FOREIGN))
    return tmp_path


def arm_with_base_mesh(folder: Path, ref: str, link3_mesh: str | None = None) -> Path:
    """The reference arm in ``folder``/arm.urdf, its base drawn by the mesh ``ref`` (and link3's
    rod by ``link3_mesh``), with the problem file beside it."""
    text = REFERENCE.replace(BASE_CYLINDER, f'<mesh filename="{ref}"/>')
    if link3_mesh is not None:
        text = text.replace('<cylinder radius="0.016" length="0.35"/>',
                            f'<mesh filename="{link3_mesh}"/>')
    (folder / "arm.urdf").write_text(text)
    return write_problem(folder, urdf="arm.urdf")


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "redundant_toc.cli", *args], check=False, cwd=cwd,
                          capture_output=True, text=True, timeout=CLI_TIMEOUT_S)


def assert_refused(proc: subprocess.CompletedProcess, code: int, pattern: str) -> str:
    assert proc.returncode == code, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert "Traceback" not in proc.stderr
    assert re.search(pattern, lines[0]), lines[0]
    return lines[0]


def embedded_bytes(page: str) -> bytes:
    """The page's text and every base64 layer inside it: the msgpack scene commands, and the
    data: URIs (textures) inside those."""
    out = [page.encode("utf-8")]
    for blob in re.findall(r'"([A-Za-z0-9+/]{16,}={0,2})"', page):
        try:
            raw = base64.b64decode(blob, validate=True)
        except ValueError:
            continue
        out.append(raw)
        out += [base64.b64decode(uri + b"=" * (-len(uri) % 4))
                for uri in re.findall(rb"base64,([A-Za-z0-9+/]+=*)", raw)]
    return b"\n".join(out)


# ------------------------------------------------------------------------------ replay assets
def _fifo(meshes: Path) -> str:
    os.mkfifo(meshes / "pipe.stl")
    return "meshes/pipe.stl"


def _symlink_out(meshes: Path) -> str:
    (meshes / "link.stl").symlink_to(meshes.parent.parent / "outside" / "foreign.stl")
    return "meshes/link.stl"


def _symlink_device(meshes: Path) -> str:
    (meshes / "zero.stl").symlink_to("/dev/zero")
    return "meshes/zero.stl"


def _wrong_type(meshes: Path) -> str:
    (meshes / "notes.txt").write_bytes(FOREIGN)
    return "meshes/notes.txt"


def _not_stl(meshes: Path) -> str:
    (meshes / "fake.stl").write_bytes(b"hello " + FOREIGN)
    return "meshes/fake.stl"


def _too_big(meshes: Path) -> str:
    with open(meshes / "huge.stl", "wb") as f:  # sparse: no disk is used
        f.truncate(MAX_ASSET_BYTES + 1)
    return "meshes/huge.stl"


def _texture(init_from: str):
    def make(meshes: Path) -> str:
        (meshes / "bad.dae").write_text(collada(init_from.format(outside=meshes.parent.parent
                                                                 / "outside")))
        return "meshes/bad.dae"
    return make


HOSTILE_MESHES = [
    pytest.param(lambda m: str(m.parent.parent / "outside" / "foreign.stl"),
                 r"outside/foreign\.stl'? is not drawn: it is .*outside the model's folder",
                 id="absolute-path-outside"),
    pytest.param(lambda m: "/etc/passwd", r"'/etc/passwd' is not drawn: it is /etc/passwd, outside",
                 id="etc-passwd"),
    pytest.param(lambda m: "../outside/foreign.stl", r"outside the model's folder", id="traversal"),
    pytest.param(lambda m: f"file://{m.parent.parent}/outside/foreign.stl",
                 r"outside the model's folder", id="file-uri-outside"),
    pytest.param(lambda m: "package://nopkg/meshes/own.stl", r"package 'nopkg' is not found",
                 id="missing-package"),
    pytest.param(lambda m: "http://example.com/arm.stl", r"http:// URI, not a local file",
                 id="http-uri"),
    pytest.param(lambda m: "/dev/zero", r"'/dev/zero' is not drawn: it is /dev/zero, outside",
                 id="dev-zero"),
    pytest.param(_symlink_device, r"outside the model's folder", id="symlink-to-device"),
    pytest.param(_symlink_out, r"it is .*outside/foreign\.stl, outside", id="symlink-out"),
    pytest.param(_fifo, r"pipe\.stl is not a regular file \(a device, FIFO or folder\)", id="fifo"),
    pytest.param(_wrong_type, r"notes\.txt is not one of the file types a replay embeds",
                 id="wrong-type"),
    pytest.param(_not_stl, r"fake\.stl is not an STL mesh", id="not-an-stl"),
    pytest.param(_too_big, r"huge\.stl is 32\.0 MiB, above the 32 MiB", id="too-big"),
    pytest.param(_texture("{outside}/secret.png"),
                 r"its texture '.*outside/secret\.png': it is .*outside the model's folder",
                 id="collada-texture-absolute"),
    pytest.param(_texture("../../outside/secret.png"), r"its texture '\.\./\.\./outside/secret"
                 r"\.png': it is .*outside", id="collada-texture-traversal"),
    pytest.param(_texture("file:///etc/passwd"), r"its texture 'file:///etc/passwd': it is a URI",
                 id="collada-texture-uri"),
]


@pytest.mark.parametrize("make_ref, pattern", HOSTILE_MESHES)
def test_replay_refuses_a_foreign_asset(layout, make_ref, pattern):
    model = layout / "model"
    ref = make_ref(model / "meshes")
    problem = arm_with_base_mesh(model, ref)
    out = layout / "shared" / "replay.html"
    proc = run_cli("replay", str(problem), "--html", str(out), cwd=layout)
    line = assert_refused(proc, 2, r"^error: URDF .*arm\.urdf: link 'base_link' visual mesh "
                                   r".* is not drawn: ")
    assert re.search(pattern, line), line
    assert "a replay reads only the model's own meshes (.stl, .dae, .obj) and textures" in line
    assert not out.exists() and not (out.parent.exists() and any(out.parent.iterdir()))
    assert FOREIGN.decode() not in proc.stdout + proc.stderr


def test_replay_embeds_the_models_own_assets_and_nothing_else(layout):
    """The model's STL, COLLADA mesh and its texture are embedded; the page plays them."""
    model = layout / "model"
    (model / "package.xml").write_text("<package><name>model</name></package>")
    problem = arm_with_base_mesh(model, "package://model/meshes/own.stl",
                                 link3_mesh="meshes/own.dae")
    out = layout / "replay.html"
    proc = run_cli("replay", str(problem), "--html", str(out), "--fps", "20", cwd=layout)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    inside = embedded_bytes(out.read_text(encoding="utf-8"))
    assert OWN in inside  # the search finds what is embedded
    assert png_bytes() in inside  # the COLLADA texture, as a data: URI
    assert FOREIGN not in inside


def test_foreign_mesh_drawn_as_a_primitive_on_request(layout, tmp_path):
    model = layout / "model"
    problem = arm_with_base_mesh(model, str(layout / "outside" / "foreign.stl"))
    from redundant_toc.pipeline import solve

    solution = solve(load_problem(problem), grid_points=200)
    with pytest.raises(UrdfError, match=r"link 'base_link' visual mesh .*foreign\.stl"):
        export_replay(solution, tmp_path / "refused.html")
    assert not (tmp_path / "refused.html").exists()
    path, info = export_replay(solution, tmp_path / "replay.html",
                               ReplayOptions(fps=20.0, foreign_assets="primitive"))
    assert len(info["replaced"]) == 1 and "link 'base_link'" in info["replaced"][0]
    assert "drawn as primitives" in info["note"]
    inside = embedded_bytes(path.read_text(encoding="utf-8"))
    assert FOREIGN not in inside
    assert "drawn as primitives" in path.read_text(encoding="utf-8")  # the caption says so


# ------------------------------------------------------------------------------ physical robots
def _singular(text: str) -> str:
    """link3 a point mass on joint3's axis: turning joint3 moves nothing, M(q) is singular."""
    old = ('<origin xyz="0.175 0 0" rpy="0 0 0"/>\n      <mass value="20.0"/>\n      <inertia '
           'ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.20416666666666667" iyz="0.0" '
           'izz="0.20416666666666667"/>')
    assert old in text
    return text.replace(old, '<origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="20.0"/>\n'
                             '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>')


IMPOSSIBLE_ROBOTS = [
    pytest.param(lambda t: t.replace('<mass value="25.0"/>', '<mass value="nan"/>'),
                 r"link 'link2': <mass value='nan'> is not finite; give a finite number in kg",
                 id="nan-mass"),
    pytest.param(lambda t: t.replace('<mass value="25.0"/>', '<mass value="1e999"/>'),
                 r"link 'link2': <mass value='1e999'> is not finite", id="infinite-mass"),
    pytest.param(lambda t: t.replace('<mass value="20.0"/>', '<mass value="0"/>'),
                 r"link 'link3', moved by joint3, has no mass \(0 kg with the links fixed to it\)",
                 id="zero-mass"),
    pytest.param(lambda t: t.replace('<mass value="20.0"/>', '<mass value="-20.0"/>'),
                 r"link 'link3' has a negative mass \(-20 kg\)", id="negative-mass"),
    pytest.param(lambda t: t.replace('izz="0.38520833333333333"', 'izz="-2.0"'),
                 r"link 'link2': its inertia tensor has a negative principal moment "
                 r"\(principal moments -2, 0, 0\.385208", id="indefinite-inertia"),
    pytest.param(lambda t: t.replace('iyy="0.38520833333333333"', 'iyy="0.01"'),
                 r"link 'link2': its inertia tensor breaks the triangle inequality \(principal "
                 r"moments 0, 0\.01, 0\.385208 kg\*m\^2: 0 \+ 0\.01 < 0\.385208\)",
                 id="triangle-inequality"),
    pytest.param(lambda t: t.replace('iyy="0.625"', 'iyy="abc"'),
                 r"link 'link1': <inertia iyy='abc'> is not a number; give one in kg\*m\^2",
                 id="inertia-not-a-number"),
    pytest.param(_singular, r"M\(q\) is not positive definite at q = \(.*\) rad \(eigenvalues "
                 r".* kg\*m\^2; the weakest direction is mostly joint3\).*'link3'",
                 id="singular-mass-matrix"),
    pytest.param(lambda t: t.replace('<parent link="link2"/>', '<parent link="nolink"/>'),
                 r"does not contain a valid URDF model\. \(urdfdom: Failed to build tree: parent "
                 r"link \[nolink\] of joint \[joint3\] not found\.", id="joint-names-missing-link"),
]


@pytest.mark.parametrize("edit, pattern", IMPOSSIBLE_ROBOTS)
def test_physically_impossible_robot_is_refused(tmp_path, edit, pattern):
    (tmp_path / "arm.urdf").write_text(edit(REFERENCE))
    problem = write_problem(tmp_path, urdf="arm.urdf")
    out = tmp_path / "out.json"
    proc = run_cli("solve", str(problem), "--json", str(out), cwd=tmp_path)
    assert_refused(proc, 2, pattern)  # one line: urdfdom's own lines are folded in
    assert proc.stdout == "" and not out.exists()


def test_reference_arm_passes_the_physical_checks(robot):
    """The thin rods (ixx = 0, iyy = izz) sit on both inertia bounds and are accepted."""
    for q in robot._inertia_check_configurations():
        robot.check_mass_matrix(q)
        assert np.linalg.eigvalsh(robot.mass_matrix(q))[0] > 0.1  # kg*m^2, far from the bound


# ------------------------------------------------------------------------------ prismatic reach
PRISMATIC = """<?xml version="1.0"?>
<robot name="prismatic_arm">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="80" velocity="10"/>
  </joint>
  <link name="link1"><inertial><origin xyz="0.25 0 0"/><mass value="2.0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial></link>
  <joint name="slide" type="prismatic">
    <parent link="link1"/><child link="link2"/><origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.4" effort="100" velocity="1"/>
  </joint>
  <link name="link2"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial></link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="20" velocity="10"/>
  </joint>
  <link name="link3"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
    <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/><child link="tip"/><origin xyz="0.2 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""


def test_prismatic_joint_travel_counts_in_the_reach(tmp_path):
    """The tip starts 1.18 m from the base, beyond the 0.9 m of fixed offsets but within the
    1.3 m the 0.4 m slide adds: refused at s = 0 before, solved now."""
    (tmp_path / "slide.urdf").write_text(PRISMATIC)
    robot = RobotModel(tmp_path / "slide.urdf")
    assert robot.reach_radius() == pytest.approx(0.5 + 0.2 + 0.2 + 0.4)
    assert np.linalg.norm(robot.fk(np.array([0.3, 0.3, 0.5]))) > 0.9
    problem = write_problem(tmp_path, urdf="slide.urdf", q0="[0.3, 0.3, 0.5]", length="0.2",
                            limits="[80.0, 100.0, 20.0]", coefficient="0.0")
    proc = run_cli("solve", str(problem), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"duration\s+\d+\.\d+ s", proc.stdout), proc.stdout


# ------------------------------------------------------------------------------ work bounds
def _obstacles(count: int) -> str:
    return "\n".join(f"[[obstacles]]\ncenter = [{-1.0 - 0.01 * k}, -1.0]\nradius = 0.01"
                     for k in range(count))


def test_obstacle_count_is_bounded(tmp_path):
    problem = write_problem(tmp_path, extra=_obstacles(21))
    with pytest.raises(ProblemFileError, match=r"21 \[\[obstacles\]\] tables, more than the 20 a "
                                               r"problem file may have"):
        load_problem(problem)
    proc = run_cli("solve", str(problem), cwd=tmp_path)
    assert_refused(proc, 2, r"21 \[\[obstacles\]\] tables, more than the 20")
    assert len(load_problem(write_problem(tmp_path, extra=_obstacles(20))).obstacles) == 20


@pytest.mark.parametrize("duration_s, fps", [(1.2, 60.0), (333.3, 60.0), (1212.29, 60.0),
                                              (1212.29, 1000.0), (1e4, 1000.0), (19.0, 1000.0)])
def test_replay_frame_count_is_capped(duration_s, fps):
    rate = replay_frame_rate(duration_s, fps)
    keys = frame_times(duration_s, rate).size + 1  # and the end hold
    assert keys <= MAX_REPLAY_FRAMES
    assert rate == fps or keys >= MAX_REPLAY_FRAMES - 3  # lowered only as far as needed


def test_long_motion_replay_is_downsampled_with_a_note(tmp_path):
    """A valid 1212 s motion at --fps 1000 (1.2 million frames asked) stays at the cap."""
    problem = write_problem(tmp_path, limits="[5e-5, 3e-5, 1e-5]", coefficient="0.0")
    out = tmp_path / "long.html"
    proc = run_cli("replay", str(problem), "--html", str(out), "--fps", "1000", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    page = out.read_text(encoding="utf-8")
    assert re.search(r"1000 fps would take \d+ key frames for the 1212 s motion, above the cap "
                     rf"of {MAX_REPLAY_FRAMES}: shown at 16\.\d+ fps", page)
    assert out.stat().st_size < 40e6  # bytes (20000 frames of the reference arm: about 24 MB)


# ------------------------------------------------------------------------------ planar camera
REPLAY_ROOT = "viewer.scene_tree.children.meshcat.children.replay"


def _ndc(page, node: str) -> list[float]:
    """Normalized device coordinates (x, y in [-1, 1] on screen) of a scene node's origin."""
    return page.evaluate(f"""() => {{
        viewer.render();
        const o = {REPLAY_ROOT}.{node}.object;
        const v = new MeshCat.THREE.Vector3();
        o.getWorldPosition(v);
        return v.project(viewer.camera).toArray();
    }}""")


def test_planar_replay_opens_down_the_joint_axes(example_problems, tmp_path, browser):
    from redundant_toc.pipeline import solve

    solution = solve(example_problems["example1"], grid_points=300)
    path, info = export_replay(solution, tmp_path / "example1.html", ReplayOptions(fps=30.0))
    assert info["views"]["initial"] == "top"
    # the shared Chromium (conftest's browser fixture)
    page = browser.new_page(viewport={"width": 900, "height": 600})
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(path.as_uri())
    page.wait_for_function("window.replayReady === true")
    page.evaluate("() => { viewer.animator.pause(); viewer.animator.seek(0); }")
    camera = page.evaluate("""() => {
        const d = viewer.camera.getWorldDirection(new MeshCat.THREE.Vector3());
        return [window.replayView, viewer.camera.type, d.toArray()];
    }""")
    assert camera[:2] == ["top", "OrthographicCamera"], camera
    # three.js's world has y up (meshcat's z): the camera looks straight down world -z
    np.testing.assert_allclose(camera[2], [0.0, -1.0, 0.0], atol=1e-3)
    start, end = _ndc(page, "children.task.children.start"), _ndc(page, "children.task.children.end")
    # the 0.5 m line in -y: vertical on screen, not foreshortened (x equal, y apart)
    assert abs(start[0] - end[0]) < 1e-3 and start[1] - end[1] > 0.5, (start, end)
    visuals = "children.robot.children.visuals.children"
    for node in ("base_link_0", "link2_1", "link3_1", "tip_0"):
        x, y, _ = _ndc(page, f"{visuals}['{node}']")
        assert -0.98 < x < 0.98 and -0.98 < y < 0.98, (node, x, y)  # framed on the arm
    assert page.locator("#view-toggle").inner_text() == "3-D view (V)"
    page.keyboard.press("v")
    assert page.evaluate("() => [window.replayView, viewer.camera.type]") == [
        "orbit", "PerspectiveCamera"]
    assert page.locator("#view-toggle").inner_text() == "plane view (V)"
    page.locator("#view-toggle").click()
    assert page.evaluate("() => window.replayView") == "top"
    assert not errors, errors
    page.close()
