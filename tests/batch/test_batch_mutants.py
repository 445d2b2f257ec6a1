"""Batch-layer tests written for mutants of the mutation campaign (issue 21) that no test
killed: ``benchmarks/mutation_campaign.py`` names each mutant these tests kill."""

from __future__ import annotations

import numpy as np
import pytest

from kinechain.batch.fk import fk_batch
from kinechain.errors import NotRigidError
from kinechain.loading import load


@pytest.mark.parametrize("backend", ["numpy", "auto"])
@pytest.mark.parametrize("row", [0, 2])
def test_a_reflected_base_pose_is_refused(backend, row):
    """Mutant B6 (the det R > 0 test dropped). diag(1, 1, -1) is orthogonal
    (||R^T R - I|| = 0) but a reflection, so no base pose: NotRigidError naming the row
    and det R = -1."""
    robot = load("ur5_camera", floating_base=True)
    Q = np.zeros((3, robot.dof))
    B = np.broadcast_to(np.eye(4), (3, 4, 4)).copy()
    B[row, 2, 2] = -1.0
    with pytest.raises(NotRigidError, match=rf"row {row} is not rigid: .*det R = -1"):
        fk_batch(robot, Q, base_poses=B, backend=backend)
    # a proper rotation of the same shape is accepted: the root link is at the base pose
    B[row, 1, 1] = -1.0  # diag(1, -1, -1): a half turn about x
    out = fk_batch(robot, Q, frames=[robot.source.urdf.root], base_poses=B, backend=backend)
    np.testing.assert_array_equal(out[row, 0], B[row])
