"""Snapshot pages are safe to share (issue 13): containment, content checks, output paths.

A malicious package is built in ``tmp_path``: a canary file (a unique random token) sits
outside the package and is referenced in every way a URDF or a mesh can name a file. No
byte of the canary may reach the page: not as text, not inside any base64 run or data URI
(every base64 run of the page is decoded, recursively, and searched). Each case must
produce its warning and a stand-in (or a blank texture), and ``strict=True`` must refuse
it. A positive control (the same case with ``mesh_roots`` widened) shows the scanner does
find the canary once the file is embedded. Legitimate robots still render their meshes,
checked in headless Chromium (``tests/browser.py``).
"""

from __future__ import annotations

import base64
import json
import os
import re
import secrets
import socket
import stat
import struct
import subprocess
import sys
import tempfile
import zlib
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from kinechain.errors import (
    KinechainError,
    MeshNotFoundError,
    OutputPathError,
    UnsafeMeshError,
)
from kinechain.loading import load
from kinechain.robot.model import Robot
from kinechain.snapshots.page import Meshes, Snapshot, snapshot
from kinechain.snapshots.scene import STAND_INS_PATH, Recorder
from kinechain.urdf.meshes import BLANK_PNG_URI, robot_roots, urdf_root
from kinechain.urdf.reader import read_urdf

sys.path.insert(0, str(Path(__file__).resolve().parent))
import browser  # noqa: E402  (tests/browser.py: the headless-Chromium harness)

needs_chromium = pytest.mark.skipif(browser.chromium() is None, reason=browser.SKIP_REASON)

# --------------------------------------------------------------------------- #
# Files                                                                        #
# --------------------------------------------------------------------------- #


def png(text: bytes = b"") -> bytes:
    """A valid 1x1 PNG, with ``text`` in a tEXt chunk."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
    if text:
        out += chunk(b"tEXt", b"Comment\x00" + text)
    return out + chunk(b"IDAT", zlib.compress(b"\x00\xff\x00\x00")) + chunk(b"IEND", b"")


def ascii_stl(name: str, size: float = 0.1) -> str:
    return (
        f"solid {name}\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex {size} 0 0\n"
        f"vertex 0 {size} 0\nendloop\nendfacet\nendsolid {name}\n"
    )


def binary_stl(n: int = 12, size: float = 0.2) -> bytes:
    """A closed-ish binary STL: ``n`` triangles of a fan (a valid binary STL)."""
    import math

    out = bytearray(b"kinechain test binary stl".ljust(80, b" ")) + struct.pack("<I", n)
    for k in range(n):
        a, b = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        v = [(0, 0, size), (size * math.cos(a), size * math.sin(a), 0)]
        v.append((size * math.cos(b), size * math.sin(b), 0))
        out += struct.pack("<12fH", 0, 0, 1, *[c for p in v for c in p], 0)
    return bytes(out)


OBJ_TRIANGLE = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n"


def collada(init_from: str = "", doctype: str = "") -> str:
    """A one-triangle COLLADA file; ``init_from``: an image it names (a texture)."""
    images = (
        f'<library_images><image id="img"><init_from>{init_from}</init_from></image>'
        "</library_images>"
        if init_from
        else ""
    )
    return f"""<?xml version="1.0" encoding="utf-8"?>{doctype}
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  {images}
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 0.1 0 0 0 0.1 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n">
    <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


def urdf_text(visuals: dict[str, str]) -> str:
    """A root link with a real mesh, and one child link per ``{link: mesh reference}``."""
    links = ['<link name="root"><visual><geometry><mesh filename="meshes/ok.stl"/>'
             "</geometry></visual></link>"]  # fmt: skip
    joints = []
    for k, (name, ref) in enumerate(visuals.items()):
        links.append(
            f'<link name="{name}"><visual><origin xyz="0 0 0.05"/><geometry>'
            f'<mesh filename="{ref}"/></geometry></visual></link>'
        )
        joints.append(
            f'<joint name="j_{name}" type="fixed"><parent link="root"/><child link="{name}"/>'
            f'<origin xyz="{0.2 * (k + 1):.2f} 0 0"/></joint>'
        )
    return (
        '<?xml version="1.0"?>\n<robot name="hostile">\n'
        + "\n".join(links + joints)
        + "\n</robot>\n"
    )


class Hostile:
    """The malicious package: ``tmp/pkgs/x`` (package ``x``), secrets in ``tmp/secret``
    and ``tmp/pkgs/secret`` (both outside the package), the canary token in each."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.token = "KCCANARY" + secrets.token_hex(16)
        t = self.token
        self.secret = tmp / "secret"
        self.pkgs = tmp / "pkgs"
        self.pkg = self.pkgs / "x"
        meshes = self.pkg / "meshes"
        for d in (self.secret, self.pkgs / "secret", meshes):
            d.mkdir(parents=True)
        (self.pkg / "package.xml").write_text("<package><name>x</name></package>\n")
        for d in (self.secret, self.pkgs / "secret"):
            (d / "key.stl").write_text(ascii_stl(t))  # a valid STL: only containment refuses it
            (d / "file.obj").write_text(f"o {t}\n" + OBJ_TRIANGLE)
            (d / "tex.png").write_bytes(png(t.encode()))
            (d / "evil.mtl").write_text(f"newmtl {t}\nKd 1 0 0\nmap_Kd tex.png\n")
        (meshes / "ok.stl").write_text(ascii_stl("ok"))
        (meshes / "link.stl").symlink_to(self.secret / "key.stl")
        (meshes / "notamesh.stl").write_text(f"api_token = {t}\n")
        (meshes / "noext").write_text(f"{t}\n")
        (meshes / "token.txt").write_text(f"{t}\n")
        (meshes / "abs_tex.dae").write_text(collada(str(self.secret / "tex.png")))
        (meshes / "rel_tex.dae").write_text(collada("token.txt"))
        (meshes / "out_tex.dae").write_text(collada("../../secret/tex.png"))
        (meshes / "url_tex.dae").write_text(collada("https://example.invalid/pixel.png"))
        xxe = f'<!DOCTYPE c [<!ENTITY e SYSTEM "file://{self.secret}/key.stl">]>'
        (meshes / "xxe.dae").write_text(collada(doctype=xxe).replace("Z_UP", "&e;"))
        (meshes / "mtl_out.obj").write_text(f"mtllib ../../../secret/evil.mtl\n{OBJ_TRIANGLE}")
        (meshes / "in.mtl").write_text(f"newmtl m\nmap_Kd {self.secret}/tex.png\n")
        (meshes / "mtl_in.obj").write_text(f"mtllib in.mtl\nusemtl m\n{OBJ_TRIANGLE}")
        os.mkfifo(meshes / "fifo.stl")
        self.urdf = self.pkg / "robot.urdf"

    def robot(self, visuals: dict[str, str]) -> Robot:
        self.urdf.write_text(urdf_text(visuals))
        return Robot(read_urdf(self.urdf), name="hostile", floating_base=False,
                     package_dirs=[self.pkgs])  # fmt: skip


#: link -> (reference; {reference/tmp placeholders}, reason in the warning, error class)
CASES = {
    "pkg_dotdot": (
        "package://x/../secret/key.stl",
        "is outside the robot's roots",
        UnsafeMeshError,
    ),
    "rel_dotdot": ("../secret/file.obj", "is outside the robot's roots", UnsafeMeshError),
    "absolute": ("{secret}/key.stl", "is outside the robot's roots", UnsafeMeshError),
    "file_url": ("file://{secret}/key.stl", "is outside the robot's roots", UnsafeMeshError),
    "symlink": ("meshes/link.stl", "is outside the robot's roots", UnsafeMeshError),
    "dae_abs_texture": ("meshes/abs_tex.dae", "is outside the robot's roots", UnsafeMeshError),
    "dae_rel_nonimage": ("meshes/rel_tex.dae", "is not a PNG or JPEG image", UnsafeMeshError),
    "dae_rel_outside": ("meshes/out_tex.dae", "is outside the robot's roots", UnsafeMeshError),
    "dae_url_texture": ("meshes/url_tex.dae", "is a URL, which is never fetched", UnsafeMeshError),
    "dae_xxe": ("meshes/xxe.dae", "is not a COLLADA file", UnsafeMeshError),
    "obj_mtllib_outside": ("meshes/mtl_out.obj", "is outside the robot's roots", UnsafeMeshError),
    "mtl_map_outside": ("meshes/mtl_in.obj", "is outside the robot's roots", UnsafeMeshError),
    "not_a_mesh": ("meshes/notamesh.stl", "is not an STL file", UnsafeMeshError),
    "no_extension": ("meshes/noext", "is not a mesh file", UnsafeMeshError),
    "fifo": ("meshes/fifo.stl", "is not a regular file", UnsafeMeshError),
    "missing": ("meshes/gone.stl", "was not found", MeshNotFoundError),
}
#: Cases where the mesh itself is embedded and only what it pulls in is not.
SUB_RESOURCE = {
    "dae_abs_texture", "dae_rel_nonimage", "dae_rel_outside", "dae_url_texture",
    "obj_mtllib_outside", "mtl_map_outside",
}  # fmt: skip


def reference(case: str, h: Hostile) -> str:
    return CASES[case][0].format(secret=h.secret)


@pytest.fixture
def hostile(tmp_path):
    return Hostile(tmp_path)


# --------------------------------------------------------------------------- #
# Searching a page for the canary                                             #
# --------------------------------------------------------------------------- #

_B64_RUN = re.compile(rb"[A-Za-z0-9+/]{12,}={0,2}")


def _b64_decodings(data: bytes, depth: int) -> list[bytes]:
    """Every base64 run of ``data`` decoded (at each of the 4 alignments), recursively."""
    out = []
    for m in _B64_RUN.finditer(data):
        run = m.group(0).rstrip(b"=")
        for shift in range(4):
            part = run[shift:]
            if len(part) % 4 == 1:  # one stray character cannot be decoded: drop it
                part = part[:-1]
            if len(part) < 8:
                continue
            try:
                decoded = base64.b64decode(part + b"=" * (-len(part) % 4), validate=True)
            except ValueError:
                continue
            out.append(decoded)
            if depth > 1:
                out += _b64_decodings(decoded, depth - 1)
    return out


def _strings(obj) -> list[bytes]:
    """Every str/bytes inside a decoded msgpack command."""
    if isinstance(obj, dict):
        return [s for k, v in obj.items() for s in _strings(k) + _strings(v)]
    if isinstance(obj, (list, tuple)):
        return [s for v in obj for s in _strings(v)]
    if isinstance(obj, str):
        return [obj.encode("utf-8", "replace")]
    if isinstance(obj, (bytes, bytearray)):
        return [bytes(obj)]
    if isinstance(obj, umsgpack.Ext):
        return [bytes(obj.data)]
    return []


def page_commands(page: Path) -> list[dict]:
    text = page.read_text(encoding="utf-8")
    start = text.index("var commands = [") + len("var commands = [")
    end = text.index("\n  ];", start)
    lines = [ln.strip().rstrip(",") for ln in text[start:end].split("\n")]
    return [umsgpack.unpackb(base64.b64decode(json.loads(ln))) for ln in lines if ln]


def canary_found(page: Path, token: str) -> list[str]:
    """Where the canary appears in the page: raw, base64 anywhere, or inside a command."""
    raw = page.read_bytes()
    t = token.encode()
    where = []
    if t in raw:
        where.append("raw text")
    for shift in range(3):  # the token's own base64 at each alignment
        enc = base64.b64encode(b"\x00" * shift + t)[4 if shift else 0 :][:-4]
        if enc and enc in raw:
            where.append(f"base64 of the token (shift {shift})")
    # the page minus meshcat's viewer: its scene commands and its facts
    body = raw[raw.index(b"var commands = [") :]
    if any(t in d for d in _b64_decodings(body, depth=3)):
        where.append("a decoded base64 run")
    for cmd in page_commands(page):
        for s in _strings(cmd):
            if t in s:
                where.append(f"command {cmd.get('path')}")
            elif b"base64," in s and any(t in d for d in _b64_decodings(s, depth=2)):
                where.append(f"data URI in {cmd.get('path')}")
    return where


def data_uris(page: Path) -> dict[str, str]:
    """Every ``resources`` entry (texture key -> data URI) of the page's COLLADA objects."""
    out = {}
    for c in page_commands(page):
        obj = c.get("object", {}).get("object", {})
        out.update(obj.get("resources", {}))
    return out


# --------------------------------------------------------------------------- #
# Containment and content                                                      #
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("case", list(CASES))
def test_each_hostile_reference_warns_and_leaks_nothing(hostile, tmp_path, case):
    ref = reference(case, hostile)
    robot = hostile.robot({case: ref})
    snap = snapshot(robot, tmp_path / "page.html")
    assert snap.meshes == "visual"
    assert canary_found(snap.path, hostile.token) == []
    assert len(snap.warnings) == 1, snap.warnings
    w = snap.warnings[0]
    assert f'link "{case}"' in w and ref in w and CASES[case][1] in w and "\n" not in w
    assert w.startswith(f"{hostile.urdf}:")
    f = json.loads(
        re.search(r'id="kinechain-snapshot">(.*?)</script>', snap.path.read_text(), re.S).group(1)
    )
    assert [e["link"] for e in f["not_embedded"]] == [case]
    assert f["not_embedded"][0]["reason"] == CASES[case][1]
    cmds = page_commands(snap.path)
    boxes = [c["path"] for c in cmds if c["type"] == "set_object" and "/stand_ins/" in c["path"]]
    robot_objects = [c for c in cmds if c["type"] == "set_object" and "/robot/" in c["path"]]
    if case in SUB_RESOURCE:  # the mesh is drawn, without the refused texture/material
        assert boxes == [] and len(robot_objects) == 2
        assert "drawn without it" in w
        if case.startswith("dae_"):
            assert set(data_uris(snap.path).values()) == {BLANK_PNG_URI}
    else:  # the mesh is replaced by a labelled box at its link
        assert boxes == [f"/meshcat/stand_ins/0_{case}/box", f"/meshcat/stand_ins/0_{case}/label"]
        assert len(robot_objects) == 1  # only root's real mesh
        assert "stand-in box" in w


@pytest.mark.parametrize("case", list(CASES))
def test_strict_refuses_each_hostile_reference(hostile, tmp_path, case):
    ref = reference(case, hostile)
    robot = hostile.robot({case: ref})
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(CASES[case][2]) as info:
        snapshot(robot, out / "page.html", meshes=Meshes(strict=True))
    msg = str(info.value)
    assert ref in msg and f'link "{case}"' in msg and CASES[case][1] in msg and "\n" not in msg
    assert "strict=False" in msg
    if CASES[case][1] == "is outside the robot's roots":
        assert "mesh_roots=[" in msg
    assert list(out.iterdir()) == []


def test_all_hostile_references_in_one_page(hostile, tmp_path):
    robot = hostile.robot({case: reference(case, hostile) for case in CASES})
    snap = snapshot(robot, tmp_path / "page.html")
    assert canary_found(snap.path, hostile.token) == []
    assert len(snap.warnings) == len(CASES)
    for case, w in zip(CASES, snap.warnings):
        assert f'link "{case}"' in w
    page = snap.path.read_text(encoding="utf-8")
    assert page.count('class="stand-in"') == len(CASES)  # each on the legend
    head = page.split("var commands = [")[0]  # the caption and the facts
    # the legend shows references as the URDF wrote them, never resolved paths or roots
    assert str(hostile.pkgs / "secret") not in head and str(hostile.pkg) not in head
    assert "robot&#x27;s roots (" not in head and "searched" not in head


def test_character_references_in_the_urdf_are_resolved_before_the_check(hostile, tmp_path):
    robot = hostile.robot({"escaped": "&#46;&#46;/secret/file&#x2e;obj"})
    snap = snapshot(robot, tmp_path / "page.html")
    assert canary_found(snap.path, hostile.token) == []
    assert len(snap.warnings) == 1
    assert '"../secret/file.obj"' in snap.warnings[0] and "outside" in snap.warnings[0]


def test_widened_roots_embed_the_file_and_the_scanner_sees_it(hostile, tmp_path):
    """Positive control: with ``mesh_roots`` naming the secret directory the file is
    embedded, and the canary search finds it (so the search above can fail)."""
    ref = reference("absolute", hostile)
    robot = hostile.robot({"absolute": ref})
    snap = snapshot(robot, tmp_path / "page.html", meshes=Meshes(mesh_roots=[hostile.secret]))
    assert snap.warnings == ()
    assert "command /meshcat/robot/visuals/absolute_0" in canary_found(snap.path, hostile.token)
    robot = hostile.robot({"dae_abs_texture": reference("dae_abs_texture", hostile)})
    snap = snapshot(robot, tmp_path / "tex.html", meshes=Meshes(mesh_roots=[str(hostile.secret)]))
    assert snap.warnings == ()
    uri = "data:image/png;base64," + base64.b64encode(png(hostile.token.encode())).decode()
    assert set(data_uris(snap.path).values()) == {uri}
    assert any("data URI" in w for w in canary_found(snap.path, hostile.token))


def test_a_sibling_directory_sharing_the_package_prefix_is_outside(hostile, tmp_path):
    """``pkgs/x_evil`` starts with the package's path ``pkgs/x`` but is not inside it: a
    containment test by string prefix would embed these. The mesh, a texture and a material
    library, each reached from the package into its sibling, are refused; widening the roots
    to the sibling embeds them (so the canary search can see them)."""
    sibling = hostile.pkgs / "x_evil"
    sibling.mkdir()
    t = hostile.token
    (sibling / "key.stl").write_text(ascii_stl(t))
    (sibling / "tex.png").write_bytes(png(t.encode()))
    (sibling / "evil.mtl").write_text(f"newmtl {t}\nKd 1 0 0\n")
    meshes = hostile.pkg / "meshes"
    (meshes / "sib_tex.dae").write_text(collada("../../x_evil/tex.png"))
    (meshes / "sib_mtl.obj").write_text(f"mtllib ../../x_evil/evil.mtl\n{OBJ_TRIANGLE}")
    visuals = {
        "rel_sibling": "../x_evil/key.stl",
        "pkg_sibling": "package://x/../x_evil/key.stl",
        "abs_sibling": str(sibling / "key.stl"),
        "tex_sibling": "meshes/sib_tex.dae",
        "mtl_sibling": "meshes/sib_mtl.obj",
    }
    robot = hostile.robot(visuals)
    snap = snapshot(robot, tmp_path / "page.html")
    assert canary_found(snap.path, t) == []
    assert len(snap.warnings) == len(visuals), snap.warnings
    for link in visuals:
        (w,) = [w for w in snap.warnings if f'link "{link}"' in w]
        assert "is outside the robot's roots" in w and str(sibling) in w
    widened = snapshot(robot, tmp_path / "wide.html", meshes=Meshes(mesh_roots=[sibling]))
    assert widened.warnings == ()
    assert canary_found(widened.path, t) != []


def test_a_stand_in_sits_at_the_link_pose_times_the_visual_origin(tmp_path):
    """The box replacing a refused mesh is placed at ``T_base_link @ T_link_visual``, both
    written out here from the URDF's numbers with scipy (extrinsic xyz = URDF rpy): the
    joint origin, then the joint's turn about z, then the visual's own origin. Neither is
    the identity, so the other order (``T_link_visual @ T_base_link``) lands elsewhere."""
    from scipy.spatial.transform import Rotation

    def T(xyz, R):  # noqa: ANN001, ANN202
        M = np.eye(4)
        M[:3, :3], M[:3, 3] = R, xyz
        return M

    joint_xyz, joint_rpy, q = [0.1, 0.2, 0.3], [0.3, -0.2, 0.5], 0.8
    visual_xyz, visual_rpy = [0.05, -0.04, 0.2], [0.7, 0.1, -0.4]
    (tmp_path / "r.urdf").write_text(
        '<robot name="r"><link name="base"/><link name="arm"><visual>'
        f'<origin xyz="{" ".join(map(str, visual_xyz))}" rpy="{" ".join(map(str, visual_rpy))}"/>'
        '<geometry><mesh filename="meshes/gone.stl"/></geometry></visual></link>'
        '<joint name="j" type="revolute"><parent link="base"/><child link="arm"/>'
        f'<origin xyz="{" ".join(map(str, joint_xyz))}" rpy="{" ".join(map(str, joint_rpy))}"/>'
        '<axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>'
    )
    snap = snapshot(load(tmp_path / "r.urdf").at({"j": q}), tmp_path / "p.html")
    assert len(snap.warnings) == 1 and "drawn as a stand-in box" in snap.warnings[0]
    T_base_arm = T(joint_xyz, Rotation.from_euler("xyz", joint_rpy).as_matrix()) @ T(
        [0, 0, 0], Rotation.from_euler("z", q).as_matrix()
    )
    T_arm_visual = T(visual_xyz, Rotation.from_euler("xyz", visual_rpy).as_matrix())
    (placed,) = [
        np.array(c["matrix"]).reshape(4, 4, order="F")  # meshcat's matrices: column-major
        for c in page_commands(snap.path)
        if c["type"] == "set_transform" and c["path"] == f"{STAND_INS_PATH}/0_arm"
    ]
    np.testing.assert_allclose(placed, T_base_arm @ T_arm_visual, atol=1e-12)
    assert np.abs(T_arm_visual @ T_base_arm - T_base_arm @ T_arm_visual).max() > 0.05


def test_character_device_behind_a_mesh_name_is_refused(hostile, tmp_path):
    if os.geteuid() != 0:
        pytest.skip("mknod needs root")
    os.mknod(hostile.pkg / "meshes" / "dev.stl", stat.S_IFCHR | 0o600, os.makedev(1, 3))
    robot = hostile.robot({"dev": "meshes/dev.stl"})
    snap = snapshot(robot, tmp_path / "page.html")
    assert len(snap.warnings) == 1 and "is not a regular file" in snap.warnings[0]


def test_roots_rule(tmp_path):
    pkg = tmp_path / "ws" / "my_robot"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>my_robot</name></package>")
    (pkg / "urdf" / "r.urdf").write_text("<robot/>")
    assert urdf_root(pkg / "urdf" / "r.urdf") == os.path.realpath(pkg)
    bare = tmp_path / "bare"
    bare.mkdir()
    (bare / "r.urdf").write_text("<robot/>")
    assert urdf_root(bare / "r.urdf") == os.path.realpath(bare)
    roots = robot_roots(pkg / "urdf" / "r.urdf", [], [tmp_path / "extra"])
    assert roots.package_name == "my_robot"
    assert roots.extra == (os.path.realpath(tmp_path / "extra"),)
    assert robot_roots("<string>").urdf_root is None


def test_urdf_text_has_no_root_for_plain_paths(tmp_path):
    mesh = tmp_path / "m.stl"
    mesh.write_text(ascii_stl("m"))
    text = urdf_text({}).replace("meshes/ok.stl", str(mesh))
    robot = load(text)
    snap = snapshot(robot, tmp_path / "p.html")
    assert len(snap.warnings) == 1 and "none: the URDF was given as text" in snap.warnings[0]
    assert snapshot(robot, tmp_path / "q.html", meshes=Meshes(mesh_roots=[tmp_path])).warnings == ()


# --------------------------------------------------------------------------- #
# Legitimate robots still render their real meshes                            #
# --------------------------------------------------------------------------- #


def ros_package(tmp: Path) -> tuple[Path, bytes]:
    """``ws/my_robot``: package.xml, urdf/robot.urdf, meshes/ (binary STL, OBJ+MTL, DAE+PNG)."""
    pkg = tmp / "ws" / "my_robot"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes" / "textures").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package format='3'><name>my_robot</name></package>\n")
    (pkg / "meshes" / "base.stl").write_bytes(binary_stl())
    (pkg / "meshes" / "arm.mtl").write_text("newmtl grey\nKd 0.5 0.5 0.5\nmap_Kd textures/t.png\n")
    (pkg / "meshes" / "arm.obj").write_text(
        "mtllib arm.mtl\nusemtl grey\nv 0 0 0\nv 0.3 0 0\nv 0 0.3 0\nv 0 0 0.3\n"
        "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"
    )
    tex = png()
    (pkg / "meshes" / "textures" / "t.png").write_bytes(tex)
    dae = collada("textures/t.png").replace("0 0 0 0.1 0 0 0 0.1 0", "0 0 0 0.3 0 0 0 0.3 0")
    (pkg / "meshes" / "hand.dae").write_text(dae)
    visuals = [
        ("base", "package://my_robot/meshes/base.stl"),
        ("arm", "../meshes/arm.obj"),
        ("hand", "package://my_robot/meshes/hand.dae"),
    ]
    links = "".join(
        f'<link name="{n}"><visual><geometry><mesh filename="{r}"/></geometry>'
        f'<material name="m{n}"><color rgba="0.2 0.4 0.8 1"/></material></visual></link>'
        for n, r in visuals
    )
    joints = (
        '<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>'
        '<origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" '
        'velocity="1"/></joint><joint name="j2" type="fixed"><parent link="arm"/>'
        '<child link="hand"/><origin xyz="0.3 0 0.1"/></joint>'
    )
    (pkg / "urdf" / "robot.urdf").write_text(f'<robot name="my_robot">{links}{joints}</robot>')
    return pkg / "urdf" / "robot.urdf", tex


def test_ros_package_embeds_its_real_meshes(tmp_path):
    urdf, tex = ros_package(tmp_path)
    snap = snapshot(load(str(urdf)).at({"j1": 0.3}), tmp_path / "pkg.html")
    assert snap.warnings == () and snap.meshes == "visual"
    formats = {}
    for c in page_commands(snap.path):
        if c["type"] != "set_object" or not c["path"].startswith("/meshcat/robot/"):
            continue
        obj = c["object"]
        if obj["object"].get("type") == "_meshfile_object":
            formats[c["path"]] = ("dae", obj["object"]["data"], obj["object"]["resources"])
        else:
            g = obj["geometries"][0]
            data = g["data"].data if isinstance(g["data"], umsgpack.Ext) else g["data"]
            formats[c["path"]] = (g["format"], data, None)
    pkg = urdf.parent.parent
    assert formats["/meshcat/robot/visuals/base_0"][:2] == ("stl", binary_stl())
    assert formats["/meshcat/robot/visuals/arm_0"][:2] == (
        "obj",
        (pkg / "meshes/arm.obj").read_text(),
    )
    fmt, data, resources = formats["/meshcat/robot/visuals/hand_0"]
    assert fmt == "dae" and data == (pkg / "meshes/hand.dae").read_text()
    assert resources == {
        "textures/t.png": "data:image/png;base64," + base64.b64encode(tex).decode()
    }


@needs_chromium
def test_browser_draws_the_ros_package_and_the_panda(tmp_path):
    urdf, _ = ros_package(tmp_path)
    page = snapshot(load(str(urdf)).at({"j1": 0.3}), tmp_path / "pkg.html").path
    result = browser.probe(page)
    browser.assert_robot_drawn(result, meshes=3)
    panda = snapshot(load("panda"), tmp_path / "panda.html")
    assert panda.warnings == () and panda.meshes == "visual"
    result = browser.probe(panda.path)
    browser.assert_robot_drawn(result, meshes=10, min_fraction=0.02)


def pybullet_layout(tmp: Path) -> Path:
    """pybullet_data's layout: ``r2d2.urdf`` beside ``meshes/``, plain relative paths and no
    package.xml anywhere (the URDF's own folder is the root)."""
    root = tmp / "pybullet_data"
    (root / "meshes").mkdir(parents=True)
    (root / "meshes" / "body.obj").write_text(
        "v 0 0 0\nv 0.3 0 0\nv 0 0.3 0\nv 0 0 0.3\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"
    )
    (root / "meshes" / "leg.stl").write_bytes(binary_stl())
    (root / "r2d2.urdf").write_text(
        '<robot name="physics">'
        '<link name="base_link"><visual><geometry><mesh filename="meshes/body.obj"/>'
        "</geometry></visual></link>"
        '<link name="leg"><visual><geometry><mesh filename="meshes/leg.stl" scale="2 2 2"/>'
        "</geometry></visual></link>"
        '<joint name="leg_joint" type="revolute"><parent link="base_link"/><child link="leg"/>'
        '<origin xyz="0.2 0 0"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    return root / "r2d2.urdf"


def test_pybullet_layout_embeds_its_meshes_without_a_package(tmp_path):
    urdf = pybullet_layout(tmp_path)
    snap = snapshot(load(str(urdf)).at({"leg_joint": 0.4}), tmp_path / "r2d2.html")
    assert snap.warnings == () and snap.meshes == "visual"
    paths = {
        c["path"]
        for c in page_commands(snap.path)
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/visuals/")
    }
    assert paths == {"/meshcat/robot/visuals/base_link_0", "/meshcat/robot/visuals/leg_0"}


@needs_chromium
def test_browser_draws_the_pybullet_layout(tmp_path):
    urdf = pybullet_layout(tmp_path)
    page = snapshot(load(str(urdf)).at({"leg_joint": 0.4}), tmp_path / "r2d2.html").path
    browser.assert_robot_drawn(browser.probe(page), meshes=2)


@needs_chromium
def test_browser_draws_the_stand_ins_of_the_hostile_page(hostile, tmp_path):
    robot = hostile.robot({case: reference(case, hostile) for case in CASES})
    snap = snapshot(robot, tmp_path / "page.html")
    n_boxes = len(CASES) - len(SUB_RESOURCE)
    result = browser.probe(snap.path, robot_path=STAND_INS_PATH)
    status = result.data["status"]
    assert result.ok and status["loaded"] and status["failed"] == 0, result.data
    # the stand-ins are what the probe treats as "the robot": boxes (and their labels) drawn
    assert result.robot_meshes == n_boxes
    assert result.robot_pixels > 0.002 * result.data["pixels"]
    real = browser.probe(snap.path)  # the real meshes: root's STL and the 6 with sub-resources
    assert real.robot_meshes == 1 + len(SUB_RESOURCE)


# --------------------------------------------------------------------------- #
# Output paths                                                                 #
# --------------------------------------------------------------------------- #


def test_character_device_output_is_refused_and_kept(arm, tmp_path):
    if os.geteuid() != 0:
        pytest.skip("mknod needs root")
    dev = tmp_path / "null"
    os.mknod(dev, stat.S_IFCHR | 0o600, os.makedev(1, 3))
    with pytest.raises(OutputPathError, match="is a character device") as info:
        snapshot(arm, dev)
    assert "\n" not in str(info.value) and str(dev) in str(info.value)
    assert stat.S_ISCHR(os.lstat(dev).st_mode) and os.lstat(dev).st_rdev == os.makedev(1, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null"]


def test_fifo_output_is_refused(arm, tmp_path):
    fifo = tmp_path / "pipe.html"
    os.mkfifo(fifo)
    with pytest.raises(OutputPathError, match="is a FIFO"):
        snapshot(arm, fifo)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe.html"]


def test_socket_output_is_refused(arm):
    with tempfile.TemporaryDirectory(prefix="kc-") as d:  # short: AF_UNIX paths are <= 107 bytes
        path = Path(d) / "s.html"
        with socket.socket(socket.AF_UNIX) as s:
            s.bind(str(path))
            with pytest.raises(OutputPathError, match="is a socket"):
                snapshot(arm, path)
            assert stat.S_ISSOCK(os.lstat(path).st_mode)


def test_directory_output_is_refused(arm, tmp_path):
    d = tmp_path / "pages"
    d.mkdir()
    with pytest.raises(OutputPathError, match="is a directory") as info:
        snapshot(arm, d)
    assert f'pass a file path such as "{d}/snapshot.html"' in str(info.value)
    assert list(d.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["pages"]


def test_missing_directory_and_unwritable_directory(arm, tmp_path):
    with pytest.raises(OutputPathError, match="does not exist"):
        snapshot(arm, tmp_path / "nope" / "p.html")
    if os.geteuid() == 0:
        target = Path("/sys/kinechain-snapshot-test.html")  # root cannot create files in sysfs
        if not Path("/sys").is_dir() or os.access("/sys", os.W_OK) and target.exists():
            pytest.skip("no unwritable directory for root here")
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        target = ro / "p.html"
    with pytest.raises(OutputPathError, match="cannot write in") as info:
        snapshot(arm, target)
    assert isinstance(info.value, KinechainError) and "\n" not in str(info.value)
    assert not target.exists()


def test_private_file_keeps_its_permissions(arm, tmp_path):
    page = tmp_path / "private.html"
    page.write_text("old")
    page.chmod(0o600)
    snapshot(arm, page)
    assert stat.S_IMODE(page.stat().st_mode) == 0o600
    assert page.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    page.chmod(0o640)
    snapshot(arm, page)
    assert stat.S_IMODE(page.stat().st_mode) == 0o640


def test_symlink_output_writes_its_target(arm, tmp_path):
    real = tmp_path / "real.html"
    real.write_text("old")
    link = tmp_path / "link.html"
    link.symlink_to(real)
    snapshot(arm, link)
    assert link.is_symlink() and real.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "to_fifo.html").symlink_to(tmp_path / "fifo")
    with pytest.raises(OutputPathError, match="is a FIFO"):
        snapshot(arm, tmp_path / "to_fifo.html")


def test_keyboard_interrupt_removes_the_temporary(arm, tmp_path, monkeypatch):
    page = tmp_path / "p.html"
    page.write_text("the previous page")

    def interrupted(self):
        yield "first command"
        raise KeyboardInterrupt

    monkeypatch.setattr(Recorder, "commands", interrupted)
    with pytest.raises(KeyboardInterrupt):
        snapshot(arm, page)
    assert page.read_text() == "the previous page"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.html"]


_KILLED_RUN = """
import os, signal, sys
from kinechain.snapshots.page import snapshot
from kinechain.snapshots.scene import Recorder
def commands(self):
    yield "x" * 1_000_000
    os.kill(os.getpid(), signal.SIGKILL)
    yield ""
Recorder.commands = commands
snapshot("worked_example_arm", sys.argv[1])
"""


def test_a_killed_run_leaves_a_named_temporary_that_the_next_run_removes(arm, tmp_path):
    page = tmp_path / "p.html"
    proc = subprocess.Popen(
        [sys.executable, "-c", _KILLED_RUN, str(page)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == -9, err
    left = [p.name for p in tmp_path.iterdir()]
    assert left == [f".p.html.kinechain-tmp-{proc.pid}-0"], left
    assert (tmp_path / left[0]).stat().st_size > 1_000_000
    # one of a process still running (pid 1) is not ours to remove
    alive = tmp_path / ".p.html.kinechain-tmp-1-0"
    alive.write_text("someone else's write in progress")
    snap = snapshot(arm, page)
    assert sorted(p.name for p in tmp_path.iterdir()) == [alive.name, "p.html"]
    assert snap.size_bytes == page.stat().st_size


# --------------------------------------------------------------------------- #
# The result                                                                   #
# --------------------------------------------------------------------------- #


def test_snapshot_pickles_and_deepcopies(hostile, tmp_path):
    import copy
    import pickle

    robot = hostile.robot({"missing": "meshes/gone.stl"})
    snap = snapshot(robot, tmp_path / "p.html")
    assert isinstance(snap, Snapshot) and len(snap.warnings) == 1
    for clone in (pickle.loads(pickle.dumps(snap)), copy.deepcopy(snap)):
        assert clone == snap and clone is not snap
        assert clone.warnings == snap.warnings and isinstance(clone.warnings, tuple)
