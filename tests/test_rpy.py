"""``T.rpy()``: its angles rebuild the rotation to ``RPY_RECONSTRUCTION_TOLERANCE`` everywhere,
gimbal lock and its neighbourhood included, and stay in the documented ranges. The rotations
are built by scipy (an outside peer); the rebuild is the URDF product ``Rz Ry Rx`` written out
here by hand."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from kinechain import Transform
from kinechain.rotation import RPY_RECONSTRUCTION_TOLERANCE

EPS = np.finfo(float).eps


def _urdf_rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) @ Ry(pitch) @ Rx(roll)``, each factor by hand."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _rebuild_error(T: Transform) -> float:
    """Largest entry of ``R(rpy) - R``, asserting the documented ranges on the way."""
    roll, pitch, yaw = T.rpy()
    assert -math.pi < roll <= math.pi and -math.pi < yaw <= math.pi
    assert -math.pi / 2 <= pitch <= math.pi / 2
    return float(np.abs(_urdf_rotation(roll, pitch, yaw) - T.rotation).max())


def _scipy_rebuild_error(R: np.ndarray) -> float:
    """The same for scipy's extrinsic ``as_euler("xyz")`` (its own gimbal notice silenced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        angles = Rotation.from_matrix(R).as_euler("xyz")
    return float(np.abs(Rotation.from_euler("xyz", angles).as_matrix() - R).max())


def _near_lock(roll: float, sign: float, offset: float, yaw: float) -> Transform:
    """A rotation whose pitch is ``offset`` [rad] from ``sign * pi/2``, made by scipy."""
    pitch = sign * (math.pi / 2 - offset)
    R = Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix()
    return Transform(R, [0, 0, 0], to_frame="a", from_frame="b")


def test_the_reported_rotation_near_gimbal_lock_is_rebuilt():
    """The quaternion of the report: pitch about 5e-12 from pi/2; the old extraction took roll
    from two entries of size cos(pitch) and rebuilt the rotation only to 5e-6."""
    q = [0.48199138953132037, 0.5173821608978015, -0.4819913895328582, 0.517382160900985]
    T = Transform.from_xyz_quat([0, 0, 0], q, to_frame="a", from_frame="b")
    assert 0 < math.pi / 2 - T.rpy()[1] < 1e-11
    assert _rebuild_error(T) <= RPY_RECONSTRUCTION_TOLERANCE
    # scipy's as_euler, the outside peer, declares gimbal lock here and rebuilds to ~5e-12
    assert _rebuild_error(T) <= _scipy_rebuild_error(T.rotation)


_OFFSETS = np.logspace(-15, -3, 49)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_dense_sampling_near_gimbal_lock_rebuilds_the_rotation(sign):
    """Pitch 1e-15 .. 1e-3 rad from +-pi/2, roll and yaw on a grid: every rebuild within the
    tolerance, and never worse than scipy's (plus rounding) on the same matrix."""
    worst = 0.0
    for offset in _OFFSETS:
        for roll, yaw in ((0.3, -1.2), (-2.9, 3.1), (1.7, 0.4), (-0.6, -2.2)):
            T = _near_lock(roll, sign, float(offset), yaw)
            error = _rebuild_error(T)
            assert error <= _scipy_rebuild_error(T.rotation) + 16 * EPS, (offset, roll, yaw)
            worst = max(worst, error)
    assert worst <= RPY_RECONSTRUCTION_TOLERANCE


@settings(max_examples=300, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.sampled_from([1.0, -1.0]),
    st.floats(-15.0, -3.0),
    st.floats(-math.pi, math.pi),
)
def test_rotations_near_gimbal_lock_are_rebuilt(roll, sign, exponent, yaw):
    assert _rebuild_error(_near_lock(roll, sign, 10.0**exponent, yaw)) <= (
        RPY_RECONSTRUCTION_TOLERANCE
    )


@settings(max_examples=300, deadline=None)
@given(
    st.tuples(*(st.floats(-1, 1) for _ in range(4))).filter(lambda q: sum(x * x for x in q) > 1e-2)
)
def test_random_rotations_are_rebuilt(quat):
    T = Transform.from_xyz_quat([0, 0, 0], quat, to_frame="a", from_frame="b")
    assert _rebuild_error(T) <= RPY_RECONSTRUCTION_TOLERANCE


@pytest.mark.parametrize(
    ("rpy", "expected"),
    [
        # half turns about -x and -z: the same rotations as about +x and +z, reported as +pi
        ((-math.pi, 0.0, 0.0), (math.pi, 0.0, 0.0)),
        ((0.0, 0.0, -math.pi), (0.0, 0.0, math.pi)),
        ((math.pi, 0.0, 0.0), (math.pi, 0.0, 0.0)),
        ((0.0, 0.0, math.pi), (0.0, 0.0, math.pi)),
        # a half turn about y is Rz(pi) Rx(pi): diag(-1, -1, 1) diag(1, -1, -1) = diag(-1, 1, -1)
        ((-math.pi, 0.0, -math.pi), (math.pi, 0.0, math.pi)),
    ],
)
def test_half_turns_stay_in_the_half_open_range(rpy, expected):
    T = Transform.from_xyz_rpy([0, 0, 0], rpy, to_frame="a", from_frame="b")
    got = T.rpy()
    assert got == pytest.approx(expected, abs=4 * EPS)
    assert -math.pi < got[0] <= math.pi and -math.pi < got[2] <= math.pi
    assert _rebuild_error(T) <= RPY_RECONSTRUCTION_TOLERANCE


@pytest.mark.parametrize(
    ("quat", "expected"),
    [
        ((-1.0, 0.0, 0.0, 0.0), (math.pi, 0.0, 0.0)),  # about -x
        ((0.0, 0.0, -1.0, 0.0), (0.0, 0.0, math.pi)),  # about -z
        ((0.0, -1.0, 0.0, 0.0), (math.pi, 0.0, math.pi)),  # about -y, as above
    ],
)
def test_half_turns_from_quaternions_stay_in_range(quat, expected):
    T = Transform.from_xyz_quat([0, 0, 0], quat, to_frame="a", from_frame="b")
    assert T.rpy() == pytest.approx(expected, abs=4 * EPS)
    assert _rebuild_error(T) <= RPY_RECONSTRUCTION_TOLERANCE
