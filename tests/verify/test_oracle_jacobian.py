"""The oracle's geometric Jacobian (issue 16), checked three independent ways:

* closed forms derived by hand here (planar two-link arm, prismatic, continuous, mimic
  gripper, floating base);
* central finite differences of the oracle's own forward kinematics;
* Pinocchio's ``computeFrameJacobian`` (LOCAL_WORLD_ALIGNED and LOCAL) on Panda and a
  floating-base robot. Pinocchio is imported here, in the tests, never by the oracle.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from kinechain.errors import ConfigurationError, FrameNotFoundError, KinechainError
from kinechain.verify.oracle import OracleTree, parse

#: Agreement with closed forms and with Pinocchio [m/s or rad/s per unit rate].
ATOL = 1e-12
#: Agreement with central finite differences of the FK (step FD_STEP) [same units].
FD_ATOL = 1e-6
#: Finite-difference step [rad or m].
FD_STEP = 1e-6


def _rot_vee(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis * angle) of a rotation close to the identity, shape (3,)."""
    angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0)))
    w = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w if angle < 1e-12 else w * angle / math.sin(angle)


def finite_difference_jacobian(
    tree: OracleTree,
    frame: str,
    joints: dict[str, float],
    base_pose: np.ndarray | None = None,
) -> np.ndarray:
    """(6, n) by central differences of the oracle's FK, expressed in the base frame."""
    columns = []
    for name in tree.independent_joint_names:
        plus, minus = dict(joints), dict(joints)
        plus[name] = joints.get(name, 0.0) + FD_STEP
        minus[name] = joints.get(name, 0.0) - FD_STEP
        T_plus = tree.forward_kinematics(plus, root_pose=base_pose)[frame]
        T_minus = tree.forward_kinematics(minus, root_pose=base_pose)[frame]
        v = (T_plus[:3, 3] - T_minus[:3, 3]) / (2 * FD_STEP)
        w = _rot_vee(T_plus[:3, :3] @ T_minus[:3, :3].T) / (2 * FD_STEP)
        columns.append(np.concatenate((v, w)))
    return np.column_stack(columns) if columns else np.zeros((6, 0))


# --------------------------------------------------------------------------- by hand

PLANAR_ARM = """<robot name="planar">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.7 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="fore"/><child link="tip"/>
    <origin xyz="0.4 0 0"/></joint>
</robot>"""


def test_planar_two_link_arm_in_closed_form() -> None:
    """Links l1 = 0.7, l2 = 0.4 about z: the tip is at
    (l1 c1 + l2 c12, l1 s1 + l2 s12, 0), so
    J_v = [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12], [0, 0]], J_w = [[0, 0]]*2 +
    [[1, 1]]; in the tip frame (rotated by q1 + q2 about z) J_v = [[l1 s2, 0], [l1 c2 + l2,
    l2], [0, 0]]."""
    l1, l2, q1, q2 = 0.7, 0.4, 0.6, -1.1
    tree = parse(PLANAR_ARM)
    J = tree.jacobian("tip", {"shoulder": q1, "elbow": q2})
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    expected = np.array(
        [
            [-l1 * s1 - l2 * s12, -l2 * s12],
            [l1 * c1 + l2 * c12, l2 * c12],
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [1.0, 1.0],
        ]
    )
    np.testing.assert_allclose(J, expected, atol=ATOL)
    body = tree.jacobian("tip", {"shoulder": q1, "elbow": q2}, expressed_in="tip")
    s2, c2 = math.sin(q2), math.cos(q2)
    expected_body = np.array(
        [[l1 * s2, 0.0], [l1 * c2 + l2, l2], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [1.0, 1.0]]
    )
    np.testing.assert_allclose(body, expected_body, atol=ATOL)
    assert tree.jacobian_columns() == ("shoulder", "elbow")
    # the upper link does not move with the elbow: a zero column
    upper = tree.jacobian("upper", {"shoulder": q1, "elbow": q2})
    np.testing.assert_allclose(upper[:, 1], np.zeros(6), atol=0.0)


PRISMATIC_AND_CONTINUOUS = """<robot name="slide_spin">
  <link name="base"/><link name="carriage"/><link name="wheel"/><link name="rim"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="carriage"/>
    <origin xyz="0 0 0.3" rpy="0 0 1.5707963267948966"/><axis xyz="2 0 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/></joint>
  <joint name="spin" type="continuous"><parent link="carriage"/><child link="wheel"/>
    <origin xyz="0 0.1 0"/><axis xyz="0 1 0"/></joint>
  <joint name="rim_joint" type="fixed"><parent link="wheel"/><child link="rim"/>
    <origin xyz="0 0 0.25"/></joint>
</robot>"""


def test_prismatic_and_continuous_columns_by_hand() -> None:
    """The slide moves along base y (its x axis after a quarter yaw), the wheel spins about
    base -x (carriage y after the yaw) at (-0.1, d, 0.3); a rim point 0.25 m out on the
    wheel's z, at angle a, sits at r = Rx(-a) 0.25 z = 0.25 (0, sin a, cos a) from the hub
    (rotation about -x), so d rim / d a = 0.25 (0, cos a, -sin a) = (-x) cross r."""
    d, a = 0.35, 0.8
    tree = parse(PRISMATIC_AND_CONTINUOUS)
    J = tree.jacobian("rim", {"slide": d, "spin": a})
    expected = np.array(
        [
            [0.0, 0.0],
            [1.0, 0.25 * math.cos(a)],
            [0.0, -0.25 * math.sin(a)],
            [0.0, -1.0],
            [0.0, 0.0],
            [0.0, 0.0],
        ]
    )
    np.testing.assert_allclose(J, expected, atol=ATOL)
    # the continuous joint's column is by angle rate: at a + 2 pi, the same column
    np.testing.assert_allclose(
        tree.jacobian("rim", {"slide": d, "spin": a + 2 * math.pi}), expected, atol=1e-12
    )


GRIPPER = """<robot name="gripper">
  <link name="palm"/><link name="left"/><link name="right"/>
  <joint name="left_finger" type="prismatic"><parent link="palm"/><child link="left"/>
    <origin xyz="0 0.01 0.1"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="right_finger" type="prismatic"><parent link="palm"/><child link="right"/>
    <origin xyz="0 -0.01 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" effort="1" velocity="1"/>
    <mimic joint="left_finger" multiplier="-1" offset="0.002"/></joint>
</robot>"""


def test_mimic_gripper_folds_into_the_leader() -> None:
    """right = -left + 0.002 along palm y: d right / d left = -1, so the right finger's
    column on the leader is (0, -1, 0, 0, 0, 0); the offset moves it, not its Jacobian."""
    tree = parse(GRIPPER)
    assert tree.independent_joint_names == ("left_finger",)
    q = {"left_finger": 0.013}
    np.testing.assert_allclose(tree.jacobian("left", q), [[0], [1], [0], [0], [0], [0]])
    np.testing.assert_allclose(tree.jacobian("right", q), [[0], [-1], [0], [0], [0], [0]])
    right = tree.forward_kinematics(q)["right"][:3, 3]
    np.testing.assert_allclose(right, [0.0, -0.01 - 0.013 + 0.002, 0.1], atol=1e-15)
    np.testing.assert_allclose(
        tree.jacobian("right", q), finite_difference_jacobian(tree, "right", q), atol=FD_ATOL
    )


def test_mimic_of_a_revolute_leader_with_a_multiplier_and_offset() -> None:
    """Two coaxial revolute joints, the second mimicking the first by 2 q + 0.3: a point
    0.5 m out on x turns by 3 q + 0.3 about z, so its column is 3 (-0.5 sin, 0.5 cos, 0,
    0, 0, 1) evaluated at 3 q + 0.3."""
    text = """<robot name="geared"><link name="a"/><link name="b"/><link name="c"/>
      <link name="tip"/>
      <joint name="drive" type="continuous"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/></joint>
      <joint name="gear" type="continuous"><parent link="b"/><child link="c"/>
        <axis xyz="0 0 1"/><mimic joint="drive" multiplier="2" offset="0.3"/></joint>
      <joint name="t" type="fixed"><parent link="c"/><child link="tip"/>
        <origin xyz="0.5 0 0"/></joint></robot>"""
    tree = parse(text)
    q = 0.4
    angle = 3 * q + 0.3
    expected = 3 * np.array([[-0.5 * math.sin(angle)], [0.5 * math.cos(angle)], [0], [0], [0], [1]])
    np.testing.assert_allclose(tree.jacobian("tip", {"drive": q}), expected, atol=ATOL)


FLOATING_ARM = PLANAR_ARM.replace('<robot name="planar">', '<robot name="floater">')


def test_floating_base_columns_by_hand() -> None:
    """Base at p_b with rotation R_b (yaw 0.5 about z, then lifted 1 m): the base twist
    (v_b, w_b) in the base frame moves the tip at p by R_b v_b + (R_b w_b) x (p - p_b), so
    the linear base columns are [R_b; 0] and the angular ones [-[p - p_b]x R_b; R_b]."""
    yaw = 0.5
    R_b = np.array(
        [[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0, 0, 1]]
    )
    base_pose = np.eye(4)
    base_pose[:3, :3], base_pose[:3, 3] = R_b, (0.2, -0.1, 1.0)
    tree = parse(FLOATING_ARM)
    q = {"shoulder": 0.3, "elbow": 0.9}
    J = tree.jacobian("tip", q, base_pose=base_pose, include_base=True)
    assert J.shape == (6, 8)
    assert tree.jacobian_columns(include_base=True)[:6] == (
        "base:vx", "base:vy", "base:vz", "base:wx", "base:wy", "base:wz",
    )  # fmt: skip
    r = tree.forward_kinematics(q, root_pose=base_pose)["tip"][:3, 3] - base_pose[:3, 3]
    skew_r = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    np.testing.assert_allclose(J[:3, :3], R_b, atol=ATOL)
    np.testing.assert_allclose(J[3:, :3], np.zeros((3, 3)), atol=ATOL)
    np.testing.assert_allclose(J[:3, 3:6], -skew_r @ R_b, atol=ATOL)
    np.testing.assert_allclose(J[3:, 3:6], R_b, atol=ATOL)
    # the joint columns are the fixed-base ones, rotated into the world
    fixed = tree.jacobian("tip", q)
    np.testing.assert_allclose(J[:3, 6:], R_b @ fixed[:3], atol=ATOL)
    np.testing.assert_allclose(J[3:, 6:], R_b @ fixed[3:], atol=ATOL)
    # base columns by finite differences of the base pose: T_base exp(h e_k), central
    for k in range(6):
        twist = np.zeros(6)
        twist[k] = FD_STEP
        moved = []
        for sign in (1.0, -1.0):
            step = np.eye(4)
            w = sign * twist[3:]
            theta = float(np.linalg.norm(w))
            K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
            step[:3, :3] = np.eye(3) + K if theta == 0 else np.eye(3) + K + K @ K / 2
            step[:3, 3] = sign * twist[:3]
            moved.append(tree.forward_kinematics(q, root_pose=base_pose @ step)["tip"])
        v = (moved[0][:3, 3] - moved[1][:3, 3]) / (2 * FD_STEP)
        w = _rot_vee(moved[0][:3, :3] @ moved[1][:3, :3].T) / (2 * FD_STEP)
        np.testing.assert_allclose(J[:, k], np.concatenate((v, w)), atol=FD_ATOL)


def test_planar_joint_columns_match_finite_differences() -> None:
    text = """<robot name="p"><link name="a"/><link name="b"/><link name="tip"/>
      <joint name="plane" type="planar"><parent link="a"/><child link="b"/>
        <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/><axis xyz="0 1 1"/></joint>
      <joint name="t" type="fixed"><parent link="b"/><child link="tip"/>
        <origin xyz="0.5 0.1 0"/></joint></robot>"""
    tree = parse(text)
    assert tree.jacobian_columns() == ("plane:x", "plane:y", "plane:yaw")
    value = np.array([0.2, -0.4, 0.7])
    J = tree.jacobian("tip", {"plane": value})
    columns = []
    for k in range(3):
        step = np.zeros(3)
        step[k] = FD_STEP
        T_plus = tree.forward_kinematics({"plane": value + step})["tip"]
        T_minus = tree.forward_kinematics({"plane": value - step})["tip"]
        v = (T_plus[:3, 3] - T_minus[:3, 3]) / (2 * FD_STEP)
        w = _rot_vee(T_plus[:3, :3] @ T_minus[:3, :3].T) / (2 * FD_STEP)
        columns.append(np.concatenate((v, w)))
    np.testing.assert_allclose(J, np.column_stack(columns), atol=FD_ATOL)


def test_unknown_frames_and_values_are_refused() -> None:
    tree = parse(PLANAR_ARM)
    with pytest.raises(FrameNotFoundError, match='jacobian frame: .*"tipp".*did you mean "tip"'):
        tree.jacobian("tipp")
    with pytest.raises(FrameNotFoundError, match="jacobian expressed_in: "):
        tree.jacobian("tip", expressed_in="world")
    with pytest.raises(ConfigurationError):
        tree.jacobian("tip", {"shoulder": math.nan})


# --------------------------------------------------------------------------- finite differences


def registry_urdf(robot: str) -> pathlib.Path:
    """The URDF file of a registry robot (skips the test where it is not installed)."""
    from kinechain.robot.registry import get_entry  # the registry, for its file path only

    try:
        path = pathlib.Path(get_entry(robot).urdf)
    except KinechainError as exc:
        pytest.skip(f"{robot} is not in the registry: {exc}")
    if not path.is_file():
        pytest.skip(f"{robot}: {path} is not installed")
    return path


@pytest.mark.parametrize("robot", ["panda", "ur5", "talos_arm"])
def test_registry_jacobians_match_central_differences(robot: str) -> None:
    tree = parse(registry_urdf(robot))
    rng = np.random.default_rng(16)
    frame = tree.links[-1]
    for _ in range(3):
        q = {n: float(rng.uniform(-1.5, 1.5)) for n in tree.independent_joint_names}
        J = tree.jacobian(frame, q)
        np.testing.assert_allclose(J, finite_difference_jacobian(tree, frame, q), atol=FD_ATOL)


# --------------------------------------------------------------------------- Pinocchio


class PinocchioPeer:
    """Pinocchio's frame Jacobians of one URDF, columns re-ordered to the oracle's and mimic
    followers folded into their leaders (Pinocchio models them as independent joints)."""

    def __init__(self, pin: object, text: str, tree: OracleTree, floating: bool) -> None:
        self.pin, self.tree, self.floating = pin, tree, floating
        root = (pin.JointModelFreeFlyer(),) if floating else ()  # type: ignore[attr-defined]
        self.model = pin.buildModelFromXML(text, *root)  # type: ignore[attr-defined]
        self.data = self.model.createData()
        self.mimics = {j.name: j.mimic for j in tree.joints if j.mimic is not None}
        assert all(m.leader not in self.mimics for m in self.mimics.values())  # no chains

    def configuration(self, q: dict[str, float], base_pose: np.ndarray | None) -> np.ndarray:
        pin, model = self.pin, self.model
        values = dict(q)
        for name, m in self.mimics.items():
            values[name] = m.multiplier * q[m.leader] + m.offset
        config = pin.neutral(model)  # type: ignore[attr-defined]
        if base_pose is not None:
            placement = pin.SE3(base_pose[:3, :3], base_pose[:3, 3])  # type: ignore[attr-defined]
            config[:7] = pin.SE3ToXYZQUAT(placement)  # type: ignore[attr-defined]
        for name, value in values.items():
            joint = model.joints[model.getJointId(name)]
            if joint.nq == 2:  # continuous: (cos, sin)
                config[joint.idx_q : joint.idx_q + 2] = (math.cos(value), math.sin(value))
            else:
                config[joint.idx_q] = value
        return config

    def jacobian(self, config: np.ndarray, frame: str, reference: object) -> np.ndarray:
        model = self.model
        J_pin = self.pin.computeFrameJacobian(  # type: ignore[attr-defined]
            model, self.data, config, model.getFrameId(frame, self.pin.BODY), reference
        ).reshape(6, model.nv)  # (6, 1) comes back as (6,)
        columns = [J_pin[:, :6]] if self.floating else []
        for name in self.tree.independent_joint_names:
            column = J_pin[:, model.joints[model.getJointId(name)].idx_v].copy()
            for follower, m in self.mimics.items():
                if m.leader == name:
                    column += (
                        m.multiplier * J_pin[:, model.joints[model.getJointId(follower)].idx_v]
                    )
            columns.append(column[:, None])
        return np.hstack(columns)


@pytest.mark.parametrize(
    ("robot", "floating"),
    [("panda", False), ("double_pendulum_continuous", False), ("solo12", True), ("anymal", True)],
)
def test_jacobians_agree_with_pinocchio(robot: str, floating: bool) -> None:
    pin = pytest.importorskip("pinocchio")
    path = registry_urdf(robot)
    tree = parse(path)
    peer = PinocchioPeer(pin, open(path, encoding="utf-8").read(), tree, floating)
    assert bool(peer.mimics) == (robot == "panda")  # panda_finger_joint2 mimics joint1
    rng = np.random.default_rng(1616)
    worst = {"LOCAL_WORLD_ALIGNED": 0.0, "LOCAL": 0.0}
    for _ in range(5):
        q = {n: float(rng.uniform(-1.2, 1.2)) for n in tree.independent_joint_names}
        base_pose = None
        if floating:
            xyz_quat = np.concatenate((rng.normal(size=3), rng.normal(size=4)))
            xyz_quat[3:] /= np.linalg.norm(xyz_quat[3:])
            base_pose = np.asarray(pin.XYZQUATToSE3(xyz_quat).homogeneous)
        config = peer.configuration(q, base_pose)
        kw = {"base_pose": base_pose, "include_base": floating}
        for frame in tree.links:
            for reference, expressed_in in (("LOCAL_WORLD_ALIGNED", None), ("LOCAL", frame)):
                J_pin = peer.jacobian(config, frame, getattr(pin, reference))
                J = tree.jacobian(frame, q, expressed_in=expressed_in, **kw)
                assert J.shape == J_pin.shape
                worst[reference] = max(worst[reference], float(np.abs(J - J_pin).max()))
    print(f"{robot}: largest |J_oracle - J_pinocchio| {worst}")
    assert max(worst.values()) < ATOL, worst


def test_the_pinocchio_comparison_catches_wrong_frames_and_dropped_mimics() -> None:
    """Negative controls: the comparison above would see a Jacobian in the wrong frame, a
    mimic multiplier dropped, and a sign flipped in one column."""
    pin = pytest.importorskip("pinocchio")
    path = registry_urdf("panda")
    tree = parse(path)
    peer = PinocchioPeer(pin, path.read_text(encoding="utf-8"), tree, floating=False)
    q = {n: 0.3 + 0.1 * k for k, n in enumerate(tree.independent_joint_names)}
    config = peer.configuration(q, None)
    frame = "panda_rightfinger"  # moved by panda_finger_joint2, which mimics joint1
    world = peer.jacobian(config, frame, pin.LOCAL_WORLD_ALIGNED)
    local = peer.jacobian(config, frame, pin.LOCAL)
    J = tree.jacobian(frame, q)
    assert np.abs(J - world).max() < ATOL
    assert np.abs(tree.jacobian(frame, q, expressed_in=frame) - world).max() > 0.1
    assert np.abs(J - local).max() > 0.1
    peer.mimics = {}  # fold nothing: the follower's column is lost
    assert np.abs(J - peer.jacobian(config, frame, pin.LOCAL_WORLD_ALIGNED)).max() > 0.5
    flipped = J.copy()
    flipped[:, 2] *= -1.0
    assert np.abs(flipped - world).max() > 0.1


def test_jacobians_of_every_link_at_once_equal_one_by_one() -> None:
    """``OracleTree.jacobians`` composes the FK once; each matrix is exactly the one
    :meth:`OracleTree.jacobian` gives for that link (base frame, and body with body=True)."""
    tree = parse(registry_urdf("solo12"))
    q = {n: 0.1 * k - 0.4 for k, n in enumerate(tree.independent_joint_names)}
    base = np.eye(4)
    base[:3, 3] = (0.2, -0.1, 0.4)
    kw = {"base_pose": base, "include_base": True}
    world = tree.jacobians(q, **kw)
    body = tree.jacobians(q, body=True, **kw)
    assert list(world) == list(tree.links) == list(body)
    for link in tree.links:
        assert np.array_equal(world[link], tree.jacobian(link, q, **kw))
        assert np.array_equal(body[link], tree.jacobian(link, q, expressed_in=link, **kw))
    assert list(tree.jacobians(q, frames=["FL_FOOT"], **kw)) == ["FL_FOOT"]
    with pytest.raises(FrameNotFoundError, match='jacobian frame: .*"FL_FOOTT"'):
        tree.jacobians(q, frames=["FL_FOOTT"])
