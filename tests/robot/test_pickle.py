"""Every public value type pickles and deep-copies, and the copy computes the same.

A Robot travels as its URDF text, options and sensors (Pinocchio is rebuilt on
the other side), so it is small and can be sent to worker processes
(``multiprocessing``, ``concurrent.futures``, Dask). Expected values are the
original object's own results: the copy must reproduce them exactly.
"""

from __future__ import annotations

import copy
import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import pytest

import kinechain
from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import RobotLoadError
from kinechain.loading import load
from kinechain.robot.model import Robot
from kinechain.robot.registry import RobotEntry, get_entry
from kinechain.sensing.result import Resolution
from kinechain.transform import Transform
from kinechain.verify.check import CheckReport, check
from kinechain.verify.drift import DriftReport, run_lab

#: Largest accepted pickle of the Panda robot [bytes]: its URDF text alone is ~15 kB,
#: compressed ~2 kB; a dump of Pinocchio's model would be ~100 kB.
PANDA_PICKLE_MAX_BYTES = 8 * 1024


def _pickled(obj: Any) -> Any:
    return pickle.loads(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


COPIES = [pytest.param(_pickled, id="pickle"), pytest.param(copy.deepcopy, id="deepcopy")]


def _mount(parent: str, name: str) -> Transform:
    return Transform.from_xyz_rpy(
        (0.05, -0.02, 0.1), (0.3, -0.2, 1.1), to_frame=parent, from_frame=name
    )


@pytest.fixture(scope="module")
def ur5() -> Robot:
    robot = load("ur5_camera")  # a declared camera, plus one attached here
    robot.attach_sensor("tool_cam", "wrist_3_link", _mount("wrist_3_link", "tool_cam"))
    return robot


def _same_robot(a: Robot, b: Robot, seed: int) -> None:
    assert b is not a and b.layout.model is not a.layout.model
    assert (b.name, b.layout.floating_base, b.base_frame) == (
        a.name,
        a.layout.floating_base,
        a.base_frame,
    )
    assert b.joint_names == a.joint_names and b.frame_names == a.frame_names
    assert b.source.entry == a.source.entry and b.source.package_dirs == a.source.package_dirs
    assert b.source.urdf.source == a.source.urdf.source and b.source.urdf.text == a.source.urdf.text
    assert list(b.sensors) == list(a.sensors)
    for name, s in a.sensors.items():
        t = b.sensors[name]
        assert (t.parent, t.intrinsics) == (s.parent, s.intrinsics)
        assert np.array_equal(t.T_parent_sensor.matrix, s.T_parent_sensor.matrix)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        q = a.random_configuration(1, seed=rng)[0]
        assert np.array_equal(b.fk(q).matrices, a.fk(q).matrices)
        last = a.frame_names[-1]
        assert np.array_equal(
            b.transform(last, a.link_names[1], q).matrix,
            a.transform(last, a.link_names[1], q).matrix,
        )


@pytest.mark.parametrize("copier", COPIES)
def test_robot_with_sensors_round_trips(ur5, copier):
    twin = copier(ur5)
    _same_robot(ur5, twin, seed=1)
    q = ur5.random_configuration(1, seed=np.random.default_rng(2))[0]
    pts = np.array([[0.1, -0.2, 1.5], [0.0, 0.0, 0.4]])
    for sensor in ("wrist_camera", "tool_cam"):
        want = kinechain.resolve(
            ur5.at(q), pts, sensor=sensor, noise=kinechain.Noise(joint_sigma=0.01)
        )
        got = kinechain.resolve(
            twin.at(q), pts, sensor=sensor, noise=kinechain.Noise(joint_sigma=0.01)
        )
        assert np.array_equal(got.points, want.points)
        assert np.array_equal(got.covariance, want.covariance)
    # the copy is a robot of its own: a sensor attached to it stays there
    twin.attach_sensor("extra", "base_link", _mount("base_link", "extra"))
    assert "extra" in twin.frame_names and "extra" not in ur5.frame_names


@pytest.mark.parametrize("copier", COPIES)
def test_floating_base_and_file_robots_round_trip(tmp_path, copier):
    solo = load("solo12")
    twin = copier(solo)
    _same_robot(solo, twin, seed=3)
    B = Transform.from_xyz_rpy(
        (1, 2, 0.3), (0.1, 0.2, 0.3), to_frame="world", from_frame="base_link"
    )
    q = solo.random_configuration(np.random.default_rng(4))
    assert np.array_equal(twin.fk(q, base_pose=B).matrices, solo.fk(q, base_pose=B).matrices)
    path = tmp_path / "panda_copy.urdf"
    path.write_text(load("panda").source.urdf.text)
    from_file = load(path)
    twin = copier(from_file)
    _same_robot(from_file, twin, seed=5)
    assert twin.source.urdf.source == str(path) and twin.source.package_dirs == (
        tmp_path.resolve(),
    )


def test_a_pickled_panda_is_its_compressed_urdf_not_pinocchio():
    panda = load("panda")
    size = len(pickle.dumps(panda, protocol=pickle.HIGHEST_PROTOCOL))
    text = len(panda.source.urdf.text.encode())
    print(f"pickled Panda Robot: {size} bytes (URDF text {text} bytes)")
    assert size < PANDA_PICKLE_MAX_BYTES and size < text


@pytest.mark.parametrize("copier", COPIES)
def test_transforms_round_trip_also_when_drifted(copier):
    T = Transform.from_xyz_rpy((1, 2, 3), (0.1, 0.2, 0.3), to_frame="a", from_frame="b", unit="mm")
    drifted_m = np.array(T.matrix)
    drifted_m[:3, :3] *= 1.0 + 1e-4  # det > 0, off SO(3) by ~3.5e-4
    D = Transform.from_matrix(drifted_m, to_frame="a", from_frame="b", allow_drift=True)
    assert D.orthogonality_error() > ORTHOGONALITY_TOLERANCE
    for t in (T, D):
        c = copier(t)
        assert (c.to_frame, c.from_frame, c.unit) == (t.to_frame, t.from_frame, t.unit)
        assert np.array_equal(c.matrix, t.matrix) and not c.matrix.flags.writeable
        assert c.orthogonality_error() == t.orthogonality_error()


@pytest.mark.parametrize("copier", COPIES)
def test_poses_round_trip_read_only(copier):
    panda = load("panda")
    poses = panda.fk(panda.random_configuration(1, seed=np.random.default_rng(6))[0])
    c = copier(poses)
    assert c.frame_names == poses.frame_names and c.base_frame == poses.base_frame
    assert np.array_equal(c.matrices, poses.matrices) and not c.matrices.flags.writeable
    assert np.array_equal(c["panda_hand"].matrix, poses["panda_hand"].matrix)


@pytest.mark.parametrize("copier", COPIES)
def test_resolutions_round_trip_read_only(ur5, copier):
    q = ur5.random_configuration(1, seed=np.random.default_rng(7))[0]
    uv = np.array([[320.0, 240.0], [10.0, 400.0]])
    res = kinechain.resolve(
        ur5.at(q),
        kinechain.Pixels(uv, [1.5, 0.8]),
        sensor="wrist_camera",
        noise=kinechain.Noise(pixel_sigma=1.0),
    )
    batch = kinechain.resolve(
        kinechain.states(ur5, ur5.random_configuration(2, seed=np.random.default_rng(8))),
        np.array([[0.1, 0.2, 1.0], [0.0, 0.1, 2.0]]),
        sensor="tool_cam",
    )
    for r in (res, batch):
        c = copier(r)
        assert isinstance(c, Resolution) and repr(c) == repr(r)
        for key in ("points", "covariance", "transforms", "transform_index"):
            a, b = getattr(r, key), getattr(c, key)
            if a is None:
                assert b is None
                continue
            assert np.array_equal(a, b) and not b.flags.writeable
        if r.transform is not None:
            assert np.array_equal(c.transform.matrix, r.transform.matrix)


@pytest.mark.parametrize("copier", COPIES)
def test_check_and_drift_reports_and_registry_entries_round_trip(copier):
    report = check(load("ur5"), samples=2)
    c = copier(report)
    assert isinstance(c, CheckReport) and c == report and c.to_dict() == report.to_dict()
    with pytest.raises(TypeError):
        c.per_link["x"] = None  # type: ignore[index]
    lab = run_lab(iterations=(5, 20), cadences=(1, None))
    d = copier(lab)
    assert isinstance(d, DriftReport) and d.to_dict() == lab.to_dict()
    for a, b in zip(lab.runs, d.runs):
        assert np.array_equal(a.orthogonality_error, b.orthogonality_error)
        assert not b.orthogonality_error.flags.writeable
    entry = get_entry("ur5_camera")
    e = copier(entry)
    assert isinstance(e, RobotEntry) and e == entry
    assert [dict(s) for s in e.sensors] == [dict(s) for s in entry.sensors]
    with pytest.raises(TypeError):
        e.sensors[0]["name"] = "x"  # type: ignore[index]


def _worker_fk(robot: Robot, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In a worker process: every frame's pose, and a camera detection resolved, per row."""
    poses = np.array([robot.fk(q).matrices for q in Q])
    points = np.array(
        [kinechain.resolve(robot.at(q), [0.1, -0.1, 1.0], sensor="tool_cam").points for q in Q]
    )
    return poses, points


@pytest.mark.parametrize("method", ["spawn", "fork", "forkserver"])
def test_robots_travel_to_worker_processes(ur5, method):
    if method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"no {method} start method on this platform")
    rng = np.random.default_rng(9)
    Q = ur5.random_configuration(4, seed=rng)
    want = _worker_fk(ur5, Q)  # also leaves this process's thread data in use before a fork
    ctx = multiprocessing.get_context(method)
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        results = list(pool.map(_worker_fk, [ur5, ur5], [Q, Q[::-1]]))
    assert np.array_equal(results[0][0], want[0]) and np.array_equal(results[0][1], want[1])
    assert np.array_equal(results[1][0], want[0][::-1])


def test_a_robot_pickled_in_another_layout_is_refused_by_name():
    rebuild, (state,) = load("ur5").__reduce__()
    with pytest.raises(RobotLoadError, match="cannot unpickle a Robot of pickle layout 99"):
        rebuild({**state, "version": 99})
