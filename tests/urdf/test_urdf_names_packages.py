"""Issue 17 leftovers in the URDF layer: a display name for URDF text (expanded xacro),
the xacro hint decided by ``xacro_files.looks_like_xacro``, and ``package:///`` mesh
references (Talos's ``talos_full_v2.urdf``) resolved as Pinocchio resolves them."""

from __future__ import annotations

import os
import pathlib

import pinocchio as pin
import pytest

from kinechain.errors import MeshNotFoundError, URDFError
from kinechain.robot.registry import erd_robots_dir
from kinechain.urdf import looks_like_xacro, read_urdf, resolve_mesh
from kinechain.urdf.meshes import Located, locate, robot_roots, split_package_uri

EXPANDED = "robot.urdf.xacro (expanded)"


def _urdf(*body: str) -> str:
    return "\n".join(['<robot name="r">', '<link name="a"/>', *body, "</robot>"]) + "\n"


# --------------------------------------------------------------------------- #
# read_urdf(text, name=...)                                                    #
# --------------------------------------------------------------------------- #


def test_errors_in_named_text_name_the_display_name_and_line():
    text = _urdf('<link name="b"/>', '<joint name="j" type="revolute">', "</joint>")
    with pytest.raises(URDFError) as info:
        read_urdf(text, name=EXPANDED)
    # line 4 is the <joint start tag (1: <robot, 2: <link a, 3: <link b)
    assert str(info.value).startswith(f'{EXPANDED}:4: joint "j": has no <parent link="..."/>')
    assert "<string>" not in str(info.value)
    with pytest.raises(URDFError, match=r"^<string>:4: joint"):  # without a name: as before
        read_urdf(text)


def test_warnings_of_named_text_name_it_and_source_stays_string():
    text = _urdf(
        '<link name="b"/>',
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<limit lower="1" upper="-1" effort="1" velocity="1"/></joint>',
    )
    robot = read_urdf(text, name=EXPANDED)
    assert len(robot.warnings) == 1 and robot.warnings[0].startswith(f'{EXPANDED}:4: joint "j":')
    assert robot.source == "<string>"  # the mesh roots and the oracle still see URDF text
    assert robot.display_name == EXPANDED and robot.label == EXPANDED
    plain = read_urdf(text)
    assert plain.display_name is None and plain.label == "<string>"


def test_a_named_file_keeps_its_path_as_source(tmp_path: pathlib.Path):
    path = tmp_path / "arm.urdf"
    path.write_text(_urdf('<joint name="j" type="bogus"/>'))
    with pytest.raises(URDFError, match=r"^arm \(expanded\):3: joint \"j\": type \"bogus\""):
        read_urdf(path, name="arm (expanded)")
    path.write_text(_urdf())
    assert read_urdf(path, name="arm (expanded)").source == str(path)


@pytest.mark.parametrize("bad", ["", "  ", 3])
def test_name_must_be_a_non_empty_str(bad):
    with pytest.raises(URDFError, match=r"read_urdf: name must be a non-empty str"):
        read_urdf(_urdf(), name=bad)


# --------------------------------------------------------------------------- #
# The xacro hint follows looks_like_xacro                                      #
# --------------------------------------------------------------------------- #

XACRO_CASES = {
    # text -> whether it holds unexpanded xacro (decided by hand)
    "expression in an attribute": (_urdf('<material name="${colour}"/>'), True),
    "substitution in an attribute": (_urdf('<material name="$(arg side)_grey"/>'), True),
    "xacro element": (_urdf('<xacro:property name="p" value="1"/>'), True),
    "expression in a comment only": (_urdf("<!-- width = ${w} -->"), False),
    "namespace declaration only": (
        '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="a"/></robot>',
        False,
    ),
}


@pytest.mark.parametrize("case", sorted(XACRO_CASES))
def test_xacro_warning_when_and_only_when_looks_like_xacro(case):
    text, expected = XACRO_CASES[case]
    assert looks_like_xacro(text) is expected
    warned = [w for w in read_urdf(text).warnings if "looks like unexpanded xacro" in w]
    assert len(warned) == (1 if expected else 0)
    if expected:
        assert warned[0].startswith("<string>:") and "expand it first" in warned[0]


# --------------------------------------------------------------------------- #
# package:/// (three slashes)                                                  #
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize(
    "uri, parts",
    [
        ("package:///pkg/meshes/a.stl", ("pkg", "meshes/a.stl")),
        ("package://pkg/meshes/a.stl", ("pkg", "meshes/a.stl")),
        ("package://pkg//meshes/a.stl", ("pkg", "meshes/a.stl")),
        ("package:///m.stl", None),
        ("package://pkg", None),
        ("package://", None),
        ("file:///pkg/a.stl", None),
    ],
)
def test_split_package_uri(uri, parts):
    assert split_package_uri(uri) == parts


@pytest.fixture
def share(tmp_path: pathlib.Path) -> pathlib.Path:
    (tmp_path / "share/pkg/meshes").mkdir(parents=True)
    (tmp_path / "share/pkg/meshes/a.stl").write_text("solid a\nendsolid a\n")
    return tmp_path / "share"


def test_three_slashes_resolve_inside_the_package_directories(share: pathlib.Path):
    want = share / "pkg/meshes/a.stl"
    got = resolve_mesh("package:///pkg/meshes/a.stl", urdf_dir=None, package_dirs=[share])
    assert got == want
    # the snapshot's containment check finds the same file, under the package's root
    loc = locate("package:///pkg/meshes/a.stl", robot_roots(None, [share]))
    assert isinstance(loc, Located) and loc.real == os.path.realpath(want)
    assert loc.roots[0] == os.path.realpath(share / "pkg")


def test_a_double_slash_never_escapes_the_package_directories(
    share: pathlib.Path, tmp_path: pathlib.Path
):
    outside = tmp_path / "outside.stl"
    outside.write_text("solid o\nendsolid o\n")
    # "package://pkg/" + "/abs/outside.stl": joining would drop the package directory
    uri = f"package://pkg/{outside}"
    with pytest.raises(MeshNotFoundError, match="not found; searched: "):
        resolve_mesh(uri, urdf_dir=None, package_dirs=[share])


def test_three_slashes_draw_one_warning_per_file():
    mesh = '<visual><geometry><mesh filename="package:///pkg/meshes/{}.stl"/></geometry></visual>'
    text = _urdf(
        '<link name="b">' + mesh.format("b") + mesh.format("c") + "</link>",
        '<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>',
    )
    robot = read_urdf(text)
    assert robot.warnings == (
        '<string>:3: link "b": <mesh filename="package:///pkg/meshes/b.stl"> (2 mesh references '
        'in all): "package:///" has an empty package name; read as "package://pkg/meshes/b.stl", '
        "the path inside the package directories, as Pinocchio reads it (ROS's "
        "resource_retriever refuses it); write package://<package>/<path>",
    )
    assert [g.filename for g in robot.link("b").visuals] == [
        "package:///pkg/meshes/b.stl",
        "package:///pkg/meshes/c.stl",
    ]


TALOS_V2 = erd_robots_dir() / "talos_data" / "robots" / "talos_full_v2.urdf"


@pytest.mark.skipif(not TALOS_V2.is_file(), reason="example-robot-data's talos_full_v2.urdf")
def test_talos_full_v2_meshes_resolve_where_pinocchio_finds_them():
    share = erd_robots_dir().parent.parent  # holds example-robot-data/
    urdf = read_urdf(TALOS_V2)
    refs = [g.filename for lk in urdf.links for g in lk.visuals if g.kind == "mesh"]
    assert refs and all(r.startswith("package:///") for r in refs)
    ours = {os.path.normpath(resolve_mesh(r, urdf_dir=None, package_dirs=[share])) for r in refs}
    model = pin.buildModelFromUrdf(str(TALOS_V2))
    geom = pin.buildGeomFromUrdf(
        model, str(TALOS_V2), pin.GeometryType.VISUAL, package_dirs=[str(share)]
    )
    # Pinocchio's meshPath of a box or cylinder is "BOX", "CYLINDER": not a file
    theirs = {os.path.normpath(o.meshPath) for o in geom.geometryObjects if os.sep in o.meshPath}
    assert ours == theirs and len(ours) > 10
    assert sum("package:///" in w for w in urdf.warnings) == 1
