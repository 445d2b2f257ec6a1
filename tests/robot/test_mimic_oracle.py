"""Mimic joints with nonzero multipliers and offsets (robots/parallel_gripper.urdf) against
the independent oracle: fk and transform, rotation and translation, random configurations;
a negative control shows the oracle sees a wrong offset."""

from __future__ import annotations

import re

import numpy as np
import pytest

from kinechain.errors import URDFError
from kinechain.loading import load
from kinechain.robot.registry import get_entry, registry
from kinechain.verify import oracle

#: Agreement with the oracle [m] and [dimensionless rotation-matrix entries].
ORACLE_TOL = 1e-12
#: A wrong mimic offset moves the frames by at least this much [m or matrix entries].
VISIBLE = 1e-3

GRIPPER = "parallel_gripper"
#: (follower, leader, multiplier, offset) as robots/parallel_gripper.urdf writes them.
MIMICS = [
    ("finger_right_joint", "finger_left_joint", -1.0, -0.005),
    ("thumb_joint", "knuckle_joint", 2.0, 0.1),
    ("turret_follower_joint", "turret_joint", 0.5, -0.2),
    ("slide_joint", "finger_left_joint", 3.0, 0.01),
]


@pytest.fixture(scope="module")
def gripper():
    return load(GRIPPER)


@pytest.fixture(scope="module")
def tree():
    return oracle.parse(get_entry(GRIPPER).urdf)


def test_the_gripper_is_a_kinechain_registry_robot_with_its_mimics(gripper):
    entry = registry()[GRIPPER]
    assert entry.source == "kinechain" and entry.urdf.name == "parallel_gripper.urdf"
    assert gripper.joint_names == (
        "wrist_joint",
        "finger_left_joint",
        "knuckle_joint",
        "turret_joint",
    )
    assert [(n, *gripper.joints[n].mimic) for n, *_ in MIMICS] == MIMICS
    for follower, leader, mul, off in MIMICS:
        slot = gripper.layout.joints[follower]
        assert slot.column == gripper.joint_names.index(leader)
        assert (slot.multiplier, slot.offset) == (mul, off)
    kinds = {
        gripper.layout.model.joints[s.pin_id].shortname() for s in gripper.layout.joints.values()
    }
    # aligned and unaligned revolute, prismatic and continuous joints all carry a mimic
    assert {
        "JointModelRevoluteUnaligned",
        "JointModelPrismaticUnaligned",
        "JointModelRUBX",
    } <= kinds


@pytest.mark.parametrize("seed", range(8))
def test_fk_matches_the_oracle_at_random_configurations(gripper, tree, seed):
    joints = gripper.random_configuration(seed=seed)
    want = tree.forward_kinematics(joints)
    poses = gripper.fk(joints)
    for link in gripper.link_names:
        np.testing.assert_allclose(poses[link].matrix, want[link], rtol=0, atol=ORACLE_TOL)


@pytest.mark.parametrize("seed", range(4))
def test_transform_between_mimic_driven_frames_matches_the_oracle(gripper, tree, seed):
    joints = gripper.random_configuration(seed=100 + seed)
    want = tree.forward_kinematics(joints)
    for target, source in [("finger_left", "finger_right"), ("tool", "slider"), ("slider", "palm")]:
        T = gripper.transform(target, source, joints)
        expected = np.linalg.inv(want[target]) @ want[source]
        assert (T.to_frame, T.from_frame) == (target, source)
        np.testing.assert_allclose(T.matrix, expected, rtol=0, atol=ORACLE_TOL)


@pytest.mark.parametrize("seed", range(4))
def test_pinocchio_at_robot_q_matches_the_oracle(gripper, tree, seed):
    # the reference path kinechain check holds the kernels to: Pinocchio's own FK at the q
    # that robot.q builds (mimic multipliers and offsets, a continuous follower's cos/sin)
    joints = gripper.random_configuration(seed=200 + seed)
    want = tree.forward_kinematics(joints)
    M = gripper.layout.reference_poses(gripper.q(joints))
    for link in gripper.link_names:
        k = gripper.layout.index(link)
        np.testing.assert_allclose(M[k], want[link], rtol=0, atol=ORACLE_TOL)


def test_batch_fk_matches_the_oracle_too(gripper, tree):
    Q = gripper.random_configuration(16, seed=np.random.default_rng(7))
    out = gripper.fk_batch(Q)
    for i, row in enumerate(Q):
        want = tree.forward_kinematics(dict(zip(gripper.joint_names, row)))
        for k, link in enumerate(gripper.link_names):
            np.testing.assert_allclose(out[i, k], want[link], rtol=0, atol=ORACLE_TOL)


@pytest.mark.parametrize("follower, leader, mul, off", MIMICS)
def test_negative_control_the_oracle_sees_a_wrong_offset(gripper, follower, leader, mul, off):
    # the same URDF with this follower's offset dropped: the oracle must then disagree,
    # so the agreement above is not an accident of offsets being ignored on both sides
    text = get_entry(GRIPPER).urdf.read_text()
    pattern = rf'(<mimic joint="{leader}" multiplier="{mul:g}") offset="{off:g}"'
    wrong, n = re.subn(pattern, r'\1 offset="0"', text)
    assert n == 1, pattern
    joints = gripper.random_configuration(seed=3)
    bad = oracle.parse(wrong).forward_kinematics(joints)
    poses = gripper.fk(joints)
    child = {"finger_right_joint": "finger_right", "thumb_joint": "thumb"}.get(follower)
    child = child or {"turret_follower_joint": "turret_follower", "slide_joint": "slider"}[follower]
    assert np.abs(poses[child].matrix - bad[child]).max() > VISIBLE


# ---------------------------------------------------------------- declared out of order

#: Followers declared before their leaders: "a" mimics "b" which mimics "c" (a chain, in the
#: tree's order too: a's link is nearest the root), and "f" mimics "g", declared after it.
#: a, b, c slide along x, y, z; f and g turn about z, g one metre out along f's x.
OUT_OF_ORDER = """<robot name="out_of_order">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/>
  <link name="l5"/>
  <joint name="a" type="prismatic"><parent link="base"/><child link="l1"/><axis xyz="1 0 0"/>
    <limit lower="-5" upper="5" effort="1" velocity="1"/>
    <mimic joint="b" multiplier="2" offset="0.1"/></joint>
  <joint name="b" type="prismatic"><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" effort="1" velocity="1"/>
    <mimic joint="c" multiplier="-3" offset="0.05"/></joint>
  <joint name="c" type="prismatic"><parent link="l2"/><child link="l3"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="f" type="revolute"><parent link="l3"/><child link="l4"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
    <mimic joint="g" multiplier="0.5" offset="0.2"/></joint>
  <joint name="g" type="revolute"><parent link="l4"/><child link="l5"/><axis xyz="0 0 1"/>
    <origin xyz="1 0 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>"""


def _rz(theta: float, xyz) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = xyz
    return T


def test_a_mimic_chain_declared_out_of_order_unwinds_from_the_free_leader():
    # by hand at c = 0.2, g = 0.6: b = -3 c + 0.05 = -0.55, a = 2 b + 0.1 = -1.0,
    # f = 0.5 g + 0.2 = 0.5 (unwinding from a's end instead gives a = 0.5, b = -1.45)
    c, g = 0.2, 0.6
    b, a, f = -0.55, -1.0, 0.5
    corner = (a, b, c)
    want = {
        "l1": _rz(0.0, (a, 0, 0)),
        "l2": _rz(0.0, (a, b, 0)),
        "l3": _rz(0.0, corner),
        "l4": _rz(f, corner),
        "l5": _rz(f + g, np.add(corner, (np.cos(f), np.sin(f), 0.0))),
    }
    poses = oracle.parse(OUT_OF_ORDER).forward_kinematics({"c": c, "g": g})
    for link, T in want.items():
        np.testing.assert_allclose(poses[link], T, rtol=0, atol=1e-15, err_msg=link)
    # Pinocchio (through kinechain, which takes no chains: its message gives the direct
    # mimic) on the same robot with a mimicking c directly: a = 2 (-3 c + 0.05) + 0.1
    with pytest.raises(URDFError, match="make a mimic c with multiplier -6 and offset 0.2"):
        load(OUT_OF_ORDER)
    direct = OUT_OF_ORDER.replace(
        '<mimic joint="b" multiplier="2" offset="0.1"/>',
        '<mimic joint="c" multiplier="-6" offset="0.2"/>',
    )
    robot = load(direct)
    assert robot.joint_names == ("c", "g")  # the followers f, b, a derived
    pin_poses = robot.fk({"c": c, "g": g})
    for link in want:
        np.testing.assert_allclose(pin_poses[link].matrix, poses[link], rtol=0, atol=ORACLE_TOL)
    # the direct robot through the oracle, at random configurations, agrees with Pinocchio
    tree = oracle.parse(direct)
    for seed in range(4):
        joints = robot.random_configuration(seed=seed)
        for link, T in tree.forward_kinematics(joints).items():
            np.testing.assert_allclose(robot.fk(joints)[link].matrix, T, atol=ORACLE_TOL)
