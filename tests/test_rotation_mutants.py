"""Ground-layer tests written for mutants of the mutation campaign (issue 21) that no test
killed: ``benchmarks/mutation_campaign.py`` names each mutant these tests kill."""

from __future__ import annotations

import numpy as np
import pytest

from kinechain.rotation import reproject_rotation
from kinechain.transform import Transform


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("angle", [0.0, 0.3, -2.5])
def test_reprojecting_a_near_reflection_gives_the_nearest_proper_rotation(angle):
    """Mutant G4 (the det(U V^T) sign fix dropped). By hand: D = diag(2, 1.5, -0.5) has
    singular values (2, 1.5, 0.5) and U V^T = diag(1, 1, -1), a reflection; the nearest
    proper rotation flips the smallest singular direction back, giving I (Higham 1989).
    For R0 @ D it is R0 (the Frobenius norm is invariant under R0)."""
    R0 = _rz(angle)
    M = R0 @ np.diag([2.0, 1.5, -0.5])
    R = reproject_rotation(M)
    np.testing.assert_allclose(R, R0, atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    # a stack (..., 3, 3) is fixed row by row: one proper, one near-reflection
    stack = reproject_rotation(np.stack([_rz(0.7), M]))
    np.testing.assert_allclose(stack[0], _rz(0.7), atol=1e-12)
    np.testing.assert_allclose(stack[1], R0, atol=1e-12)


def test_quaternion_has_nonnegative_w_for_a_rotation_past_pi():
    """Guards the w >= 0 convention (mutant G6) with a hand value: a rotation of 3*pi/2
    about z is the rotation of -pi/2, whose quaternion with w >= 0 is
    (0, 0, -sin(pi/4), cos(pi/4))."""
    T = Transform.from_matrix(
        np.block([[_rz(1.5 * np.pi), np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]),
        to_frame="a",
        from_frame="b",
    )
    h = np.sqrt(0.5)
    np.testing.assert_allclose(T.quaternion_xyzw(), [0.0, 0.0, -h, h], atol=1e-12)
