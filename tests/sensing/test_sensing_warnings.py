"""Plausibility warnings (issue 20): detections farther from a sensor than its declared
maximum range are flagged in ``Resolution.warnings``, with the unit that would fit; the
noise of ``resolve`` is one value (Noise)."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

import kinechain
from kinechain.camera.sensor import CAMERA_MAX_RANGE_M
from kinechain.errors import ConfigurationError, KinechainWarning, SensorError
from kinechain.sensing.noise import Noise
from kinechain.tour import TOUR_JOINTS
from kinechain.transform import Transform


def test_millimetres_given_as_metres_are_flagged(ur5):
    # the case: 120, -50, 310 (mm) given as metres is |p| = sqrt(113000) = 336.16 m from the camera
    res = kinechain.resolve(ur5.at(TOUR_JOINTS), [120, -50, 310], sensor="wrist_camera")
    assert res.trusted  # epsilon cannot see it: the chain is fine
    (w,) = res.warnings
    assert "1 detection(s) (row(s) [0]) lie up to 336.2 m" in w
    assert "beyond its max_range of 20 m" in w and 'pass unit="mm"' in w
    mm = kinechain.resolve(ur5.at(TOUR_JOINTS), [120, -50, 310], sensor="wrist_camera", unit="mm")
    assert mm.warnings == ()
    near = kinechain.resolve(
        ur5.at(TOUR_JOINTS), [[0.1, 0.0, 1.0], [0.0, 0.0, 19.9]], sensor="wrist_camera"
    )
    assert near.warnings == ()
    assert CAMERA_MAX_RANGE_M == 20.0 and ur5.sensors["wrist_camera"].max_range == 20.0


def test_far_points_in_millimetres_say_check_the_unit(ur5):
    res = kinechain.resolve(
        ur5.at(TOUR_JOINTS), [[0, 0, 1.0], [0, 0, 25000.0]], sensor="wrist_camera", unit="mm"
    )
    (w,) = res.warnings
    assert "(row(s) [1]) lie up to 25 m" in w and "check the detections' unit" in w
    assert 'unit="mm"' not in w


def test_declared_and_attached_max_range(panda, arm):
    assert panda.sensors["hand_camera"].max_range == 10.0  # robots/sensors.json
    res = kinechain.resolve(panda.at(), [0.0, 0.0, 12.0], sensor="hand_camera")
    assert "beyond its max_range of 10 m" in res.warnings[0]
    # a non-camera sensor has no default range: nothing is flagged
    assert arm.sensors["wrist_camera"].max_range is None
    assert kinechain.resolve(arm.at(), [0, 0, 1e4], sensor="wrist_camera").warnings == ()
    T = Transform.from_xyz_rpy((0, 0, 0), (0, 0, 0), to_frame="camera", from_frame="lidar")
    arm.attach_sensor("lidar", "camera", T, max_range=100.0)
    assert (
        kinechain.resolve(arm.at(), [0, 0, 150.0], sensor="lidar")
        .warnings[0]
        .startswith("1 detection(s)")
    )
    batch = kinechain.resolve(
        kinechain.states(arm, [[0.0], [0.1]]), [[0, 0, 150.0], [0, 0, 1.0]], sensor="lidar"
    )
    assert "(row(s) [0])" in batch.warnings[0]


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), True, "20"])
def test_a_bad_max_range_is_refused(arm, bad):
    T = Transform.from_xyz_rpy((0, 0, 0), (0, 0, 0), to_frame="camera", from_frame="lidar")
    with pytest.raises(
        SensorError,
        match=r'sensor "lidar": max_range = .* must be a positive finite number of metres',
    ):
        arm.attach_sensor("lidar", "camera", T, max_range=bad)
    assert "lidar" not in arm.sensors


def test_noise_is_one_value(ur5):
    p = np.array([[0.12, -0.05, 0.31], [0.0, 0.1, 0.5]])
    state = ur5.at(TOUR_JOINTS)
    a = kinechain.resolve(state, p, sensor="wrist_camera", noise=Noise(joint_sigma=0.002))
    b = kinechain.resolve(state, p, sensor="wrist_camera", noise=Noise(joint_sigma=0.0))
    bare = kinechain.resolve(state, p, sensor="wrist_camera", noise=Noise())
    np.testing.assert_array_equal(a.points, bare.points)
    assert (
        bare.covariance is None and np.all(b.covariance == 0.0) and a.covariance.shape == (2, 3, 3)
    )
    with pytest.raises(ConfigurationError, match=r"noise= must be a Noise\(...\), got dict"):
        kinechain.resolve(state, p, sensor="wrist_camera", noise={"joint_sigma": 0.1})


# ------------------------------------------------ the same warnings through Python's warnings
MM_AS_M = [120, -50, 310]  # millimetres given as metres: 336.2 m from the camera


def test_plausibility_warnings_are_python_warnings_too(ur5):
    """Each line of ``Resolution.warnings`` is also a KinechainWarning, attributed to the
    caller's line (this file), from resolve, resolve_batch and resolve_pixels."""
    calls = {
        "resolve": lambda: kinechain.resolve(ur5.at(TOUR_JOINTS), MM_AS_M, sensor="wrist_camera"),
        "resolve_batch": lambda: kinechain.resolve(
            kinechain.states(ur5, [list(TOUR_JOINTS.values())]), [MM_AS_M], sensor="wrist_camera"
        ),
        # the principal point 336.2 m deep: (0, 0, 336.2) in the optical frame
        "resolve_pixels": lambda: kinechain.resolve(
            ur5.at(), kinechain.Pixels([320.0, 240.0], 336.2), sensor="wrist_camera"
        ),
    }
    for name, call in calls.items():
        with pytest.warns(KinechainWarning) as record:
            res = call()
        assert [str(w.message) for w in record] == list(res.warnings), name
        assert "lie up to 336.2 m" in res.warnings[0], name
        assert record[0].filename == __file__, name
    with warnings.catch_warnings():
        warnings.simplefilter("error", KinechainWarning)
        with pytest.raises(KinechainWarning, match="were they given in millimetres"):
            kinechain.resolve(ur5.at(TOUR_JOINTS), MM_AS_M, sensor="wrist_camera")
        kinechain.resolve(
            ur5.at(), [0.1, 0.0, 1.0], sensor="wrist_camera"
        )  # a plausible point: no warning


def test_the_cli_prints_a_sensing_warning_once():
    """The CLI prints ``res.warnings`` itself, in its words; Python's copy is silenced."""
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--point", "120,-50,310"]
    run = subprocess.run(
        [sys.executable, "-m", "kinechain", *argv], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr
    lines = [line for line in run.stderr.splitlines() if "336.2 m" in line]
    assert len(lines) == 1 and lines[0].startswith("warning: 1 detection(s)"), run.stderr
    assert "pass --unit mm" in lines[0] and "KinechainWarning" not in run.stderr
