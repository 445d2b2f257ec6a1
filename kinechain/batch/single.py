"""One configuration as a batch of one: the kernels that serve a robot's single queries.

:meth:`Robot.fk`, :meth:`~Robot.transform`, :meth:`~Robot.at`, :meth:`~Robot.jacobian`
and small :meth:`~Robot.fk_batch` calls all go through the :class:`SingleKernels` their
robot was given when it was built (:func:`kinechain.batch.robot_kernels.kernels_for`, with the backend
:func:`kinechain.batch.backend.choose` picks: numba when it imports, else numpy). Nothing
is process-global: two robots may hold different backends, and any number of threads may
share one robot's kernels (each call has its own output).

Every query has two steps. The *fast* step (:meth:`SingleKernels.poses`, ``relative``,
``poses_and_inverses``, ``jacobian``, ``batch``) takes what the caller passed, checks the
common inputs itself (a float64 array of shape (dof,), a dict of every joint by name) and
returns the result, or ``None`` where it does not apply (another input form, a value out of
bounds, an unknown frame, drift checks, a joint of several values): the numpy kernels always
return ``None`` here. The robot then validates the input (and raises its usual error) and
calls the *validated* step (:meth:`SingleKernels.all_poses`, ``frame_jacobian``), which
runs the same kernels on the validated values, or the batch path of one
(:func:`kinechain.batch.fk.fk_batch` and :func:`kinechain.batch.jacobian.jacobian_batch`
with N = 1) for a base pose, drift checks or a planar joint. Both steps give the bits of
``fk_batch``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.batch.fk import fk_batch
from kinechain.batch.jacobian import jacobian_batch
from kinechain.layout.robot_layout import RobotLayout

__all__ = ["SingleKernels", "base_columns"]


class SingleKernels:
    """The numpy kernels of single queries (see the module docstring): no fast step, and
    the validated step through the numpy batch path of one;
    :class:`~kinechain.batch.compiled_single.CompiledSingle` is the compiled one.

    Attributes:
        backend: ``"numpy"`` or ``"numba"``, what every call of these kernels runs on.
    """

    backend = "numpy"
    #: What the validated step's batch path of one is given as ``backend=``.
    batch_backend = "numpy"

    def warm_up(self, layout: RobotLayout) -> float:
        """Prepare every kernel ``layout``'s queries use, now; the seconds it took [s]
        (numpy has nothing to compile: 0.0)."""
        return 0.0

    # -------------------------------------------- the fast step: None where it does not apply
    def poses(self, layout: RobotLayout, joints: Any, check_limits: bool) -> np.ndarray | None:
        """``T_base_frame`` of every frame, (F, 4, 4) [m], or ``None``."""
        return None

    def poses_and_inverses(
        self, layout: RobotLayout, joints: Any, check_limits: bool
    ) -> np.ndarray | None:
        """Every frame's ``T_base_frame`` and its inverse, (2, F, 4, 4) [m], or ``None``."""
        return None

    def relative(
        self, layout: RobotLayout, joints: Any, target: str, source: str, check_limits: bool
    ) -> np.ndarray | None:
        """``T_target_source``, (4, 4) [m], or ``None``."""
        return None

    def jacobian(
        self, layout: RobotLayout, joints: Any, frame: str, expressed_in: str, check_limits: bool
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """``(J, poses)``: the (6, dof) Jacobian of ``frame``'s origin in ``expressed_in``'s
        axes and every frame's pose (F, 4, 4) [m], or ``None``."""
        return None

    def batch(
        self, layout: RobotLayout, Q: Any, frames: Any, check_limits: bool
    ) -> np.ndarray | None:
        """``fk_batch(Q, frames)`` of a small float64 batch, or ``None``."""
        return None

    # ------------------------------------------- the validated step: always an answer
    def all_poses(self, layout: RobotLayout, v: np.ndarray, base: np.ndarray | None) -> np.ndarray:
        """``T_base_frame`` of every frame, a new (F, 4, 4) [m], at validated joint values
        ``v`` (dof,) float64 and ``base`` (the floating base's ``(x, y, z, qx, qy, qz, qw)``,
        or ``None``: the identity)."""
        if base is None:
            M = self.poses(layout, v, False)
            if M is not None:
                return M
        bases = None if base is None else base[None, :]
        frames = layout.frame_names
        return fk_batch(
            layout, v[None, :], frames, None, np.float64, bases, False, self.batch_backend
        )[0]

    def frame_jacobian(
        self, layout: RobotLayout, v: np.ndarray, frame: str, expressed_in: str,
        base: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """``(J, poses)`` as :meth:`jacobian`, at validated joint values ``v`` (dof,) and
        ``base`` (as :meth:`all_poses`)."""
        if base is None:
            got = self.jacobian(layout, v, frame, expressed_in, False)
            if got is not None:
                return got
        bases = None if base is None else base[None, :]
        J = jacobian_batch(
            layout, v[None, :], frame, expressed_in=expressed_in, check_limits=False,
            base_poses=bases, backend=self.batch_backend,
        )[0]  # fmt: skip
        return J, self.all_poses(layout, v, base)


def base_columns(poses: np.ndarray, k: int, root: int) -> np.ndarray:
    """The six base columns of frame ``k``'s Jacobian in the base frame's axes, (6, 6):
    the velocity of its origin and its angular velocity per unit base twist ``(v_b, w_b)``,
    both given in the root link ``root``'s frame (Pinocchio's free-flyer velocity):
    ``v = R_r v_b - [p_k - p_r]x R_r w_b`` and ``w = R_r w_b``. ``poses``: (F, 4, 4) [m]."""
    R = poses[root, :3, :3]
    d = poses[k, :3, 3] - poses[root, :3, 3]
    cross = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[:3, 3:] = -cross @ R
    out[3:, 3:] = R
    return out
