"""Planar joints: a wall-climbing base whose plane's normal is x (not z), with an arm.

poses by hand (translation in the plane, rotation about the axis), the independent oracle,
Pinocchio's own planar joint (on the same robot with the plane written out as an origin
rotation), ``fk`` against ``fk_batch`` (both backends) and the one-call kernels,
Jacobians against central differences, pickling, the value forms and their
errors, and ``kinechain fk`` with the joint's coordinates.
"""

from __future__ import annotations

import json
import math
import pickle
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

import kinechain as kc
from kinechain.batch import compiled_single as single
from kinechain.cli import main
from kinechain.errors import ConfigurationError, URDFError
from kinechain.layout.planar import plane_rotation
from kinechain.verify import oracle

WALL_CRAWLER = Path(__file__).parents[1] / "urdf" / "data" / "planar" / "wall_crawler.urdf"
#: Agreement of two computations of one pose or Jacobian [m, rad, or per unit rate].
ATOL = 1e-12
#: Central-difference step [m or rad] and the agreement it allows (error ~ h^2).
FD_STEP = 1e-6
FD_ATOL = 1e-8
COORDINATES = ("wall:x", "wall:y", "wall:yaw")


@pytest.fixture
def crawler() -> kc.Robot:
    return kc.load(WALL_CRAWLER)


def _configs(robot: kc.Robot, n: int, seed: int = 3) -> np.ndarray:
    """n configurations: the planar coordinates well beyond the sampling range (x, y in
    [-3, 3] m, yaw in [-7, 7] rad), the arm within its limits."""
    rng = np.random.default_rng(seed)
    Q = robot.random_configuration(n, seed=rng)
    Q[:, :2] = rng.uniform(-3.0, 3.0, (n, 2))
    Q[:, 2] = rng.uniform(-7.0, 7.0, n)
    return Q


def _homogeneous(R: np.ndarray, t: tuple[float, float, float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def test_the_coordinates_are_the_joint_values(crawler):
    assert crawler.joint_names == (*COORDINATES, "shoulder", "slide", "wrist")
    assert [(crawler.joints[n].type, crawler.joints[n].planar) for n in COORDINATES] == [
        ("prismatic", "wall"),
        ("prismatic", "wall"),
        ("continuous", "wall"),
    ]
    assert crawler.joints["shoulder"].planar is None
    for n in COORDINATES:  # unlimited: sampled from 1 m and one turn
        assert crawler.layout.limits[n] == (-math.inf, math.inf)
    lo, hi = crawler.layout.sampling_bounds()
    np.testing.assert_array_equal(lo[:3], [-1.0, -1.0, -math.pi])
    np.testing.assert_array_equal(hi[:3], [1.0, 1.0, math.pi])
    # far outside the sampling range is no limit violation
    crawler.fk({"wall:x": 40.0, "wall:yaw": 30.0}, check_limits=True)


def test_poses_by_hand(crawler):
    # the plane's normal is x: R_n = Ry(+90 deg) (z onto x), so x runs along -z, y along +y
    lift = _homogeneous(np.eye(3), (0.0, 0.0, 0.5))  # the joint origin
    cases = {
        (0.4, 0.0, 0.0): _homogeneous(np.eye(3), (0.0, 0.0, -0.4)),
        (0.0, 0.1, 0.0): _homogeneous(np.eye(3), (0.0, 0.1, 0.0)),
        (0.0, 0.0, 0.7): _homogeneous(Rotation.from_euler("x", 0.7).as_matrix(), (0, 0, 0)),
        (0.4, 0.1, math.pi / 2): np.array(
            [[1.0, 0, 0, 0], [0, 0, -1, 0.1], [0, 1, 0, -0.4], [0, 0, 0, 1]]
        ),
    }
    for (x, y, yaw), motion in cases.items():
        got = crawler.fk({"wall:x": x, "wall:y": y, "wall:yaw": yaw})["chassis"]
        np.testing.assert_allclose(got.matrix, lift @ motion, atol=ATOL)
    # yaw turns about the normal through the moved origin: the shoulder (0.1, 0, 0.05)
    # from the chassis turns in the world's yz plane about (0, 0.1, 0.1)
    shoulder = crawler.fk({"wall:x": 0.4, "wall:y": 0.1, "wall:yaw": math.pi / 2})["upper_arm"]
    np.testing.assert_allclose(shoulder.translation, [0.1, 0.1 - 0.05, 0.1], atol=ATOL)


def test_values_by_coordinate_together_or_in_order_agree(crawler):
    x, y, yaw = 0.3, -1.2, 2.5
    one_by_one = crawler.fk({"wall:x": x, "wall:y": y, "wall:yaw": yaw, "slide": 0.1})
    together = crawler.fk({"wall": (x, y, yaw), "slide": 0.1})
    in_order = crawler.fk([x, y, yaw, 0.0, 0.1, 0.0])
    for link in crawler.link_names:
        np.testing.assert_array_equal(together[link].matrix, one_by_one[link].matrix)
        np.testing.assert_array_equal(in_order[link].matrix, one_by_one[link].matrix)
    q = crawler.q({"wall": (x, y, yaw)})  # Pinocchio's (x, y, cos yaw, sin yaw)
    np.testing.assert_array_equal(q[:4], [x, y, math.cos(yaw), math.sin(yaw)])
    full = {"wall": (x, y, yaw), "shoulder": 0.0, "slide": 0.0, "wrist": 0.0}
    assert crawler.values(full, strict=True).tolist()[:3] == [x, y, yaw]


def test_bad_planar_values_are_refused(crawler):
    with pytest.raises(ConfigurationError, match=r'planar joint "wall" takes three values'):
        crawler.fk({"wall": (0.1, 0.2)})
    with pytest.raises(ConfigurationError, match=r'joint "wall:yaw" has value nan'):
        crawler.fk({"wall": (0.1, 0.2, math.nan)})
    with pytest.raises(ConfigurationError, match="strict=True needs every joint"):
        crawler.values({"wall:x": 1.0, "shoulder": 0.0, "slide": 0.0, "wrist": 0.0}, strict=True)


def test_a_planar_joint_given_whole_and_by_a_coordinate_is_refused(crawler):
    """As the oracle refuses it: either order of the dict, never one silently winning."""
    for joints in (
        {"wall": (5.0, 2.0, 3.0), "wall:x": 1.0},
        {"wall:x": 1.0, "wall": (5.0, 2.0, 3.0)},
    ):
        with pytest.raises(ConfigurationError) as info:
            crawler.fk(joints)
        assert str(info.value) == (
            'wall_crawler: joint "wall" (planar) is given both whole and as "wall:x"; '
            "give one of them"
        )


PLANAR_SRDF = """<robot name="wall_crawler">
  <group name="all"><chain base_link="world" tip_link="tool"/></group>
  <group_state name="up" group="all">
    <joint name="wall" value="0.1 0.2 0.3"/><joint name="shoulder" value="0.5"/>
  </group_state>
  <group_state name="by_coordinate" group="all"><joint name="wall:x" value="0.4"/></group_state>
  <group_state name="two_values" group="all"><joint name="wall" value="0.1 0.2"/></group_state>
  <group_state name="both" group="all">
    <joint name="wall" value="0.1 0.2 0.3"/><joint name="wall:x" value="0.9"/>
  </group_state>
</robot>
"""


def test_an_srdf_state_sets_a_planar_joint_by_its_three_values_or_a_coordinate(crawler):
    """MoveIt writes a planar joint's state as its three values; 'up' lost them (it was
    {'shoulder': 0.5}, no warning)."""
    robot = kc.load(WALL_CRAWLER, srdf=PLANAR_SRDF)
    assert {k: dict(v) for k, v in robot.named_configurations.items()} == {
        "up": {"wall:x": 0.1, "wall:y": 0.2, "wall:yaw": 0.3, "shoulder": 0.5},
        "by_coordinate": {"wall:x": 0.4},
    }
    (note,) = [w for w in robot.warnings if "two_values" in w]
    assert note.endswith(
        'state "two_values": planar joint "wall" of wall_crawler takes three values (x [m], '
        'y [m], yaw [rad]), the SRDF gives 2 (value="0.1 0.2"), so the state is left out'
    )
    (note,) = [w for w in robot.warnings if '"both"' in w]  # was {..., "wall:x": 0.9}
    assert note.endswith(
        'state "both": planar joint "wall" of wall_crawler is given both whole and as '
        '"wall:x", so the state is left out; give one of them'
    )


def test_an_srdf_beside_a_planar_robot_is_paired_by_its_file_name(tmp_path):
    urdf = tmp_path / "wall_crawler.urdf"
    urdf.write_text(WALL_CRAWLER.read_text())
    only_planar = PLANAR_SRDF.replace('<joint name="shoulder" value="0.5"/>', "")
    (tmp_path / "wall_crawler.srdf").write_text(only_planar)
    robot = kc.load(urdf)
    assert robot.named_configurations["up"] == {"wall:x": 0.1, "wall:y": 0.2, "wall:yaw": 0.3}
    assert dict(robot.named_configurations["by_coordinate"]) == {"wall:x": 0.4}


def test_a_coordinate_name_another_joint_has_is_refused():
    text = WALL_CRAWLER.read_text().replace('name="shoulder"', 'name="wall:x"')
    with pytest.raises(URDFError, match='coordinate "wall:x" is also the name of another joint'):
        kc.load(text)


def test_the_oracle_agrees_on_poses_and_jacobians(crawler):
    report = kc.check(crawler, samples=200, seed=1, jacobians=True)
    assert report.passed, report
    assert report.max_translation_error <= ATOL and report.max_rotation_error <= ATOL
    assert report.max_jacobian_error <= ATOL


def test_the_oracle_takes_coordinates_or_the_triple():
    tree = oracle.parse(WALL_CRAWLER)
    a = tree.forward_kinematics({"wall:x": 0.3, "wall:yaw": -1.0})
    b = tree.forward_kinematics({"wall": (0.3, 0.0, -1.0)})
    np.testing.assert_array_equal(a["tool"], b["tool"])
    with pytest.raises(ConfigurationError, match="is given both whole and as"):
        tree.forward_kinematics({"wall": (0.3, 0.0, -1.0), "wall:x": 0.3})


def test_pinocchios_parser_drops_the_axis_and_kinechain_turns_the_plane(crawler):
    # Pinocchio's URDF parser builds its planar joint in the joint frame's XY plane: the
    # chassis moves along the world's x there, while the URDF plane (normal x) holds no x
    raw = pin.buildModelFromXML(WALL_CRAWLER.read_text())
    data = raw.createData()
    q = pin.neutral(raw)
    q[0] = 0.4
    pin.framesForwardKinematics(raw, data, q)
    np.testing.assert_allclose(data.oMf[raw.getFrameId("chassis")].translation, [0.4, 0, 0.5])
    np.testing.assert_allclose(
        crawler.fk({"wall:x": 0.4})["chassis"].translation, [0.0, 0.0, 0.1], atol=ATOL
    )


def test_pinocchios_planar_joint_agrees_with_the_plane_written_out(crawler):
    # the same robot for Pinocchio with the plane in the origin: the joint origin turned by
    # Ry(+90 deg) (z onto x), a link in between, and the turn undone by a fixed joint
    text = WALL_CRAWLER.read_text().replace(
        '<child link="chassis"/>\n    <origin xyz="0 0 0.5" rpy="0 0 0"/>',
        f'<child link="plane"/>\n    <origin xyz="0 0 0.5" rpy="0 {math.pi / 2!r} 0"/>',
    )
    text = text.replace(
        "</robot>",
        '<link name="plane"/><joint name="unturn" type="fixed"><parent link="plane"/>'
        f'<child link="chassis"/><origin rpy="0 {-math.pi / 2!r} 0"/></joint></robot>',
    )
    assert text.count('link="plane"') == 2
    peer = pin.buildModelFromXML(text)
    data = peer.createData()
    for v in _configs(crawler, 40):
        x, y, yaw, shoulder, slide, wrist = v.tolist()
        q = np.array([x, y, math.cos(yaw), math.sin(yaw), shoulder, slide])
        q = np.concatenate([q, [math.cos(wrist), math.sin(wrist)]])
        pin.framesForwardKinematics(peer, data, q)
        poses = crawler.fk(v, check_limits=False)
        for link in crawler.link_names:
            want = data.oMf[peer.getFrameId(link, pin.BODY)].homogeneous
            np.testing.assert_allclose(poses[link].matrix, want, atol=ATOL)


def test_the_body_inertias_follow_the_turned_plane(crawler):
    # Pinocchio's centre of mass (its inertias, the lidar's merged into the chassis body,
    # re-expressed in the turned joint frame) against the URDF inertials placed by fk
    masses = {"chassis": (3.0, (0.02, -0.03, 0.04)), "lidar": (0.5, (0.01, 0, 0.02))}
    masses["upper_arm"] = (1.0, (0.0, 0.15, 0.0))
    data = crawler.layout.model.createData()
    for v in _configs(crawler, 10):
        poses = crawler.fk(v, check_limits=False)
        total = sum(m * (poses[link].matrix @ [*c, 1.0])[:3] for link, (m, c) in masses.items())
        com = pin.centerOfMass(crawler.layout.model, data, crawler.q(v, check_limits=False))
        np.testing.assert_allclose(com, total / 4.5, atol=ATOL)


def test_fk_batch_backends_and_the_compiled_engine_agree_with_the_oracle(crawler):
    Q = _configs(crawler, 64)
    tree = oracle.parse(WALL_CRAWLER)
    want = np.array(
        [
            [
                tree.forward_kinematics(dict(zip(crawler.joint_names, v)))[f]
                for f in crawler.link_names
            ]
            for v in Q.tolist()
        ]
    )
    one = np.array([crawler.fk(v).matrices for v in Q])
    np.testing.assert_allclose(one, want, atol=ATOL)
    for backend in ("numba", "numpy"):
        np.testing.assert_allclose(crawler.fk_batch(Q, backend=backend), want, atol=ATOL)
    assert single.program_for(crawler.layout) is not None  # the one-call kernels serve it
    served = np.array([crawler.fk(v).matrices for v in Q])
    np.testing.assert_allclose(served, want, atol=ATOL)
    np.testing.assert_allclose(crawler.fk_batch(Q[:3]), want[:3], atol=ATOL)


def _fd_column(robot: kc.Robot, frame: str, v: np.ndarray, k: int) -> np.ndarray:
    """Central difference of frame's twist per unit rate of value k, base frame (6,)."""
    step = np.zeros_like(v)
    step[k] = FD_STEP
    Tp = robot.fk(v + step, check_limits=False)[frame].matrix
    Tm = robot.fk(v - step, check_limits=False)[frame].matrix
    w = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec()
    return np.concatenate([(Tp[:3, 3] - Tm[:3, 3]), w]) / (2 * FD_STEP)


def test_jacobians_agree_with_central_differences(crawler):
    Q = _configs(crawler, 12, seed=5)
    Js = {}
    for frame in ("chassis", "hand", "tool"):
        batch = np.asarray(crawler.jacobian_batch(Q, frame))
        for i, v in enumerate(Q):
            J = crawler.jacobian(frame, v).matrix
            fd = np.column_stack([_fd_column(crawler, frame, v, k) for k in range(len(v))])
            np.testing.assert_allclose(J, fd, atol=FD_ATOL)
            np.testing.assert_allclose(batch[i], J, atol=ATOL)
            local = crawler.jacobian(frame, v, expressed_in=frame).matrix
            R = crawler.fk(v)[frame].rotation
            np.testing.assert_allclose(local, np.vstack((R.T @ J[:3], R.T @ J[3:])), atol=ATOL)
            Js[frame, i] = J
    for (frame, i), J in Js.items():  # Pinocchio's planar joint, its columns turned
        ref = crawler.layout.reference_jacobian(crawler.q(Q[i]), frame, crawler.base_frame)
        np.testing.assert_allclose(ref, J, atol=ATOL)
    assert crawler.jacobian("tool", Q[0]).columns == crawler.joint_names


def test_a_pickled_robot_keeps_its_planar_joint(crawler):
    copy = pickle.loads(pickle.dumps(crawler))
    assert copy.joint_names == crawler.joint_names
    assert copy.layout.planar_blocks == crawler.layout.planar_blocks == ((0, 0),)
    Q = _configs(crawler, 8)
    np.testing.assert_array_equal(copy.fk_batch(Q), crawler.fk_batch(Q))
    for v in Q:
        np.testing.assert_array_equal(
            copy.jacobian("tool", v).matrix, crawler.jacobian("tool", v).matrix
        )


def test_plane_rotation_takes_z_onto_the_normal():
    for n in ([1, 0, 0], [0, 0, 1], [0, 0, -1], [0.3, -2, 0.5], [1e-9, 0, -1], [0, 1e-12, 1]):
        R = plane_rotation(n)
        unit = np.asarray(n, float) / np.linalg.norm(n)
        np.testing.assert_allclose(R[:, 2], unit, atol=ATOL)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=ATOL)
        assert abs(np.linalg.det(R) - 1.0) <= ATOL
    np.testing.assert_allclose(
        plane_rotation([1, 0, 0]), Rotation.from_euler("y", 90, degrees=True).as_matrix(), atol=ATOL
    )
    np.testing.assert_array_equal(plane_rotation([0, 0, 2]), np.eye(3))
    np.testing.assert_array_equal(plane_rotation([0, 0, -1]), np.diag([1.0, -1.0, -1.0]))


def test_cli_fk_takes_the_coordinates(capsys):
    argv = ["fk", str(WALL_CRAWLER), "--joint", "wall:x=0.4", "--joint", "wall:y=0.1"]
    argv += ["--joint", "wall:yaw=90", "--degrees", "--frame", "chassis", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    # degrees convert the angle only: x and y stay metres
    assert [out["joints"][n] for n in COORDINATES] == [0.4, 0.1, pytest.approx(math.pi / 2)]
    want = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0.1], [0, 1, 0, 0.1], [0, 0, 0, 1]])
    np.testing.assert_allclose(out["frames"]["chassis"]["matrix"], want, atol=ATOL)


def test_cli_robots_names_the_planar_joints_links(capsys):
    assert main(["robots", str(WALL_CRAWLER), "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)["joints"]}
    for n in COORDINATES:  # each coordinate moves the planar joint's child in its parent
        assert (rows[n]["parent"], rows[n]["child"]) == ("world", "chassis")
    assert [rows[n]["unit"] for n in COORDINATES] == ["m", "m", "rad"]


def test_cli_joint_with_the_three_values_names_the_coordinates(capsys):
    assert main(["fk", str(WALL_CRAWLER), "--joint", "wall=1,2,3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(
        "argument --joint: wall: '1,2,3' is not a number; --joint takes one number (a planar "
        "joint P's three: --joint P:x=X --joint P:y=Y --joint P:yaw=YAW; every joint: "
        "--joints V1,V2,...)"
    )
