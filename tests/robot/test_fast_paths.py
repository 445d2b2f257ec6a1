"""The single-query fast paths (issue 19): same q, same poses, same refusals as the full path.

The fast paths (a float64 array of every joint, a dict of every joint by name; ``q`` gathered
from the values where that is what the affine map does; one placement update where a frame
is the base) are checked against computations that do not use them: the affine map
``q = A v + b`` written out here, and Pinocchio's own ``framesForwardKinematics``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from kinechain import load
from kinechain.errors import ConfigurationError, JointLimitError


def _affine_q(robot, v):
    """Pinocchio q from the layout's slots, written out (no fast path): a joint's value is
    multiplier x its leader's + offset; a continuous joint stores (cos, sin) of it."""
    q = np.array(pin.neutral(robot.layout.model), float)
    for s in robot.layout.joints.values():
        a = s.multiplier * v[s.column] + s.offset
        if s.type == "continuous":
            q[s.idx_q : s.idx_q + 2] = np.cos(a), np.sin(a)
        else:
            q[s.idx_q] = a
    return q


def _pinocchio_T(robot, target, source, q):
    """``T_target_source`` from Pinocchio's frame placements, inverted here in numpy."""
    model = robot.layout.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    ids = robot.layout.frame_ids

    def pose(frame):
        return data.oMf[ids[frame]].homogeneous

    return np.linalg.inv(pose(target)) @ pose(source)


def test_panda_q_is_the_values_gathered_finger_mimic_included(panda):
    # panda_finger_joint2 mimics panda_finger_joint1 (x 1 + 0): q has 9 rows for 8 values
    assert panda.layout.model.nq == 9 and panda.dof == 8
    gather = panda.layout.joints["panda_finger_joint2"].column
    v = panda.random_configuration(1, seed=np.random.default_rng(3))[0]
    q_array = panda.q(v)
    q_dict = panda.q(dict(zip(panda.joint_names, v.tolist())))
    np.testing.assert_array_equal(q_array, _affine_q(panda, v))
    np.testing.assert_array_equal(q_dict, q_array)
    assert q_array[8] == v[gather] == v[7]


def test_mimic_multipliers_and_offsets_take_the_affine_map():
    robot = load("parallel_gripper")  # mimics with multipliers and offsets: no gather
    v = robot.random_configuration(1, seed=np.random.default_rng(5))[0]
    for joints in (v, dict(zip(robot.joint_names, v.tolist()))):
        np.testing.assert_allclose(robot.q(joints), _affine_q(robot, v), rtol=0, atol=1e-15)


def test_fast_values_takes_only_complete_plain_inputs(panda):
    config_values = panda.values
    v = panda.random_configuration(1, seed=np.random.default_rng(4))[0]
    full = dict(zip(panda.joint_names, v.tolist()))
    got = config_values(v)  # a valid float64 array is taken as it is, and handed back copied
    np.testing.assert_array_equal(got, v)
    assert not np.shares_memory(got, v)
    np.testing.assert_array_equal(config_values(full), v)
    partial = dict(list(full.items())[:3])
    expected = panda.layout.neutral.copy()
    expected[:3] = v[:3]
    np.testing.assert_array_equal(config_values(partial), expected)


@pytest.mark.parametrize(
    "bad, error, fragment",
    [
        ({"panda_joint1": True}, ConfigurationError, "a bool"),
        ({"panda_joint1": float("nan")}, ConfigurationError, "values must be finite"),
        ({"panda_joint1": np.float32("nan")}, ConfigurationError, "values must be finite"),
        ({"panda_joint1": 3.5}, JointLimitError, '"panda_joint1" = 3.5 is outside its limits'),
        ({"panda_joint1": 1e300}, ConfigurationError, "MAX_MAGNITUDE"),
        ({"panda_finger_joint2": 0.01}, ConfigurationError, "is a mimic joint"),
    ],
)
def test_a_complete_dict_with_one_bad_value_raises_the_full_paths_error(
    panda, bad, error, fragment
):
    joints = {**dict.fromkeys(panda.joint_names, 0.0), "panda_joint4": -1.0}
    if "panda_finger_joint2" in bad:
        del joints["panda_finger_joint1"]  # still dof keys: the mimic takes its place
    joints.update(bad)
    assert len(joints) == panda.dof
    for call in (
        panda.values,
        panda.q,
        panda.fk,
        lambda j: panda.transform("panda_hand", "panda_link0", j),
    ):
        with pytest.raises(error, match=fragment):
            call(joints)


def test_a_bad_array_value_raises_the_full_paths_error(panda):
    v = panda.layout.neutral.copy()
    v[2] = np.inf
    with pytest.raises(ConfigurationError, match='"panda_joint3" has value inf'):
        panda.transform("panda_hand", "panda_link0", v)
    v[2] = 3.5
    with pytest.raises(JointLimitError, match='"panda_joint3" = 3.5'):
        panda.q(v)
    assert panda.q(v, check_limits=False)[2] == 3.5


def test_layout_frame_ids_and_identity_frames(panda, ur5):
    layout = panda.layout
    assert dict(layout.frame_ids) == dict(zip(layout.frame_names, layout.pin_frame_ids))
    assert layout.frame_ids["panda_hand"] == panda.layout.model.getFrameId("panda_hand")
    assert layout.identity_frames == {"panda_link0"}
    floating = load("panda", floating_base=True)
    assert floating.layout.identity_frames == {floating.base_frame}
    assert ur5.layout.identity_frames >= {ur5.base_frame}


@pytest.mark.parametrize(
    "target, source",
    [
        ("panda_hand", "panda_link0"),  # source is the base: one update and an inverse
        ("panda_link0", "panda_hand"),  # target is the base: one update
        ("panda_hand", "panda_link3"),  # neither
        ("panda_link0", "panda_link0"),
    ],
)
def test_transform_matches_pinocchio_frame_placements(panda, target, source):
    v = panda.random_configuration(1, seed=np.random.default_rng(11))[0]
    T = panda.transform(target, source, v)
    assert (T.to_frame, T.from_frame) == (target, source)
    expected = _pinocchio_T(panda, target, source, _affine_q(panda, v))
    np.testing.assert_allclose(T.matrix, expected, rtol=0, atol=1e-12)


def test_transform_with_a_floating_base_matches_pinocchio():
    robot = load("panda", floating_base=True)
    pose = np.eye(4)
    pose[:3, 3] = [0.5, -0.2, 0.1]
    v = robot.random_configuration(1, seed=np.random.default_rng(12))[0]
    q = robot.q(v, base_pose=pose)
    for target, source in ((robot.base_frame, "panda_hand"), ("panda_hand", robot.base_frame)):
        T = robot.transform(target, source, v, base_pose=pose)
        np.testing.assert_allclose(T.matrix, _pinocchio_T(robot, target, source, q), atol=1e-12)


@pytest.mark.parametrize(
    "target, source",
    [("panda_hand", "panda_link0"), ("panda_link0", "panda_hand"), ("panda_hand", "panda_link3")],
)
def test_state_transform_from_or_to_the_base_matches_pinocchio(panda, target, source):
    v = panda.random_configuration(1, seed=np.random.default_rng(13))[0]
    state = panda.at(v)
    T = state.transform(target, source)
    assert (T.to_frame, T.from_frame) == (target, source) and not T.matrix.flags.writeable
    expected = _pinocchio_T(panda, target, source, _affine_q(panda, v))
    np.testing.assert_allclose(T.matrix, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(T.matrix, panda.transform(target, source, v).matrix, atol=1e-15)
