"""Hostile values for resolve, its noise options and the time buffer: each one a
KinechainError naming the input (a raw ValueError/OverflowError/AttributeError before,
or, for booleans in a list, a point silently at 1)."""

from __future__ import annotations

import numpy as np
import pytest

import kinechain
from kinechain import ShapeError, StateBuffer, TimestampError, load
from kinechain.errors import ConfigurationError

S = "wrist_camera"


@pytest.fixture
def cam():
    robot = load("ur5_camera")
    return robot, robot.values()


def test_detections_that_are_not_real_numbers(cam):
    robot, v = cam
    for bad, match in (([[1, 2, 3], [4, 5]], "detections must be real numbers: setting an array"),
                       ([True, 0, 1], "detections must be real numbers, not True/False")):  # fmt: skip
        with pytest.raises(ShapeError, match=match):
            kinechain.resolve(robot.at(v), bad, sensor=S)
    with pytest.raises(ShapeError, match="detections must be real numbers"):
        kinechain.resolve(
            kinechain.states(robot, np.tile(v, (2, 1))), [[1, 2, 3], [4, 5]], sensor=S
        )
    with pytest.raises(ShapeError, match="point_covariance must be real numbers"):
        kinechain.resolve(
            robot.at(v), [0, 0, 1], sensor=S, noise=kinechain.Noise(point_covariance=[[1, 0], [0]])
        )


@pytest.mark.parametrize("keyword", ["joint_sigma"])
def test_an_int_beyond_float64_as_a_standard_deviation(cam, keyword):
    robot, v = cam
    with pytest.raises(ShapeError, match=rf"{keyword} = inf must be finite, >= 0 and at most"):
        kinechain.resolve(
            robot.at(v), [0, 0, 1], sensor=S, noise=kinechain.Noise(**{keyword: 10**400})
        )


def test_time_buffer_arguments(cam):
    robot, v = cam
    with pytest.raises(ConfigurationError, match="StateBuffer takes the Robot whose states"):
        StateBuffer(None)
    for window in ("10", 10**400, True, 1j):  # "10" was parsed as 10 s
        with pytest.raises(TimestampError, match="window must be a positive number of seconds"):
            StateBuffer(robot, window=window)
    buf = StateBuffer(robot)
    buf.add(0.0, v)
    buf.add(1.0, v)
    with pytest.raises(ConfigurationError, match="the configuration is a state"):
        kinechain.resolve(buf, [0, 0, 1], sensor=S)
    with pytest.raises(TimestampError, match="real numbers of seconds"):
        kinechain.resolve(buf.at([[0.5], [0.5, 0.6]]), [[0, 0, 1], [0, 0, 2]], sensor=S)


def test_transform_for_takes_a_point_index(cam):
    robot, v = cam
    res = kinechain.resolve(robot.at(v), [[0, 0, 1], [0, 0, 2]], sensor=S)
    assert res.transform_for(-1) == res.transform_for(1) == res.transform_for(0)
    for row in (2, -3, "x", None, 1.0, True):
        with pytest.raises(ShapeError, match=r"row must be a point index in \[-2, 2\)"):
            res.transform_for(row)


def test_sensor_records_are_checked_wherever_they_are_made(cam):
    from kinechain import FrameMismatchError, SensorError, Transform
    from kinechain.camera.sensor import Sensor

    robot, _ = cam

    def T(name, R=None, **kw):
        R = np.eye(3) if R is None else R
        return Transform(R, (0.1, 0, 0), to_frame="tool0", from_frame=name, **kw)

    with pytest.raises(SensorError, match=r"T_parent_sensor is not rigid .*pass T.reprojected\(\)"):
        robot.attach_sensor("s", "tool0", T("s", np.eye(3) * 1.01, allow_drift=True))
    with pytest.raises(SensorError, match="UTF-8 cannot encode"):
        robot.attach_sensor("\udc80x", "tool0", T("\udc80x"))
    with pytest.raises(SensorError, match="max_range = 1000.* must be a positive finite number"):
        robot.attach_sensor("s", "tool0", T("s"), max_range=10**400)
    for record in (None, {"name": "x"}):
        with pytest.raises(SensorError, match="sensor name must be a non-empty string"):
            robot.attach_sensor(record)
    with pytest.raises(SensorError, match="T_parent_sensor must be a Transform"):
        Sensor("x", "tool0", np.eye(4))
    with pytest.raises(FrameMismatchError, match="needs T_world_x, got T_tool0_x"):
        Sensor("x", "world", T("x"))
    assert "s" not in robot.frame_names  # nothing attached by the refused calls
