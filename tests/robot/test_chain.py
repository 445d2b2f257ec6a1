"""Forward kinematics and lookups: hand-computed arms, group identities over random
configurations, copies at the boundary, unknown frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinechain import FrameNotFoundError, Transform
from kinechain.loading import load
from kinechain.verify import oracle

PANDA = load("panda")
UR5 = load("ur5_camera")


def test_worked_example_arm_by_name():
    robot = load("worked_example_arm")
    poses = robot.fk({"wrist_joint": 0.0})
    # T_base_wrist = translate (0, 0, 1); T_wrist_camera = translate (0.5, 0, 0.25)
    np.testing.assert_allclose(poses["wrist"].translation, [0, 0, 1.0], atol=1e-15)
    np.testing.assert_allclose(poses["camera"].translation, [0.5, 0, 1.25], atol=1e-15)
    np.testing.assert_allclose(poses["camera"].rotation, np.eye(3), atol=1e-15)
    assert (poses["camera"].to_frame, poses["camera"].from_frame) == ("base", "camera")
    p_base = poses["camera"] @ np.array([0.30, 0.10, 0.20])
    np.testing.assert_allclose(p_base, [0.80, 0.10, 1.45], atol=1e-15)
    # rotating the wrist by 90 deg about z swings the camera offset (0.5, 0) onto (0, 0.5)
    turned = robot.fk({"wrist_joint": math.pi / 2})["camera"]
    np.testing.assert_allclose(turned.translation, [0.0, 0.5, 1.25], atol=1e-15)


def test_three_link_arm_by_name():
    robot = load("three_link_arm")
    c = math.sqrt(0.5)
    at_zero = robot.fk()["gripper"]
    np.testing.assert_allclose(at_zero.translation, [0.4 + 0.3 * c, 0.3 * c, 1.0], atol=1e-15)
    # shoulder at 90 deg: the whole arm turns, (x, y) -> (-y, x)
    turned = robot.fk({"shoulder_joint": math.pi / 2})["gripper"]
    np.testing.assert_allclose(turned.translation, [-0.3 * c, 0.4 + 0.3 * c, 1.0], atol=1e-15)
    # elbow at -45 deg cancels the fixed 45 deg: gripper straight ahead at x = 0.7
    straight = robot.fk({"elbow_joint": -math.pi / 4})["gripper"]
    np.testing.assert_allclose(straight.translation, [0.7, 0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(straight.rotation, np.eye(3), atol=1e-15)


def test_fk_returns_every_frame_as_labelled_copies():
    poses = PANDA.fk()
    assert set(poses) == set(PANDA.frame_names)
    assert "hand_camera" in poses  # the declared sensor is a frame like any link
    T = poses["panda_hand"]
    assert (T.to_frame, T.from_frame, T.unit) == ("panda_link0", "panda_hand", "m")
    before = T.matrix.copy()
    PANDA.fk(PANDA.random_configuration(seed=1))  # Pinocchio's data changes underneath ...
    np.testing.assert_array_equal(T.matrix, before)  # ... our pose does not
    with pytest.raises(ValueError):
        poses.matrices[0, 0, 0] = 1.0
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"'):
        poses["panda_hnd"]
    assert poses.get("panda_hnd") is None


def test_lookup_unknown_frame_lists_frames():
    with pytest.raises(FrameNotFoundError, match=r"Frames: \[.*panda_link0"):
        PANDA.transform("panda_link0", "gripper")


def test_transform_and_fk_match_the_oracle():
    """Both Pinocchio paths (frame placements for ``transform``, every frame for ``fk``)
    against the independent oracle's 4x4 products, at a random configuration."""
    j = PANDA.random_configuration(seed=5)
    tree = oracle.parse(PANDA.source.urdf.text)
    expected = tree.forward_kinematics(j)  # {link: T_link0_link}, the mimic finger derived
    poses = PANDA.fk(j)
    for link in PANDA.link_names:
        np.testing.assert_allclose(poses[link].matrix, expected[link], atol=1e-12)
    T = PANDA.transform("panda_link3", "panda_hand", j)
    by_hand = np.linalg.inv(expected["panda_link3"]) @ expected["panda_hand"]
    np.testing.assert_allclose(T.matrix, by_hand, atol=1e-12)
    assert (T.to_frame, T.from_frame) == ("panda_link3", "panda_hand")
    assert PANDA.transform("panda_link0", "panda_hand", j).allclose(poses["panda_hand"], 1e-12)


frames = st.sampled_from(UR5.frame_names)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), frames, frames, frames)
def test_lookup_group_identities(seed, a, b, c):
    j = UR5.random_configuration(seed=seed)
    T_ab, T_bc, T_ac = (UR5.transform(x, y, j) for x, y in ((a, b), (b, c), (a, c)))
    assert (T_ab @ T_bc).allclose(T_ac, 1e-9)
    assert T_ab.inverse().allclose(UR5.transform(b, a, j), 1e-9)
    assert UR5.transform(a, a, j).allclose(Transform.identity(a), 1e-12)
