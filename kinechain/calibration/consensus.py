"""A start that a few bad samples cannot move: the closed form of each of many small subsets
of the samples, each scored by the median over all samples of its pose errors (least median
of squares: a subset of good samples explains more than half of them), the best kept.

With ``N`` samples, every triple when there are at most :data:`MAX_SUBSETS` of them, else
:data:`MAX_SUBSETS` triples drawn with a fixed seed (the same samples give the same start).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

import kinechain.calibration.closed_form as closed_form
from kinechain.calibration.lie import inverse, log_so3

__all__ = ["SUBSET_SIZE", "MAX_SUBSETS", "MIN_SAMPLES", "INLIER_RATIO", "consensus_start"]

#: Samples per subset: three give two relative motions, enough for a rotation and a
#: translation when their axes differ.
SUBSET_SIZE = 3

#: The most subsets tried.
MAX_SUBSETS = 200

#: Fewest samples for a consensus (fewer cannot out-vote a bad one).
MIN_SAMPLES = 5

#: The seed of the subsets drawn when there are more than :data:`MAX_SUBSETS`.
SUBSET_SEED = 0


def _subsets(n: int) -> np.ndarray:
    if math.comb(n, SUBSET_SIZE) <= MAX_SUBSETS:
        return np.array(list(itertools.combinations(range(n), SUBSET_SIZE)))
    rng = np.random.default_rng(SUBSET_SEED)
    return np.array([rng.choice(n, SUBSET_SIZE, replace=False) for _ in range(MAX_SUBSETS)])


#: A sample whose rotation or translation error at the consensus exceeds this many times
#: the median sample's is left out of the first fit [dimensionless] (a Gaussian error's norm
#: passes 5 times its median about once in 10^9 draws).
INLIER_RATIO = 5.0


def consensus_start(A: np.ndarray, M: np.ndarray) -> tuple | None:
    """``(X, Z, inliers)``: ``X``, ``Z`` (4, 4) of the subset whose median rotation [rad] and
    translation [m] errors over all samples, each over the smallest any subset reached, sum
    smallest, and (N,) the samples within :data:`INLIER_RATIO` of its medians; None for
    fewer than :data:`MIN_SAMPLES` samples or no finite subset."""
    if len(A) < MIN_SAMPLES:
        return None
    found = []
    Mt = np.swapaxes(M[:, :3, :3], 1, 2)
    with np.errstate(all="ignore"):
        for idx in _subsets(len(A)):
            X, Z = closed_form.solve("park", A[idx], M[idx])
            if not (np.isfinite(X).all() and np.isfinite(Z).all()):
                continue
            P = inverse(X) @ A @ Z
            rot = np.linalg.norm(log_so3(Mt @ P[:, :3, :3]), axis=1)
            trans = np.linalg.norm(P[:, :3, 3] - M[:, :3, 3], axis=1)
            found.append((float(np.median(rot)), float(np.median(trans)), X, Z, rot, trans))
    if not found:
        return None
    medians = np.array([f[:2] for f in found])
    best = np.maximum(medians.min(axis=0), 1e-300)
    r, t, X, Z, rot, trans = found[int(np.argmin((medians / best).sum(axis=1)))]
    inliers = (rot <= INLIER_RATIO * max(r, 1e-12)) & (trans <= INLIER_RATIO * max(t, 1e-12))
    return X, Z, inliers
