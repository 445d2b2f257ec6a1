"""Tests of the HTML snapshots (kinechain.snapshots.page).

Two kinds: tests that read the written page back in Python (self-contained, sizes,
atomic writes, the decoded scene commands, the ghost's arithmetic, the CLI), and
browser tests that open pages in headless Chromium (``tests/browser.py``) and
assert the robot and the markers were drawn where ``fk`` puts them, against a
control render with the robot hidden. The browser tests skip where Chromium is
not installed (``apt-get install chromium``).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
import umsgpack

import kinechain
import kinechain.snapshots.page as snapshot_module
from kinechain.cli import main
from kinechain.errors import (
    FrameNotFoundError,
    KinechainError,
    MeshNotFoundError,
    ShapeError,
)
from kinechain.loading import load
from kinechain.snapshots import geometry, mesh_objects
from kinechain.snapshots.ghost import wrong_order_ghost
from kinechain.snapshots.markers import rotation_y_to
from kinechain.snapshots.meshcat_api import main_js
from kinechain.snapshots.page import (
    DETECTION_COLOR,
    GHOST_COLOR,
    BasePoints,
    Meshes,
    Snapshot,
    snapshot,
)
from kinechain.snapshots.scene import Recorder

sys.path.insert(0, str(Path(__file__).resolve().parent))
import browser  # noqa: E402  (tests/browser.py: the headless-Chromium harness)

needs_chromium = pytest.mark.skipif(browser.chromium() is None, reason=browser.SKIP_REASON)

#: A configuration of the tour robot with every rotation non-trivial.
UR5_JOINTS = {
    "shoulder_pan_joint": 0.3,
    "shoulder_lift_joint": -1.2,
    "elbow_joint": 1.4,
    "wrist_1_joint": -0.8,
    "wrist_2_joint": 1.1,
    "wrist_3_joint": 0.4,
}
#: A detection in the wrist camera's optical frame (z forward) [m].
P_CAMERA = np.array([0.03, -0.02, 0.35])


# --------------------------------------------------------------------------- #
# Reading a page back                                                          #
# --------------------------------------------------------------------------- #


def facts(page: Path) -> dict:
    text = page.read_text(encoding="utf-8")
    m = re.search(
        r'<script type="application/json" id="kinechain-snapshot">(.*?)</script>', text, re.S
    )
    assert m, "the page carries no facts"
    return json.loads(m.group(1))


def commands(page: Path) -> list[dict]:
    """The page's scene commands, decoded (base64 -> msgpack -> dict)."""
    text = page.read_text(encoding="utf-8")
    start = text.index("var commands = [") + len("var commands = [")
    end = text.index("\n  ];", start)
    out = []
    for line in text[start:end].split("\n"):
        line = line.strip().rstrip(",")
        if line:
            out.append(umsgpack.unpackb(base64.b64decode(json.loads(line))))
    return out


def transforms(cmds: list[dict]) -> dict[str, np.ndarray]:
    return {
        c["path"]: np.array(c["matrix"], dtype=float).reshape(4, 4).T
        for c in cmds
        if c["type"] == "set_transform"
    }


def objects(cmds: list[dict], prefix: str) -> list[str]:
    return [c["path"] for c in cmds if c["type"] == "set_object" and c["path"].startswith(prefix)]


def write_arm(tmp_path: Path, mesh: str, *, with_file: bool) -> Path:
    """A two-link URDF whose visual is ``mesh`` (relative to the URDF), collisions boxes."""
    if with_file:
        target = tmp_path / mesh
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(mesh_objects.PLACEHOLDER_STL)
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        f"""<?xml version="1.0"?>
<robot name="tiny_arm">
  <link name="base">
    <visual><geometry><mesh filename="{mesh}"/></geometry></visual>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <link name="tip">
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="tip"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""
    )
    return urdf


# --------------------------------------------------------------------------- #
# The file                                                                     #
# --------------------------------------------------------------------------- #


def test_returns_path_and_size(panda, tmp_path):
    out = tmp_path / "p.html"
    snap = snapshot(panda, out, meshes="shapes")
    assert isinstance(snap, Snapshot)
    assert snap.path == out.absolute() and out.is_file()
    assert snap.size_bytes == out.stat().st_size > 0
    assert snap.meshes == "shapes" and snap.objects > 0 and snap.seconds >= 0
    assert str(snap) == f"{out.absolute()} ({snap.size_bytes} bytes)"
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.size_bytes = 1  # type: ignore[misc]


@pytest.mark.parametrize("meshes", ["visual", "collision", "shapes"])
def test_page_is_self_contained(panda, tmp_path, meshes):
    page = snapshot(panda, tmp_path / "p.html", frames=["panda_hand"], meshes=meshes).path
    text = page.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.I), "an external script"
    assert not re.search(r"<link\b", text, re.I), "an external stylesheet"
    assert not re.search(r"""\b(src|href)\s*=\s*["']?\s*(https?:)?//""", text, re.I)
    assert not re.search(r"""url\(\s*["']?(https?:)?//""", text, re.I)
    assert not re.search(r"""(fetch|import)\(\s*["'](https?:)?//""", text)
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    # every mesh travelled inside the page (DAE text, STL bytes); textures as data: URIs
    meshes_seen = 0
    for c in commands(page):
        obj = c.get("object", {}).get("object", {})
        geoms = c.get("object", {}).get("geometries", [])
        if obj.get("type") == "_meshfile_object" or any(
            g.get("type") == "_meshfile" for g in geoms
        ):
            meshes_seen += 1
        for uri in obj.get("resources", {}).values():
            assert uri == "" or uri.startswith("data:"), uri
        assert "url" not in obj and all("url" not in g for g in geoms)
    kinds = (
        []
        if meshes == "shapes"
        else [
            g.kind
            for lk in panda.source.urdf.links
            for g in (lk.visuals if meshes == "visual" else lk.collisions)
        ]
    )
    assert meshes_seen == kinds.count("mesh") and robot_objects(page) >= len(kinds)


def test_mesh_modes_sizes_panda_and_tour_robot(panda, ur5, tmp_path, record_property):
    sizes = {}
    for robot in (panda, ur5):
        for mode in ("visual", "collision", "shapes"):
            snap = snapshot(robot, tmp_path / f"{robot.name}_{mode}.html", meshes=mode)
            assert snap.meshes == mode
            sizes[f"{robot.name}/{mode}"] = snap.size_bytes
    record_property("snapshot_sizes_bytes", sizes)
    print("snapshot sizes [bytes]:", sizes)
    viewer = len(main_js())
    for name in ("panda", "ur5_camera"):
        assert sizes[f"{name}/visual"] > sizes[f"{name}/collision"] > sizes[f"{name}/shapes"]
        assert sizes[f"{name}/shapes"] < viewer + 60_000  # the viewer and a few kB of scene
    assert 10e6 < sizes["panda/visual"] < 20e6
    assert 0.5e6 < sizes["panda/collision"] < 2e6


def test_panda_cold_and_warm_pages(panda, tmp_path):
    """The cached geometry serves the next configuration (its timing, formerly asserted
    here under 1.5 s, is benchmarks/bench_snapshots.py's)."""
    geometry.clear_cache()  # cold: geometry built and encoded again
    cold = snapshot(panda, tmp_path / "cold.html", frames=["panda_hand"])
    warm = snapshot(panda.at({"panda_joint2": 0.4}), tmp_path / "warm.html", frames=["panda_hand"])
    assert cold.meshes == warm.meshes == "visual"
    assert cold.objects == warm.objects and abs(cold.size_bytes - warm.size_bytes) < 1000


def test_generation_prints_nothing(panda, tmp_path, capfd):
    geometry.clear_cache()
    snapshot(panda, tmp_path / "p.html", meshes="collision")
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_missing_mesh_strict_is_an_error_naming_it_and_leaves_nothing(tmp_path):
    robot = load(str(write_arm(tmp_path, "meshes/gone.stl", with_file=False)))
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    with pytest.raises(MeshNotFoundError) as info:
        snapshot(robot, out_dir / "arm.html", meshes=Meshes(strict=True))
    msg = str(info.value)
    assert "meshes/gone.stl" in msg and 'link "base"' in msg and "arm.urdf:4" in msg
    assert 'meshes="shapes"' in msg and "strict=False" in msg and "\n" not in msg
    assert list(out_dir.iterdir()) == []  # no page, no temporary file


def test_missing_mesh_is_a_labelled_stand_in_and_a_warning(tmp_path):
    robot = load(str(write_arm(tmp_path, "meshes/gone.stl", with_file=False)))
    snap = snapshot(robot, tmp_path / "arm.html")
    assert snap.meshes == "visual"
    assert len(snap.warnings) == 1
    w = snap.warnings[0]
    assert w.startswith(f'{tmp_path / "arm.urdf"}:4: link "base": visual mesh "meshes/gone.stl"')
    assert "was not found" in w and "stand-in box" in w and "\n" not in w
    cmds = commands(snap.path)
    assert objects(cmds, "/meshcat/stand_ins/0_base") == [
        "/meshcat/stand_ins/0_base/box",
        "/meshcat/stand_ins/0_base/label",
    ]
    label = [c for c in cmds if c["path"] == "/meshcat/stand_ins/0_base/label"][0]
    assert label["object"]["textures"][0]["text"] == "base: gone.stl was not found"
    # the box sits at the link (the mesh origin: identity here) at the neutral configuration
    assert np.allclose(transforms(cmds)["/meshcat/stand_ins/0_base"], np.eye(4))
    f = facts(snap.path)
    assert f["not_embedded"] == [
        {
            "link": "base",
            "kind": "mesh",
            "reference": "meshes/gone.stl",
            "mesh": None,
            "reason": "was not found",
            "stand_in": True,
        }
    ]
    page = snap.path.read_text(encoding="utf-8")
    legend = 'stand-in box: link "base": mesh "meshes/gone.stl" was not found'
    assert html.escape(legend) in page  # the caption (the legend) lists it
    assert str(tmp_path) not in page  # the page names no local path


def test_shapes_need_no_mesh_file(tmp_path):
    robot = load(str(write_arm(tmp_path, "meshes/gone.stl", with_file=False)))
    snap = snapshot(robot.at({"j": 0.5}), tmp_path / "arm.html", meshes="shapes")
    assert snap.meshes == "shapes"
    paths = objects(commands(snap.path), "/meshcat/robot")
    assert "/meshcat/robot/links/base" in paths and "/meshcat/robot/joints/j" in paths


def test_relative_mesh_of_a_urdf_file_is_embedded(tmp_path):
    robot = load(str(write_arm(tmp_path, "meshes/base.stl", with_file=True)))
    snap = snapshot(robot, tmp_path / "arm.html")
    assert snap.meshes == "visual"
    robot_objects = [
        c
        for c in commands(snap.path)
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")
    ]
    assert len(robot_objects) == 2  # the mesh and the sphere
    stl = [c for c in robot_objects if c["object"]["geometries"][0].get("format") == "stl"]
    assert len(stl) == 1 and bytes(stl[0]["object"]["geometries"][0]["data"].data).startswith(
        b"solid"
    )


def test_robot_without_geometry_is_drawn_as_shapes(tmp_path):
    robot = load("worked_example_arm")
    snap = snapshot(robot, tmp_path / "w.html", meshes="visual")
    assert snap.meshes == "shapes" and facts(snap.path)["meshes"] == "shapes"


def test_failure_midway_leaves_no_page_and_keeps_the_old_one(panda, tmp_path, monkeypatch):
    out = tmp_path / "p.html"
    out.write_text("the previous page")

    def broken(self):
        yield "first command"
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(Recorder, "commands", broken)
    with pytest.raises(OSError, match="simulated"):
        snapshot(panda, out, meshes="shapes")
    assert out.read_text() == "the previous page"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.html"]


def test_replaces_an_existing_page_with_normal_permissions(panda, tmp_path):
    out = tmp_path / "p.html"
    out.write_text("old")
    snapshot(panda, out, meshes="shapes")
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert out.stat().st_mode & 0o044, "the page should be readable like any new file"


def test_bad_arguments(panda, tmp_path):
    with pytest.raises(KinechainError, match="meshes must be one of"):
        snapshot(panda, tmp_path / "p.html", meshes="fancy")
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"'):
        snapshot(panda, tmp_path / "p.html", frames=["panda_hnd"])
    with pytest.raises(FrameNotFoundError, match="sensor"):
        snapshot(panda, tmp_path / "p.html", sensors=["nope"])
    with pytest.raises(ShapeError, match=r"\(N, 3\)"):
        snapshot(panda, tmp_path / "p.html", points=[[1.0, 2.0]])
    with pytest.raises(ShapeError, match="finite"):
        snapshot(panda, tmp_path / "p.html", ghost=[[np.nan, 0, 0]])
    with pytest.raises(KinechainError, match="does not exist"):
        snapshot(panda, tmp_path / "missing_dir" / "p.html")
    assert list(tmp_path.iterdir()) == []


def test_package_exports_the_function(tmp_path):
    import kinechain

    assert kinechain.snapshot is snapshot_module.snapshot
    snap = kinechain.snapshot("worked_example_arm", tmp_path / "w.html")
    assert snap.path.is_file() and snap.size_bytes == snap.path.stat().st_size


# --------------------------------------------------------------------------- #
# The scene, decoded in Python                                                 #
# --------------------------------------------------------------------------- #


def test_scene_holds_frames_sensors_points_at_fk(ur5, tmp_path):
    T_base_cam = ur5.transform(ur5.base_frame, "wrist_camera", UR5_JOINTS)
    p_base = T_base_cam.apply(P_CAMERA)
    ghost = wrong_order_ghost(ur5.at(UR5_JOINTS), "wrist_camera", P_CAMERA)
    page = snapshot(
        ur5.at(UR5_JOINTS),
        tmp_path / "u.html",
        frames=["tool0", "forearm_link"],
        ghost=ghost,
        points=p_base,
        meshes="collision",
    ).path
    cmds = commands(page)
    tf = transforms(cmds)
    poses = ur5.fk(UR5_JOINTS)
    for f in ("tool0", "forearm_link"):
        np.testing.assert_allclose(tf[f"/meshcat/frames/{f}"], poses[f].matrix, atol=1e-12)
        assert f"/meshcat/frames/{f}/label" in objects(cmds, "/meshcat/frames/")
    np.testing.assert_allclose(tf["/meshcat/sensors/wrist_camera"], T_base_cam.matrix, atol=1e-12)
    np.testing.assert_allclose(tf["/meshcat/points/detections/0"][:3, 3], p_base, atol=1e-12)
    np.testing.assert_allclose(tf["/meshcat/points/ghost/0"][:3, 3], ghost, atol=1e-12)
    # the robot's meshes are placed at the configuration: one per collision geometry
    robot_meshes = objects(cmds, "/meshcat/robot/")
    assert len(robot_meshes) == sum(len(lk.collisions) for lk in ur5.source.urdf.links)
    f = facts(page)
    assert f["joints"] == pytest.approx(UR5_JOINTS)
    np.testing.assert_allclose(f["frames"]["tool0"], poses["tool0"].matrix, atol=1e-12)


def frustum_vertices(page: Path, sensor: str) -> np.ndarray:
    """The frustum's line-segment vertices (2k, 3) in the camera's optical frame [m]."""
    (frustum,) = [
        c
        for c in commands(page)
        if c["path"] == f"/meshcat/sensors/{sensor}/frustum" and c["type"] == "set_object"
    ]
    pos = frustum["object"]["geometries"][0]["data"]["attributes"]["position"]
    return np.frombuffer(pos["array"].data, dtype=np.float32).reshape(-1, 3).astype(float)


#: The image rectangle's outer edge: pixel centres are integers, so the border of a
#: width x height image is [-0.5, width - 0.5] x [-0.5, height - 0.5] [px].
EDGE_PX = 0.5


def test_frustum_follows_the_intrinsics(ur5, tmp_path):
    page = snapshot(ur5.at(UR5_JOINTS), tmp_path / "u.html", meshes="shapes").path
    intr = ur5.sensors["wrist_camera"].intrinsics
    assert intr.distortion_model == "plumb_bob" and not any(intr.distortion)  # a pinhole
    xyz = frustum_vertices(page, "wrist_camera")
    assert np.allclose(xyz[0:8:2], 0)  # four rays from the optical centre
    corners = xyz[1:8:2]  # their ends: the image corners
    depth = corners[0, 2]
    assert depth > 0 and np.allclose(corners[:, 2], depth)  # z forward
    lo, w, h = -EDGE_PX, intr.width - EDGE_PX, intr.height - EDGE_PX
    for (u, v), c in zip([(lo, lo), (w, lo), (w, h), (lo, h)], corners):
        np.testing.assert_allclose(c[0] / depth * intr.fx + intr.cx, u, atol=1e-3)
        np.testing.assert_allclose(c[1] / depth * intr.fy + intr.cy, v, atol=1e-3)


# --------------------------------------------------------------------------- #
# The ghost                                                                    #
# --------------------------------------------------------------------------- #


def test_ghost_reversed_is_the_document_bug():
    robot = load("worked_example_arm")
    p = np.array([0.30, 0.10, 0.20])
    # identity rotations: the order does not matter, as the document says
    right = robot.transform("base", "wrist_camera", {"wrist_joint": 0.0}).apply(p)
    np.testing.assert_allclose(right, [0.80, 0.10, 1.45], atol=1e-12)
    np.testing.assert_allclose(
        wrong_order_ghost(robot.at({"wrist_joint": 0.0}), "wrist_camera", p), right, atol=1e-12
    )
    # a rotated wrist: T_WC T_BW instead of T_BW T_WC
    j = {"wrist_joint": 0.9}
    T_bw = np.asarray(robot.transform("base", "wrist", j).matrix)
    T_wc = np.asarray(robot.transform("wrist", "camera", j).matrix)
    want = (T_wc @ T_bw @ np.append(p, 1.0))[:3]
    got = wrong_order_ghost(robot.at(j), "wrist_camera", p)
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert np.linalg.norm(got - robot.transform("base", "wrist_camera", j).apply(p)) > 0.1


def test_ghost_inverted_and_shapes(ur5):
    T = ur5.transform(ur5.base_frame, "wrist_camera", UR5_JOINTS)
    got = wrong_order_ghost(ur5.at(UR5_JOINTS), "wrist_camera", P_CAMERA, bug="inverted")
    np.testing.assert_allclose(got, T.inverse().apply(P_CAMERA), atol=1e-12)
    many = wrong_order_ghost(ur5.at(UR5_JOINTS), "wrist_camera", np.tile(P_CAMERA, (4, 1)))
    assert many.shape == (4, 3)
    np.testing.assert_allclose(
        many[2], wrong_order_ghost(ur5.at(UR5_JOINTS), "wrist_camera", P_CAMERA)
    )
    with pytest.raises(KinechainError, match="bug must be one of"):
        wrong_order_ghost(ur5.at(UR5_JOINTS), "wrist_camera", P_CAMERA, bug="sideways")
    with pytest.raises(FrameNotFoundError):
        wrong_order_ghost(ur5.at(UR5_JOINTS), "wrist_camra", P_CAMERA)


# --------------------------------------------------------------------------- #
# The CLI                                                                      #
# --------------------------------------------------------------------------- #


def test_cli_snapshot(ur5, tmp_path, capsys):
    out = tmp_path / "cli.html"
    argv = ["snapshot", "ur5_camera", "--frames", "tool0", "--point", "0.03,-0.02,0.35"]
    argv += ["--sensor", "wrist_camera", "--ghost", "--meshes", "shapes", "-o", str(out)]
    argv += [f"--joint={n}={v}" for n, v in UR5_JOINTS.items()]
    assert main(argv) == 0
    printed = capsys.readouterr().out.strip()
    assert printed == f"{out.absolute()} ({out.stat().st_size} bytes)"
    f = facts(out)
    T = ur5.transform(ur5.base_frame, "wrist_camera", UR5_JOINTS)
    np.testing.assert_allclose(f["points"], [T.apply(P_CAMERA)], atol=1e-12)
    np.testing.assert_allclose(
        f["ghost"], [wrong_order_ghost(ur5.at(UR5_JOINTS), "wrist_camera", P_CAMERA)], atol=1e-12
    )
    assert list(f["frames"]) == ["tool0"] and f["meshes"] == "shapes"


def test_cli_snapshot_outside_the_limits_resolves_and_ghosts_at_the_drawn_state(ur5, tmp_path):
    out = tmp_path / "wide.html"
    joints = dict(UR5_JOINTS, elbow_joint=4.0)  # limits [-pi, pi]
    argv = ["snapshot", "ur5_camera", "--point", "0.03,-0.02,0.35", "--sensor", "wrist_camera"]
    argv += ["--ghost", "--meshes", "shapes", "--no-check-limits", "-o", str(out)]
    argv += [f"--joint={n}={v}" for n, v in joints.items()]
    assert main(argv) == 0
    f = facts(out)
    T = np.asarray(ur5.fk(joints, check_limits=False)["wrist_camera"].matrix)
    np.testing.assert_allclose(f["points"], [T[:3, :3] @ P_CAMERA + T[:3, 3]], atol=1e-12)
    state = ur5.at(joints, check_limits=False)
    np.testing.assert_allclose(
        f["ghost"], [wrong_order_ghost(state, "wrist_camera", P_CAMERA)], atol=1e-12
    )
    assert f["joints"]["elbow_joint"] == 4.0 and f["within_limits"] is False


def test_cli_snapshot_errors(tmp_path, capsys):
    assert main(["snapshot", "panda", "--ghost", "-o", str(tmp_path / "x.html")]) == 2
    assert "--ghost needs --sensor" in capsys.readouterr().err
    assert main(["snapshot", "panda", "--frames", "panda_hnd", "-o", str(tmp_path / "x.html")]) == 2
    assert 'did you mean "panda_hand"' in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- #
# In the browser                                                               #
# --------------------------------------------------------------------------- #


def robot_objects(page: Path) -> int:
    return len(objects(commands(page), "/meshcat/robot/"))


@needs_chromium
@pytest.mark.parametrize("meshes", ["visual", "shapes"])
def test_browser_draws_the_panda(panda, tmp_path, meshes):
    page = snapshot(
        panda.at({"panda_joint2": 0.5, "panda_joint4": -1.8}),
        tmp_path / "p.html",
        meshes=meshes,
    ).path
    result = browser.probe(page)
    browser.assert_robot_drawn(result, meshes=robot_objects(page))
    assert result.robot_meshes == robot_objects(page)
    print(f"{meshes}: {result.robot_pixels} robot pixels, {result.seconds:.2f} s in chromium")


@needs_chromium
@pytest.mark.parametrize("control", ["robot hidden", "scene never loaded", "blank page"])
def test_browser_negative_controls_report_not_drawn(panda, tmp_path, control):
    page = snapshot(panda, tmp_path / "p.html", meshes="shapes").path
    before = ""
    if control == "robot hidden":
        before = browser.hide_robot_script()
    elif control == "scene never loaded":
        page = browser.without_commands(page, tmp_path / "empty.html")
    else:
        page = tmp_path / "blank.html"
        page.write_text("<!DOCTYPE html><html><body></body></html>")
    result = browser.probe(page, before=before)
    with pytest.raises(browser.NotDrawn, match="robot not drawn"):
        browser.assert_robot_drawn(result, meshes=1)
    if control == "robot hidden":  # the page itself loaded fine: only the robot is missing
        assert result.ok and result.data["status"]["loaded"]
        assert result.robot_pixels == 0 and result.robot_meshes == 0


@needs_chromium
def test_browser_markers_where_fk_and_the_sensor_chain_put_them(ur5, tmp_path):
    T_base_cam = ur5.transform(ur5.base_frame, "wrist_camera", UR5_JOINTS)
    if hasattr(ur5, "resolve"):
        p_base = np.asarray(
            kinechain.resolve(ur5.at(UR5_JOINTS), P_CAMERA, sensor="wrist_camera").points
        )
        np.testing.assert_allclose(p_base, T_base_cam.apply(P_CAMERA), atol=1e-12)
    else:  # pragma: no cover
        p_base = T_base_cam.apply(P_CAMERA)
    ghost = wrong_order_ghost(ur5.at(UR5_JOINTS), "wrist_camera", P_CAMERA)
    page = snapshot(
        ur5.at(UR5_JOINTS),
        tmp_path / "u.html",
        frames=["tool0"],
        ghost=ghost,
        points=p_base,
        meshes="collision",
    ).path
    paths = [
        "/meshcat/frames/tool0",
        "/meshcat/sensors/wrist_camera",
        "/meshcat/points/detections/0",
        "/meshcat/points/ghost/0",
    ]
    result = browser.probe(
        page, paths=paths, colors={"detection": DETECTION_COLOR, "ghost": GHOST_COLOR}
    )
    browser.assert_robot_drawn(result, meshes=robot_objects(page))
    # the scene graph's world poses, read in the page, are fk's
    np.testing.assert_allclose(
        result.world(paths[0]), ur5.fk(UR5_JOINTS)["tool0"].matrix, atol=1e-9
    )
    np.testing.assert_allclose(result.world(paths[1]), T_base_cam.matrix, atol=1e-9)
    np.testing.assert_allclose(result.world(paths[2])[:3, 3], p_base, atol=1e-9)
    np.testing.assert_allclose(result.world(paths[3])[:3, 3], ghost, atol=1e-9)
    # the uniquely coloured markers are rendered where a pinhole camera with the page's
    # eye, target and field of view projects them (computed here, not in the page)
    cam = facts(page)["camera"]
    for name, p in (("detection", p_base), ("ghost", ghost)):
        seen = result.color(name)
        assert seen["count"] > 20, f"{name} marker not rendered: {seen}"
        want = browser.project(
            p,
            cam["eye"],
            cam["target"],
            fov_deg=cam["fov_deg"],
            width=browser.WIDTH,
            height=browser.HEIGHT,
        )
        np.testing.assert_allclose([seen["x"] + 0.5, seen["y"] + 0.5], want, atol=2.0)


@needs_chromium
def test_browser_screenshot_of_the_page_as_it_is(ur5, tmp_path):
    """The page renders by itself (its own loop, no probe): a screenshot differs from
    that of the same page with the robot hidden."""
    from PIL import Image, ImageChops

    page = snapshot(
        ur5.at(UR5_JOINTS), tmp_path / "u.html", frames=["tool0"], meshes="collision"
    ).path
    shown = np.asarray(Image.open(browser.screenshot(page, tmp_path / "shown.png")).convert("RGB"))
    hidden = np.asarray(
        Image.open(
            browser.screenshot(page, tmp_path / "hidden.png", before=browser.hide_robot_script())
        ).convert("RGB")
    )
    assert shown.shape == hidden.shape
    changed = (np.abs(shown.astype(int) - hidden.astype(int)).max(axis=2) > 24).sum()
    assert changed > 0.01 * shown.shape[0] * shown.shape[1], f"only {changed} pixels show the robot"
    assert (
        ImageChops.difference(Image.fromarray(shown), Image.fromarray(hidden)).getbbox() is not None
    )


def test_cylinder_rotation_maps_y_onto_any_direction():
    rng = np.random.default_rng(7)
    dirs = [np.array(d, float) for d in ([0, 1, 0], [0, -1, 0], [1e-10, -1, 0], [1, 0, 0])]
    dirs += list(rng.normal(size=(200, 3)))
    for d in dirs:
        d = d / np.linalg.norm(d)
        R = rotation_y_to(d)
        np.testing.assert_allclose(R @ [0.0, 1.0, 0.0], d, atol=1e-7)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
        assert np.linalg.det(R) > 0


def test_many_points_become_one_cloud(panda, tmp_path):
    rng = np.random.default_rng(1)
    P = rng.uniform(-0.5, 0.5, size=(300, 3)) + [0.0, 0.0, 0.5]
    page = snapshot(
        panda,
        tmp_path / "p.html",
        ghost=P + 0.05,
        points=P,
        meshes="shapes",
    ).path
    cmds = commands(page)
    assert objects(cmds, "/meshcat/points/detections/") == ["/meshcat/points/detections/cloud"]
    assert objects(cmds, "/meshcat/points/ghost/") == ["/meshcat/points/ghost/cloud"]
    assert "/meshcat/points/ghost_links" in objects(cmds, "/meshcat/points/")
    np.testing.assert_allclose(facts(page)["points"], P, atol=1e-12)


def test_covariance_draws_3_sigma_ellipsoids(ur5, tmp_path):
    res = kinechain.resolve(
        ur5.at(UR5_JOINTS),
        [P_CAMERA, P_CAMERA + 0.1],
        sensor="wrist_camera",
        noise=kinechain.Noise(joint_sigma=0.003),
    )
    page = snapshot(ur5.at(UR5_JOINTS), tmp_path / "e.html", points=res, meshes="shapes").path
    tf = transforms(commands(page))
    for i in range(2):
        M = tf[f"/meshcat/points/ellipsoids/{i}"]
        np.testing.assert_allclose(M[:3, 3], res.points[i], atol=1e-12)
        # a unit sphere mapped by A = V diag(3 sigma): A A^T = 9 C
        A = M[:3, :3]
        np.testing.assert_allclose(A @ A.T, 9.0 * res.covariance[i], atol=1e-15)
    np.testing.assert_allclose(facts(page)["covariance"], res.covariance, atol=1e-18)
    with pytest.raises(ShapeError, match="covariance"):
        snapshot(
            ur5.at(UR5_JOINTS),
            tmp_path / "bad.html",
            points=BasePoints(res.points, res.covariance[:1]),
        )


@needs_chromium
def test_browser_draws_the_tours_snapshot(tmp_path, capsys):
    from kinechain.cli import main
    from kinechain.tour import TOUR_DETECTION_M, TOUR_JOINTS

    assert main(["tour", "--out-dir", str(tmp_path)]) == 0
    capsys.readouterr()
    page = tmp_path / "kinechain-tour.html"
    robot = load("ur5_camera")
    p_base = kinechain.resolve(
        robot.at(TOUR_JOINTS), TOUR_DETECTION_M, sensor="wrist_camera"
    ).points
    paths = ["/meshcat/frames/tool0", "/meshcat/points/detections/0"]
    result = browser.probe(page, paths=paths, colors={"detection": DETECTION_COLOR})
    browser.assert_robot_drawn(result, meshes=robot_objects(page))
    np.testing.assert_allclose(
        result.world(paths[0]), robot.fk(TOUR_JOINTS)["tool0"].matrix, atol=1e-9
    )
    np.testing.assert_allclose(result.world(paths[1])[:3, 3], p_base, atol=1e-9)
    assert result.color("detection")["count"] > 20
