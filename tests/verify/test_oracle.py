"""Tests of the independent FK oracle. Every expected value is worked out by hand here.

Reminder: ``T_A_B`` maps a point in B into A. A rotation's columns are the child axes
expressed in the parent, so "R maps x onto y" means column 0 of R is (0, 1, 0).
"""

from __future__ import annotations

import ast
import importlib.metadata
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from kinechain.constants import REPROJECT_THRESHOLD
from kinechain.errors import ConfigurationError, JointNotFoundError, URDFError
from kinechain.verify.oracle import (
    forward_kinematics,
    motion_matrix,
    origin_matrix,
    parse,
    planar_basis,
    reproject_rotation,
    rotation_axis_angle,
    rotation_drift,
    rotation_rpy,
)

ORACLE_PATH = Path(__file__).resolve().parents[2] / "kinechain" / "verify" / "oracle.py"
HALF_PI = math.pi / 2
ATOL = 1e-12

# Rz(90 deg): x -> y, y -> -x, z -> z.
RZ_90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
# Rx(90 deg): x -> x, y -> z, z -> -y.
RX_90 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def make_urdf(links: str, joints: str, name: str = "test_bot") -> str:
    """``<robot>`` with one ``<link name>`` per word of ``links`` and the given joint XML."""
    link_xml = "".join(f'<link name="{link}"/>' for link in links.split())
    return f'<robot name="{name}">{link_xml}{joints}</robot>'


def pose(R: np.ndarray, p: tuple[float, float, float]) -> np.ndarray:
    """The 4x4 [[R, p], [0, 0, 0, 1]] written out."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


# ------------------------------------------------------------------ rotation helpers


def test_rpy_quarter_yaw_maps_x_onto_y() -> None:
    R = rotation_rpy((0.0, 0.0, HALF_PI))
    np.testing.assert_allclose(R, RZ_90, atol=1e-15)
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)


def test_rpy_roll_pitch_is_rz_ry_rx_not_rx_ry_rz() -> None:
    roll, pitch = 0.3, 0.5
    cr, sr = 0.955336489125606, 0.29552020666133955  # cos 0.3, sin 0.3
    cp, sp = 0.8775825618903728, 0.479425538604203  # cos 0.5, sin 0.5
    # Rz(0) Ry(p) Rx(r) = [[cp, sp sr, sp cr], [0, cr, -sr], [-sp, cp sr, cp cr]]
    fixed_axis = np.array(
        [
            [0.8775825618903728, 0.1416799342470381, 0.45801271084729195],
            [0.0, 0.955336489125606, -0.29552020666133955],
            [-0.479425538604203, 0.2593433800522308, 0.8383866435942036],
        ]
    )
    np.testing.assert_allclose(
        fixed_axis, [[cp, sp * sr, sp * cr], [0, cr, -sr], [-sp, cp * sr, cp * cr]], atol=1e-15
    )
    np.testing.assert_allclose(rotation_rpy((roll, pitch, 0.0)), fixed_axis, atol=1e-15)
    # Rx(r) Ry(p) = [[cp, 0, sp], [sr sp, cr, -sr cp], [-cr sp, sr, cr cp]]: another matrix.
    wrong_order = np.array([[cp, 0, sp], [sr * sp, cr, -sr * cp], [-cr * sp, sr, cr * cp]])
    assert np.abs(wrong_order - fixed_axis).max() > 0.1
    # The same rotation reached through a URDF <origin rpy>.
    tree = parse(
        make_urdf(
            "a b",
            '<joint name="j" type="fixed"><parent link="a"/><child link="b"/>'
            '<origin rpy="0.3 0.5 0"/></joint>',
        )
    )
    np.testing.assert_allclose(tree.forward_kinematics()["b"][:3, :3], fixed_axis, atol=1e-15)


def test_axis_angle_quarter_turn_and_third_turn() -> None:
    np.testing.assert_allclose(rotation_axis_angle((0, 0, 1), HALF_PI), RZ_90, atol=1e-15)
    # 120 deg about (1, 1, 1)/sqrt(3) permutes the axes: x -> y -> z -> x.
    cycle = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose(rotation_axis_angle((1, 1, 1), 2 * math.pi / 3), cycle, atol=1e-15)
    np.testing.assert_allclose(rotation_axis_angle((2, 2, 2), 2 * math.pi / 3), cycle, atol=1e-15)


def test_origin_and_motion_matrices() -> None:
    np.testing.assert_allclose(
        origin_matrix((1, 2, 3), (0, 0, HALF_PI)), pose(RZ_90, (1, 2, 3)), atol=1e-15
    )
    assert np.array_equal(motion_matrix("fixed", (1, 0, 0), None), np.eye(4))
    np.testing.assert_allclose(
        motion_matrix("prismatic", (0, 1, 0), 0.25), pose(np.eye(3), (0, 0.25, 0)), atol=1e-15
    )


unit_floats = st.floats(-1.0, 1.0, allow_nan=False)
angles = st.floats(-10.0, 10.0, allow_nan=False)
#: Shortest axis the properties are tested on: below it a unit axis is mostly rounding.
MIN_AXIS_NORM = 1e-3
#: Axes with a direction: hypothesis draws only these (no early return skips a case).
axes = st.tuples(unit_floats, unit_floats, unit_floats).filter(
    lambda a: float(np.linalg.norm(a)) >= MIN_AXIS_NORM
)


def test_the_axis_strategy_generates_enough_cases() -> None:
    # the filter must not starve the properties below: of 100 examples asked for, every
    # one run is a valid axis and at least 100 run (hypothesis counts only valid examples)
    seen: list[tuple[float, float, float]] = []

    @settings(max_examples=100, database=None, derandomize=True)
    @given(axes)
    def record(axis: tuple[float, float, float]) -> None:
        seen.append(axis)

    record()
    assert len(seen) >= 100
    assert all(np.linalg.norm(axis) >= MIN_AXIS_NORM for axis in seen)
    assert len({tuple(np.sign(axis)) for axis in seen}) >= 8  # many directions, not one


@given(axes, angles, angles)
def test_axis_angle_properties(axis: tuple[float, float, float], a: float, b: float) -> None:
    k = np.array(axis)
    assert np.linalg.norm(k) >= MIN_AXIS_NORM  # the strategy's promise
    k = k / np.linalg.norm(k)
    R_a, R_b = rotation_axis_angle(k, a), rotation_axis_angle(k, b)
    np.testing.assert_allclose(R_a @ k, k, atol=1e-12)  # the axis is left in place
    np.testing.assert_allclose(R_a @ R_b, rotation_axis_angle(k, a + b), atol=1e-12)
    assert rotation_drift(R_a) < 1e-12
    assert np.linalg.det(R_a) == pytest.approx(1.0, abs=1e-12)


@given(axes)
def test_planar_basis_is_right_handed(axis: tuple[float, float, float]) -> None:
    n = np.array(axis)
    assume(np.linalg.norm(n) >= MIN_AXIS_NORM)  # the strategy's promise, stated
    n = n / np.linalg.norm(n)
    u, v = planar_basis(n)
    np.testing.assert_allclose([u @ u, v @ v, u @ v, u @ n, v @ n], [1, 1, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(np.cross(u, v), n, atol=1e-12)


# ------------------------------------------------------------------ each joint type


def test_fixed_joint_is_its_origin() -> None:
    urdf = make_urdf(
        "base tool",
        '<joint name="mount" type="fixed"><parent link="base"/><child link="tool"/>'
        '<origin xyz="1 2 3"/></joint>',
    )
    poses = forward_kinematics(urdf)
    assert np.array_equal(poses["base"], np.eye(4))
    np.testing.assert_allclose(poses["tool"], pose(np.eye(3), (1, 2, 3)), atol=ATOL)


REVOLUTE = make_urdf(
    "base arm tip",
    '<joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>'
    '<origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3"/></joint>'
    '<joint name="wrist" type="fixed"><parent link="arm"/><child link="tip"/>'
    '<origin xyz="0.5 0 0"/></joint>',
)


def test_revolute_quarter_turn() -> None:
    poses = forward_kinematics(REVOLUTE, {"shoulder": HALF_PI})
    np.testing.assert_allclose(poses["arm"], pose(RZ_90, (1, 0, 0)), atol=ATOL)
    # arm's x axis is base's y, so the tip 0.5 along arm x sits at (1, 0.5, 0).
    np.testing.assert_allclose(poses["tip"], pose(RZ_90, (1, 0.5, 0)), atol=ATOL)
    # A point (1, 0, 0) in arm lands at (1, 0, 0) + (0, 1, 0) = (1, 1, 0) in base.
    np.testing.assert_allclose(poses["arm"] @ [1, 0, 0, 1], [1, 1, 0, 1], atol=ATOL)


def test_continuous_wraps_and_half_turn() -> None:
    urdf = make_urdf(
        "base wheel",
        '<joint name="spin" type="continuous"><parent link="base"/><child link="wheel"/>'
        '<axis xyz="0 1 0"/></joint>',
    )
    tree = parse(urdf)
    at = tree.forward_kinematics({"spin": 0.7})["wheel"]
    wrapped = tree.forward_kinematics({"spin": 0.7 + 2 * math.pi})["wheel"]
    np.testing.assert_allclose(at, wrapped, atol=ATOL)
    # Half a turn about y: x -> -x, y -> y, z -> -z.
    half = tree.forward_kinematics({"spin": math.pi})["wheel"]
    np.testing.assert_allclose(half, pose(np.diag([-1.0, 1.0, -1.0]), (0, 0, 0)), atol=ATOL)


def test_prismatic_slides_along_the_axis_in_the_joint_frame() -> None:
    urdf = make_urdf(
        "base slider turned",
        '<joint name="lift" type="prismatic"><parent link="base"/><child link="slider"/>'
        '<origin xyz="0 0 1"/><axis xyz="0 1 0"/></joint>'
        '<joint name="side" type="prismatic"><parent link="base"/><child link="turned"/>'
        '<origin rpy="0 0 1.5707963267948966"/><axis xyz="1 0 0"/></joint>',
    )
    poses = forward_kinematics(urdf, {"lift": 0.25, "side": 0.5})
    np.testing.assert_allclose(poses["slider"], pose(np.eye(3), (0, 0.25, 1)), atol=ATOL)
    # The joint frame is yawed 90 deg, so its x axis is base y: 0.5 along base y.
    np.testing.assert_allclose(poses["turned"], pose(RZ_90, (0, 0.5, 0)), atol=ATOL)


FLOATING = make_urdf(
    "world body",
    '<joint name="free" type="floating"><parent link="world"/><child link="body"/>'
    '<origin xyz="0 0 1"/><axis xyz="0 0 0"/></joint>',
)


def test_floating_reproduces_the_given_pose_after_the_origin() -> None:
    T_joint_body = pose(RZ_90, (1, 2, 3))
    poses = forward_kinematics(FLOATING, {"free": T_joint_body})
    # The origin only lifts by (0, 0, 1): translation (1, 2, 3 + 1), rotation unchanged.
    assert np.array_equal(poses["body"], pose(RZ_90, (1, 2, 4)))
    assert np.array_equal(forward_kinematics(FLOATING)["body"], pose(np.eye(3), (0, 0, 1)))


def planar_urdf(axis: str) -> str:
    return make_urdf(
        "base puck",
        '<joint name="slide" type="planar"><parent link="base"/><child link="puck"/>'
        f'<axis xyz="{axis}"/></joint>',
    )


def test_planar_about_z_is_x_y_yaw() -> None:
    poses = forward_kinematics(planar_urdf("0 0 1"), {"slide": (0.5, -0.25, HALF_PI)})
    np.testing.assert_allclose(poses["puck"], pose(RZ_90, (0.5, -0.25, 0)), atol=ATOL)
    u, v = planar_basis((0.0, 0.0, 1.0))
    assert u.tolist() == [1.0, 0.0, 0.0] and v.tolist() == [0.0, 1.0, 0.0]  # exactly


def test_planar_other_axes_use_the_documented_basis() -> None:
    # Axis x: the shortest rotation z -> x is 90 deg about y, taking x -> -z and y -> y,
    # so (x, y) = (1, 2) is 1 * (0, 0, -1) + 2 * (0, 1, 0) = (0, 2, -1); yaw is about x.
    poses = forward_kinematics(planar_urdf("1 0 0"), {"slide": (1.0, 2.0, HALF_PI)})
    np.testing.assert_allclose(poses["puck"], pose(RX_90, (0, 2, -1)), atol=ATOL)
    # Axis -z: the half-turn about x, so u = x, v = -y: (1, 2) -> (1, -2, 0).
    poses = forward_kinematics(planar_urdf("0 0 -1"), {"slide": (1.0, 2.0, 0.0)})
    np.testing.assert_allclose(poses["puck"], pose(np.eye(3), (1, -2, 0)), atol=ATOL)


def test_non_unit_axis_is_normalised() -> None:
    def urdf(axis: str) -> str:
        return make_urdf(
            "a b",
            '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
            f'<axis xyz="{axis}"/></joint>',
        )

    c, s = math.cos(0.4), math.sin(0.4)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    long_axis = forward_kinematics(urdf("0 0 2"), {"j": 0.4})["b"]
    unit_axis = forward_kinematics(urdf("0 0 1"), {"j": 0.4})["b"]
    np.testing.assert_allclose(long_axis, pose(Rz, (0, 0, 0)), atol=ATOL)
    np.testing.assert_allclose(unit_axis, long_axis, atol=ATOL)
    assert parse(urdf("0 0 2")).joints[0].axis == (0.0, 0.0, 1.0)


def test_missing_axis_is_x_and_missing_origin_is_identity() -> None:
    urdf = make_urdf(
        "a b", '<joint name="j" type="prismatic"><parent link="a"/><child link="b"/></joint>'
    )
    np.testing.assert_allclose(
        forward_kinematics(urdf, {"j": 2.0})["b"], pose(np.eye(3), (2, 0, 0)), atol=ATOL
    )


# ------------------------------------------------------------------ mimic


MIMIC = make_urdf(
    "base a b c d",
    '<joint name="lead" type="revolute"><parent link="base"/><child link="a"/>'
    '<axis xyz="0 0 1"/></joint>'
    '<joint name="follow" type="prismatic"><parent link="base"/><child link="b"/>'
    '<axis xyz="1 0 0"/><mimic joint="lead" multiplier="-2" offset="0.1"/></joint>'
    '<joint name="follow2" type="prismatic"><parent link="base"/><child link="c"/>'
    '<axis xyz="0 1 0"/><mimic joint="follow" multiplier="3"/></joint>'
    '<joint name="same" type="prismatic"><parent link="base"/><child link="d"/>'
    '<axis xyz="0 0 1"/><mimic joint="lead"/></joint>',
)


def test_mimic_multiplier_offset_and_chains() -> None:
    poses = forward_kinematics(MIMIC, {"lead": 0.3})
    # follow = -2 * 0.3 + 0.1 = -0.5 along x; follow2 = 3 * (-0.5) + 0 = -1.5 along y;
    # same = 1 * 0.3 + 0 = 0.3 along z (the default multiplier and offset).
    np.testing.assert_allclose(poses["b"][:3, 3], [-0.5, 0, 0], atol=ATOL)
    np.testing.assert_allclose(poses["c"][:3, 3], [0, -1.5, 0], atol=ATOL)
    np.testing.assert_allclose(poses["d"][:3, 3], [0, 0, 0.3], atol=ATOL)
    # With the leader left out it is 0: follow = 0.1, follow2 = 0.3.
    poses = forward_kinematics(MIMIC)
    np.testing.assert_allclose(poses["c"][:3, 3], [0, 0.3, 0], atol=ATOL)
    assert parse(MIMIC).joints[1].mimic == ("lead", -2.0, 0.1)


def test_mimic_value_may_be_repeated_but_not_changed() -> None:
    tree = parse(MIMIC)
    tree.forward_kinematics({"lead": 0.3, "follow": -0.5, "follow2": -1.5 + 1e-13})
    with pytest.raises(ConfigurationError, match='"follow" .*mimics "lead"'):
        tree.forward_kinematics({"lead": 0.3, "follow": 0.0})
    with pytest.raises(ConfigurationError):
        tree.forward_kinematics({"follow2": -1.5 + 1e-9})


def test_mimic_errors_and_fixed_mimic_ignored() -> None:
    def urdf(mimic_target: str, second_mimic: str = "") -> str:
        return make_urdf(
            "a b c",
            '<joint name="x" type="revolute"><parent link="a"/><child link="b"/>'
            f'{second_mimic}</joint><joint name="y" type="revolute"><parent link="b"/>'
            f'<child link="c"/><mimic joint="{mimic_target}"/></joint>',
        )

    with pytest.raises(URDFError, match='"y" mimics "nope"'):
        parse(urdf("nope"))
    with pytest.raises(URDFError, match="cycle"):
        parse(urdf("x", '<mimic joint="y"/>'))
    with pytest.raises(URDFError, match="cycle"):
        parse(urdf("y"))  # a joint mimicking itself
    fixed = make_urdf(
        "a b",
        '<joint name="f" type="fixed"><parent link="a"/><child link="b"/>'
        '<mimic joint="ghost"/></joint>',
    )
    assert parse(fixed).joints[0].mimic is None
    planar = make_urdf(
        "a b c",
        '<joint name="x" type="revolute"><parent link="a"/><child link="b"/></joint>'
        '<joint name="p" type="planar"><parent link="b"/><child link="c"/>'
        '<mimic joint="x"/></joint>',
    )
    with pytest.raises(URDFError, match='"p" is planar and cannot mimic'):
        parse(planar)


# ------------------------------------------------------------------ tree shapes


def test_branch_two_children_of_one_link() -> None:
    urdf = make_urdf(
        "base left right left_finger right_finger",
        '<joint name="to_left" type="fixed"><parent link="base"/><child link="left"/>'
        '<origin xyz="0 1 0"/></joint>'
        '<joint name="to_right" type="fixed"><parent link="base"/><child link="right"/>'
        '<origin xyz="0 -1 0"/></joint>'
        '<joint name="left_j" type="revolute"><parent link="left"/><child link="left_finger"/>'
        '<origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>'
        '<joint name="right_j" type="prismatic"><parent link="right"/>'
        '<child link="right_finger"/><axis xyz="1 0 0"/></joint>',
    )
    tree = parse(urdf)
    poses = tree.forward_kinematics({"left_j": HALF_PI, "right_j": 0.5})
    np.testing.assert_allclose(poses["left_finger"], pose(RZ_90, (1, 1, 0)), atol=ATOL)
    np.testing.assert_allclose(poses["right_finger"], pose(np.eye(3), (0.5, -1, 0)), atol=ATOL)
    # Tree order: root first, every parent before its children.
    assert tree.root == "base" and tree.links[0] == "base"
    for joint in tree.joints:
        assert tree.links.index(joint.parent) < tree.links.index(joint.child)
    assert set(tree.links) == set(urdf_links := "base left right left_finger right_finger".split())
    assert len(tree.links) == len(urdf_links)


def test_links_reached_only_through_fixed_joints() -> None:
    urdf = make_urdf(
        "base mid tip",
        '<joint name="a" type="fixed"><parent link="base"/><child link="mid"/>'
        '<origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/></joint>'
        '<joint name="b" type="fixed"><parent link="mid"/><child link="tip"/>'
        '<origin xyz="1 0 0"/></joint>',
    )
    poses = forward_kinematics(urdf)
    # mid's x axis is base y, so tip = (1, 0, 0) + (0, 1, 0).
    np.testing.assert_allclose(poses["mid"], pose(RZ_90, (1, 0, 0)), atol=ATOL)
    np.testing.assert_allclose(poses["tip"], pose(RZ_90, (1, 1, 0)), atol=ATOL)


def test_root_pose_premultiplies_everything() -> None:
    urdf = make_urdf(
        "base child",
        '<joint name="j" type="fixed"><parent link="base"/><child link="child"/>'
        '<origin xyz="1 0 0"/></joint>',
    )
    T_world_base = pose(RZ_90, (10, 0, 0))
    poses = forward_kinematics(urdf, root_pose=T_world_base)
    assert np.array_equal(poses["base"], T_world_base)
    # (10, 0, 0) + Rz90 (1, 0, 0) = (10, 1, 0).
    np.testing.assert_allclose(poses["child"], pose(RZ_90, (10, 1, 0)), atol=ATOL)
    with pytest.raises(ConfigurationError):
        forward_kinematics(urdf, root_pose=np.ones((4, 4)))
    with pytest.raises(ConfigurationError):
        forward_kinematics(urdf, root_pose=np.eye(3))


def test_results_are_fresh_float_arrays_for_every_link() -> None:
    tree = parse(REVOLUTE)
    first = tree.forward_kinematics({"shoulder": 0.1})
    assert list(first) == list(tree.links) == ["base", "arm", "tip"]
    for T in first.values():
        assert T.shape == (4, 4) and T.dtype == np.float64
    first["base"][0, 0] = 99.0
    first["arm"][0, 3] = 99.0
    second = tree.forward_kinematics({"shoulder": 0.1})
    assert np.array_equal(second["base"], np.eye(4))
    assert second["arm"][0, 3] == 1.0
    assert first["arm"] is not second["arm"]


def test_file_paths_and_xml_declarations(tmp_path: Path) -> None:
    text = '\n  <?xml version="1.0" encoding="utf-8"?>\n' + REVOLUTE
    path = tmp_path / "bot.urdf"
    path.write_text(text.strip(), encoding="utf-8")
    for source in (text.strip(), path, str(path)):
        assert parse(source).links == ("base", "arm", "tip")
    with pytest.raises(URDFError, match="cannot read"):
        parse(tmp_path / "missing.urdf")


def test_transmission_and_gazebo_joints_are_not_kinematic() -> None:
    urdf = make_urdf(
        "a b",
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>'
        '<transmission name="t"><joint name="j_motor"><hardwareInterface>x</hardwareInterface>'
        '</joint></transmission><gazebo><joint name="g"/><link name="ghost"/></gazebo>',
    )
    tree = parse(urdf)
    assert [joint.name for joint in tree.joints] == ["j"] and tree.links == ("a", "b")
    with pytest.raises(JointNotFoundError):
        tree.forward_kinematics({"j_motor": 0.0})


# ------------------------------------------------------------------ errors


def chain(joint_type: str = "revolute", extra: str = "") -> str:
    return make_urdf(
        "a b",
        f'<joint name="elbow" type="{joint_type}"><parent link="a"/><child link="b"/>'
        f"{extra}</joint>",
    )


@pytest.mark.parametrize(
    ("urdf", "message"),
    [
        ('<robot name="r"><link name="a"></robot>', "not well-formed"),
        (chain("spherical"), 'joint "elbow" has type "spherical".*revolute'),
        (chain(extra='<axis xyz="0 0 0"/>'), '"elbow".*zero axis'),
        (chain(extra="<axis/>"), '"elbow".*no xyz'),
        (chain(extra='<origin xyz="1 two 3"/>'), '"elbow".*origin xyz="1 two 3"'),
        (chain(extra='<origin rpy="nan 0 0"/>'), '"elbow".*origin rpy'),
        (chain(extra='<origin xyz="inf 0 0"/>'), '"elbow".*origin xyz'),
        (chain(extra='<origin xyz="1 2"/>'), "three finite numbers"),
        (chain(extra='<mimic joint="elbow" multiplier="x"/>'), '"elbow".*mimic multiplier'),
        (
            make_urdf(
                "a", '<joint name="j" type="fixed"><parent link="nope"/><child link="a"/></joint>'
            ),
            'parent link "nope"',
        ),
        (
            make_urdf(
                "a b c",
                '<joint name="j1" type="fixed"><parent link="b"/><child link="c"/>'
                '</joint><joint name="j2" type="fixed"><parent link="c"/><child link="b"/>'
                "</joint>",
            ),
            "cycle",
        ),
        (
            make_urdf(
                "b c",
                '<joint name="j1" type="fixed"><parent link="b"/><child link="c"/>'
                '</joint><joint name="j2" type="fixed"><parent link="c"/><child link="b"/>'
                "</joint>",
            ),
            "cycle",
        ),
        (
            make_urdf(
                "a b c",
                '<joint name="j1" type="fixed"><parent link="a"/><child link="c"/>'
                '</joint><joint name="j2" type="fixed"><parent link="b"/><child link="c"/>'
                "</joint>",
            ),
            'child of two joints, "j1" and "j2"',
        ),
        (make_urdf("a b", ""), "several root links"),
        (make_urdf("a a", ""), 'link "a" is defined twice'),
        ('<robot><link name="a"/></robot>', "no name"),
        ('<robot name="empty"></robot>', "no <link>"),
        ('<model name="m"><link name="a"/></model>', "not <robot>"),
    ],
)
def test_bad_urdf_raises_urdf_error(urdf: str, message: str) -> None:
    with pytest.raises(URDFError, match=message):
        parse(urdf)


def test_zero_axis_on_a_fixed_joint_is_ignored() -> None:
    assert parse(chain("fixed", '<axis xyz="0 0 0"/>')).joints[0].axis == (1.0, 0.0, 0.0)


def test_unknown_joint_name_suggests_the_closest() -> None:
    with pytest.raises(JointNotFoundError, match='"elbw".*did you mean "elbow"'):
        forward_kinematics(chain(), {"elbw": 0.1})


@pytest.mark.parametrize("value", [math.nan, math.inf, "0.1", True, [0.1, 0.2], None])
def test_bad_scalar_values(value: object) -> None:
    with pytest.raises(ConfigurationError):
        forward_kinematics(chain(), {"elbow": value})


def test_bad_values_for_other_joint_types() -> None:
    with pytest.raises(ConfigurationError, match="fixed"):
        forward_kinematics(chain("fixed"), {"elbow": 0.0})
    with pytest.raises(ConfigurationError):
        forward_kinematics(FLOATING, {"free": np.eye(3)})
    with pytest.raises(ConfigurationError):
        forward_kinematics(FLOATING, {"free": 2 * np.eye(4)})  # scaled, not a rotation
    with pytest.raises(ConfigurationError):
        forward_kinematics(planar_urdf("0 0 1"), {"slide": (1.0, 2.0)})
    with pytest.raises(ConfigurationError, match="mapping"):
        forward_kinematics(chain(), [0.1])  # type: ignore[arg-type]


# ------------------------------------------------------------------ independence


#: The oracle's modules: kinechain/verify/oracle.py and its oracle_*.py pieces.
ORACLE_MODULES = sorted(ORACLE_PATH.parent.glob("oracle*.py"))
#: Everything an oracle module may import: the standard library modules it uses, numpy,
#: kinechain's errors and constants, and its own pieces (never kinechain.rotation,
#: kinechain.transform, kinechain.robot or kinechain.urdf: the oracle keeps its own math).
ORACLE_ALLOWED_IMPORTS = {
    "__future__", "math", "os", "stat", "xml.etree.ElementTree", "collections.abc",
    "dataclasses", "typing", "numpy", "kinechain.errors", "kinechain.constants",
    "kinechain.checks",
} | {f"kinechain.verify.{path.stem}" for path in ORACLE_MODULES}  # fmt: skip


def _imported_modules(path: Path) -> set[str]:
    modules: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            modules.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path.name}: relative imports hide what is imported"
            modules.add(node.module or "")
    return modules


def test_oracle_imports_nothing_but_stdlib_numpy_and_the_grounds_errors_constants_checks() -> None:
    names = {path.stem for path in ORACLE_MODULES}
    assert {"oracle", "oracle_geometry", "oracle_xml", "oracle_values"} <= names, names
    for path in ORACLE_MODULES:
        modules = _imported_modules(path)
        assert modules, f"{path.name}: the ast walk found no imports at all"
        for module in modules:
            top = module.split(".")[0]
            assert top not in {"pinocchio", "pin", "urdfdom", "urdf_parser_py", "hppfcl", "coal"}
            if top == "kinechain":
                allowed = {"kinechain.errors", "kinechain.constants", "kinechain.checks"}
                assert module in allowed or module.startswith("kinechain.verify.oracle"), module
        assert modules <= ORACLE_ALLOWED_IMPORTS, (path.name, modules - ORACLE_ALLOWED_IMPORTS)
    # the entry point pulls in its pieces, and they are the only kinechain.verify it reads
    entry = {m for m in _imported_modules(ORACLE_PATH) if m.startswith("kinechain.verify")}
    assert entry == {f"kinechain.verify.{n}" for n in names - {"oracle"}}, entry


def test_importing_the_oracle_loads_no_pinocchio() -> None:
    code = (
        "import sys, kinechain.verify.oracle\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('pinocchio', 'pin')]\n"
        "assert not bad, bad\n"
    )
    root = str(ORACLE_PATH.parents[2])
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr


# ------------------------------------------------------------------ drift guard


def test_long_awkward_chain_stays_orthonormal() -> None:
    n = 200
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0.1 -0.02 0.03" rpy="{0.1 + 0.37 * i} {-1.234567 + 0.011 * i} '
        f'{3.0123456789 - 0.7 * i}"/><axis xyz="0.3 -0.5 {0.81 + 0.01 * i}"/></joint>'
        for i in range(n)
    )
    tree = parse(make_urdf(" ".join(f"l{i}" for i in range(n + 1)), joints))
    values = {f"j{i}": 0.5 * math.sin(1.7 * i) + 1.1 for i in range(n)}
    poses = tree.forward_kinematics(values)
    assert len(poses) == n + 1
    drifts = [float(np.linalg.norm(T[:3, :3].T @ T[:3, :3] - np.eye(3))) for T in poses.values()]
    assert max(drifts) < REPROJECT_THRESHOLD  # so no pose was re-projected: each returned
    # pose is the composed product whose drift the guard measured, and max_drift must be
    # exactly the largest drift measured here, independently, on the returned poses
    assert tree.max_drift == max(drifts)
    assert tree.max_drift > 0.0  # 200 awkward products do not round to an exact rotation


def test_polygon_chain_closes() -> None:
    # 200 unit steps along x, each followed by a turn of 2 pi / 200 about z, trace a
    # regular 200-gon: the last link is back on the root, unrotated.
    n = 200
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>'
        for i in range(n)
    )
    tree = parse(make_urdf(" ".join(f"l{i}" for i in range(n + 1)), joints))
    poses = tree.forward_kinematics({f"j{i}": 2 * math.pi / n for i in range(n)})
    np.testing.assert_allclose(poses[f"l{n}"], np.eye(4), atol=1e-9)


def test_drifting_floating_value_is_reprojected() -> None:
    eps = 1e-9
    T_value = np.eye(4)
    T_value[0, 1] = eps  # R = I + eps E01: R^T R - I = eps (E01 + E10) + eps^2 E11
    poses = (tree := parse(FLOATING)).forward_kinematics({"free": T_value})
    # ||R^T R - I||_F = sqrt(2 eps^2 + eps^4) ~ sqrt(2) eps, above the threshold.
    assert tree.max_drift == pytest.approx(math.sqrt(2) * eps, rel=1e-6)
    assert rotation_drift(poses["body"][:3, :3]) < REPROJECT_THRESHOLD
    # The closest rotation is about I + eps (E01 - E10) / 2.
    expected = np.eye(3)
    expected[0, 1], expected[1, 0] = eps / 2, -eps / 2
    np.testing.assert_allclose(poses["body"][:3, :3], expected, atol=1e-15)
    tree.forward_kinematics()
    assert tree.max_drift < REPROJECT_THRESHOLD  # refreshed by each call


def test_reproject_rotation_directly() -> None:
    c, s = math.cos(0.7), math.sin(0.7)
    R_true = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    perturbation = 1e-6 * np.array([[1.0, -2.0, 0.5], [0.3, 1.0, -1.0], [2.0, 0.1, -0.7]])
    R = reproject_rotation(R_true + perturbation)
    assert np.linalg.norm(R.T @ R - np.eye(3)) < 1e-14
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(R, R_true, atol=1e-5)
    # A reflection comes back as a proper rotation (det +1), not as a reflection.
    assert np.linalg.det(reproject_rotation(np.diag([1.0, 1.0, -1.0]))) == pytest.approx(1.0)


# ------------------------------------------------------------------ real robots


#: example-robot-data's URDFs (paths under its robots/ folder) the oracle refuses, each with
#: a fragment of its message; every other file must parse.
ERD_REFUSED = {
    "alex_description/urdf/alex_psyonic_hands.urdf": (
        'joint "Left_index_q2" mimics "index_q1", which is not a joint of the robot'
    ),
    "ur_description/urdf/ur3.urdf": "<robot> has no name attribute",  # an empty <robot>
}


def _erd_robots() -> Path | None:
    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    return Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def example_robot_data_urdfs() -> list[Path]:
    robots = _erd_robots()
    return [] if robots is None else sorted(robots.glob("**/*.urdf"))


def test_every_example_robot_data_urdf_parses_or_raises_urdf_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    paths = example_robot_data_urdfs()
    if not paths:
        pytest.skip("example-robot-data is not installed")
    robots = _erd_robots()
    assert robots is not None
    parsed, rejected = {}, {}
    for path in paths:
        key = path.relative_to(robots).as_posix()  # two files are named anymal.urdf
        try:
            tree = parse(path)
        except URDFError as exc:
            rejected[key] = str(exc)
            continue
        poses = tree.forward_kinematics()
        assert list(poses) == list(tree.links)
        assert all(rotation_drift(T[:3, :3]) < REPROJECT_THRESHOLD for T in poses.values())
        parsed[key] = tree
    assert capsys.readouterr() == ("", "")
    # exactly the known files are refused, each for its known reason; all others parse
    assert set(rejected) == set(ERD_REFUSED), sorted(set(rejected) ^ set(ERD_REFUSED))
    for key, fragment in ERD_REFUSED.items():
        assert rejected[key].startswith(f"{robots / key}: ") and fragment in rejected[key]
    assert len(parsed) == len(paths) - len(ERD_REFUSED) >= 60
    by_name = {key.rsplit("/", 1)[-1]: tree for key, tree in parsed.items()}
    # fixed joints with <mimic> are accepted
    assert by_name["talos_reduced.urdf"].name == "talos"
    # panda_finger_joint2 mimics panda_finger_joint1
    mimics = [joint.mimic for joint in by_name["panda.urdf"].joints if joint.mimic]
    assert [mimic.leader for mimic in mimics] == ["panda_finger_joint1"]
