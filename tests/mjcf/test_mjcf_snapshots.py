"""Snapshots of MJCF robots: mesh and primitive geoms drawn at their MJCF placements, read
back from the page and compared with MuJoCo's own geom poses."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc

umsgpack = pytest.importorskip("umsgpack")

MODEL = Path(__file__).parent / "models" / "shapes.xml"
TOLERANCE = 1e-9


def _commands(page: Path) -> list[dict]:
    """The page's scene commands (base64 -> msgpack -> dict)."""
    text = page.read_text(encoding="utf-8")
    start = text.index("var commands = [") + len("var commands = [")
    end = text.index("\n  ];", start)
    lines = [line.strip().rstrip(",") for line in text[start:end].split("\n")]
    return [umsgpack.unpackb(base64.b64decode(json.loads(line))) for line in lines if line]


def _drawn(page: Path) -> dict[str, tuple[str, np.ndarray]]:
    """Visual path -> (geometry type, its 4x4 pose in the page's world)."""
    kinds, poses = {}, {}
    for c in _commands(page):
        if not c["path"].startswith("/meshcat/robot/visuals/"):
            continue
        if c["type"] == "set_object":
            kinds[c["path"]] = c["object"]["geometries"][0]["type"]
        elif c["type"] == "set_transform":
            poses[c["path"]] = np.array(c["matrix"], dtype=float).reshape(4, 4).T
    return {p: (kinds[p], poses[p]) for p in kinds}


def test_an_mjcf_snapshot_draws_its_geoms_where_mujoco_puts_them(tmp_path):
    """Visual-only geoms only (the colliding sphere is a collision shape): the mesh at the
    body pose times its written pos/euler (MuJoCo's geom_xpos of a mesh is moved to the
    mesh's centre of mass, so that one is by hand; the page folds the mesh's scale into
    its matrix), the box at MuJoCo's geom_xpos/xmat, the
    capsule's cylinder at MuJoCo's geom_xpos and its end spheres at the segment's ends."""
    mujoco = pytest.importorskip("mujoco")
    robot = kc.load(MODEL)
    snap = kc.snapshot(robot.at({"j": 0.4}), tmp_path / "shapes.html")
    assert snap.meshes == "visual"
    drawn = _drawn(snap.path)
    kinds = sorted(k for k, _ in drawn.values())
    assert kinds == [
        "BoxGeometry",
        "CylinderGeometry",
        "SphereGeometry",
        "SphereGeometry",
        "_meshfile",
    ]
    model = mujoco.MjModel.from_xml_path(str(MODEL))
    data = mujoco.MjData(model)
    data.qpos[0] = 0.4
    mujoco.mj_kinematics(model, data)
    by_kind = {}
    for kind, T in drawn.values():
        by_kind.setdefault(kind, []).append(T)
    geom = {int(model.geom_type[g]): g for g in range(model.ngeom) if model.geom_contype[g] == 0}
    g_box, g_capsule = geom[mujoco.mjtGeom.mjGEOM_BOX], geom[mujoco.mjtGeom.mjGEOM_CAPSULE]
    T_box = by_kind["BoxGeometry"][0]
    assert np.abs(T_box[:3, 3] - data.geom_xpos[g_box]).max() <= TOLERANCE
    assert np.abs(T_box[:3, :3] - data.geom_xmat[g_box].reshape(3, 3)).max() <= TOLERANCE
    T_cyl = by_kind["CylinderGeometry"][0]
    assert np.abs(T_cyl[:3, 3] - data.geom_xpos[g_capsule]).max() <= TOLERANCE
    axis = data.geom_xmat[g_capsule].reshape(3, 3)[:, 2]
    half = model.geom_size[g_capsule][1]
    ends = sorted((T[:3, 3] for T in by_kind["SphereGeometry"]), key=lambda p: p[2])
    want = sorted(
        (data.geom_xpos[g_capsule] + s * half * axis for s in (-1, 1)), key=lambda p: p[2]
    )
    assert np.abs(np.array(ends) - np.array(want)).max() <= TOLERANCE
    T_world_base = np.eye(4)
    T_world_base[:3, :3], T_world_base[:3, 3] = data.xmat[1].reshape(3, 3), data.xpos[1]
    c, s = np.cos(np.pi / 2), np.sin(np.pi / 2)
    T_base_mesh = np.array([[1, 0, 0, 0.1], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])
    T_mesh, want = by_kind["_meshfile"][0], T_world_base @ T_base_mesh
    assert np.abs(T_mesh[:3, 3] - want[:3, 3]).max() <= TOLERANCE
    assert np.abs(T_mesh[:3, :3] - 2.0 * want[:3, :3]).max() <= TOLERANCE  # scale="2 2 2"


def test_the_collision_shapes_are_the_colliding_geoms(tmp_path):
    robot = kc.load(MODEL)
    shapes = {lk.name: (len(lk.visuals), len(lk.collisions)) for lk in robot.source.urdf.links}
    assert shapes["base"] == (5, 1)  # mesh, box, capsule as 3; the sphere collides
    snap = kc.snapshot(robot, tmp_path / "c.html", meshes="collision")
    assert snap.meshes == "collision"
