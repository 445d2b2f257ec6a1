"""Tests of kinechain.urdf.reader: strict URDF reading with line-numbered errors."""

from __future__ import annotations

import importlib.metadata
import math
import os
import pathlib
import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinechain.errors import (
    FrameNotFoundError,
    JointNotFoundError,
    KinechainError,
    MeshNotFoundError,
    URDFError,
)
from kinechain.urdf import (
    JOINT_TYPES,
    UrdfGeometry,
    UrdfJoint,
    UrdfLink,
    UrdfMimic,
    UrdfRobot,
    read_urdf,
    resolve_mesh,
)

# --------------------------------------------------------------------------- #
# Helpers                                                                      #
# --------------------------------------------------------------------------- #

LIMIT = '<limit lower="-1" upper="1" effort="10" velocity="2"/>'


def line_of(text: str, needle: str, nth: int = 0) -> int:
    """1-based line of the ``nth`` occurrence of ``needle`` in ``text``."""
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    return hits[nth]


def robot(*body: str, name: str = "r") -> str:
    """A URDF with ``body`` elements, one per line, inside ``<robot name=...>``."""
    return "\n".join([f'<robot name="{name}">', *body, "</robot>"]) + "\n"


def joint(
    name: str,
    parent: str,
    child: str,
    jtype: str = "revolute",
    extra: str = LIMIT,
) -> str:
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/>'
        f'<child link="{child}"/>{extra}</joint>'
    )


def links(*names: str) -> list[str]:
    return [f'<link name="{n}"/>' for n in names]


def chain(extra: str = LIMIT, jtype: str = "revolute") -> str:
    """Three links a -> b -> c; joint j1 carries ``extra``."""
    return robot(*links("a", "b", "c"), joint("j1", "a", "b", jtype, extra), joint("j2", "b", "c"))


def error_of(text: str) -> str:
    with pytest.raises(URDFError) as info:
        read_urdf(text)
    return str(info.value)


def expect(text: str, *fragments: str, needle: str | None = None) -> str:
    """Read ``text``, expect a URDFError containing every fragment (and the line of ``needle``)."""
    message = error_of(text)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    if needle is not None:
        assert message.startswith(f"<string>:{line_of(text, needle)}: "), message
    return message


# --------------------------------------------------------------------------- #
# Happy path                                                                   #
# --------------------------------------------------------------------------- #

ARM = textwrap.dedent(
    """\
    <?xml version="1.0"?>
    <robot name="arm">
      <!-- a comment -->
      <link name="base">
        <inertial>
          <origin xyz="0 0 0.1"/>
          <mass value="2.0"/>
          <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
        </inertial>
        <visual>
          <origin xyz="0 0 0" rpy="0 0 0"/>
          <geometry>
            <mesh filename="package://arm_description/meshes/base.stl" scale="1 1 1"/>
          </geometry>
        </visual>
        <collision>
          <geometry>
            <box size="0.1 0.2 0.3"/>
          </geometry>
        </collision>
        <collision>
          <geometry><cylinder radius="0.05" length="0.2"/></geometry>
        </collision>
      </link>
      <link name="upper"/>
      <link name="lower">
        <visual><geometry><sphere radius="0.02"/></geometry></visual>
      </link>
      <link name="tool"/>
      <link name="finger"/>
      <joint name="shoulder" type="revolute">
        <parent link="base"/>
        <child link="upper"/>
        <origin xyz="0.1 -0.2 0.3" rpy="0.5 -0.25 1e-1"/>
        <axis xyz="0 0 2"/>
        <limit lower="-2.5" upper="2.5" effort="87" velocity="2.175"/>
        <dynamics damping="0.1" friction="0.0"/>
      </joint>
      <joint name="elbow" type="continuous">
        <parent link="upper"/>
        <child link="lower"/>
        <axis xyz="0 1 0"/>
        <limit effort="12" velocity="3.5"/>
      </joint>
      <joint name="slide" type="prismatic">
        <parent link="lower"/>
        <child link="tool"/>
        <limit upper="0.04" effort="20" velocity="0.2"/>
      </joint>
      <joint name="finger_joint" type="prismatic">
        <parent link="tool"/>
        <child link="finger"/>
        <axis xyz="0 -1 0"/>
        <limit lower="0" upper="0.08" effort="20" velocity="0.2"/>
        <mimic joint="slide" multiplier="-2" offset="0.01"/>
      </joint>
      <transmission name="t1">
        <joint name="shoulder"><hardwareInterface>Effort</hardwareInterface></joint>
      </transmission>
      <gazebo><joint name="ghost" type="spherical"/></gazebo>
    </robot>
    """
)


def test_arm_read_field_by_field() -> None:
    r = read_urdf(ARM)
    assert isinstance(r, UrdfRobot)
    assert r.name == "arm"
    assert r.source == "<string>"
    assert r.text == ARM
    assert r.root == "base"
    assert r.link_names == ("base", "upper", "lower", "tool", "finger")
    assert r.joint_names == ("shoulder", "elbow", "slide", "finger_joint")

    shoulder = r.joint("shoulder")
    assert shoulder == UrdfJoint(
        name="shoulder",
        type="revolute",
        parent="base",
        child="upper",
        xyz=(0.1, -0.2, 0.3),
        rpy=(0.5, -0.25, 0.1),
        axis=(0.0, 0.0, 1.0),  # "0 0 2" normalised
        lower=-2.5,
        upper=2.5,
        velocity=2.175,
        effort=87.0,
        mimic=None,
        line=line_of(ARM, '<joint name="shoulder"'),
    )
    elbow = r.joint("elbow")
    assert (elbow.type, elbow.axis, elbow.xyz, elbow.rpy) == (
        "continuous",
        (0.0, 1.0, 0.0),
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
    )
    assert (elbow.lower, elbow.upper, elbow.velocity, elbow.effort) == (None, None, 3.5, 12.0)
    slide = r.joint("slide")
    assert slide.axis == (1.0, 0.0, 0.0)  # URDF default
    assert (slide.lower, slide.upper) == (0.0, 0.04)  # missing lower means 0
    finger = r.joint("finger_joint")
    assert finger.mimic == UrdfMimic(joint="slide", multiplier=-2.0, offset=0.01)
    assert finger.axis == (0.0, -1.0, 0.0)

    base = r.link("base")
    assert base == UrdfLink(
        name="base",
        line=line_of(ARM, '<link name="base"'),
        visuals=(
            UrdfGeometry(
                "mesh",
                "package://arm_description/meshes/base.stl",
                line_of(ARM, "<mesh"),
            ),
        ),
        collisions=(
            UrdfGeometry("box", None, line_of(ARM, "<box")),
            UrdfGeometry("cylinder", None, line_of(ARM, "<cylinder")),
        ),
    )
    assert r.link("lower").visuals == (UrdfGeometry("sphere", None, line_of(ARM, "<sphere")),)
    assert r.link("tool") == UrdfLink("tool", line_of(ARM, '<link name="tool"'), (), ())


def test_line_numbers() -> None:
    r = read_urdf(ARM)
    for j in r.joints:
        assert j.line == line_of(ARM, f'<joint name="{j.name}"')
    for lk in r.links:
        assert lk.line == line_of(ARM, f'<link name="{lk.name}"')
    # a multi-line start tag: the line of its "<"
    text = '<robot\n name="r">\n<link\n name="a"\n/>\n</robot>'
    r = read_urdf(text)
    assert r.link("a").line == 3


def test_transmission_and_gazebo_joints_are_not_kinematic() -> None:
    assert "ghost" not in read_urdf(ARM).joint_names


def test_read_from_path_str_and_pathlike(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(ARM)
    for source in (path, str(path)):
        r = read_urdf(source)
        assert r.source == str(path)
        assert r.text == ARM
        assert r.joints == read_urdf(ARM).joints


def test_file_errors_name_the_path(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "bad.urdf"
    text = chain('<axis xyz="0 0 0"/>' + LIMIT)
    path.write_text(text)
    message = str(pytest.raises(URDFError, read_urdf, path).value)
    assert message.startswith(f'{path}:{line_of(text, "j1")}: joint "j1": <axis')


def test_utf8_bom_and_declared_encoding(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "bom.urdf"
    path.write_bytes(b"\xef\xbb\xbf" + robot('<link name="café"/>').encode("utf-8"))
    assert read_urdf(path).root == "café"
    latin = tmp_path / "latin.urdf"
    latin.write_bytes(
        b'<?xml version="1.0" encoding="ISO-8859-1"?>\n'
        + robot('<link name="café"/>').encode("latin-1")
    )
    r = read_urdf(latin)
    assert r.root == "café" and "café" in r.text


def test_tree_order_on_a_branch() -> None:
    # base has two branches; the joint of the second branch comes first in the document
    text = robot(
        *links("base", "l1", "l2", "r1", "r2", "r3"),
        joint("z_right", "base", "r1"),
        joint("a_left", "base", "l1"),
        joint("r12", "r1", "r2"),
        joint("l12", "l1", "l2"),
        joint("r13", "r1", "r3"),
    )
    r = read_urdf(text)
    assert r.root == "base"
    assert r.tree_order() == ("base", "r1", "r2", "r3", "l1", "l2")
    assert r.tree_order(siblings="name") == ("base", "l1", "l2", "r1", "r2", "r3")
    with pytest.raises(ValueError, match='siblings must be "document" or "name", not .alphab'):
        r.tree_order(siblings="alphabetical")


def test_single_link_robot() -> None:
    r = read_urdf(robot('<link name="only"/>'))
    assert (r.root, r.joints, r.tree_order()) == ("only", (), ("only",))


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_tree_order_puts_parents_first(data: st.DataObject) -> None:
    n = data.draw(st.integers(1, 25), label="links")
    parents = [data.draw(st.integers(0, i - 1)) for i in range(1, n)]  # link i's parent
    order = data.draw(st.permutations(list(range(1, n))), label="joint order")
    names = data.draw(st.permutations([f"L{i}" for i in range(n)]), label="link names")
    body = links(*names) + [joint(f"j{i}", names[parents[i - 1]], names[i]) for i in order]
    r = read_urdf(robot(*body))
    assert r.root == names[0]
    for siblings in ("document", "name"):
        tree = r.tree_order(siblings=siblings)
        assert sorted(tree) == sorted(names)
        position = {name: k for k, name in enumerate(tree)}
        for j in r.joints:
            assert position[j.parent] < position[j.child]


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False)] * 3),
    st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(
        lambda v: math.sqrt(sum(x * x for x in v)) > 1e-3
    ),
)
def test_numbers_round_trip_and_axis_is_unit(
    xyz: tuple[float, float, float], axis: tuple[float, float, float]
) -> None:
    def fmt(v: tuple[float, ...]) -> str:
        return " ".join(repr(x) for x in v)

    extra = f'<origin xyz="{fmt(xyz)}"/><axis xyz="{fmt(axis)}"/>' + LIMIT
    j = read_urdf(chain(extra)).joint("j1")
    assert j.xyz == xyz
    assert math.isclose(math.sqrt(sum(a * a for a in j.axis)), 1.0, rel_tol=1e-12)
    norm = math.sqrt(sum(a * a for a in axis))
    for got, raw in zip(j.axis, axis, strict=True):
        assert math.isclose(got, raw / norm, rel_tol=1e-12, abs_tol=1e-15)


def test_fixed_and_floating_joints_ignore_axis() -> None:
    r = read_urdf(chain('<axis xyz="0 0 0"/>', jtype="fixed"))
    assert r.joint("j1").axis == (1.0, 0.0, 0.0)
    assert (r.joint("j1").lower, r.joint("j1").upper) == (None, None)
    assert read_urdf(chain('<axis xyz="0 1 0"/>', jtype="floating")).joint("j1").axis == (1, 0, 0)
    planar = read_urdf(chain('<axis xyz="0 0 3"/>', jtype="planar")).joint("j1")
    assert planar.axis == (0.0, 0.0, 1.0)


def test_mimic_defaults_and_mimic_on_fixed_joint_is_ignored() -> None:
    text = robot(
        *links("a", "b", "c", "d"),
        joint("j1", "a", "b"),
        joint("j2", "b", "c", extra=LIMIT + '<mimic joint="j1"/>'),
        joint("j3", "c", "d", "fixed", '<mimic joint="j1" multiplier="3"/>'),
    )
    r = read_urdf(text)
    assert r.joint("j2").mimic == UrdfMimic("j1", 1.0, 0.0)
    assert r.joint("j3").mimic is None


def test_joint_and_link_lookup_suggest() -> None:
    r = read_urdf(ARM)
    with pytest.raises(JointNotFoundError, match=r'did you mean "elbow"\? Joints: \[shoulder, '):
        r.joint("elbo")
    with pytest.raises(FrameNotFoundError, match=r'Link "uper" is not a link of arm; did you mean'):
        r.link("uper")


def test_robot_is_frozen_and_hashable() -> None:
    r = read_urdf(ARM)
    with pytest.raises(AttributeError):
        r.name = "other"  # type: ignore[misc]
    assert hash(r) == hash(read_urdf(ARM))
    assert "<robot" not in repr(r)  # the text is left out of the repr


# --------------------------------------------------------------------------- #
# Reading: files, strings, sizes                                               #
# --------------------------------------------------------------------------- #


def test_missing_file_suggests_near_names(tmp_path: pathlib.Path) -> None:
    (tmp_path / "panda.urdf").write_text(robot('<link name="a"/>'))
    (tmp_path / "ur5.urdf").write_text(robot('<link name="a"/>'))
    message = str(pytest.raises(URDFError, read_urdf, str(tmp_path / "pand.urdf")).value)
    assert message.startswith(f"{tmp_path / 'pand.urdf'}: file does not exist")
    assert f'did you mean "{tmp_path / "panda.urdf"}"?' in message
    assert "URDF files in" in message and "[panda.urdf, ur5.urdf]" in message
    message = str(pytest.raises(URDFError, read_urdf, tmp_path / "nodir" / "x.urdf").value)
    assert "file does not exist (nor does its directory" in message


def test_str_that_is_not_xml_nor_a_file() -> None:
    message = error_of("robot name='x'")
    assert "file does not exist" in message
    assert 'a str is read as XML text only when it starts with "<"' in message
    with pytest.raises(URDFError, match="empty string"):
        read_urdf("")
    with pytest.raises(URDFError, match="cannot read the file"):
        read_urdf("x" * 5000)  # file name too long


def test_directory_is_not_a_urdf(tmp_path: pathlib.Path) -> None:
    (tmp_path / "a.urdf").write_text("")
    with pytest.raises(URDFError, match=r"is a directory, not a URDF file\. URDF files in it: "):
        read_urdf(tmp_path)


def test_wrong_source_type() -> None:
    with pytest.raises(TypeError):
        read_urdf(42)  # type: ignore[arg-type]


def test_enormous_file_is_refused_before_reading(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "huge.urdf"
    with open(path, "wb") as f:  # a sparse file: 20 MiB that take no disk space
        f.truncate(20 * 1024 * 1024)
    opened = []
    real_open = open
    real_os_open = os.open
    monkeypatch.setattr("builtins.open", lambda *a, **k: opened.append(a) or real_open(*a, **k))
    monkeypatch.setattr("os.open", lambda *a, **k: opened.append(a) or real_os_open(*a, **k))
    message = str(pytest.raises(URDFError, read_urdf, path).value)
    monkeypatch.undo()
    assert message == (
        f"{path}: 20971520 bytes is larger than the limit of 16777216 bytes "
        "(pass max_bytes=... to read_urdf to raise it)"
    )
    assert not opened
    small = robot('<link name="a"/>')
    with pytest.raises(URDFError, match=r"^<string>: \d+ bytes is larger than the limit of 10 "):
        read_urdf(small, max_bytes=10)
    assert read_urdf(small, max_bytes=len(small)).root == "a"
    with pytest.raises(ValueError, match=r"max_bytes must be a positive int \[bytes\], not 0"):
        read_urdf(small, max_bytes=0)


# --------------------------------------------------------------------------- #
# The validation catalogue (docs/errors.md)                                    #
# --------------------------------------------------------------------------- #


def test_not_xml(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "robot.urdf"
    path.write_text("this is not XML\n")
    message = str(pytest.raises(URDFError, read_urdf, path).value)
    assert message.startswith(f"{path}:1: not XML (syntax error")
    expect("<robot name='r'><link name='a'></robot>", "not well-formed XML: mismatched tag")
    expect("<robot name='r'/><robot name='s'/>", "junk after document element")


def test_empty_file(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "empty.urdf"
    path.write_text("  \n")
    message = str(pytest.raises(URDFError, read_urdf, path).value)
    assert message == f"{path}: the file is empty; expected a URDF (<robot ...>)"
    path.write_text("<?xml version='1.0'?>\n<!-- only a comment -->\n")
    assert "no XML element found" in str(pytest.raises(URDFError, read_urdf, path).value)


def test_truncated_file() -> None:
    text = chain()
    cut = text[: text.index('<joint name="j2"') + 10]
    expect(cut, "the XML ends inside <robot> opened on line 1", "is the file truncated?")
    cut = text[: text.index("<child", text.index('<joint name="j2"'))]
    expect(cut, "ends inside <joint> opened on line 6", needle='<joint name="j2"')


def test_entity_declarations_are_refused() -> None:
    bomb = '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">]>\n' + robot(
        '<link name="&a;"/>'
    )
    expect(bomb, 'declares the XML entity "a"', "refuses")


def test_root_element_not_robot() -> None:
    expect(
        '<?xml version="1.0"?>\n<sdf version="1.6"><model name="m"/></sdf>',
        "<string>:2: the root element is <sdf>",
        '<robot name="...">',
        "SDF",
    )


def test_robot_without_name() -> None:
    expect(
        '<robot>\n<link name="a"/>\n</robot>',
        "<string>:1: <robot> has no name attribute",
        '<robot> has no name attribute; URDF requires <robot name="...">',
    )
    expect('<robot name=" ">\n<link name="a"/>\n</robot>', "<robot> has an empty name")


def test_empty_robot() -> None:
    expect('<robot name="r">\n</robot>', '<string>:1: robot "r" has no <link>')
    expect(
        '<robot name="r" xmlns:xacro="x">\n<xacro:include filename="a.xacro"/>\n</robot>',
        "run xacro",
    )


def test_parent_link_missing_suggests() -> None:
    text = robot(*links("link1", "link2"), joint("j2", "lnk1", "link2"))
    message = expect(
        text,
        'joint "j2": parent link "lnk1" does not exist; did you mean "link1"',
        "Links: [link1, link2]",
        needle='<joint name="j2"',
    )
    assert message == (
        '<string>:4: joint "j2": parent link "lnk1" does not exist; did you mean "link1" or '
        '"link2"? Links: [link1, link2]'
    )


def test_child_link_missing() -> None:
    text = robot(*links("base", "arm"), joint("j", "base", "hand"))
    expect(
        text, 'joint "j": child link "hand" does not exist.', "Links: [base, arm]", needle="<joint"
    )


def test_two_joints_with_the_same_child() -> None:
    text = robot(*links("a", "b", "c"), joint("j1", "a", "c"), joint("j2", "b", "c"))
    expect(
        text,
        'joint "j2": link "c" is already the child of joint "j1" (line 5)',
        needle='<joint name="j2"',
    )


def test_cycle() -> None:
    text = robot(
        *links("base", "a", "b", "c"),
        joint("j0", "base", "a"),
        joint("j1", "c", "b"),
        joint("j2", "b", "c"),
    )
    # base -> a is a tree; b and c form a loop with no root
    expect(text, 'the joints "j1", "j2" form a cycle', "a URDF must be a tree", needle='"j1"')
    expect(robot(*links("a"), joint("j", "a", "a")), 'parent and child are the same link "a"')


def test_several_root_links() -> None:
    text = robot(*links("base", "arm", "stray", "lost"), joint("j", "base", "arm"))
    expect(
        text,
        '3 root links (links that are the child of no joint): "base" (line 2), "stray" (line 4), '
        '"lost" (line 5)',
        needle='<link name="stray"',
    )


def test_joint_type_not_in_urdf() -> None:
    message = expect(
        chain("", jtype="spherical"),
        'joint "j1": type "spherical" is not a URDF joint type',
        "URDF has none",
        "Valid types: revolute, continuous, prismatic, fixed, floating, planar",
        needle='"j1"',
    )
    assert all(t in message for t in JOINT_TYPES)
    expect(chain(jtype="revolut"), 'did you mean "revolute"?')
    expect(chain(jtype="screw"), 'type "screw" is not a URDF joint type. Valid types: revolute')
    expect(
        robot(*links("a", "b"), '<joint name="j"><parent link="a"/><child link="b"/></joint>'),
        'joint "j": has no type attribute; valid types: revolute',
    )


def test_zero_axis() -> None:
    expect(
        chain('<axis xyz="0 0 0"/>' + LIMIT),
        'joint "j1": <axis xyz="0 0 0">: the axis has zero length',
        needle='"j1"',
    )
    expect(chain('<axis xyz="1e-12 0 0"/>' + LIMIT), "zero length")


def test_non_unit_axis_is_normalised() -> None:
    assert read_urdf(chain('<axis xyz="0 0 2"/>' + LIMIT)).joint("j1").axis == (0.0, 0.0, 1.0)
    s = 1 / math.sqrt(2)
    axis = read_urdf(chain('<axis xyz="0 -3 3"/>' + LIMIT)).joint("j1").axis
    assert axis == pytest.approx((0.0, -s, s), abs=1e-15)


BAD_NUMBERS = [
    ('<origin xyz="nan 0 0"/>', '<origin xyz="nan 0 0">: "nan" is not a finite number'),
    ('<origin xyz="0 inf 0"/>', '<origin xyz="0 inf 0">: "inf" is not a finite number'),
    ('<origin rpy="0 0 -Infinity"/>', '"-Infinity" is not a finite number'),
    ('<origin xyz="0 0 1e999"/>', '"1e999" is not a finite number'),
    ('<origin xyz="0 abc 0"/>', '<origin xyz="0 abc 0">: "abc" is not a number'),
    ('<origin xyz="0 1_0 0"/>', '"1_0" is not a number'),
    ('<origin xyz="0,0,0"/>', "expected 3 numbers, got 1"),
    ('<origin xyz="1 2"/>', '<origin xyz="1 2">: expected 3 numbers, got 2'),
    ('<origin rpy="1 2 3 4"/>', '<origin rpy="1 2 3 4">: expected 3 numbers, got 4'),
    ('<origin xyz=""/>', "expected 3 numbers, got 0"),
    ('<axis xyz="0 nan 1"/>', '<axis xyz="0 nan 1">: "nan" is not a finite number'),
    ('<axis xyz="0 z 1"/>', '"z" is not a number'),
    ('<axis xyz="0 1"/>', "expected 3 numbers, got 2"),
]


@pytest.mark.parametrize(("element", "fragment"), BAD_NUMBERS)
def test_bad_numbers_in_origin_and_axis(element: str, fragment: str) -> None:
    expect(chain(element + LIMIT), 'joint "j1": <', fragment, needle='"j1"')


@pytest.mark.parametrize(
    ("limit", "fragment"),
    [
        ('<limit lower="nan" upper="1" effort="1" velocity="1"/>', 'lower="nan">: "nan" is not'),
        ('<limit lower="-1" upper="inf" effort="1" velocity="1"/>', '"inf" is not a finite'),
        ('<limit lower="-1" upper="1" effort="x" velocity="1"/>', '<limit effort="x">: "x" is not'),
        ('<limit lower="-1" upper="1" effort="1" velocity="1 2"/>', "expected a number, got 2"),
    ],
)
def test_bad_numbers_in_limits(limit: str, fragment: str) -> None:
    expect(chain(limit), 'joint "j1": <limit ', fragment, needle='"j1"')


def test_lower_limit_above_upper() -> None:
    """URDF 1.0/1.1: PyBullet's "no limit" (a warning); URDF 1.2: urdfdom refuses it."""
    text = chain('<limit lower="1.5" upper="-1.5" effort="1" velocity="1"/>')
    r = read_urdf(text)
    assert (r.joint("j1").lower, r.joint("j1").upper) == (None, None)
    assert r.warnings == (
        f'<string>:{line_of(text, "j1")}: joint "j1": <limit lower="1.5" upper="-1.5">: lower '
        "is above upper; read as no position limit (PyBullet's convention), so joint values "
        "are not checked; give lower <= upper to limit it",
    )
    r = read_urdf(chain('<limit lower="0.5" effort="1" velocity="1"/>'))  # upper 0 < lower
    assert r.joint("j1").lower is None
    assert "(a missing lower or upper means 0); read as no position limit" in r.warnings[0]
    v12 = chain('<limit lower="1.5" upper="-1.5" effort="1" velocity="1"/>').replace(
        '<robot name="r">', '<robot name="r" version="1.2">'
    )
    expect(v12, 'joint "j1": <limit lower="1.5" upper="-1.5">: lower is above upper')
    # continuous joints have no position limits to order
    r = read_urdf(chain('<limit lower="1" upper="-1" effort="1" velocity="1"/>', "continuous"))
    assert r.warnings == ()


@pytest.mark.parametrize("jtype", ["revolute", "prismatic"])
def test_revolute_and_prismatic_need_a_limit(jtype: str) -> None:
    expect(
        chain("", jtype=jtype),
        f'joint "j1": a {jtype} joint must have <limit lower="..." upper="..."',
        'use type="continuous"',
        needle='"j1"',
    )


@pytest.mark.parametrize("attr", ["effort", "velocity"])
def test_limit_needs_effort_and_velocity(attr: str) -> None:
    limit = LIMIT.replace(f'{attr}="', 'x="')
    expect(chain(limit), f'joint "j1": <limit> has no {attr} attribute; URDF requires {attr}=')


def test_mimic_of_a_missing_joint() -> None:
    text = robot(
        *links("a", "b", "c"),
        joint("finger_1", "a", "b"),
        joint("finger_2", "b", "c", extra=LIMIT + '<mimic joint="finger1"/>'),
    )
    expect(
        text,
        'joint "finger_2": mimics joint "finger1", which does not exist; did you mean "finger_1"',
        "Joints: [finger_1, finger_2]",
        needle='"finger_2"',
    )
    expect(
        robot(*links("a", "b"), joint("j", "a", "b", extra=LIMIT + "<mimic/>")),
        "<mimic> has no joint attribute",
    )


def test_mimic_chain_names_the_composed_relation() -> None:
    text = robot(
        *links("a", "b", "c", "d"),
        joint("j1", "a", "b"),
        joint("j2", "b", "c", extra=LIMIT + '<mimic joint="j1" multiplier="2" offset="0.5"/>'),
        joint("j3", "c", "d", extra=LIMIT + '<mimic joint="j2" multiplier="-3" offset="0.25"/>'),
    )
    # q3 = -3 q2 + 0.25 = -3 (2 q1 + 0.5) + 0.25 = -6 q1 - 1.25
    message = expect(text, needle='"j3"')
    assert message == (
        f'<string>:{line_of(text, chr(34) + "j3")}: joint "j3": mimic chains are not supported: '
        "j3 mimics j2 which mimics j1; make j3 mimic j1 with multiplier -6 and offset -1.25"
    )


def test_longer_mimic_chain_composes_to_the_first_leader() -> None:
    body = [joint("j0", "l0", "l1")]
    for i, (m, o) in enumerate([(2, 1), (3, 0), (0.5, -2)], start=1):
        extra = LIMIT + f'<mimic joint="j{i - 1}" multiplier="{m}" offset="{o}"/>'
        body.append(joint(f"j{i}", f"l{i}", f"l{i + 1}", extra=extra))
    text = robot(*links("l0", "l1", "l2", "l3", "l4"), *body[::-1])  # j3 first in the document
    # q3 = .5 q2 - 2 = .5 (3 q1) - 2 = 1.5 (2 q0 + 1) - 2 = 3 q0 - 0.5
    expect(
        text,
        "j3 mimics j2 which mimics j1 which mimics j0; make j3 mimic j0 with "
        "multiplier 3 and offset -0.5",
    )


def test_mimic_cycles() -> None:
    text = robot(
        *links("a", "b", "c"),
        joint("j1", "a", "b", extra=LIMIT + '<mimic joint="j2"/>'),
        joint("j2", "b", "c", extra=LIMIT + '<mimic joint="j1"/>'),
    )
    expect(text, 'joint "j1": mimic cycle: j1 mimics j2 which mimics j1', needle='"j1"')
    expect(chain(LIMIT + '<mimic joint="j1"/>'), 'joint "j1": mimics itself (a mimic cycle)')


def test_mimic_of_a_fixed_leader_or_by_a_multi_dof_joint() -> None:
    text = robot(
        *links("a", "b", "c"),
        joint("j1", "a", "b", "fixed", ""),
        joint("j2", "b", "c", extra=LIMIT + '<mimic joint="j1"/>'),
    )
    expect(text, 'joint "j2": mimics joint "j1", which is fixed (line 5)', needle='"j2"')
    expect(
        chain('<mimic joint="j2"/>', jtype="floating"),
        'joint "j1": a floating joint cannot mimic another joint',
    )
    expect(chain('<mimic joint="j2" multiplier="x"/>', jtype="fixed"), '"x" is not a number')


def test_duplicate_link_names() -> None:
    text = robot(*links("a", "b", "a"), joint("j", "a", "b"))
    expect(text, 'link "a": duplicate link name (first defined on line 2)')
    assert error_of(text).startswith("<string>:4:")


def test_duplicate_joint_names() -> None:
    text = robot(*links("a", "b", "c"), joint("j", "a", "b"), joint("j", "b", "c"))
    message = expect(text, 'joint "j": duplicate joint name (first defined on line 5)')
    assert message.startswith("<string>:6:")


def test_joint_or_link_without_a_name() -> None:
    expect(robot("<link/>"), "<string>:2: <link> has no name attribute; every link needs")
    expect(robot('<link name=""/>'), "<string>:2: <link> has an empty name")
    expect(
        robot(*links("a", "b"), '<joint type="fixed"><parent link="a"/><child link="b"/></joint>'),
        "<string>:4: <joint> has no name attribute; every joint needs a unique name",
    )


def test_joint_without_parent_or_child() -> None:
    expect(
        robot(*links("a", "b"), '<joint name="j" type="fixed"><child link="b"/></joint>'),
        'joint "j": has no <parent link="..."/>',
    )
    expect(
        robot(*links("a", "b"), '<joint name="j" type="fixed"><parent link="a"/><child/></joint>'),
        'joint "j": <child> has no link attribute',
    )


@pytest.mark.parametrize(
    ("link", "fragment"),
    [
        ("<visual/>", 'link "a": <visual> has no <geometry>'),
        ("<collision><geometry/></collision>", "<geometry> of <collision> is empty"),
        ("<visual><geometry><capsule/></geometry></visual>", "<capsule> is not a URDF geometry"),
        ("<visual><geometry><mesh/></geometry></visual>", "<mesh> has no filename"),
        ('<visual><geometry><box size="1 1"/></geometry></visual>', "expected 3 numbers, got 2"),
        ("<visual><geometry><sphere/></geometry></visual>", "<sphere> has no radius attribute"),
        ('<visual><geometry><cylinder radius="1"/></geometry></visual>', "has no length"),
        (
            '<visual><origin xyz="a 0 0"/><geometry><sphere radius="1"/></geometry></visual>',
            'link "a" <visual>: <origin xyz="a 0 0">: "a" is not a number',
        ),
        ("<inertial/>", '<inertial> has no <mass value="..."/> [kg]'),
        ('<inertial><mass value="1"/></inertial>', "<inertial> has no <inertia"),
        ('<inertial><mass value="1"/><inertia ixx="1"/></inertial>', "has no ixy attribute"),
        ('<inertial><mass value="nan"/></inertial>', '"nan" is not a finite number'),
    ],
)
def test_bad_link_contents(link: str, fragment: str) -> None:
    """A malformed inertial/visual/collision does not move a frame: it is dropped, with a
    warning that names the file, the line and the element (issue 17)."""
    text = robot(f'<link name="a">{link}</link>', *links("b"), joint("j", "a", "b"))
    r = read_urdf(text)
    (warning,) = r.warnings
    assert warning.startswith(f"<string>:{line_of(text, '<link')}: "), warning
    assert fragment in warning, warning
    assert "\n" not in warning
    element = "inertial" if "inertial" in link else "visual" if "visual" in link else "collision"
    if element == "inertial":
        assert warning.endswith("; the <inertial> is ignored (kinematics are unaffected)")
    else:
        assert warning.endswith(f"this <{element}> (line 2) is dropped (kinematics are unaffected)")
    a = r.link("a")
    assert a.visuals == a.collisions == ()
    assert a.dropped_visuals == ((2,) if element == "visual" else ())
    assert a.dropped_collisions == ((2,) if element == "collision" else ())
    assert r.joint_names == ("j",)


def test_bad_dynamics_numbers() -> None:
    expect(chain(LIMIT + '<dynamics damping="fast"/>'), 'joint "j1": <dynamics damping="fast">')


# --------------------------------------------------------------------------- #
# resolve_mesh                                                                 #
# --------------------------------------------------------------------------- #


@pytest.fixture
def meshes(tmp_path: pathlib.Path) -> pathlib.Path:
    for rel in ("share/arm/meshes/base.stl", "flat/meshes/hand.dae", "urdf/parts/elbow.stl"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("solid")
    return tmp_path


def test_resolve_package_uri(meshes: pathlib.Path) -> None:
    share, flat = str(meshes / "share"), str(meshes / "flat")
    got = resolve_mesh("package://arm/meshes/base.stl", urdf_dir=None, package_dirs=[flat, share])
    assert got == meshes / "share/arm/meshes/base.stl" and got.is_absolute()
    # d/rest when d/pkg/rest does not exist
    got = resolve_mesh("package://arm/meshes/hand.dae", urdf_dir=None, package_dirs=[share, flat])
    assert got == meshes / "flat/meshes/hand.dae"
    # the first directory wins
    (meshes / "flat/meshes/base.stl").write_text("solid")
    got = resolve_mesh("package://arm/meshes/base.stl", urdf_dir=None, package_dirs=[flat, share])
    assert got == meshes / "flat/meshes/base.stl"


def test_resolve_relative_and_file_uri(
    meshes: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    urdf_dir = meshes / "urdf"
    want = meshes / "urdf/parts/elbow.stl"
    assert resolve_mesh("parts/elbow.stl", urdf_dir=str(urdf_dir), package_dirs=[]) == want
    assert resolve_mesh("file://parts/elbow.stl", urdf_dir=urdf_dir, package_dirs=[]) == want
    assert resolve_mesh(f"file://{want}", urdf_dir=None, package_dirs=[]) == want
    assert resolve_mesh(str(want), urdf_dir="/nowhere", package_dirs=[]) == want
    monkeypatch.chdir(urdf_dir)
    assert resolve_mesh("parts/elbow.stl", urdf_dir=None, package_dirs=[]) == want


def test_missing_mesh_snapshot(meshes: pathlib.Path) -> None:
    share, flat = meshes / "share", meshes / "flat"
    with pytest.raises(MeshNotFoundError) as info:
        resolve_mesh(
            "package://arm/meshes/Base.stl", urdf_dir=None, package_dirs=[share, flat], link="base"
        )
    assert str(info.value) == (
        f'mesh "package://arm/meshes/Base.stl" of link "base" not found; searched: '
        f"{share}/arm/meshes/Base.stl, {share}/meshes/Base.stl, {flat}/arm/meshes/Base.stl, "
        f"{flat}/meshes/Base.stl (package directories: {share}, {flat}); "
        f'did you mean "{share}/arm/meshes/base.stl"?'
    )
    assert isinstance(info.value, FileNotFoundError) and isinstance(info.value, KinechainError)


def test_missing_mesh_relative_snapshot(meshes: pathlib.Path) -> None:
    with pytest.raises(MeshNotFoundError) as info:
        resolve_mesh("parts/wrist.stl", urdf_dir=meshes / "urdf", package_dirs=[])
    assert str(info.value) == (
        f'mesh "parts/wrist.stl" not found; searched: {meshes}/urdf/parts/wrist.stl'
    )


def test_missing_mesh_without_package_dirs() -> None:
    with pytest.raises(MeshNotFoundError, match='no package directories were given.*"arm" folder'):
        resolve_mesh("package://arm/m.stl", urdf_dir=None, package_dirs=[])


@pytest.mark.parametrize("bad", ["package://arm", "package:///m.stl", "package://"])
def test_malformed_package_uri(bad: str) -> None:
    with pytest.raises(MeshNotFoundError, match="malformed package URI"):
        resolve_mesh(bad, urdf_dir=None, package_dirs=["/"])


def test_unsupported_scheme() -> None:
    with pytest.raises(MeshNotFoundError, match=r'the "model://" scheme is not supported'):
        resolve_mesh("model://arm/m.stl", urdf_dir=None, package_dirs=[], link="l")


def test_a_directory_is_not_a_mesh(meshes: pathlib.Path) -> None:
    with pytest.raises(
        MeshNotFoundError,
        match=r'^mesh "parts" not found; searched: (\S*)/urdf/parts; \1/urdf/parts is a directory, not a mesh file$',
    ):
        resolve_mesh("parts", urdf_dir=meshes / "urdf", package_dirs=[])


# --------------------------------------------------------------------------- #
# Every URDF of example-robot-data                                             #
# --------------------------------------------------------------------------- #


def _erd_dir() -> pathlib.Path | None:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    path = pathlib.Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return path if path.is_dir() else None


ERD = _erd_dir()
ERD_URDFS = sorted(ERD.glob("**/*.urdf")) if ERD else []

#: The example-robot-data URDFs that violate the URDF format, and why.
ERD_INVALID = {
    "ur_description/urdf/ur3.urdf": "<robot> has no name attribute",
    # "index_q1" should be "Left_index_q1" / "Right_index_q1"; Pinocchio ignores
    # mimics by default and fails with mimic=True.
    "alex_description/urdf/alex_psyonic_hands.urdf": 'mimics joint "index_q1", which does not',
}


def _erd_id(path: pathlib.Path) -> str:
    assert ERD is not None
    return path.relative_to(ERD).as_posix()


@pytest.mark.skipif(not ERD_URDFS, reason="example-robot-data is not installed")
@pytest.mark.parametrize("path", ERD_URDFS, ids=_erd_id)
def test_example_robot_data_reads_or_raises_urdf_error(path: pathlib.Path) -> None:
    key = _erd_id(path)
    try:
        r = read_urdf(path)
    except URDFError as exc:
        assert key in ERD_INVALID, f"unexpected URDFError: {exc}"
        assert ERD_INVALID[key] in str(exc)
        assert str(exc).startswith(f"{path}:")
        return
    assert key not in ERD_INVALID, f"{key} now reads cleanly"
    assert r.source == str(path)
    assert sorted(r.tree_order()) == sorted(r.link_names)
    for j in r.joints:
        assert math.isclose(sum(a * a for a in j.axis), 1.0, rel_tol=1e-12)
        if j.type in ("revolute", "prismatic") and j.lower is None:  # read as unlimited
            assert j.upper is None
            assert any(f'joint "{j.name}": <limit> has neither' in w for w in r.warnings)
        elif j.type in ("revolute", "prismatic"):
            assert j.lower is not None and j.upper is not None and j.lower <= j.upper


@pytest.mark.skipif(not ERD_URDFS, reason="example-robot-data is not installed")
def test_example_robot_data_agrees_with_pinocchio() -> None:
    """Joint order (siblings by name) and limits match what Pinocchio builds."""
    pin = pytest.importorskip("pinocchio")
    assert ERD is not None
    for path in ERD_URDFS:
        if _erd_id(path) in ERD_INVALID:
            continue
        r = read_urdf(path)
        model = pin.buildModelFromXML(r.text)
        parent_joint = {j.child: j for j in r.joints}
        moving = [
            parent_joint[lk].name
            for lk in r.tree_order(siblings="name")
            if lk in parent_joint and parent_joint[lk].type != "fixed"
        ]
        assert moving == list(model.names)[1:], path
        for j in r.joints:
            if j.type in ("revolute", "prismatic"):
                iq = model.joints[model.getJointId(j.name)].idx_q
                # no lower/upper: kinechain reads no limit, urdfdom the default 0, 0
                lower, upper = (0.0, 0.0) if j.lower is None else (j.lower, j.upper)
                assert model.lowerPositionLimit[iq] == pytest.approx(lower), (path, j.name)
                assert model.upperPositionLimit[iq] == pytest.approx(upper), (path, j.name)


def test_no_pinocchio_import() -> None:
    """No module of kinechain.urdf imports Pinocchio (function-level imports included), and
    of kinechain only the ground it stands on (errors, constants, checks) and its own modules."""
    import ast

    package = pathlib.Path(__file__).parents[2] / "kinechain" / "urdf"
    modules = sorted(package.glob("*.py"))
    assert len(modules) >= 10  # the split package, not one file
    for path in modules:
        imported: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imported |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module:
                imported.add(node.module)
        assert not {i for i in imported if i.split(".")[0] == "pinocchio"}, path.name
        ours = {i for i in imported if i.split(".")[0] == "kinechain"}
        assert all(
            i in ("kinechain.errors", "kinechain.constants", "kinechain.checks")
            or i.startswith("kinechain.urdf.")
            for i in ours
        ), (path.name, ours)
