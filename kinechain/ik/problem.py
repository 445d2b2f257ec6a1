"""One inverse-kinematics problem as the solver's arrays: the frame's chain packed from the
batch plan, the free columns, the bounds, and the target in the chain's own base.

The chain is the batch plan of the one frame (:func:`kinechain.batch.plan.batch_plan`),
packed once per plan (:meth:`BatchPlan.derived`) in the layout :mod:`kinechain.ik.lm`
reads. A floating base is held: the plan's free-flyer slot is the identity, so the chain's
poses are ``T_root_frame``, and a target given in the base frame (``"world"``) is turned
into the root link's frame by the start's base pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.batch.plan import batch_plan
from kinechain.constants import MAX_MAGNITUDE, ORTHOGONALITY_TOLERANCE
from kinechain.errors import (
    ConfigurationError,
    FrameMismatchError,
    JointNotFoundError,
    NotRigidError,
)
from kinechain.ik.lm import HEAD, SLOT, chain_pose
from kinechain.layout.joint_types import JOINT_TYPES
from kinechain.layout.robot_layout import RobotLayout
from kinechain.transform import Transform

__all__ = [
    "Chain",
    "Problem",
    "chain_of",
    "check_target",
    "free_mask",
    "prepare",
    "rigid_rows",
    "root_from_reference",
    "target_rows",
]


@dataclass(frozen=True, eq=False)
class Chain:
    """A frame's chain packed for :mod:`kinechain.ik.lm`.

    Attributes:
        frame: the frame.
        prog: the packed program (read-only float64).
        columns: the value columns that move the frame (sorted, read-only int64).
        bounds: (4, dof): clamp lower, upper (``-inf, inf``: an angle wrapped to one
            turn), sampling lower, upper [rad or m], read-only.
    """

    frame: str
    prog: np.ndarray
    columns: np.ndarray
    bounds: np.ndarray


def _pack(layout: RobotLayout, frame: str) -> Chain:
    plan = batch_plan(layout, (frame,))
    if plan.unsupported:  # pragma: no cover - a Robot's layout has none
        raise ConfigurationError(
            f"{layout.robot}: joints {list(plan.unsupported)} cannot be solved"
        )
    nj = plan.num_joints
    prog = np.zeros(HEAD + SLOT * nj)
    prog[0], prog[1] = nj, plan.frame_slot[0]
    prog[2:14] = plan.frame_placement[0]
    for j in range(nj):
        b = HEAD + SLOT * j
        prog[b : b + 3] = plan.kind[j], plan.parent[j], plan.column[j]
        prog[b + 3 : b + 15] = plan.placement[j]
        prog[b + 15 : b + 18] = plan.axis[j]
        prog[b + 18], prog[b + 19] = plan.multiplier[j], plan.offset[j]
    prog.flags.writeable = False
    columns = np.unique(plan.column[plan.column >= 0]).astype(np.int64)
    columns.flags.writeable = False
    return Chain(frame, prog, columns, _bounds(layout))


def _bounds(layout: RobotLayout) -> np.ndarray:
    units = [JOINT_TYPES[layout.joints[n].type].unit for n in layout.joint_names]
    angular = np.array([u == "rad" for u in units], bool)
    lo, hi = layout.lower, layout.upper
    wrap = angular & ~np.isfinite(lo) & ~np.isfinite(hi)  # wrapped to one turn
    lo = np.where(wrap, -np.inf, np.where(np.isfinite(lo), lo, -MAX_MAGNITUDE))
    hi = np.where(wrap, np.inf, np.where(np.isfinite(hi), hi, MAX_MAGNITUDE))
    slo, shi = layout.sampling_bounds()
    bounds = np.ascontiguousarray(np.vstack((lo, hi, slo, shi)).reshape(4, -1), np.float64)
    bounds.flags.writeable = False
    return bounds


def chain_of(layout: RobotLayout, frame: str) -> Chain:
    """The (cached) packed chain of ``frame`` (FrameNotFoundError for an unknown one)."""
    return _plan_chain(layout, frame)[1]


def _plan_chain(layout: RobotLayout, frame: str) -> tuple[Any, Chain]:
    """``(the batch plan of frame, its packed chain)``, both cached."""
    plan = batch_plan(layout, (frame,))
    return plan, plan.derived("ik_chain", lambda: _pack(layout, frame))


def free_mask(layout: RobotLayout, free: Any) -> np.ndarray:
    """(dof,) bool: the independent joints allowed to move (``None``: every one). Unknown
    names raise JointNotFoundError (nearest names); a mimic joint a ConfigurationError."""
    mask = np.zeros(layout.dof, bool)
    if free is None:
        mask[:] = True
        return mask
    if isinstance(free, (str, bytes)) or not isinstance(free, Sequence | set | frozenset):
        raise ConfigurationError(
            f"free must be a sequence of joint names, got {free!r:.60}; pass free=[{free!r:.40}]"
        )
    index = {n: k for k, n in enumerate(layout.joint_names)}
    for name in free:
        if name in index:
            mask[index[name]] = True
        elif name in layout.mimic_joint_names:
            leader = layout.joint_names[layout.joints[name].column]
            raise ConfigurationError(
                f'{layout.robot}: joint "{name}" is a mimic joint (it follows "{leader}"); '
                f'free takes independent joints: free=[..., "{leader}"]'
            )
        elif isinstance(name, str) and f"{name}:x" in index:  # a planar joint: its three
            for c in ("x", "y", "yaw"):
                mask[index[f"{name}:{c}"]] = True
        else:
            raise JointNotFoundError.for_name(name, layout.robot, layout.joint_names)
    return mask


@dataclass(frozen=True, eq=False)
class Problem:
    """One frame's problem: the chain, the free columns on it, the bounds, the base pose.

    Attributes:
        chain: the frame's :class:`Chain`.
        idx: ``[n, the n free columns on the chain, each column's free index or -1]``.
        bounds: (4, dof): clamp lower, upper (``-inf, inf``: an angle wrapped to one turn),
            sampling lower, upper [rad or m].
        base: ``T_base_root`` (4, 4) of a floating base (the start's), else None.
    """

    chain: Chain
    idx: np.ndarray
    bounds: np.ndarray
    base: np.ndarray | None

    @property
    def free_count(self) -> int:
        """Number of free columns on the chain."""
        return int(self.idx[0])


def prepare(layout: RobotLayout, frame: str, mask: np.ndarray, base: np.ndarray | None) -> Problem:
    """The :class:`Problem` of ``frame`` with the free ``mask`` (dof,) and a floating base's
    ``T_base_root`` ``base`` (4, 4) or None. ConfigurationError when no free joint moves it."""
    plan, chain = _plan_chain(layout, frame)
    idx = plan.derived("ik_idx:" + mask.tobytes().hex(), lambda: _free_index(layout, chain, mask))
    return Problem(chain, idx, chain.bounds, base)


def _free_index(layout: RobotLayout, chain: Chain, mask: np.ndarray) -> np.ndarray:
    """``[n, the n free columns on the chain, each column's free index or -1]`` (shared: never
    written)."""
    cols = np.array([c for c in chain.columns if mask[c]], np.int64)
    if not len(cols):
        moving = [layout.joint_names[c] for c in chain.columns]
        raise ConfigurationError(
            f'{layout.robot}: no free joint moves frame "{chain.frame}"'
            + (f"; free=... must name one of {moving}" if moving else " (it is fixed to the base)")
        )
    fidx = np.full(layout.dof, -1, np.int64)
    fidx[cols] = np.arange(len(cols))
    # left writeable: the compiled solver's cached signatures take a writeable index
    return np.concatenate(([len(cols)], cols, fidx)).astype(np.int64)


def root_from_reference(
    layout: RobotLayout, problem: Problem, ref: str, v: np.ndarray
) -> np.ndarray:
    """``T_root_ref`` (4, 4) at values ``v``: the pose of the target's frame in the chain's
    base. ConfigurationError when a free joint moves ``ref`` (a target must be given in a
    frame the solve does not move)."""
    if layout.floating_base and ref == layout.base_frame:
        assert problem.base is not None
        R, p = problem.base[:3, :3], problem.base[:3, 3]
        T_root_base = np.eye(4)  # the rigid inverse
        T_root_base[:3, :3], T_root_base[:3, 3] = R.T, -(R.T @ p)
        return T_root_base
    chain = chain_of(layout, ref)
    fidx = problem.idx[1 + problem.free_count :]
    moving = [layout.joint_names[c] for c in chain.columns if fidx[c] >= 0]
    if moving:
        raise ConfigurationError(
            f'{layout.robot}: the target is given in frame "{ref}", which the free joints '
            f'{moving} move; give it in the base frame "{layout.base_frame}" '
            "(T_base_frame) or hold those joints (free=[...] without them)"
        )
    F = np.empty(12)
    chain_pose(chain.prog, np.ascontiguousarray(v, np.float64), F)
    T = np.eye(4)
    T[:3, :] = F.reshape(3, 4)
    return T


def target_rows(T_root_targets: np.ndarray) -> np.ndarray:
    """(N, 12): the rows of each (N, 4, 4) target's 3x4, C-contiguous."""
    return np.ascontiguousarray(T_root_targets[:, :3, :].reshape(-1, 12))


def rigid_rows(M: np.ndarray, what: str) -> None:
    """Each (N, 4, 4) matrix of M is a rigid transform (finite, ``[0 0 0 1]`` last row,
    ``||R^T R - I||_F <= ORTHOGONALITY_TOLERANCE``, ``det R > 0``), else a NotRigidError
    naming the first row that is not."""
    R = M[:, :3, :3]
    with np.errstate(invalid="ignore", over="ignore"):
        drift = np.linalg.norm(np.swapaxes(R, 1, 2) @ R - np.eye(3), axis=(1, 2))
        bad = ~np.isfinite(M).all(axis=(1, 2)) | ~(drift <= ORTHOGONALITY_TOLERANCE)
        bad |= ~(np.linalg.det(R) > 0) | (np.abs(M[:, 3] - (0.0, 0.0, 0.0, 1.0)).max(axis=1) > 0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise NotRigidError(
            f"{what}[{k}] is not a rigid transform (||R^T R - I||_F = {drift[k]:.3g}, "
            f"last row {M[k, 3].tolist()}); give [R | t; 0 0 0 1] with R in SO(3)",
            float(drift[k]),
        )


def check_target(layout: RobotLayout, target: Any, frame: str) -> Transform:
    """``target`` as a labelled ``T_<ref>_<frame>`` Transform in metres, ``ref`` a frame of
    the robot; else a FrameMismatchError saying which label does not fit."""
    if not isinstance(target, Transform):
        raise FrameMismatchError(
            f"target must be a labelled Transform T_<frame of {layout.robot}>_{frame}, got "
            f"{type(target).__name__}; build one with kc.Transform.from_matrix(M, "
            f'to_frame="{layout.base_frame}", from_frame="{frame}")'
        )
    if target.from_frame != frame:
        raise FrameMismatchError(
            f"target is T_{target.to_frame}_{target.from_frame}, a pose of frame "
            f'"{target.from_frame}", but the frame to solve is "{frame}"; label the target '
            f'from_frame="{frame}" or solve for frame "{target.from_frame}"'
        )
    if not layout.has_frame(target.to_frame):
        raise FrameMismatchError(
            f'target is given in frame "{target.to_frame}", which is not a frame of '
            f"{layout.robot}; give T_{layout.base_frame}_{frame} (its base frame) or "
            "T_<any of its frames>_" + frame
        )
    return target if target.unit == "m" else target.to_unit("m")
