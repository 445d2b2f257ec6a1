"""kinechain.logs on real MCAP files written with mcap-ros2-support's writer.

The logs hold a UR5 with a wrist camera on a base driving at 0.3 m/s along odom x while
turning at 0.5 rad/s, joints moving at constant rates (so the buffer's linear
interpolation and SLERP are exact), and detections, one stamped 65 ms before the latest
state: the source document's stale-lookup case. Expected points are computed here from
the closed-form trajectory with ``robot.transform`` at the exact joint values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mcap_ros2.writer")
pytest.importorskip("pyarrow")

import kinechain as kc  # noqa: E402
from kinechain.cli import main  # noqa: E402
from kinechain.logs import LogTopics, read_joint_states, resolve_log  # noqa: E402

SEP = "=" * 80 + "\n"
TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
XYZ = "float64 x\nfloat64 y\nfloat64 z\n"
QUAT = "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"


def _msgdef(main_text: str, *deps: str) -> str:
    """A ROS 2 concatenated .msg definition, as rosbag2 stores it in MCAP schemas."""
    return main_text + "".join(SEP + d for d in deps)


JOINT_STATE = _msgdef(
    "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
    "float64[] effort\n",
    HEADER,
    TIME,
)
POINT_STAMPED = _msgdef(
    "std_msgs/Header header\nPoint point\n", HEADER, TIME, "MSG: geometry_msgs/Point\n" + XYZ
)
TF_MESSAGE = _msgdef(
    "geometry_msgs/TransformStamped[] transforms\n",
    "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\n"
    "Transform transform\n",
    HEADER,
    TIME,
    "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n",
    QUAT,
    "MSG: geometry_msgs/Vector3\n" + XYZ,
)
ODOMETRY = _msgdef(
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
    "geometry_msgs/TwistWithCovariance twist\n",
    HEADER,
    TIME,
    "MSG: geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n",
    "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n",
    "MSG: geometry_msgs/Point\n" + XYZ,
    QUAT,
    "MSG: geometry_msgs/TwistWithCovariance\nTwist twist\nfloat64[36] covariance\n",
    "MSG: geometry_msgs/Twist\nVector3 linear\nVector3 angular\n",
    "MSG: geometry_msgs/Vector3\n" + XYZ,
)

T0 = 1_700_000_000  # a Unix-time epoch [s], as real logs have
RATE_HZ = 100
N_STATES = 101  # 0 .. 1.0 s
SPEED = 0.3  # base speed along odom x [m/s]
YAW_RATE = 0.5  # [rad/s]
Q0 = np.array([0.1, -1.2, 1.4, -0.6, 1.1, 0.2])
W = np.array([0.4, 0.2, -0.3, 0.25, -0.2, 0.5])  # joint rates [rad/s]
# detection offsets [s] from T0: one at the latest state - 65 ms, one before the log,
# one after it, one in another frame
DETECTIONS = [(0.935, (0.1, -0.05, 0.8), "wrist_camera"), (0.5, (0.0, 0.0, 0.5), "wrist_camera")]
OUTSIDE = [(-0.2, (0.0, 0.0, 1.0), "wrist_camera"), (1.3, (0.0, 0.0, 1.0), "wrist_camera")]
OTHER = [(0.4, (0.0, 0.0, 1.0), "camera_link")]


def _stamp(t: float) -> dict:
    ns = round(t * 1e9)
    return {"sec": T0 + ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(t: float, frame: str) -> dict:
    return {"stamp": _stamp(t), "frame_id": frame}


def _base_xyz_quat(t: float) -> tuple[list[float], list[float]]:
    yaw = YAW_RATE * t
    return [SPEED * t, 0.0, 0.0], [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]


def _write_log(
    path, base: str = "odom", extra_names: bool = True, zero_quat_at: int | None = None
) -> None:
    from mcap_ros2.writer import Writer

    robot = kc.load("ur5_camera")
    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        ps = w.register_msgdef("geometry_msgs/msg/PointStamped", POINT_STAMPED)
        tf = w.register_msgdef("tf2_msgs/msg/TFMessage", TF_MESSAGE)
        od = w.register_msgdef("nav_msgs/msg/Odometry", ODOMETRY)
        for k in range(N_STATES):
            t = k / RATE_HZ
            log_ns = (T0 * 10**9) + round(t * 1e9)
            q = Q0 + W * t
            names = list(robot.joint_names) + (["finger_joint"] if extra_names else [])
            msg = {"header": _header(t, ""), "name": names, "position": [*q.tolist(), 0.0][: len(names)],
                   "velocity": [], "effort": []}  # fmt: skip
            w.write_message("/joint_states", js, msg, log_time=log_ns, publish_time=log_ns)
            xyz, quat = _base_xyz_quat(t)
            if k == zero_quat_at:
                quat = [0.0, 0.0, 0.0, 0.0]  # a broken odometry message: no rotation
            pose = {"position": dict(zip("xyz", xyz)), "orientation": dict(zip("xyzw", quat))}
            if base == "odom":
                odom = {"header": _header(t, "odom"), "child_frame_id": "world",
                        "pose": {"pose": pose, "covariance": [0.0] * 36},
                        "twist": {"twist": {"linear": {"x": SPEED, "y": 0.0, "z": 0.0},
                                            "angular": {"x": 0.0, "y": 0.0, "z": YAW_RATE}},
                                  "covariance": [0.0] * 36}}  # fmt: skip
                w.write_message("/odom", od, odom, log_time=log_ns, publish_time=log_ns)
            else:
                tr = {"header": _header(t, "odom"), "child_frame_id": "world",
                      "transform": {"translation": dict(zip("xyz", xyz)),
                                    "rotation": dict(zip("xyzw", quat))}}  # fmt: skip
                w.write_message(
                    "/tf", tf, {"transforms": [tr]}, log_time=log_ns, publish_time=log_ns
                )
        for i, (t, p, frame) in enumerate(DETECTIONS + OUTSIDE + OTHER):
            log_ns = (T0 + 2) * 10**9 + i  # logged after the states, in list order
            msg = {"header": _header(t, frame), "point": dict(zip("xyz", p))}
            w.write_message("/detections", ps, msg, log_time=log_ns, publish_time=log_ns)
        w.finish()


def _expected(robot, t: float, p, target: str) -> np.ndarray:
    """The point in ``target`` from the closed-form state at offset ``t``."""
    q = Q0 + W * t
    T_bs = np.asarray(robot.transform(robot.base_frame, "wrist_camera", q).matrix)
    x = T_bs[:3, :3] @ np.asarray(p) + T_bs[:3, 3]
    if target == robot.base_frame:
        return x
    xyz, quat = _base_xyz_quat(t)
    B = kc.Transform.from_xyz_quat(xyz, quat, to_frame="odom", from_frame="world").matrix
    return B[:3, :3] @ x + B[:3, 3]


@pytest.fixture(scope="module")
def robot():
    return kc.load("ur5_camera")


@pytest.fixture(scope="module")
def log_odom(tmp_path_factory):
    path = tmp_path_factory.mktemp("logs") / "run.mcap"
    _write_log(path, base="odom")
    return path


@pytest.fixture(scope="module")
def log_tf(tmp_path_factory):
    path = tmp_path_factory.mktemp("logs") / "run_tf.mcap"
    _write_log(path, base="tf")
    return path


def test_read_joint_states_fills_the_buffer_and_reports_names(robot, log_odom):
    log = read_joint_states(log_odom, robot, base_topic="/odom")
    buf = log.buffer
    assert log.messages == N_STATES and len(buf) == N_STATES and log.base_samples == N_STATES
    assert log.extra_names == ("finger_joint",) and log.missing_joints == ()
    assert buf.oldest == pytest.approx(T0, abs=1e-6)
    assert buf.latest - buf.oldest == pytest.approx(1.0, abs=1e-6)
    # a stamp between samples: the joint values and base pose of the closed-form trajectory
    st = buf.at(T0 + 0.935)
    np.testing.assert_allclose(st.values, Q0 + W * 0.935, atol=1e-6)
    xyz, quat = _base_xyz_quat(0.935)
    np.testing.assert_allclose(st.base_pose.translation, xyz, atol=1e-7)
    np.testing.assert_allclose(st.base_pose.quaternion_xyzw(), quat, atol=1e-7)


def test_missing_joints_are_reported(robot, tmp_path):
    from mcap_ros2.writer import Writer

    path = tmp_path / "partial.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        for k in range(3):
            msg = {"header": _header(k * 0.1, ""), "name": ["elbow_joint"], "position": [0.1 * k],
                   "velocity": [], "effort": []}  # fmt: skip
            w.write_message("/joint_states", js, msg, log_time=k + 1, publish_time=k + 1)
        w.finish()
    log = read_joint_states(path, robot)
    assert set(log.missing_joints) == set(robot.joint_names) - {"elbow_joint"}
    assert log.buffer.at(T0 + 0.2).joints["elbow_joint"] == pytest.approx(0.2)


@pytest.mark.parametrize("which", ["odom", "tf"])
def test_resolve_log_at_each_stamp_with_moving_base(robot, log_odom, log_tf, which):
    path, topic = (log_odom, "/odom") if which == "odom" else (log_tf, "/tf")
    res = resolve_log(
        path,
        robot,
        sensor="wrist_camera",
        detections="/detections",
        target="odom",
        topics=LogTopics(base_topic=topic),
    )
    c = res.columns
    assert len(res) == len(DETECTIONS + OUTSIDE + OTHER) and res.frame == "odom"
    for i, (t, p, _) in enumerate(DETECTIONS):
        got = np.array([c["x"][i], c["y"][i], c["z"][i]])
        np.testing.assert_allclose(got, _expected(robot, t, p, "odom"), atol=1e-6)
        assert c["trusted"][i] and c["error"][i] is None and c["round_trip_error"][i] < 1e-12
        assert c["stamp"][i] == pytest.approx(T0 + t, abs=1e-6)
    # the detection 65 ms before the latest state: 5 ms from its bracketing samples,
    # and resolving it with the latest state instead misplaces it by centimetres
    assert c["gap"][0] == pytest.approx(0.005, abs=1e-6)
    stale = _expected(robot, 1.0, DETECTIONS[0][1], "odom")
    assert np.linalg.norm(stale - [c["x"][0], c["y"][0], c["z"][0]]) > 0.015


def test_detections_outside_the_buffer_are_reported_per_message(robot, log_odom):
    res = resolve_log(
        log_odom,
        robot,
        sensor="wrist_camera",
        detections="/detections",
        topics=LogTopics(base_topic="/odom"),
    )
    c = res.columns
    k = len(DETECTIONS)
    past, future, other = k, k + 1, k + 2
    assert "lookup would require extrapolation 200.000 ms into the past" in c["error"][past]
    assert "into the future" in c["error"][future] and "300.000 ms" in c["error"][future]
    assert 'frame_id "camera_link"' in c["error"][other]
    for i in (past, future, other):
        assert math.isnan(c["x"][i]) and not c["trusted"][i]
    assert c["gap"][past] == pytest.approx(0.2, abs=1e-6)
    assert len(res.problems) == 3
    # base frame by default: the base pose does not enter
    for i, (t, p, _) in enumerate(DETECTIONS):
        got = [c["x"][i], c["y"][i], c["z"][i]]
        np.testing.assert_allclose(got, _expected(robot, t, p, "world"), atol=1e-6)


def test_cli_log_resolve_writes_parquet(robot, log_odom, tmp_path, capsys):
    import pyarrow.parquet as pq

    out = tmp_path / "det.parquet"
    rc = main(["log", "resolve", str(log_odom), "--robot", "ur5_camera", "--sensor",
               "wrist_camera", "--detections", "/detections", "--base-topic", "/odom",
               "-o", str(out)])  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0
    table = pq.read_table(out)
    assert table.column_names == [
        "index", "stamp", "frame_id", "point_x", "point_y", "point_z", "x", "y", "z",
        "round_trip_error", "gap", "trusted", "error",
    ]  # fmt: skip
    assert table.num_rows == len(DETECTIONS + OUTSIDE + OTHER)
    assert table.schema.metadata[b"kinechain.frame"] == b"world"
    assert cap.err.count("not resolved") == 3 and "rows/s" in cap.out


def test_log_rows_keep_the_message_index_frame_and_point(robot, log_odom, tmp_path, capsys):
    """The table held only the stamp and the resolved point: a row could not be joined
    back to its message. Each row now keeps the message's index on the topic, its
    header.frame_id and its point, as written (``_write_log`` writes them in list order)."""
    import pyarrow.parquet as pq

    out = tmp_path / "det.parquet"
    rc = main(["log", "resolve", str(log_odom), "--robot", "ur5_camera", "--sensor",
               "wrist_camera", "--detections", "/detections", "-o", str(out)])  # fmt: skip
    capsys.readouterr()
    assert rc == 0
    rows = pq.read_table(out).to_pylist()
    written = DETECTIONS + OUTSIDE + OTHER
    assert [r["index"] for r in rows] == list(range(len(written)))
    assert [r["frame_id"] for r in rows] == [frame for _, _, frame in written]
    assert [(r["point_x"], r["point_y"], r["point_z"]) for r in rows] == [p for _, p, _ in written]
    assert [r["stamp"] for r in rows] == [T0 + t for t, _, _ in written]  # as float64 sums
    res = resolve_log(log_odom, robot, sensor="wrist_camera", detections="/detections")
    assert res.columns["frame_id"][len(DETECTIONS + OUTSIDE)] == "camera_link"
    np.testing.assert_array_equal(res.columns["point_z"], [p[2] for _, p, _ in written])


def test_cli_log_resolve_user_errors(log_odom, tmp_path, capsys):
    rc = main(["log", "resolve", str(log_odom), "--robot", "ur5_camera", "--sensor", "wrist_cam",
               "--detections", "/detections", "-o", str(tmp_path / "x.parquet")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "SensorError" not in err[0] and "wrist_camera" in err[0]
    rc = main(["log", "resolve", str(tmp_path / "none.mcap"), "--robot", "ur5_camera", "--sensor",
               "wrist_camera", "--detections", "/d", "-o", str(tmp_path / "y.parquet")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "does not exist" in err[0]


def test_wrong_topic_types_are_refused(robot, log_odom):
    with pytest.raises(kc.ConfigurationError, match="no sensor_msgs/msg/JointState"):
        read_joint_states(log_odom, robot, topic="/odom")
    with pytest.raises(kc.ConfigurationError, match="must carry geometry_msgs/msg/PointStamped"):
        resolve_log(log_odom, robot, sensor="wrist_camera", detections="/joint_states")
    with pytest.raises(kc.ConfigurationError, match="no pose of"):
        read_joint_states(log_odom, robot, base_topic="/odom", odom_frame="map")


def test_a_broken_base_pose_is_reported_not_fatal(robot, tmp_path):
    """One odometry message with a zero quaternion: read_joint_states reports it (as it does a
    bad joint state) and still places the base from the others."""
    path = tmp_path / "broken.mcap"
    _write_log(path, base="odom", zero_quat_at=40)
    log = kc.logs.read_joint_states(path, robot, base_topic="/odom")
    lines = [d for d in log.dropped if d.startswith("base pose at ")]
    assert len(lines) == 1 and f"{T0 + 0.4:.9f} s" in lines[0] and "has no rotation" in lines[0]
    state = log.buffer.at(T0 + 0.55)
    xyz, quat = _base_xyz_quat(0.55)
    want = kc.Transform.from_xyz_quat(xyz, quat, to_frame="odom", from_frame="world")
    assert state.base_pose.allclose(want, atol=1e-6)


def test_published_mimic_joints_are_known_and_derived(tmp_path):
    """Gripper drivers publish the mimic finger too: it is neither an unknown name nor stored
    (kinechain derives it from its leader)."""
    from mcap_ros2.writer import Writer

    panda = kc.load("panda")
    path = tmp_path / "panda.mcap"
    names = [*panda.joint_names, "panda_finger_joint2"]
    values = [0.1, -0.2, 0.3, -1.5, 0.2, 1.2, 0.4, 0.02, 0.035]  # the mimic value disagrees
    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        for k in range(3):
            msg = {"header": _header(k * 0.1, ""), "name": names, "position": values,
                   "velocity": [], "effort": []}  # fmt: skip
            ns = T0 * 10**9 + k * 10**8
            w.write_message("/joint_states", js, msg, log_time=ns, publish_time=ns)
        w.finish()
    log = kc.logs.read_joint_states(path, panda)
    assert log.extra_names == () and log.missing_joints == ()
    state = log.buffer.at(T0 + 0.1)
    np.testing.assert_array_equal(state.values, values[:8])
    # the follower's pose comes from the leader (multiplier 1, offset 0), not the logged 0.035
    poses = panda.fk(dict(zip(panda.joint_names, values[:8])))
    right = poses["panda_rightfinger"].inverse() @ poses["panda_hand"]
    assert right.translation[1] == pytest.approx(0.02)


# ------------------------------------------------------------------ malformed logs
def _write_states(path, states, points=()) -> None:
    """A log of ``states``: ``(t, names, positions, nanosec or None)`` JointState messages
    on /joint_states, and ``points``: ``(t, xyz, nanosec or None)`` PointStamped in the
    wrist camera frame on /detections. ``nanosec`` overrides the header's (malformed)."""
    from mcap_ros2.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        ps = w.register_msgdef("geometry_msgs/msg/PointStamped", POINT_STAMPED)
        for i, (t, names, pos, ns) in enumerate(states):
            header = _header(t, "")
            if ns is not None:
                header["stamp"]["nanosec"] = ns
            msg = {"header": header, "name": names, "position": pos, "velocity": [], "effort": []}
            w.write_message("/joint_states", js, msg, log_time=i + 1, publish_time=i + 1)
        for i, (t, p, ns) in enumerate(points):
            header = _header(t, "wrist_camera")
            if ns is not None:
                header["stamp"]["nanosec"] = ns
            msg = {"header": header, "point": dict(zip("xyz", p))}
            log_ns = 10**6 + i
            w.write_message("/detections", ps, msg, log_time=log_ns, publish_time=log_ns)
        w.finish()


def _full(robot, q) -> tuple[list[str], list[float]]:
    return list(robot.joint_names), [float(v) for v in q]


def test_topics_are_one_value(robot, log_odom):
    """resolve_log reads its topics and frame ids from one LogTopics; anything else is refused
    naming the type, and the same topics given to read_joint_states fill the same buffer."""
    with pytest.raises(kc.ConfigurationError, match="topics must be a LogTopics, e.g. "):
        resolve_log(log_odom, robot, sensor="wrist_camera", detections="/detections",
                    topics={"base_topic": "/odom"})  # fmt: skip
    topics = LogTopics(base_topic="/odom")
    assert topics == LogTopics("/joint_states", "/odom", "odom", None)
    res = resolve_log(log_odom, robot, sensor="wrist_camera", detections="/detections",
                      topics=topics)  # fmt: skip
    log = read_joint_states(log_odom, robot, "/joint_states", base_topic="/odom")
    np.testing.assert_array_equal(res.states.buffer.stamps, log.buffer.stamps)
    assert res.states.base_samples == log.base_samples > 0


def test_a_topic_not_in_the_log_is_refused_naming_the_topics(robot, log_odom, tmp_path, capsys):
    """A typo in a topic name read as an empty topic: an empty table and exit 0. Now the
    error names the log's topics (and the closest one)."""
    with pytest.raises(kc.ConfigurationError) as exc:
        resolve_log(log_odom, robot, sensor="wrist_camera", detections="/nope")
    msg = str(exc.value)
    assert 'Topic "/nope" is not a topic of the MCAP log' in msg
    assert "/detections" in msg and "/joint_states" in msg
    assert "detections= names a geometry_msgs/msg/PointStamped topic; in this log: " in msg
    with pytest.raises(kc.ConfigurationError, match='did you mean "/joint_states"'):
        read_joint_states(log_odom, robot, topic="/joint_state")
    with pytest.raises(kc.ConfigurationError, match='Topic "/odm" is not a topic'):
        read_joint_states(log_odom, robot, base_topic="/odm")
    rc = main(["log", "resolve", str(log_odom), "--robot", "ur5_camera", "--sensor",
               "wrist_camera", "--detections", "/nope", "-o", str(tmp_path / "x.parquet")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and 'Topic "/nope" is not a topic' in err[-1]
    assert not (tmp_path / "x.parquet").exists()


def test_a_joint_named_twice_in_one_message_is_reported(robot, tmp_path):
    q = Q0.tolist()
    names, pos = _full(robot, q)
    twice = (0.1, [*names, "elbow_joint"], [*pos, q[2] + 0.5], None)  # two elbow values
    same = (0.2, [*names, "elbow_joint"], [*pos, q[2]], None)  # the same value twice: fine
    path = tmp_path / "twice.mcap"
    _write_states(path, [(0.0, names, pos, None), twice, same, (0.3, names, pos, None)])
    log = read_joint_states(path, robot)
    lines = [d for d in log.dropped if "named twice" in d]
    assert len(lines) == 1 and f"{T0 + 0.1:.9f} s" in lines[0]
    assert 'joint "elbow_joint" is named twice, with positions' in lines[0]
    assert len(log.buffer) == 3  # 0.0, 0.2, 0.3: the contradictory message is not stored


def test_a_message_naming_no_joint_is_not_stored(robot, tmp_path):
    """An empty name list stored the neutral (or carried-forward) state at its stamp."""
    names, pos = _full(robot, Q0)
    path = tmp_path / "empty.mcap"
    _write_states(path, [(0.0, names, pos, None), (0.1, [], [], None), (0.2, names, pos, None)])
    log = read_joint_states(path, robot)
    assert len(log.buffer) == 2 and log.missing_joints == ()
    assert any(f"{T0 + 0.1:.9f} s: an empty name list (no joint set); skipped" in d
               for d in log.dropped)  # fmt: skip
    np.testing.assert_allclose(log.buffer.at(T0 + 0.1).values, Q0, atol=1e-12)
    only = tmp_path / "neutral.mcap"
    _write_states(only, [(0.0, [], [], None)])
    with pytest.raises(kc.ConfigurationError, match="none of the 1 sensor_msgs/msg/JointState"):
        read_joint_states(only, robot)


def test_a_malformed_stamp_is_reported_per_message(robot, tmp_path):
    """``nanosec`` >= 1e9 was read as more than a second; now the message is skipped."""
    names, pos = _full(robot, Q0)
    path = tmp_path / "nanosec.mcap"
    states = [(0.0, names, pos, None), (0.1, names, pos, 1_500_000_000), (0.2, names, pos, None)]
    _write_states(path, states, [(0.1, (0.0, 0.0, 0.5), None), (0.1, (0.0, 0.0, 0.5), 10**9)])
    log = read_joint_states(path, robot)
    assert len(log.buffer) == 2
    assert any("header.stamp nanosec = 1500000000 is not within [0, 1e9)" in d for d in log.dropped)
    res = resolve_log(path, robot, sensor="wrist_camera", detections="/detections")
    c = res.columns
    assert c["error"][0] is None and c["trusted"][0]
    assert "header.stamp nanosec = 1000000000 is not within [0, 1e9)" in c["error"][1]
    assert math.isnan(c["x"][1]) and not c["trusted"][1]
    assert res.problems == (f"/detections #1: {c['error'][1]}",)


def test_a_non_finite_position_is_skipped_and_not_carried_forward(robot, tmp_path):
    names, pos = _full(robot, Q0)
    bad = [*pos[:2], math.nan, *pos[3:]]
    path = tmp_path / "nan.mcap"
    later = (0.2, ["wrist_3_joint"], [0.7], None)  # names one joint: the others carry forward
    _write_states(path, [(0.0, names, pos, None), (0.1, names, bad, None), later])
    log = read_joint_states(path, robot)
    assert any('joint "elbow_joint" has position nan; positions must be finite' in d
               for d in log.dropped)  # fmt: skip
    st = log.buffer.at(T0 + 0.2)
    assert st.joints["elbow_joint"] == pytest.approx(Q0[2]) and st.joints["wrist_3_joint"] == 0.7


def test_two_messages_at_one_stamp_that_disagree_are_reported(robot, tmp_path):
    names, pos = _full(robot, Q0)
    path = tmp_path / "clash.mcap"
    clash = (0.0, ["elbow_joint"], [pos[2] + 0.1], None)  # same stamp, another elbow value
    _write_states(path, [(0.0, names, pos, None), clash, (0.1, names, pos, None)])
    log = read_joint_states(path, robot)
    assert any("in an earlier message at the same stamp" in d for d in log.dropped)
    assert log.buffer.at(T0).joints["elbow_joint"] == pytest.approx(Q0[2])


def test_a_log_path_that_is_not_a_path_is_refused(robot):
    for bad in (None, 5):
        with pytest.raises(kc.ConfigurationError, match="the MCAP log must be a path"):
            read_joint_states(bad, robot)
        with pytest.raises(kc.ConfigurationError, match="the MCAP log must be a path"):
            resolve_log(bad, robot, sensor="wrist_camera", detections="/detections")


def test_a_joint_first_named_after_the_first_state_is_reported(robot, tmp_path):
    """The states before a joint's first message hold it at neutral: said, not silent."""
    names, pos = _full(robot, Q0)
    path = tmp_path / "late.mcap"
    _write_states(path, [(0.0, names[:5], pos[:5], None), (0.1, names, pos, None)])
    log = read_joint_states(path, robot)
    assert log.late_joints == ("wrist_3_joint",) and log.missing_joints == ()
    assert log.buffer.at(T0).joints["wrist_3_joint"] == 0.0  # neutral, reported


def test_writing_the_table_to_a_bad_path_is_an_output_path_error(robot, log_odom, tmp_path):
    res = resolve_log(log_odom, robot, sensor="wrist_camera", detections="/detections")
    with pytest.raises(kc.OutputPathError, match="the output must be a path, got NoneType"):
        res.write_parquet(None)
    with pytest.raises(kc.OutputPathError, match="cannot write"):
        res.write_parquet(tmp_path)  # a directory


# ------------------------------------------------------------- schemas that lie
def _write_renamed(path, renamed: str, definition: str, msg: dict) -> None:
    """A log whose ``renamed`` schema carries ``definition`` (another message's), with one
    such message on /joint_states or /detections, beside well-formed joint states."""
    from mcap_ros2.writer import Writer

    robot = kc.load("ur5_camera")
    names, pos = _full(robot, Q0)
    with open(path, "wb") as f:
        w = Writer(f)
        if renamed == "sensor_msgs/msg/JointState":
            js = w.register_msgdef(renamed, definition)
            w.write_message("/joint_states", js, msg, log_time=1, publish_time=1)
        else:
            js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
            good = {"header": _header(0.0, ""), "name": names, "position": pos,
                    "velocity": [], "effort": []}  # fmt: skip
            w.write_message("/joint_states", js, good, log_time=1, publish_time=1)
            ps = w.register_msgdef(renamed, definition)
            w.write_message("/detections", ps, msg, log_time=2, publish_time=2)
        w.finish()


def test_a_schema_named_joint_state_with_another_definition_is_refused(robot, tmp_path, capsys):
    """A JointState schema whose definition is PointStamped's was a raw AttributeError
    ('name'); now a ConfigurationError names the topic, the schema and the missing field."""
    path = tmp_path / "renamed.mcap"
    point = {"header": _header(0.0, "wrist_camera"), "point": {"x": 0.0, "y": 0.0, "z": 0.5}}
    definition = POINT_STAMPED.replace("\nPoint point", "\ngeometry_msgs/Point point")
    _write_renamed(path, "sensor_msgs/msg/JointState", definition, point)
    with pytest.raises(kc.ConfigurationError) as exc:
        read_joint_states(path, robot)
    assert str(exc.value).startswith(
        'topic "/joint_states": its schema is named sensor_msgs/msg/JointState but its '
        'definition is another message: it has no field "name"'
    )
    rc = main(["log", "resolve", str(path), "--robot", "ur5_camera", "--sensor",
               "wrist_camera", "--detections", "/joint_states", "-o", str(tmp_path / "x.parquet")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 2 and 'it has no field "name"' in err[-1]  # after "reading"


def test_a_point_stamped_schema_with_another_definition_is_refused(robot, tmp_path):
    """A PointStamped schema whose definition is JointState's: a raw AttributeError ('point')."""
    path = tmp_path / "renamed_point.mcap"
    js = {"header": _header(0.0, "wrist_camera"), "name": [], "position": [], "velocity": [],
          "effort": []}  # fmt: skip
    _write_renamed(path, "geometry_msgs/msg/PointStamped", JOINT_STATE, js)
    with pytest.raises(kc.ConfigurationError, match='it has no field "point.x"'):
        resolve_log(path, robot, sensor="wrist_camera", detections="/detections")
    # a field of the right name with the wrong type: a JointState whose names are numbers
    bad = tmp_path / "numbers.mcap"
    numbers = JOINT_STATE.replace("string[] name", "float64[] name")
    _write_renamed(bad, "sensor_msgs/msg/JointState", numbers,
                   {"header": _header(0.0, ""), "name": [1.0], "position": [0.1],
                    "velocity": [], "effort": []})  # fmt: skip
    with pytest.raises(kc.ConfigurationError, match=r'its field "name" holds list \[1\.0\]'):
        read_joint_states(bad, robot)


def test_the_sample_log_example_resolves_back_to_its_target(robot, tmp_path, capsys):
    """examples/sample_log.py writes a log to try ``log resolve`` on: every detection in
    the buffer comes back at the fixed target it was computed from, the late one says why."""
    import importlib.util
    import subprocess
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "sample_log.py"
    log = tmp_path / "sample.mcap"
    run = subprocess.run([sys.executable, str(path), "--out", str(log)], capture_output=True,
                         text=True, check=True, timeout=120)  # fmt: skip
    assert f"wrote {log}: 101 joint states" in run.stdout and "kinechain log resolve" in run.stdout
    spec = importlib.util.spec_from_file_location("sample_log", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    written = mod.write_log(tmp_path / "again.mcap")
    assert (tmp_path / "again.mcap").read_bytes() == log.read_bytes()  # deterministic
    out = tmp_path / "det.parquet"
    rc = main(["log", "resolve", str(log), "--robot", "ur5_camera", "--sensor", "wrist_camera",
               "--detections", "/detections", "-o", str(out)])  # fmt: skip
    assert rc == 0 and "11 detections" in capsys.readouterr().out
    import pyarrow.parquet as pq

    rows = pq.read_table(out).to_pylist()
    assert [(r["point_x"], r["point_y"], r["point_z"]) for r in rows] == [
        (m["point"]["x"], m["point"]["y"], m["point"]["z"]) for m in written
    ]
    for r in rows[:-1]:
        np.testing.assert_allclose([r["x"], r["y"], r["z"]], [0.5, 0.3, 0.1], atol=1e-12)
        assert r["trusted"] and r["error"] is None
        assert r["gap"] == pytest.approx(0.005, abs=1e-6)  # float64 stamps: 0.24 us at 1.7e9 s
    assert "extrapolation 200.000 ms into the future" in rows[-1]["error"]
    # what docs/data.md says of the sample
    doc = " ".join((path.parents[1] / "docs" / "data.md").read_text().split())
    assert f"sample_log.mcap ({round(log.stat().st_size / 1000)} kB)" in doc
    assert "one second of a moving UR5 (101 JointState messages) and eleven" in doc
    assert f"fixed at {tuple(mod.TARGET.tolist())} m in `world`" in doc and len(rows) == 11
    assert f"stamped {mod.LATE_S - 1.0:.1f} s after the last joint state" in doc


def test_a_tf_schema_whose_transforms_lack_a_field_is_refused(robot, tmp_path):
    """A TFMessage schema whose TransformStamped has no child_frame_id: a raw AttributeError
    when the base poses were read; an empty transforms list first is no proof either way."""
    from mcap_ros2.writer import Writer

    names, pos = _full(robot, Q0)
    definition = TF_MESSAGE.replace("string child_frame_id\nTransform", "Transform")
    tr = {"header": _header(0.0, "odom"),
          "transform": {"translation": {"x": 0.0, "y": 0.0, "z": 0.0},
                        "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}  # fmt: skip
    path = tmp_path / "tf.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        tf = w.register_msgdef("tf2_msgs/msg/TFMessage", definition)
        msg = {"header": _header(0.0, ""), "name": names, "position": pos, "velocity": [],
               "effort": []}  # fmt: skip
        w.write_message("/joint_states", js, msg, log_time=1, publish_time=1)
        w.write_message("/tf", tf, {"transforms": []}, log_time=2, publish_time=2)
        w.write_message("/tf", tf, {"transforms": [tr]}, log_time=3, publish_time=3)
        w.finish()
    with pytest.raises(kc.ConfigurationError) as exc:
        read_joint_states(path, robot, base_topic="/tf")
    assert 'topic "/tf": its schema is named tf2_msgs/msg/TFMessage' in str(exc.value)
    assert 'transforms[0]: it has no field "child_frame_id"' in str(exc.value)
