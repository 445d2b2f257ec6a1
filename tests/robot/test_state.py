"""RobotState (``robot.at(joints)``): poses computed once, against the oracle's FK; lookups
between frames; the values used; immutability, pickling, sharing between threads."""

from __future__ import annotations

import pickle
import threading

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinechain import load
from kinechain.errors import FrameNotFoundError, JointLimitError, JointNotFoundError
from kinechain.robot.state import RobotState
from kinechain.transform import Transform
from kinechain.verify import oracle

#: Agreement with the oracle's forward kinematics [m, dimensionless].
ORACLE_ATOL = 1e-12


def test_poses_and_lookups_match_the_oracle(panda):
    v = panda.random_configuration(1, seed=np.random.default_rng(19))[0]
    state = panda.at(v)
    assert isinstance(state, RobotState)
    links = oracle.parse(panda.source.urdf.text).forward_kinematics(dict(zip(panda.joint_names, v)))
    for link in panda.link_names:
        T = state[link]
        assert (T.to_frame, T.from_frame, T.unit) == ("panda_link0", link, "m")
        np.testing.assert_allclose(T.matrix, links[link], atol=ORACLE_ATOL)
    for target, source in (("panda_hand", "panda_link0"), ("panda_link3", "panda_leftfinger")):
        T = state.transform(target, source)
        assert (T.to_frame, T.from_frame) == (target, source)
        expected = np.linalg.inv(links[target]) @ links[source]
        np.testing.assert_allclose(T.matrix, expected, atol=ORACLE_ATOL)
    # the sensor frame is a frame like any link, and lookups agree with robot.transform
    T_cam = state.transform("hand_camera", "panda_link2")
    assert T_cam.allclose(panda.transform("hand_camera", "panda_link2", v), 1e-12)
    np.testing.assert_array_equal(state.matrices, panda.fk(v).matrices)
    assert set(state) == set(panda.frame_names) and len(state) == len(panda.frame_names)


def test_floating_base_state():
    solo = load("solo12")
    rng = np.random.default_rng(7)
    R = Rotation.random(random_state=rng).as_matrix()
    B = Transform(R, [0.2, -0.4, 0.3], to_frame="world", from_frame="base_link")
    v = solo.random_configuration(1, seed=rng)[0]
    state = solo.at(v, base_pose=B)
    assert state.base_frame == "world"
    assert state["base_link"].allclose(B, 1e-12)
    assert state["world"].allclose(Transform.identity("world"), 0.0)
    root = oracle.parse(solo.source.urdf.text).forward_kinematics(
        dict(zip(solo.joint_names, v)), root_pose=B.matrix
    )
    np.testing.assert_allclose(state["FL_FOOT"].matrix, root["FL_FOOT"], atol=ORACLE_ATOL)


def test_values_used_are_a_frozen_copy(panda):
    v = panda.random_configuration(1, seed=np.random.default_rng(2))[0]
    state = panda.at(v)
    v[0] = 0.0  # the caller's array changes afterwards ...
    assert state.values[0] != 0.0  # ... the state does not
    assert dict(state.joints) == dict(zip(panda.joint_names, state.values.tolist()))
    assert state.joint_names == panda.joint_names
    neutral = panda.at()
    np.testing.assert_array_equal(neutral.values, panda.values(None))
    by_name = panda.at({"panda_joint4": -1.0})
    assert by_name.joints["panda_joint4"] == -1.0
    for a in (state.values, state.matrices):
        with pytest.raises(ValueError):
            a[0] = 1.0
    with pytest.raises(AttributeError, match="immutable"):
        state.base_frame = "x"  # type: ignore[misc]
    with pytest.raises(TypeError):
        state.joints["panda_joint1"] = 0.0  # type: ignore[index]


def test_errors_are_those_of_fk(panda):
    with pytest.raises(JointLimitError, match="panda_joint4"):
        panda.at({"panda_joint4": 1.0})  # limits [-3.07, -0.07]
    with pytest.raises(JointNotFoundError, match="panda_jiont1"):
        panda.at({"panda_jiont1": 0.0})
    state = panda.at()
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"'):
        state["panda_hnd"]
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"'):
        state.transform("panda_link0", "panda_hnd")
    with pytest.raises(FrameNotFoundError, match="Frames:"):
        state["gripper"]


def test_pickles_by_value(panda):
    state = panda.at(panda.random_configuration(1, seed=np.random.default_rng(4))[0])
    twin = pickle.loads(pickle.dumps(state))
    np.testing.assert_array_equal(twin.matrices, state.matrices)
    np.testing.assert_array_equal(twin.values, state.values)
    assert not twin.matrices.flags.writeable and not twin.values.flags.writeable
    assert twin.transform("panda_hand", "panda_link3") == state.transform(
        "panda_hand", "panda_link3"
    )


def test_one_state_shared_by_threads(panda):
    state = panda.at(panda.random_configuration(1, seed=np.random.default_rng(8))[0])
    pairs = [(a, b) for a in panda.frame_names for b in panda.frame_names]
    expected = [state.transform(a, b).matrix.copy() for a, b in pairs]
    wrong: list[int] = []

    def worker() -> None:
        for _ in range(20):
            for k, (a, b) in enumerate(pairs):
                if not np.array_equal(state.transform(a, b).matrix, expected[k]):
                    wrong.append(k)

    threads = [threading.Thread(target=worker) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert wrong == []


def test_kept_products_repeat_the_first_answer_and_are_bounded(panda, monkeypatch):
    from kinechain.robot import state as state_module

    monkeypatch.setattr(state_module, "PRODUCTS_KEPT", 5)
    v = panda.random_configuration(1, seed=np.random.default_rng(21))[0]
    state = panda.at(v)
    size = len(pickle.dumps(state))
    moving = [n for n in panda.frame_names if n != panda.base_frame]
    pairs = [(a, b) for a in moving[:4] for b in moving[4:8]]  # 16 pairs > 5 kept
    first = [state.transform(a, b) for a, b in pairs]
    again = [state.transform(a, b) for a, b in pairs]
    for (a, b), T1, T2 in zip(pairs, first, again):
        assert np.array_equal(T1.matrix, T2.matrix) and (T2.to_frame, T2.from_frame) == (a, b)
        expected = np.linalg.inv(state[a].matrix) @ state[b].matrix  # by hand, numpy
        np.testing.assert_allclose(T2.matrix, expected, rtol=0, atol=1e-15)
        assert not T2.matrix.flags.writeable
    assert len(pickle.dumps(state)) == size  # kept products are not part of the value
    with pytest.raises(ValueError):
        again[0].matrix[0, 3] = 1.0  # a kept product cannot be changed through a result
    assert np.array_equal(state.transform(*pairs[0]).matrix, first[0].matrix)
