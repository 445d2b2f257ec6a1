"""kinechain.load (the face kinechain/loading.py): SRDF named configurations, xacro files,
warnings, strict joint values, display names, random configurations, paths."""

from __future__ import annotations

import math
import os
import pickle
import re
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc
from kinechain.errors import ConfigurationError, JointLimitError, RobotNotFoundError, URDFError
from kinechain.loading import load
from kinechain.robot.registry import get_entry
from kinechain.snapshots.legend import display_name
from kinechain.urdf.srdf import find_srdf

DATA = Path(__file__).resolve().parents[1] / "urdf" / "data" / "xacro"
DEMO_PKG = DATA / "demo_description"
DEMO = DEMO_PKG / "urdf" / "arm.urdf.xacro"
PKGS = {"demo_description": DEMO_PKG}

#: The demo arm by hand (tests/urdf/test_xacro.py): base -> shoulder (z, height 0.1) ->
#: elbow (z, 0.3 along x) -> tool (fixed, L2 + tool_length along x, 90 degrees about z).
L1, L2, HEIGHT = 0.3, 0.2, 0.1

TWO = """<robot name="{name}">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" effort="1" velocity="1"/></joint>
</robot>"""

SRDF = """<robot name="{name}">
  <group name="all"><joint name="j1"/><joint name="j2"/></group>
  <group_state name="{state}" group="all">
    <joint name="j1" value="0.5"/><joint name="j2" value="-0.1"/>
  </group_state>
</robot>"""


def _tool_pose(q1: float, q2: float, tool_length: float) -> np.ndarray:
    a, r = q1 + q2, L2 + tool_length
    T = np.eye(4)
    T[:3, 3] = [L1 * math.cos(q1) + r * math.cos(a), L1 * math.sin(q1) + r * math.sin(a), HEIGHT]
    b = a + math.pi / 2
    T[:2, :2] = [[math.cos(b), -math.sin(b)], [math.sin(b), math.cos(b)]]
    return T


# ------------------------------------------------------------------------------ SRDF
def test_talos_half_sitting_from_load_matches_the_srdf_text():
    robot = load("talos")
    text = find_srdf(get_entry("talos").urdf).read_text()
    block = re.search(r'<group_state name="half_sitting".*?</group_state>', text, re.S).group(0)
    expected = {
        j: float(v)
        for j, v in re.findall(r'<joint name="([^"]+)" value="([^"]+)"', block)
        if j != "root_joint"
    }
    assert len(expected) == 30 and expected["leg_left_4_joint"] == 0.859395
    assert dict(robot.named_configurations["half_sitting"]) == expected
    assert robot.source.srdf is not None and "half_sitting" in robot.source.srdf.state_names
    want = robot.values(expected)
    np.testing.assert_array_equal(robot.values("half_sitting"), want)
    assert np.array_equal(robot.fk("half_sitting").matrices, robot.fk(expected).matrices)
    T = robot.transform("arm_left_7_link", "leg_right_6_link", "half_sitting")
    assert T == robot.transform("arm_left_7_link", "leg_right_6_link", expected)
    with pytest.raises(TypeError):
        robot.named_configurations["mine"] = {}  # type: ignore[index]


def test_an_unknown_configuration_name_suggests_the_nearest():
    robot = load("talos")
    with pytest.raises(ConfigurationError, match='did you mean "half_sitting"') as info:
        robot.fk("half_siting")
    assert "named configuration" in str(info.value) and info.value.choices == ("half_sitting",)
    with pytest.raises(ConfigurationError, match="defines none; pass load"):
        load(TWO.format(name="two")).fk("home")


def test_an_explicit_srdf_is_read_and_its_errors_raise(tmp_path):
    urdf = tmp_path / "two.urdf"
    urdf.write_text(TWO.format(name="two"))
    (tmp_path / "elsewhere.srdf").write_text(SRDF.format(name="two", state="home"))
    robot = load(urdf, srdf=tmp_path / "elsewhere.srdf")
    assert dict(robot.named_configurations) == {"home": {"j1": 0.5, "j2": -0.1}}
    np.testing.assert_allclose(robot.fk("home")["c"].translation, [math.cos(0.5) * 0.9,
                               math.sin(0.5) * 0.9, 1.0], rtol=0, atol=1e-15)  # fmt: skip
    (tmp_path / "bad.srdf").write_text("<robot name='two'><group_state name=")
    with pytest.raises(URDFError, match="bad.srdf"):
        load(urdf, srdf=tmp_path / "bad.srdf")


def test_an_srdf_found_beside_the_urdf_is_read_and_a_broken_one_is_a_warning(tmp_path):
    urdf = tmp_path / "two.urdf"
    urdf.write_text(TWO.format(name="two"))
    assert load(urdf).named_configurations == {} and load(urdf).source.srdf is None
    (tmp_path / "two.srdf").write_text(SRDF.format(name="two", state="ready"))
    assert list(load(urdf).named_configurations) == ["ready"]
    (tmp_path / "two.srdf").write_text("<robot name='two'><group_state name=")
    robot = load(urdf)
    assert robot.named_configurations == {} and robot.source.srdf is None
    (warning,) = robot.warnings
    assert warning.startswith(f"{tmp_path / 'two.srdf'}: SRDF not read (")
    assert warning.endswith("named configurations unavailable") and "\n" not in warning


def test_srdf_states_outside_the_limits_are_load_warnings_and_checked_on_use(tmp_path):
    urdf = tmp_path / "two.urdf"
    urdf.write_text(TWO.format(name="two"))
    (tmp_path / "two.srdf").write_text(
        SRDF.format(name="two", state="far").replace('value="0.5"', 'value="2.5"')
    )
    robot = load(urdf)
    assert any('"j1" = 2.5 is outside its limits' in w for w in robot.warnings)
    with pytest.raises(JointLimitError, match='"j1" = 2.5 is outside its limits'):
        robot.fk("far")
    assert (
        robot.fk("far", check_limits=False)["b"] == robot.fk({"j1": 2.5}, check_limits=False)["b"]
    )


def test_a_robot_pickles_with_its_named_configurations_and_warnings():
    robot = load("talos")
    copy = pickle.loads(pickle.dumps(robot))
    assert dict(copy.named_configurations) == dict(robot.named_configurations)
    assert copy.warnings == robot.warnings
    assert np.array_equal(copy.fk("half_sitting").matrices, robot.fk("half_sitting").matrices)


# ----------------------------------------------------------------------------- xacro
def test_a_xacro_file_loads_with_args_and_package_dirs_and_passes_check():
    robot = kc.load(DEMO, xacro_args={"prefix": "left_", "tool_length": 0.05}, package_dirs=PKGS)
    assert robot.joint_names == ("left_shoulder_joint", "left_elbow_joint")
    assert robot.warnings == ()
    assert display_name(robot) == robot.name
    assert kc.check(robot).passed
    for q1, q2 in [(0.0, 0.0), (0.4, -1.1), (-1.2, 2.3)]:
        T = robot.fk({"left_shoulder_joint": q1, "left_elbow_joint": q2})["left_tool"]
        np.testing.assert_allclose(T.matrix, _tool_pose(q1, q2, 0.05), rtol=0, atol=1e-12)
    # defaults (no xacro_args): the suffix alone asks for expansion
    plain = kc.load(DEMO, package_dirs=PKGS)
    assert plain.link_names == ("base_link", "upper_arm", "forearm", "tool")
    assert any(str(DEMO_PKG.parent) == str(p) for p in plain.source.package_dirs)


def test_xacro_warnings_reach_robot_warnings():
    robot = kc.load(DEMO, xacro_args={"prefx": "a_"}, package_dirs=PKGS)
    (warning,) = robot.warnings
    assert "prefx" in warning and str(DEMO) in warning


def test_example_robot_data_hector_xacro_loads_and_passes_check():
    erd = get_entry("hector").urdf.parents[2]  # share/example-robot-data/robots
    robot = kc.load(DATA / "hector_fixed.xacro", package_dirs={"example-robot-data": erd.parent})
    assert robot.link_names == ("base_link",) == kc.load("hector").link_names
    assert any("redefining global symbol: pi" in w for w in robot.warnings)
    assert kc.check(robot).passed


def test_a_xacro_error_is_a_urdf_error_naming_the_file(tmp_path):
    with pytest.raises(URDFError, match="demo_description"):
        kc.load(DEMO)  # $(find demo_description) without package_dirs
    bad = tmp_path / "bad.urdf.xacro"
    bad.write_text('<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                   '<link name="a"/><link name="a"/></robot>')  # fmt: skip
    with pytest.raises(URDFError, match=rf"^{re.escape(str(bad))} \(expanded\):\d+: .*a"):
        kc.load(bad)  # valid xacro, invalid URDF: the message names the xacro file


# ------------------------------------------------------------------- joint values
def test_strict_requires_every_joint():
    robot = load("panda")
    with pytest.raises(ConfigurationError, match=r"strict=True needs every joint; missing 7: "):
        robot.fk({"panda_joint1": 0.1}, strict=True)
    with pytest.raises(ConfigurationError, match='missing 8: "panda_joint1"'):
        robot.transform("panda_hand", "panda_link0", strict=True)
    full = dict(zip(robot.joint_names, [0.1, 0, 0, -1, 0, 1, 0, 0.01]))
    assert robot.fk(full, strict=True)["panda_hand"] == robot.fk(full)["panda_hand"]
    assert robot.fk(list(full.values()), strict=True)["panda_hand"] == robot.fk(full)["panda_hand"]
    np.testing.assert_array_equal(robot.values({"panda_joint1": 0.1})[3], -1.5708)  # neutral


def test_random_configuration_one_or_n_and_seeded():
    robot = load("panda")
    one = robot.random_configuration(seed=5)
    assert isinstance(one, dict) and list(one) == list(robot.joint_names)
    assert (
        one
        == robot.random_configuration(seed=5)
        == robot.random_configuration(np.random.default_rng(5))
    )
    Q = robot.random_configuration(10000, seed=1)
    assert Q.shape == (10000, robot.dof)
    lo, hi = robot.layout.sampling_bounds()
    assert (Q >= lo).all() and (Q <= hi).all() and np.ptp(Q[:, 0]) > 0.9 * (hi[0] - lo[0])
    np.testing.assert_array_equal(Q, robot.random_configuration(n=10000, seed=1))
    assert robot.random_configuration(0, seed=1).shape == (0, robot.dof)
    for bad in (2.5, True, -1, "3"):
        with pytest.raises(ConfigurationError, match="takes a count >= 0 or None"):
            robot.random_configuration(bad)


# ------------------------------------------------------------------ names and paths
def test_display_name_prefers_the_file_stem_over_a_generic_robot_name(tmp_path):
    (tmp_path / "r2d2.urdf").write_text(TWO.format(name="physics"))
    (tmp_path / "arm.urdf").write_text(TWO.format(name="my_arm"))
    assert display_name(load(tmp_path / "r2d2.urdf")) == "r2d2"
    assert load(tmp_path / "r2d2.urdf").name == "physics"  # unchanged
    assert display_name(load(tmp_path / "arm.urdf")) == "my_arm"
    assert display_name(load(TWO.format(name="plane"))) == "plane"  # text: no file stem
    assert display_name(load("laikago")) == "laikago"


@pytest.mark.skipif(not hasattr(os, "symlink"), reason="no symlinks on this platform")
def test_a_dangling_symlink_reaches_the_urdf_reader(tmp_path):
    link = tmp_path / "robot.urdf"
    link.symlink_to(tmp_path / "gone.urdf")
    with pytest.raises(URDFError, match="robot.urdf"):
        load(link)
    with pytest.raises(RobotNotFoundError, match="does not exist"):
        load(tmp_path / "never.urdf")


def test_a_robot_file_format_is_one_reader_plus_its_row_in_formats(tmp_path, monkeypatch):
    """A new format is a reader returning a validated UrdfRobot and a row in FORMATS: a toy
    format (a zlib-compressed URDF, ``.urdfz``) registered this way loads, and its robot
    computes what the plain URDF's does; the two built-in rows route as documented."""
    import zlib

    import kinechain.loading as loading
    from kinechain.urdf.reader import read_urdf

    plain = get_entry("ur5_camera").urdf
    packed = tmp_path / "arm.urdfz"
    packed.write_bytes(zlib.compress(plain.read_bytes()))

    def read_urdfz(source, xacro_args, package_dirs):
        return read_urdf(zlib.decompress(Path(source).read_bytes()).decode("utf-8")), (), ()

    toy = loading.RobotFormat(
        "zlib URDF", (".urdfz",), lambda s, a: str(s).endswith(".urdfz"), read_urdfz
    )
    assert [f.name for f in loading.FORMATS] == ["xacro", "MJCF", "URDF"]
    with pytest.raises(URDFError):  # not registered: read as URDF, and it is not XML
        load(packed)
    monkeypatch.setattr(loading, "FORMATS", (toy,) + loading.FORMATS)
    robot, reference = load(packed), load(plain)
    assert (robot.source.format, reference.source.format) == ("zlib urdf", "urdf")
    q = reference.random_configuration(seed=3)
    for frame in reference.link_names:
        assert np.allclose(robot.fk(q)[frame].matrix, reference.fk(q)[frame].matrix, atol=0)
    with pytest.raises(RobotNotFoundError, match='URDF file "missing.urdfz" does not exist'):
        load("missing.urdfz")  # the registered ending names a file, not a registry robot
    # the built-in routing: a .xacro path or xacro_args -> xacro; anything else -> URDF
    claims = {f.name: f.claims for f in loading.FORMATS}
    assert claims["xacro"](DEMO, None) and claims["xacro"]("<robot/>", {})
    assert not claims["xacro"](plain, None) and claims["URDF"](plain, None)
