"""Snapshot features of issues 15, 17, 20 and 21, each against an independent expectation.

* placement (issue 21): every robot mesh's world transform, read back from the page's
  scene graph in headless Chromium (``browser.py``), equals ``robot.fk`` at the requested
  configuration times the URDF's own ``<origin>`` and ``scale`` (parsed here with
  ElementTree), and a page drawn at the neutral configuration fails that comparison;
* the frustum of a distorted camera (issue 15) lies on its distorted image border, as
  OpenCV's ``cv2.projectPoints`` projects it;
* a malformed ``<visual>`` the URDF reader dropped (issue 17) is a stand-in, a warning and
  a legend entry, and the link's other shapes are still drawn;
* ``snapshot(robot, path=...)``, ``check_limits=False``, the display name, the base frame
  on the legend, ``sensors=False``, ``--title`` and ``--json`` (issue 20, 21).
"""

from __future__ import annotations

import html
import json
import math
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import cv2
import numpy as np
import pytest

import kinechain
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.cli import main
from kinechain.errors import FrameMismatchError, JointLimitError, OutputPathError, URDFError
from kinechain.loading import load
from kinechain.snapshots.legend import display_name
from kinechain.snapshots.mesh_objects import without_elements
from kinechain.snapshots.page import Meshes, snapshot
from kinechain.transform import Transform

sys.path.insert(0, str(Path(__file__).resolve().parent))
import browser  # noqa: E402  (tests/snapshots/browser.py: the headless-Chromium harness)
from test_snapshot_safety import binary_stl  # noqa: E402
from test_snapshots import EDGE_PX, UR5_JOINTS, commands, facts, frustum_vertices  # noqa: E402

needs_chromium = pytest.mark.skipif(browser.chromium() is None, reason=browser.SKIP_REASON)

#: Agreement of a mesh's world transform in the page with fk [m] (float64 end to end).
PLACEMENT_TOL_M = 1e-9
#: How far a mesh drawn at the wrong configuration is at least [m].
WRONG_PLACEMENT_M = 1e-2


# --------------------------------------------------------------------------- #
# Expected mesh placements, from the URDF text and fk only                     #
# --------------------------------------------------------------------------- #


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: ``Rz(y) Ry(p) Rx(r)``, written out by hand."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def numbers(text: str | None, default: str) -> list[float]:
    return [float(x) for x in (text or default).split()]


def expected_mesh_poses(robot, joints, tag: str) -> dict[str, np.ndarray]:
    """Scene path -> ``T_base_link T_link_shape diag(scale, 1)`` for every ``<tag>``
    (Pinocchio's geometry names: ``LINK_k``, k counting the link's ``<tag>`` elements)."""
    root = ET.fromstring(Path(robot.source.urdf.source).read_text())
    poses = robot.fk(joints)
    out = {}
    for link in root.findall("link"):
        for k, el in enumerate(link.findall(tag)):
            origin = el.find("origin")
            T = np.eye(4)
            if origin is not None:
                T[:3, :3] = rpy_matrix(*numbers(origin.get("rpy"), "0 0 0"))
                T[:3, 3] = numbers(origin.get("xyz"), "0 0 0")
            shape = el.find("geometry")[0]
            scale = numbers(shape.get("scale"), "1 1 1") if shape.tag == "mesh" else [1, 1, 1]
            T = np.asarray(poses[link.get("name")].matrix) @ T @ np.diag([*scale, 1.0])
            out[f"/meshcat/robot/visuals/{link.get('name')}_{k}"] = T
    return out


def placement_errors(result: browser.ProbeResult, expected: dict[str, np.ndarray]) -> dict:
    """Scene path -> largest difference [m] between the page's world transform and ours."""
    errors = {}
    for path, T in expected.items():
        got = result.world(path)
        assert got is not None, f"no scene node {path}"
        errors[path] = float(np.abs(got - T).max())
    return errors


def scene_meshes(page: Path) -> set[str]:
    return {
        c["path"]
        for c in commands(page)
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/visuals/")
    }


def write_tilted_arm(tmp_path: Path) -> Path:
    """A package with a two-joint arm whose meshes have rotated, offset origins and
    non-uniform scales (so a placement error in any factor shows)."""
    pkg = tmp_path / "tilted"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>tilted</name></package>\n")
    (pkg / "meshes" / "part.stl").write_bytes(binary_stl())
    mesh = '<mesh filename="package://tilted/meshes/part.stl" scale="2 1 0.5"/>'
    (pkg / "arm.urdf").write_text(
        f"""<?xml version="1.0"?>
<robot name="tilted">
  <link name="base"><visual><origin xyz="0.1 0 0.05" rpy="0.3 -0.2 0.9"/>
    <geometry>{mesh}</geometry></visual></link>
  <link name="upper"><visual><origin xyz="0 0.1 0.2" rpy="-0.7 0.4 0.1"/>
    <geometry>{mesh}</geometry></visual>
    <visual><origin xyz="0 0 0.4"/><geometry><box size="0.1 0.2 0.3"/></geometry></visual></link>
  <link name="fore"><visual><origin xyz="0.15 0 0" rpy="0 1.2 0"/>
    <geometry>{mesh}</geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 0.5" rpy="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""
    )
    return pkg / "arm.urdf"


@needs_chromium
def test_browser_meshes_are_placed_at_the_requested_configuration(tmp_path):
    """Issue 21: the scene graph's mesh transforms are fk's at the joints asked for; the
    same check on a page drawn at the neutral configuration fails."""
    robot = load(str(write_tilted_arm(tmp_path)))
    joints = {"j1": 1.1, "j2": -0.8}
    expected = expected_mesh_poses(robot, joints, "visual")
    assert len(expected) == 4
    page = snapshot(robot.at(joints), tmp_path / "tilted.html").path
    assert scene_meshes(page) == set(expected)
    result = browser.probe(page, paths=list(expected))
    browser.assert_robot_drawn(result, meshes=4)
    errors = placement_errors(result, expected)
    assert max(errors.values()) < PLACEMENT_TOL_M, errors
    # the control: meshes drawn at the neutral configuration fail the same comparison
    neutral = snapshot(robot, tmp_path / "neutral.html").path
    wrong = placement_errors(browser.probe(neutral, paths=list(expected)), expected)
    moved = [p for p in expected if "base_" not in p]  # the base link does not move
    assert min(wrong[p] for p in moved) > WRONG_PLACEMENT_M, wrong


@needs_chromium
def test_browser_ur5_collision_meshes_at_the_requested_configuration(ur5, tmp_path):
    expected = expected_mesh_poses(ur5, UR5_JOINTS, "collision")
    page = snapshot(ur5.at(UR5_JOINTS), tmp_path / "u.html", meshes="collision").path
    assert scene_meshes(page) == set(expected)
    result = browser.probe(page, paths=list(expected))
    errors = placement_errors(result, expected)
    assert max(errors.values()) < PLACEMENT_TOL_M, errors
    neutral = snapshot(ur5, tmp_path / "n.html", meshes="collision").path
    wrong = placement_errors(browser.probe(neutral, paths=list(expected)), expected)
    assert sum(e > WRONG_PLACEMENT_M for e in wrong.values()) >= len(expected) - 2, wrong


# --------------------------------------------------------------------------- #
# Issue 15: the frustum from the camera model                                  #
# --------------------------------------------------------------------------- #


def with_camera(robot, intr: CameraIntrinsics, name: str = "lens"):
    T = Transform.from_xyz_rpy([0.0, 0.0, 0.05], [0.0, 0.0, 0.0], to_frame="tool0", from_frame=name)
    robot.attach_sensor(name, "tool0", T, intrinsics=intr)
    return robot


def cv2_pixels(intr: CameraIntrinsics, xyz: np.ndarray) -> np.ndarray:
    """OpenCV's projection of optical-frame points (N, 3) [m] to pixels (N, 2)."""
    uv, _ = cv2.projectPoints(xyz.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), intr.K, intr.D)
    return uv.reshape(-1, 2)


def distance_to_border(uv: np.ndarray, w: int, h: int) -> np.ndarray:
    """Distance [px] of each pixel from the image rectangle's outer edge (inside or out)."""
    lo, hi = np.array([-EDGE_PX, -EDGE_PX]), np.array([w - EDGE_PX, h - EDGE_PX])
    outside = np.linalg.norm(np.maximum(np.maximum(lo - uv, uv - hi), 0.0), axis=1)
    inside = np.minimum(np.abs(uv - lo), np.abs(uv - hi)).min(axis=1)
    return np.where(outside > 0, outside, inside)


#: How close to the image border the frustum's border vertices project [px] (float32 storage).
BORDER_TOL_PX = 1e-3


def test_frustum_of_a_distorted_camera_is_its_distorted_border(tmp_path):
    intr = CameraIntrinsics(
        fx=520.0, fy=505.0, cx=331.0, cy=236.0, width=640, height=480,
        distortion=(-0.28, 0.07, 8e-4, -5e-4, 0.0),
    )  # fmt: skip
    robot = with_camera(load("ur5_camera"), intr)
    page = snapshot(robot.at(UR5_JOINTS), tmp_path / "d.html", meshes="shapes").path
    xyz = frustum_vertices(page, "lens")
    assert np.isfinite(xyz).all()
    rays = xyz[0:8:2]
    assert np.allclose(rays, 0)
    corners = xyz[1:8:2]
    lo, w, h = -EDGE_PX, intr.width - EDGE_PX, intr.height - EDGE_PX
    np.testing.assert_allclose(
        cv2_pixels(intr, corners), [(lo, lo), (w, lo), (w, h), (lo, h)], atol=BORDER_TOL_PX
    )
    border = xyz[8:-2]  # the border's segments (the last two vertices are the tick)
    assert len(border) == 2 * 4 * 16
    d = distance_to_border(cv2_pixels(intr, border), intr.width, intr.height)
    assert d.max() < BORDER_TOL_PX, d.max()
    # a pinhole's border (the formula the frustum used before) is off this lens's border
    depth = corners[0, 2]
    pinhole = np.array(
        [
            ((u - intr.cx) / intr.fx * depth, (v - intr.cy) / intr.fy * depth, depth)
            for u, v in [(lo, lo), (w, h)]
        ]
    )
    assert np.abs(cv2_pixels(intr, pinhole) - [(lo, lo), (w, h)]).max() > 10.0


def test_frustum_drops_the_border_beyond_the_lens_field(tmp_path):
    """A strong barrel lens whose image corners lie beyond the field (no ray reaches
    them): those border pixels are dropped, what is drawn is finite and on the border."""
    intr = CameraIntrinsics(
        fx=300.0, fy=300.0, cx=320.0, cy=240.0, width=640, height=480,
        distortion=(-0.2, 0.0, 0.0, 0.0, 0.0),
    )  # fmt: skip
    border = intr.border(1.0, 16)
    missing = ~np.isfinite(border).all(axis=1)
    assert missing[[0, 16, 32, 48]].all() and 0 < missing.sum() < len(border)  # corners beyond
    robot = with_camera(load("ur5_camera"), intr)
    page = snapshot(robot.at(UR5_JOINTS), tmp_path / "f.html", meshes="shapes").path
    xyz = frustum_vertices(page, "lens")
    assert np.isfinite(xyz).all()
    ends = xyz[1::2][np.all(xyz[0::2] == 0, axis=1)]  # the rays' ends
    runs = sum(1 for i in range(64) if not missing[i] and (missing[i - 1] or missing[(i + 1) % 64]))
    assert len(ends) == runs
    drawn = np.vstack([ends, xyz[2 * len(ends) : -2]])
    d = distance_to_border(cv2_pixels(intr, drawn), intr.width, intr.height)
    assert d.max() < BORDER_TOL_PX, d.max()


# --------------------------------------------------------------------------- #
# Issue 17: a malformed visual is a stand-in                                   #
# --------------------------------------------------------------------------- #

MALFORMED = """<?xml version="1.0"?>
<robot name="racecar">
  <link name="base">
    <visual>
      <geometry><mesh filename="meshes/chassis.stl" scale="1 1 1 1"/></geometry>
    </visual>
    <visual><origin xyz="0 0 0.2"/><geometry><box size="0.1 0.1 0.1"/></geometry></visual>
  </link>
  <link name="wheel">
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>
  <joint name="axle" type="revolute"><parent link="base"/><child link="wheel"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.fixture
def racecar(tmp_path):
    urdf = tmp_path / "racecar.urdf"
    urdf.write_text(MALFORMED)
    return load(str(urdf))


def test_malformed_visual_is_a_stand_in_a_warning_and_a_legend_entry(racecar, tmp_path):
    assert racecar.source.urdf.links[0].dropped_visuals == (4,)
    with pytest.warns(kinechain.KinechainWarning) as issued:
        snap = snapshot(racecar.at({"axle": 0.4}), tmp_path / "r.html")
    assert len(snap.warnings) == 1
    w = snap.warnings[0]
    # the page's warning is issued through Python's warnings too, at the caller's line
    page_warnings = [x for x in issued if "malformed <visual>" in str(x.message)]
    assert [str(x.message) for x in page_warnings] == [w]
    assert page_warnings[0].filename == __file__
    assert w.startswith(f'{racecar.source.urdf.source}:4: link "base": malformed <visual>')
    assert 'scale="1 1 1 1"' in w and "stand-in box" in w and "\n" not in w
    cmds = commands(snap.path)
    boxes = [c["path"] for c in cmds if c["type"] == "set_object" and "/stand_ins/" in c["path"]]
    assert boxes == ["/meshcat/stand_ins/0_base/box", "/meshcat/stand_ins/0_base/label"]
    label = [c for c in cmds if c["path"] == "/meshcat/stand_ins/0_base/label"][0]
    assert label["object"]["textures"][0]["text"] == "base: malformed <visual> (line 4)"
    # the link's well-formed box and the wheel are still drawn (Pinocchio alone drops both
    # of base's visuals when one is malformed)
    assert {
        c["path"] for c in cmds if c["type"] == "set_object" and "/robot/visuals/" in c["path"]
    } == {
        "/meshcat/robot/visuals/base_0",
        "/meshcat/robot/visuals/wheel_0",
    }
    f = facts(snap.path)
    assert f["not_embedded"] == [
        {"link": "base", "kind": "visual", "reference": None, "mesh": None, "stand_in": True,
         "line": 4, "reason": f["not_embedded"][0]["reason"]}
    ]  # fmt: skip
    assert f["not_embedded"][0]["reason"].startswith("malformed: <mesh scale=")
    page = snap.path.read_text(encoding="utf-8")
    assert html.escape('stand-in box: link "base": malformed <visual> (line 4)') in page
    assert page.count('class="stand-in"') == 1


def test_malformed_visual_stand_in_sits_at_its_link(racecar, tmp_path):
    snap = snapshot(racecar.at({"axle": 0.4}), tmp_path / "r.html")
    tf = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in commands(snap.path)
        if c["type"] == "set_transform"
    }
    np.testing.assert_allclose(tf["/meshcat/stand_ins/0_base"], np.eye(4), atol=1e-12)
    # the well-formed box at its origin: 0.2 m above base
    np.testing.assert_allclose(tf["/meshcat/robot/visuals/base_0"][:3, 3], [0, 0, 0.2], atol=1e-12)


def test_malformed_visual_strict_refuses_naming_the_line(racecar, tmp_path):
    with pytest.raises(URDFError) as info:
        snapshot(racecar, tmp_path / "r.html", meshes=Meshes(strict=True))
    msg = str(info.value)
    assert (
        f"{racecar.source.urdf.source}:4" in msg
        and 'link "base"' in msg
        and "malformed <visual>" in msg
    )
    assert "strict=False" in msg and 'meshes="shapes"' in msg and "\n" not in msg
    assert not (tmp_path / "r.html").exists()


def test_malformed_visual_is_not_drawn_in_shapes_mode(racecar, tmp_path):
    snap = snapshot(racecar, tmp_path / "r.html", meshes="shapes")
    assert snap.warnings == () and snap.meshes == "shapes"


def test_without_elements_cuts_only_the_named_elements():
    text = "\n\n" + MALFORMED  # whitespace before <?xml, as the URDF reader accepts
    out = without_elements(text, {"visual": frozenset({6}), "collision": frozenset()})
    root = ET.fromstring(out.strip())
    base = root.find("link")
    assert [v.find("geometry")[0].tag for v in base.findall("visual")] == ["box"]
    assert len(root.find("link[@name='wheel']").findall("visual")) == 1
    assert without_elements(text, {"visual": frozenset(), "collision": frozenset()}) is text


# --------------------------------------------------------------------------- #
# Issue 20: joints optional, check_limits, titles, the base frame              #
# --------------------------------------------------------------------------- #


def test_path_keyword_alone_draws_the_neutral_configuration(panda, tmp_path):
    snap = kinechain.snapshot(panda, path=tmp_path / "n.html", meshes="shapes")
    assert snap.path == (tmp_path / "n.html").absolute()
    assert facts(snap.path)["joints"] == pytest.approx(dict(panda.at().joints))
    # the call the issue reports: the page path given where the joints go
    snap = kinechain.snapshot(panda, str(tmp_path / "p.html"), meshes="shapes")
    assert snap.path.is_file() and facts(snap.path)["joints"] == pytest.approx(
        dict(panda.at().joints)
    )
    snap = snapshot(panda.at({"panda_joint1": 0.3}), tmp_path / "q.html", meshes="shapes")
    assert facts(snap.path)["joints"]["panda_joint1"] == 0.3  # the state at joint values


def test_missing_path_says_how_to_pass_it(panda, tmp_path):
    with pytest.raises(OutputPathError, match=r'no output file; pass path="snapshot.html"'):
        snapshot(panda.at({"panda_joint1": 0.3}))
    with pytest.raises(OutputPathError, match="no output file"):
        snapshot(panda)
    # joint values where the path goes: the message says they belong in the state
    with pytest.raises(OutputPathError, match=r"got dict \(joint values go in the state"):
        snapshot(panda, {"panda_joint1": 0.3})


def test_the_state_is_what_is_drawn(ur5, tmp_path):
    state = ur5.fk(UR5_JOINTS)  # fk's state, as at's
    f = facts(snapshot(state, tmp_path / "s.html", frames=["tool0"], meshes="shapes").path)
    assert f["joints"] == pytest.approx(dict(state.joints))
    assert all(f["joints"][n] == v for n, v in UR5_JOINTS.items())
    assert f["within_limits"] is True
    np.testing.assert_allclose(f["frames"]["tool0"], state["tool0"].matrix, atol=1e-12)
    # a registry name is its robot's neutral configuration
    f = facts(snapshot("worked_example_arm", tmp_path / "n.html", meshes="shapes").path)
    assert f["joints"] == pytest.approx(dict(load("worked_example_arm").at().joints))


def test_a_resolution_is_drawn_in_the_base_frame_only(ur5, tmp_path):
    p_cam = [[0.02, -0.01, 0.30], [0.0, 0.05, 0.25]]
    state = ur5.at(UR5_JOINTS)
    res = kinechain.resolve(state, p_cam, sensor="wrist_camera")
    f = facts(snapshot(state, tmp_path / "r.html", points=res, meshes="shapes").path)
    expected = state.transform(ur5.base_frame, "wrist_camera").apply(np.array(p_cam))
    np.testing.assert_allclose(f["points"], expected, atol=1e-12)
    away = kinechain.resolve(state, p_cam, sensor="wrist_camera", target="tool0")
    with pytest.raises(FrameMismatchError, match=f'resolve with target="{ur5.base_frame}"'):
        snapshot(state, tmp_path / "t.html", points=away, meshes="shapes")
    assert not (tmp_path / "t.html").exists()
    # the mesh choice as a value draws what the word draws
    assert snapshot(state, tmp_path / "m.html", meshes=Meshes("shapes")).meshes == "shapes"


def test_check_limits_false_draws_outside_the_limits(ur5, tmp_path):
    joints = dict(UR5_JOINTS, elbow_joint=4.0)  # limits [-pi, pi]
    with pytest.raises(JointLimitError, match="elbow_joint"):
        snapshot(ur5.at(joints), tmp_path / "x.html", meshes="shapes")
    snap = snapshot(
        ur5.at(joints, check_limits=False),
        tmp_path / "x.html",
        frames=["tool0"],
        meshes="shapes",
    )
    f = facts(snap.path)
    assert f["joints"]["elbow_joint"] == 4.0 and f["within_limits"] is False
    np.testing.assert_allclose(
        f["frames"]["tool0"], ur5.fk(joints, check_limits=False)["tool0"].matrix, atol=1e-12
    )


def test_title_uses_the_display_name_and_legend_names_the_base_frame(tmp_path):
    urdf = tmp_path / "r2d2.urdf"
    urdf.write_text(MALFORMED.replace('name="racecar"', 'name="physics"'))
    robot = load(str(urdf))
    assert robot.name == "physics" and display_name(robot) == "r2d2"
    page = snapshot(robot, urdf.with_suffix(".html"), meshes="shapes").path.read_text()
    assert "<title>r2d2 - kinechain snapshot</title>" in page
    head = page.split("var commands = [")[0]
    assert "<b>r2d2</b>" in head and html.escape('r2d2 (URDF robot "physics") (shapes)') in head
    assert html.escape('base frame "base"') in head


def test_legend_names_the_base_frame_not_a_link_called_base(ur5, tmp_path):
    assert ur5.base_frame == "world" and "base" in ur5.link_names
    page = snapshot(
        ur5.at(UR5_JOINTS),
        tmp_path / "u.html",
        points=[0.1, 0.2, 0.3],
        meshes="shapes",
    ).path
    head = page.read_text().split("var commands = [")[0]
    assert head.count(html.escape('base frame "world"')) == 2  # the positions and the detections
    assert facts(page)["base_frame"] == "world"


def test_generator_is_kinechains_version(panda, tmp_path):
    page = snapshot(panda, tmp_path / "v.html", meshes="shapes").path.read_text()
    assert f'<meta name="generator" content="kinechain {kinechain.__version__}">' in page


# --------------------------------------------------------------------------- #
# Issue 21: sensors=False, --title, --json                                     #
# --------------------------------------------------------------------------- #


def sensor_objects(page: Path) -> list[str]:
    return [
        c["path"]
        for c in commands(page)
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/sensors/")
    ]


def test_sensors_false_draws_no_sensor(ur5, tmp_path):
    shown = snapshot(ur5.at(UR5_JOINTS), tmp_path / "s.html", meshes="shapes").path
    assert "/meshcat/sensors/wrist_camera/frustum" in sensor_objects(shown)  # the control
    assert list(facts(shown)["sensors"]) == ["wrist_camera"]
    page = snapshot(ur5.at(UR5_JOINTS), tmp_path / "n.html", sensors=False, meshes="shapes").path
    assert sensor_objects(page) == [] and facts(page)["sensors"] == {}
    assert facts(page)["paths"]["sensors"] == {}


def test_cli_title_is_the_page_title_and_heading(tmp_path, capsys):
    out = tmp_path / "t.html"
    title = "Mug <pick> & place"
    assert (
        main(
            [
                "snapshot",
                "worked_example_arm",
                "--meshes",
                "shapes",
                "--title",
                title,
                "-o",
                str(out),
            ]
        )
        == 0
    )
    capsys.readouterr()
    text = out.read_text(encoding="utf-8")
    assert f"<title>{html.escape(title)}</title>" in text
    assert f"<b>{html.escape(title)}</b>" in text and "<pick>" not in text


def test_cli_json_describes_the_written_page(tmp_path, capsys):
    out = tmp_path / "j.html"
    argv = [
        "snapshot",
        "ur5_camera",
        "--meshes",
        "shapes",
        "--frames",
        "tool0",
        "-o",
        str(out),
        "--json",
    ]
    assert main(argv) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["path"] == str(out.absolute()) and got["size_bytes"] == out.stat().st_size
    assert got["meshes"] == "shapes" and got["warnings"] == [] and got["seconds"] > 0
    n_objects = len([c for c in commands(out) if c["type"] == "set_object"])
    assert got["objects"] == n_objects


def test_cli_json_lists_the_malformed_visual(tmp_path, capsys):
    urdf = tmp_path / "racecar.urdf"
    urdf.write_text(MALFORMED)
    out = tmp_path / "r.html"
    assert main(["snapshot", str(urdf), "-o", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    got = json.loads(cap.out)
    assert len(got["warnings"]) == 1 and re.search(
        r"racecar\.urdf:4: .*malformed <visual>", got["warnings"][0]
    )
