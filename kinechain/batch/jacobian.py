"""Batched geometric Jacobians: ``J`` of one frame for N configurations at once.

:func:`jacobian_batch` returns an (N, 6, dof) array. Rows ``(vx, vy, vz, wx, wy, wz)``: the
velocity [m/s] of the *origin* of ``frame`` and its angular velocity [rad/s], per unit
joint rate ([rad/s] or [m/s]). Columns: :attr:`Robot.joint_names` order; a mimic joint
adds its multiplier times its own column to its (ultimate) leader's column; continuous
joints by their angle rate; joints not between the base and ``frame`` give zero columns.
A floating base's six base columns are not included (they are not joint values).

Expression frame: ``expressed_in=None`` (or the base frame) gives both halves in the base
frame, Pinocchio's ``LOCAL_WORLD_ALIGNED``; ``expressed_in=frame`` the body Jacobian,
Pinocchio's ``LOCAL``; any other frame E of the robot rotates both halves by ``R_E^T``
(the point stays the origin of ``frame``). This is :meth:`Robot.jacobian`'s convention
and the oracle's (:meth:`kinechain.verify.oracle.OracleTree.jacobian`).

Backends as :func:`~kinechain.batch.fk.fk_batch`: numba
(:mod:`kinechain.batch.jacobian_kernels`) or numpy; they agree to float64 rounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

import kinechain.constants as constants
from kinechain.batch.backend import choose
from kinechain.batch.checks import bounds, check_base, check_out, check_q
from kinechain.batch.numpy_backend import Scratch, chunk_poses
from kinechain.batch.plan import BatchPlan, batch_plan, check_frame_name, frame_chain
from kinechain.errors import ConfigurationError
from kinechain.layout.joint_types import AXIS_OF_KIND, PRISMATIC_KINDS, REVOLUTE_KINDS
from kinechain.layout.robot_layout import RobotLayout

__all__ = ["JacobianProgram", "jacobian_batch"]

_F64 = np.dtype(np.float64)
#: :func:`kinechain.batch.jacobian_kernels.ready`, once the compiled backend was first asked for.
_READY: list[Any] = []


@dataclass(frozen=True)
class JacobianProgram:
    """The joints a frame's Jacobian sums over, from a plan for ``(frame[, E])``.

    Attributes:
        jslot: plan slot of each driven joint between the base and the frame, (k,).
        jrev: whether each is revolute (else prismatic), (k,) bool.
        jcol: column of ``Q`` (the leader's for a mimic joint), (k,).
        jmul: mimic multiplier (1.0 when independent), (k,).
        jaxis: the axis (0, 1, 2) of an axis-aligned joint, -1 for an unaligned one, (k,).
        fslot, fM: the frame's slot (-1: the universe) and placement rows (12,) [m].
        eslot, eM: the expression frame's slot (-2: the base frame, no rotation) and
            placement rows (12,).
    """

    jslot: np.ndarray
    jrev: np.ndarray
    jcol: np.ndarray
    jmul: np.ndarray
    jaxis: np.ndarray
    fslot: int
    fM: np.ndarray
    eslot: int
    eM: np.ndarray


def _program(plan: BatchPlan, rotate: bool) -> JacobianProgram:
    chain = [
        int(s)
        for s in frame_chain(plan, 0)
        if plan.column[s] >= 0 and plan.kind[s] in REVOLUTE_KINDS + PRISMATIC_KINDS
    ]
    e = len(plan.frames) - 1
    return JacobianProgram(
        jslot=np.array(chain, np.int64),
        jrev=np.array([plan.kind[s] in REVOLUTE_KINDS for s in chain], np.bool_),
        jcol=np.array([plan.column[s] for s in chain], np.int64),
        jmul=np.array([plan.multiplier[s] for s in chain], np.float64),
        jaxis=np.array([AXIS_OF_KIND.get(int(plan.kind[s]), -1) for s in chain], np.int64),
        fslot=int(plan.frame_slot[0]),
        fM=np.ascontiguousarray(plan.frame_placement[0]),
        eslot=int(plan.frame_slot[e]) if rotate else -2,
        eM=np.ascontiguousarray(plan.frame_placement[e]),
    )


def jacobian_batch(
    robot: Any,
    Q: Any,
    frame: str,
    *,
    expressed_in: str | None = None,
    out: np.ndarray | None = None,
    check_limits: bool = True,
    base_poses: Any = None,
    backend: str = "auto",
) -> np.ndarray:
    """Geometric Jacobians of ``frame`` for N configurations, shape (N, 6, dof), float64.

    Args:
        robot: a loaded :class:`~kinechain.robot.model.Robot`, or its
            :class:`~kinechain.layout.robot_layout.RobotLayout` (read once).
        Q: joint values, shape (N, dof), :attr:`Robot.joint_names` order [rad or m].
        frame: the frame whose origin's velocity is wanted (link, sensor or base).
        expressed_in: ``None`` or the base frame: base-frame axes (Pinocchio's
            ``LOCAL_WORLD_ALIGNED``); ``frame``: body axes (``LOCAL``); any other frame.
        out: a writeable C-contiguous float64 array of shape (N, 6, dof); returned.
        check_limits: refuse values outside the URDF limits (``JointLimitError``).
        base_poses: floating base only: ``T_base_root`` per row, (N, 4, 4) or (N, 7).
        backend: ``"auto"``, ``"numpy"`` or ``"numba"``.

    Rows ``(vx, vy, vz, wx, wy, wz)`` [m/s, rad/s per unit joint rate]; columns in
    ``joint_names`` order, mimic joints folded into their leaders with their multipliers.

    ``benchmarks/bench_batch.py`` times it against a loop of Pinocchio's
    ``computeFrameJacobian`` (the kernel runs on every core).

    Raises:
        FrameNotFoundError: an unknown ``frame`` or ``expressed_in`` (with suggestions).
        ConfigurationError, JointLimitError, NotRigidError: bad ``Q`` or ``base_poses``,
            as :func:`~kinechain.batch.fk.fk_batch`.
        ShapeError: ``out`` of the wrong shape, dtype or layout.
        MissingDependencyError: ``backend="numba"`` without numba installed.
    """
    layout = robot if isinstance(robot, RobotLayout) else robot.layout
    plan, rotate = _plan(layout, frame, expressed_in)
    which = choose(backend, "jacobian_batch")
    jp = plan.derived(f"jacobian{int(rotate)}", lambda: _program(plan, rotate))
    if which == "numba" and backend == "auto" and not _ready(layout, plan, jp, Q):
        which = "numpy"  # the compiled kernels are being built: the numpy path serves
    A = check_q(layout, Q, check_limits, compiled=which == "numba")
    n, dof = A.shape
    base = check_base(layout, base_poses, n)
    result = np.empty((n, 6, dof)) if out is None else check_out(out, (n, 6, dof), _F64)
    if n == 0 or dof == 0:
        result[...] = 0.0
        return result
    if out is not None and np.may_share_memory(A, result):
        A = A.copy()
    if which == "numba":
        _run_numba(plan, jp, A, base, result)
    else:
        _jacobian_numpy(plan, jp, A, base, result)
    return result


def _plan(layout: Any, frame: Any, expressed_in: Any) -> tuple[BatchPlan, bool]:
    """The plan for ``(frame[, expressed_in])`` and whether the result is rotated."""
    check_frame_name(layout, frame)
    rotate = expressed_in is not None and expressed_in != layout.base_frame
    if rotate:
        check_frame_name(layout, expressed_in, "expressed_in")
    plan = batch_plan(layout, (frame, expressed_in) if rotate else (frame,))
    if plan.unsupported:
        raise ConfigurationError(
            f"{layout.robot} has joints jacobian_batch cannot drive from Q: "
            f"{', '.join(plan.unsupported)}"
        )
    return plan, rotate


def _ready(layout: Any, plan: BatchPlan, jp: JacobianProgram, Q: Any) -> bool:
    """Whether the compiled kernels of this call can run now (loaded, cached, or compiled now
    by the compile policy, :mod:`kinechain.compiling`); else the numpy path serves."""
    if not _READY:  # bound once: importing the kernels needs numba
        from kinechain.batch.jacobian_kernels import ready

        _READY.append(ready)
    try:
        n = len(Q)
    except TypeError:  # not a sequence: check_q refuses it
        n = 0

    def args() -> tuple[tuple, tuple]:  # one row's arguments, to type them
        A = np.zeros((1, layout.dof))
        out = np.empty((1, 6, layout.dof))
        return (A, *bounds(layout, True)), _numba_args(plan, jp, A, None, out)

    return _READY[0](n, args)


def _numba_args(
    plan: BatchPlan, jp: JacobianProgram, A: np.ndarray, base: Any, out: np.ndarray
) -> tuple:
    """The Jacobian kernels' arguments for rows ``A`` (N, dof) into ``out`` (N, 6, dof)."""
    from kinechain.batch.kernels import plan_args

    pa = plan_args(plan, A, base, constants.REPROJECT_THRESHOLD)
    # plan_args: (dof, b, has_base, kind, parent, M, axis, col, mul, off, check,
    #             fslot, fM, fident, fcheck, thr, slow_trig); the chunk kernel gets no frames
    return (
        len(A), A.reshape(-1), *pa[:11], pa[15], pa[16],
        jp.jslot, jp.jrev, jp.jcol, jp.jmul, jp.jaxis, jp.fslot, jp.fM, jp.eslot, jp.eM, out.reshape(-1),
    )  # fmt: skip


def _run_numba(
    plan: BatchPlan, jp: JacobianProgram, A: np.ndarray, base: Any, out: np.ndarray
) -> None:
    from kinechain.batch.jacobian_kernels import jacobian_numba
    from kinechain.batch.kernels import PARALLEL_MIN

    jacobian_numba(_numba_args(plan, jp, A, base, out), len(A), PARALLEL_MIN)


def _jacobian_numpy(
    plan: BatchPlan, jp: JacobianProgram, Q: np.ndarray, base: Any, out: np.ndarray
) -> None:
    dof = Q.shape[1]
    for i0, i1, scratch in chunk_poses(plan, Q, base, 6 * dof):
        out[i0:i1] = _chunk_jacobian(plan, jp, scratch, dof)


def _pose(scratch: Scratch, slot: int, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R (n, 3, 3), t (n, 3)) of (slot pose) @ M over the chunk; slot -1: the universe."""
    P = scratch.universe if slot < 0 else scratch.slots[slot]  # P[m, r, i] = T_i[r, m]
    R = P[:3].transpose(2, 1, 0)
    t = P[3].T
    M3 = M.reshape(3, 4)
    return R @ M3[:, :3], t + R @ M3[:, 3]


def _chunk_jacobian(plan: BatchPlan, jp: JacobianProgram, scratch: Scratch, dof: int) -> np.ndarray:
    """The (n, 6, dof) Jacobians of one chunk from its slot poses."""
    n = scratch.n
    J = np.zeros((n, 6, dof))
    _, p = _pose(scratch, jp.fslot, jp.fM)
    for s, rev, c, mu in zip(jp.jslot, jp.jrev, jp.jcol, jp.jmul):
        P = scratch.slots[s]
        R, o = P[:3].transpose(2, 1, 0), P[3].T
        a = R @ plan.axis[s]  # (n, 3): the joint axis in the base frame
        if rev:
            J[:, :3, c] += mu * np.cross(a, p - o)
            J[:, 3:, c] += mu * a
        else:
            J[:, :3, c] += mu * a
    if jp.eslot >= -1:
        RE, _ = _pose(scratch, jp.eslot, jp.eM)
        RT = np.swapaxes(RE, 1, 2)
        J[:, :3] = RT @ J[:, :3]
        J[:, 3:] = RT @ J[:, 3:]
    return J
