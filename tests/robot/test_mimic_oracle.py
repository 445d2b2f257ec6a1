"""Mimic joints with nonzero multipliers and offsets (robots/parallel_gripper.urdf) against
the independent oracle: fk and transform, rotation and translation, random configurations;
a negative control shows the oracle sees a wrong offset."""

from __future__ import annotations

import re

import numpy as np
import pytest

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
    kinds = {gripper.model.joints[s.pin_id].shortname() for s in gripper.layout.joints.values()}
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


def test_batch_fk_matches_the_oracle_too(gripper, tree):
    Q = gripper.random_values(np.random.default_rng(7), 16)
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
