"""Sensing-layer tests written for mutants of the mutation campaign (issue 21) that no
test killed: ``benchmarks/mutation_campaign.py`` names each mutant these tests kill."""

from __future__ import annotations

import numpy as np
import pytest

import kinechain
from kinechain.constants import ROUND_TRIP_TOLERANCE_M
from kinechain.errors import UntrustedTransformError
from kinechain.loading import load

N = 24


def _single_row_epsilon(robot, p, q) -> float:
    """The round-trip error of one detection at one configuration, resolved alone."""
    r = kinechain.resolve(
        kinechain.states(robot, q[None]), p[None], sensor="wrist_camera", allow_untrusted=True
    )
    return r.round_trip_error


@pytest.fixture(scope="module")
def case():
    robot = load("ur5_camera")
    rng = np.random.default_rng(21)
    Q = robot.random_configuration(N, seed=rng)
    p = rng.uniform(-1.0, 1.0, size=(N, 3))  # robot scale: round trips to ~1e-16 m
    far = rng.uniform(-1.0, 1.0, size=3) * 1e12  # ulp(1e12 m) ~ 1.2e-4 m
    return robot, Q, p, far


@pytest.mark.parametrize("k", range(N))
def test_resolve_batch_epsilon_is_the_worst_row_wherever_it_is(case, k):
    """Mutant S6b (epsilon from the first row of a block): one far detection among
    ordinary ones, in every position. The batch's epsilon must be that row's own round-trip
    error (each row resolved alone: rows are independent), its worst_row k, and untrusted."""
    robot, Q, p, far = case
    p = p.copy()
    p[k] = far
    want = [_single_row_epsilon(robot, p[i], Q[i]) for i in range(N)]
    assert int(np.argmax(want)) == k and want[k] > ROUND_TRIP_TOLERANCE_M
    with pytest.raises(UntrustedTransformError):
        kinechain.resolve(kinechain.states(robot, Q), p, sensor="wrist_camera")
    res = kinechain.resolve(
        kinechain.states(robot, Q), p, sensor="wrist_camera", allow_untrusted=True
    )
    assert res.worst_row == k and not res.trusted
    assert res.round_trip_error == pytest.approx(want[k], rel=1e-12)


def test_resolve_batch_epsilon_takes_the_larger_of_two_far_rows(case):
    """Two far rows (1e10 m first, 1e13 m later): epsilon is the later, larger one."""
    robot, Q, p, far = case
    p = p.copy()
    p[3] = far * 1e-2
    p[17] = far * 10.0
    e3, e17 = (_single_row_epsilon(robot, p[i], Q[i]) for i in (3, 17))
    assert e17 > e3 > 0.0
    res = kinechain.resolve(
        kinechain.states(robot, Q), p, sensor="wrist_camera", allow_untrusted=True
    )
    assert res.worst_row == 17 and res.round_trip_error == pytest.approx(e17, rel=1e-12)
