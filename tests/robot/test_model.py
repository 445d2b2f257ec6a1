"""Robot loading and joint values: by name, continuous, mimic, floating base, errors."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from kinechain import (
    ConfigurationError,
    FrameMismatchError,
    JointLimitError,
    JointNotFoundError,
    RobotNotFoundError,
    Transform,
    URDFError,
)
from kinechain.loading import load
from kinechain.robot.registry import get_entry, registry
from kinechain.verify import oracle

#: Agreement with the oracle [m and rotation-matrix entries].
ORACLE_TOL = 1e-12

TWO_JOINTS = """<robot name="two">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 1"/><axis xyz="0 0 1"/>
    <limit lower="0.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" effort="1" velocity="1"/></joint>
</robot>"""


def test_load_from_text_and_path(tmp_path):
    robot = load(TWO_JOINTS)
    assert robot.name == "two" and robot.base_frame == "a"
    assert robot.joint_names == ("j1", "j2")
    assert robot.link_names == ("a", "b", "c")
    path = tmp_path / "two.urdf"
    path.write_text(TWO_JOINTS)
    assert load(path).joint_names == ("j1", "j2")
    assert load(str(path)).layout.limits["j1"] == (0.5, 1.5)


def test_unknown_robot_suggests_nearest_names():
    with pytest.raises(RobotNotFoundError, match='did you mean "panda"'):
        load("pandaa")
    with pytest.raises(RobotNotFoundError, match="does not exist"):
        load("/no/such/robot.urdf")


def test_neutral_inside_limits_even_when_zero_is_excluded():
    robot = load(TWO_JOINTS)
    # j1's range [0.5, 1.5] excludes 0: neutral is its midpoint; j2 includes 0
    assert dict(robot.at().joints) == {"j1": 1.0, "j2": 0.0}
    robot.fk(dict(robot.at().joints))  # and it is accepted by the limit check


def test_random_configuration_within_limits_and_seeded():
    robot = load("panda")
    a, b = robot.random_configuration(seed=3), robot.random_configuration(seed=3)
    assert a == b and a != robot.random_configuration(seed=4)
    for name, value in a.items():
        lo, hi = robot.layout.limits[name]
        assert lo <= value <= hi


def test_joint_values_by_name_or_sequence_are_the_same():
    robot = load("ur5")
    values = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6]
    by_seq = robot.fk(values)["tool0"]
    by_name = robot.fk(dict(zip(robot.joint_names, values)))["tool0"]
    assert by_seq == by_name


def test_configuration_errors_name_the_joint():
    robot = load("panda")
    with pytest.raises(JointNotFoundError, match='did you mean "panda_joint1"'):
        robot.fk({"panda_joint_1": 0.0})
    with pytest.raises(ConfigurationError, match="takes 8 joint values"):
        robot.fk([0.0] * 7)
    with pytest.raises(ConfigurationError, match='"panda_joint3" has value nan'):
        robot.fk([0, 0, math.nan, -1, 0, 1, 0, 0])
    with pytest.raises(ConfigurationError, match="inf"):
        robot.fk({"panda_joint2": math.inf})
    with pytest.raises(ConfigurationError, match="takes one number"):
        robot.fk({"panda_joint2": [1, 2]})
    with pytest.raises(ConfigurationError, match="mimic joint.*panda_finger_joint1"):
        robot.fk({"panda_finger_joint2": 0.01})
    with pytest.raises(ConfigurationError, match="fixed"):
        robot.fk({"panda_hand_joint": 0.0})
    with pytest.raises(
        JointLimitError, match=r'"panda_joint4" = 0.5 is outside its limits \[-3.0718'
    ):
        robot.fk({"panda_joint4": 0.5})
    robot.fk({"panda_joint4": 0.5}, check_limits=False)  # the explicit opt-out


def test_bad_urdf_is_a_urdf_error():
    with pytest.raises(URDFError, match='joint "j".*parent'):
        load("<robot name='x'><link name='a'/><joint name='j' type='revolute'/></robot>")


def test_every_registry_entry_loads_or_is_the_documented_exception():
    expected_failures = {"ur_ur3", "alex_psyonic_hands"}
    failures = {}
    for name in registry():
        try:
            robot = load(name)
        except URDFError as exc:
            failures[name] = str(exc)
            continue
        # hector (a quadrotor body) is a single link on a floating base
        assert robot.dof + 6 * robot.layout.floating_base >= 1 and len(robot.link_names) >= 1
    assert set(failures) == expected_failures
    assert "has no name" in failures["ur_ur3"]
    assert 'mimics joint "index_q1", which does not exist' in failures["alex_psyonic_hands"]


def test_continuous_joint_theta_and_theta_plus_two_pi_agree():
    for name in ("double_pendulum_continuous", "kinova"):
        robot = load(name)
        cont = [n for n in robot.joint_names if robot.joints[n].type == "continuous"]
        assert cont, name
        j = dict(robot.at().joints)
        j[cont[0]] = 0.7
        k = dict(j)
        k[cont[0]] = 0.7 + 2 * math.pi
        a, b = robot.fk(j), robot.fk(k)
        for link in robot.link_names:
            np.testing.assert_allclose(a[link].matrix, b[link].matrix, atol=1e-12)
        # and it really moved: 0.7 differs from 0
        assert not np.allclose(
            robot.fk(dict(robot.at().joints))[robot.link_names[-1]].matrix,
            a[robot.link_names[-1]].matrix,
        )


SPIN = """<robot name="spin"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="spin" type="continuous"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/></joint>
  <joint name="twin" type="continuous"><parent link="b"/><child link="c"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><mimic joint="spin" multiplier="2" offset="0.1"/>
  </joint>
</robot>"""


def test_a_continuous_joint_is_cos_then_sin_in_q_and_turns_by_its_angle():
    # at 0.3 rad cos and sin differ (0.955 vs 0.296): a swapped pair is pi/2 - 0.3 rad
    robot = load(SPIN)
    theta = 0.3
    q = robot.q({"spin": theta})
    slot, twin = robot.layout.joints["spin"], robot.layout.joints["twin"]
    assert q[slot.idx_q : slot.idx_q + 2].tolist() == pytest.approx(
        [math.cos(theta), math.sin(theta)], abs=1e-15
    )
    angle = 2 * theta + 0.1  # the mimic follower, a continuous joint too
    assert q[twin.idx_q : twin.idx_q + 2].tolist() == pytest.approx(
        [math.cos(angle), math.sin(angle)], abs=1e-15
    )
    # by hand: b turns by theta about z, 0.5 up; c is 1 m along b's x, turned by theta + angle
    c, s = math.cos(theta), math.sin(theta)
    want_b = [[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]]
    cc, sc = math.cos(theta + angle), math.sin(theta + angle)
    want_c = [[cc, -sc, 0, c], [sc, cc, 0, s], [0, 0, 1, 0.5], [0, 0, 0, 1]]
    poses = robot.fk({"spin": theta})
    np.testing.assert_allclose(poses["b"].matrix, want_b, rtol=0, atol=1e-15)
    np.testing.assert_allclose(poses["c"].matrix, want_c, rtol=0, atol=1e-15)
    batch = robot.fk_batch(np.array([[theta]]))
    np.testing.assert_allclose(batch[0, robot.link_names.index("c")], want_c, atol=1e-15)


def test_mimic_joint_follows_its_leader():
    robot = load("panda")
    assert robot.layout.mimic_joint_names == ("panda_finger_joint2",)
    leader, mul, off = robot.joints["panda_finger_joint2"].mimic
    assert (leader, mul, off) == ("panda_finger_joint1", 1.0, 0.0)
    poses = robot.fk({"panda_finger_joint1": 0.03})
    T_hand_left = poses["panda_hand"].inverse() @ poses["panda_leftfinger"]
    T_hand_right = poses["panda_hand"].inverse() @ poses["panda_rightfinger"]
    # panda.urdf: both fingers at z = 0.0584 in the hand, unrotated, sliding along +y and
    # (axis "0 -1 0") -y by the same value
    left, right = np.eye(4), np.eye(4)
    left[:3, 3], right[:3, 3] = [0, 0.03, 0.0584], [0, -0.03, 0.0584]
    np.testing.assert_allclose(T_hand_left.matrix, left, rtol=0, atol=1e-9)
    np.testing.assert_allclose(T_hand_right.matrix, right, rtol=0, atol=1e-9)
    used = dict(zip(robot.joint_names, robot.values({"panda_finger_joint1": 0.03}).tolist()))
    want = oracle.parse(get_entry("panda").urdf).forward_kinematics(used)  # missing: 0 there
    for link in ("panda_leftfinger", "panda_rightfinger"):
        np.testing.assert_allclose(poses[link].matrix, want[link], rtol=0, atol=ORACLE_TOL)


def test_floating_base_talos_with_a_base_pose():
    robot = load("talos")
    assert robot.layout.floating_base and robot.base_frame == "world"
    T_world_base = Transform.from_xyz_rpy(
        [1.0, -2.0, 0.9],
        [0.0, 0.0, math.pi / 2],
        to_frame="world",
        from_frame=robot.source.urdf.root,
    )
    at_origin = robot.fk()
    moved = robot.fk(base_pose=T_world_base)
    tree = oracle.parse(get_entry("talos").urdf)
    want = tree.forward_kinematics(dict(robot.at().joints), root_pose=T_world_base.matrix)
    for link in ("base_link", "arm_left_7_link", "leg_right_6_link"):
        expected = T_world_base.matrix @ at_origin[link].matrix
        np.testing.assert_allclose(moved[link].matrix, expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(moved[link].matrix, want[link], rtol=0, atol=ORACLE_TOL)
    # transform with a base pose (the validated path): T_target_source from the oracle's poses
    for target, source in [("arm_left_7_link", "leg_right_6_link"), ("base_link", "world")]:
        T = robot.transform(target, source, base_pose=T_world_base)
        T_w = {**want, "world": np.eye(4)}  # the oracle's poses are T_world_link
        expected = np.linalg.inv(T_w[target]) @ T_w[source]
        np.testing.assert_allclose(T.matrix, expected, rtol=0, atol=ORACLE_TOL)
    with pytest.raises(FrameMismatchError, match="must be T_world_base_link, got T_odom_odom"):
        robot.fk(base_pose=Transform.identity("odom"))
    with pytest.raises(ConfigurationError, match="fixed base"):
        load("panda").fk(base_pose=np.eye(4))


# ------------------------------------------------ hostile joint values and load paths
NOT_REAL = [
    pytest.param(0.5 + 0j, "complex", id="complex"),
    pytest.param(np.complex128(0.5), "complex", id="np-complex"),
    pytest.param(True, "bool", id="True"),
    pytest.param(False, "bool", id="False"),
    pytest.param(np.bool_(True), "bool", id="np-bool"),
    pytest.param("0.5", "string", id="str"),
    pytest.param(b"0.5", "string", id="bytes"),
    pytest.param(None, "NoneType", id="None"),
    pytest.param(np.array([0.5]), "shape", id="array"),
    pytest.param(np.array(0.5 + 0j), "dtype complex", id="0d-complex"),
]


@pytest.mark.parametrize("value, why", NOT_REAL)
def test_non_real_joint_values_are_refused_by_name(value, why):
    robot = load("panda")
    with pytest.raises(ConfigurationError, match=f'joint "panda_joint4" takes one number.*{why}'):
        robot.fk({"panda_joint4": value})
    seq = [0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0]
    seq[3] = value
    with pytest.raises(ConfigurationError, match=f'must be numbers.*"panda_joint4".*{why}'):
        robot.transform("panda_hand", "panda_link0", seq)


@pytest.mark.parametrize(
    "dtype, why", [(bool, "bool"), (complex, "complex"), (str, "string"), ("U3", "string")]
)
def test_joint_arrays_of_non_real_dtype_are_refused(dtype, why):
    robot = load("panda")
    q = np.zeros(8, dtype=dtype)
    with pytest.raises(ConfigurationError, match=f'"panda_joint1" takes one number.*{why}'):
        robot.transform("panda_hand", "panda_link0", q)
    obj = np.array([0.0, 0.0, 0.0, -1.0, 0.0, 1.0, "0.5", 0.0], dtype=object)
    with pytest.raises(ConfigurationError, match='"panda_joint7".*string'):
        robot.fk(obj)


def test_real_joint_values_of_every_numeric_type_give_the_float_pose():
    robot = load("panda")
    floats = [0.25, -0.5, 0.0, -1.0, 0.0, 1.0, 0.5, 0.01]
    want = robot.fk(floats).matrices
    as_types = [
        np.array(floats, dtype=object),
        tuple(floats),
        [np.float64(x) for x in floats],
        dict(zip(robot.joint_names, [np.float32(x) for x in floats])),
    ]
    for joints in as_types:
        got = robot.fk(joints).matrices
        # float32 rounds the values themselves: compare with the rounded floats' pose
        ref = (
            want
            if not isinstance(joints, dict)
            else robot.fk([float(np.float32(x)) for x in floats]).matrices
        )
        assert np.array_equal(got, ref)
    ints = [0, 0, 0, -1, 0, 1, 0, 0]
    assert np.array_equal(robot.fk(ints).matrices, robot.fk(np.array(ints, float)).matrices)
    assert np.array_equal(
        robot.fk(np.array(ints)).matrices, robot.fk(np.array(ints, float)).matrices
    )


def test_load_says_a_directory_is_a_directory(tmp_path):
    with pytest.raises(RobotNotFoundError, match=f'"{tmp_path}" is a directory, not a URDF file'):
        load(tmp_path)
    with pytest.raises(RobotNotFoundError, match="is a directory"):
        load(str(tmp_path) + "/")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_load_refuses_a_fifo_without_opening_it(tmp_path):
    fifo = tmp_path / "robot.urdf"
    os.mkfifo(fifo)  # opening it for reading would block: nobody writes to it
    with pytest.raises(RobotNotFoundError, match=r'"[^"]*robot.urdf" is a FIFO \(named pipe\)'):
        load(fifo)


def test_values_never_hands_back_the_callers_array(panda):
    """The validated vector is a copy: writing to it (or to the input) changes nothing else."""
    q = np.array([0.1, 0.2, 0.3, -1.0, 0.5, 1.0, 0.7, 0.02])
    for joints in (q, q[None][0]):
        v = panda.values(joints)
        assert not np.shares_memory(v, q)
        v[0] = 99.0
        assert q[0] == 0.1
    q.flags.writeable = False
    assert panda.values(q).flags.writeable  # the copy is the caller's to use
