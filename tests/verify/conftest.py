"""Fixtures of the verify tests: a Jacobian under test built straight from Pinocchio's
``computeFrameJacobian`` (neither kinechain's Jacobian code nor the oracle), with switches
that plant one deliberate bug each, for the negative controls of ``check(jacobians=True)``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pytest

from kinechain.transform import Transform
from kinechain.verify.oracle import parse


def pinocchio_jacobian(
    robot: Any,
    *,
    flip_column: str | None = None,
    swap_frames: bool = False,
    drop_multipliers: bool = False,
) -> Callable[..., np.ndarray]:
    """A ``check(..., jacobian=...)`` function: Pinocchio's frame Jacobian of ``robot.layout.model``
    at ``robot.q(...)``, mimic followers folded into their leaders by the URDF multipliers
    (read from the XML by the oracle's parser), the free-flyer's six columns first.

    Bugs: ``flip_column`` negates that joint's column; ``swap_frames`` answers a base-frame
    request with the body Jacobian and a body request with the base-frame one;
    ``drop_multipliers`` folds every follower with multiplier 1.
    """
    pin = pytest.importorskip("pinocchio")
    model = robot.layout.model
    data = model.createData()
    tree = parse(robot.source.urdf.text)
    followers: dict[str, list[tuple[str, float]]] = {}
    for joint in tree.joints:
        if joint.mimic is not None:  # no mimic chains in the robots tested here
            multiplier = 1.0 if drop_multipliers else joint.mimic.multiplier
            followers.setdefault(joint.mimic.leader, []).append((joint.name, multiplier))

    def idx_v(name: str) -> int:
        return int(model.joints[model.getJointId(name)].idx_v)

    def jacobian(
        frame: str,
        joints: Mapping[str, float],
        base_pose: np.ndarray | None,
        expressed_in: str | None,
    ) -> np.ndarray:
        bp = None
        if base_pose is not None:
            bp = Transform.from_matrix(
                base_pose, to_frame=robot.base_frame, from_frame=robot.source.urdf.root
            )
        q = robot.q(joints, base_pose=bp, check_limits=False)
        body = expressed_in is not None
        if swap_frames:
            body = not body
        reference = pin.LOCAL if body else pin.LOCAL_WORLD_ALIGNED
        fid = model.getFrameId(frame, pin.BODY)
        J = pin.computeFrameJacobian(model, data, q, fid, reference).reshape(6, model.nv)
        columns = [J[:, :6]] if robot.layout.floating_base else []
        for name in robot.joint_names:
            column = J[:, idx_v(name)].copy()
            for follower, multiplier in followers.get(name, ()):
                column += multiplier * J[:, idx_v(follower)]
            if name == flip_column:
                column = -column
            columns.append(column[:, None])
        return np.hstack(columns)

    return jacobian


@pytest.fixture
def peer_jacobian() -> Callable[..., Callable[..., np.ndarray]]:
    """:func:`pinocchio_jacobian`: ``peer_jacobian(robot, flip_column=..., ...)``."""
    return pinocchio_jacobian
