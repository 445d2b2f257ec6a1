"""The consensus start: the closed form of the subset of samples that explains most of them,
so that three bad samples of ten move neither the start nor the answer."""

from __future__ import annotations

import handeye_sim as sim
import numpy as np
from scipy.stats import chi2

import kinechain as kc
from kinechain.calibration.consensus import consensus_start

ROBOT = kc.load("ur5")
BAD = [1, 4, 8]


def spoil(M: np.ndarray) -> np.ndarray:
    """Three of ten detections 10 degrees and 8 cm off, each its own way."""
    M = M.copy()
    for k, i in enumerate(BAD):
        axis = np.eye(3)[k]
        M[i] = M[i] @ sim.pose(axis * np.radians(10), 0.08 * axis[::-1])
    return M


def test_a_clean_triple_explains_the_good_samples_exactly():
    data = sim.simulate(10, seed=21)
    X, Z, inliers = consensus_start(np.linalg.inv(sim.oracle_poses(data.Q)), spoil(data.M))
    np.testing.assert_allclose(X, sim.X_EYE_IN_HAND, atol=1e-9)
    np.testing.assert_allclose(Z, data.Z, atol=1e-9)
    assert np.flatnonzero(~inliers).tolist() == BAD
    assert consensus_start(np.linalg.inv(sim.oracle_poses(data.Q[:4])), data.M[:4]) is None


def test_three_bad_samples_of_ten_are_flagged_and_left_out():
    data = sim.simulate(10, noise=(np.radians(0.1), 1e-3), seed=22)
    data.M[:] = spoil(data.M)
    result = kc.calibrate_hand_eye(ROBOT, data.samples(), link=sim.LINK)
    assert np.flatnonzero(result.outliers).tolist() == BAD
    d = sim.mount_error(result, sim.X_EYE_IN_HAND)
    assert d @ np.linalg.solve(result.covariance, d) < chi2.ppf(0.999, 6)
    assert np.linalg.norm(d[3:]) < 3e-3  # [m]: the bad ones are 8 cm off
