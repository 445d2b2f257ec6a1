"""N configurations of one robot, one per detection: :class:`States`.

A :class:`~kinechain.robot.state.RobotState` is one configuration; ``States`` is the form a
resolve call takes when each detection was made at its own configuration: rows of joint
values (:func:`states`, ``Q`` of shape (N, dof), with optional per-row floating-base poses),
or a :class:`~kinechain.sensing.timebuffer.StateBuffer` read at one stamp per detection
(``buffer.at(stamps)``). Either way the chain ``T_target_sensor`` is computed once per
distinct configuration, vectorised (:meth:`States.chain`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.batch.fk import fk_batch
from kinechain.camera.arrays import readonly
from kinechain.errors import ConfigurationError, ShapeError
from kinechain.sensing.lookup import relative_batch

__all__ = ["States", "states"]


@dataclass(frozen=True, eq=False)
class States:
    """N configurations of ``robot``, one per detection (immutable; arrays read-only).

    Made by :func:`states` (rows of joint values) or ``StateBuffer.at(stamps)`` (one stamp
    per detection); passed whole to :func:`kinechain.resolve`.

    Attributes:
        robot: the :class:`~kinechain.robot.model.Robot`.
        Q: (N, dof) joint values in ``joint_names`` order [rad or m] (rows form), else None.
        base_poses: the rows' floating-base poses as ``fk_batch`` takes them, else None.
        check_limits: whether ``Q`` is checked against the URDF limits.
        buffer: the ``StateBuffer`` (stamps form), else None.
        stamps: (N,) the detections' stamps [s] (stamps form), else None.
    """

    robot: Any
    Q: np.ndarray | None = None
    base_poses: Any = None
    check_limits: bool = True
    buffer: Any = None
    stamps: np.ndarray | None = None

    def __len__(self) -> int:
        rows = self.stamps if self.Q is None else self.Q
        return len(rows) if np.ndim(rows) else 0

    @property
    def outer_frame(self) -> str | None:
        """The outer frame (``"odom"``) the buffer's base poses place the robot in, else None."""
        return None if self.buffer is None else self.buffer.outer_frame

    def check_count(self, count: int, single: bool) -> None:
        """:class:`ShapeError` unless there is one configuration per point (``count`` points
        given as an (N, 3) array; ``single``: one point given as (3,))."""
        if self.Q is None:
            shape = np.shape(self.stamps)
            if single or shape != (count,):
                raise ShapeError(
                    f"stamp must be a scalar or have one stamp per point, shape ({count},), "
                    f"got {shape}"
                )
            return
        if single:
            raise ShapeError(f"per-row states take points of shape (N, 3), got {(3,)}")
        if self.Q.ndim != 2 or self.Q.shape[0] != count:
            raise ShapeError(
                f"resolve needs one configuration per point: Q of shape ({count}, "
                f"{self.robot.dof}), got {self.Q.shape}"
            )

    def chain(self, target: str, sensor: str) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
        """``(Ms, index, extra)``: ``T_target_sensor`` (M, 4, 4) [m] per distinct
        configuration, the (N,) row -> configuration map and the stamp fields of the
        ``Resolution`` (stamps form)."""
        if self.Q is None:
            st = self.stamps
            assert st is not None
            self.buffer.check_range(st)  # before np.unique: the message names the rows
            uniq, index = np.unique(st, return_inverse=True)
            index = index.reshape(-1)
            Ms, gb, ga = self.buffer.lookup_many(target, sensor, uniq)
            extra = {
                "stamp": readonly(st.copy()),
                "gap_before": readonly(gb[index]),
                "gap_after": readonly(ga[index]),
            }
            return Ms, index, extra
        frames = [target, sensor]
        mats = fk_batch(
            self.robot, self.Q, frames=frames, base_poses=self.base_poses,
            check_limits=self.check_limits,
        )  # fmt: skip
        return relative_batch(mats[:, 0], mats[:, 1]), np.arange(len(self.Q)), {}

    def configurations(self) -> list[tuple[Any, np.ndarray]]:
        """``(state, rows)`` per distinct configuration, for covariance: a
        one-configuration ``RobotState`` there and the point rows it serves."""
        if self.Q is not None:
            if self.base_poses is not None:
                raise ConfigurationError(
                    "noise= with per-row base poses: resolve each row's state "
                    "(robot.at(q, base_pose=...)) to propagate its noise"
                )
            at = self.robot.at
            return [(at(q, check_limits=False), np.array([k])) for k, q in enumerate(self.Q)]
        out = []
        assert self.stamps is not None
        uniq, index = np.unique(self.stamps, return_inverse=True)
        for k, t in enumerate(uniq):
            st = self.buffer.at(float(t))
            out.append((st, np.flatnonzero(index.reshape(-1) == k)))
        return out


def states(robot: Any, Q: Any, *, base_poses: Any = None, check_limits: bool = True) -> States:
    """One configuration per detection: row ``i`` of ``Q`` (N, dof), in
    ``robot.joint_names`` order [rad or m] (as ``fk_batch``), is the configuration at which
    detection ``i`` was taken; ``base_poses``: a floating base's per-row poses as
    ``fk_batch`` takes them ((N, 4, 4) ``T_base_root`` or (N, 7) xyz + xyzw). The values are
    checked (shape, real numbers, limits unless ``check_limits=False``) when the chain is
    computed, by ``fk_batch``."""
    A = np.asarray(Q) if isinstance(Q, np.ndarray) else np.array(Q, dtype=float)
    return States(robot, readonly(A.copy()), base_poses, bool(check_limits))
