"""Batched forward kinematics: poses of chosen frames for N configurations at once.

:func:`fk_batch` takes ``Q`` of shape (N, dof), joint values in
:attr:`Robot.joint_names` order with the meaning :meth:`Robot.fk` gives them
(revolute and continuous joints an angle [rad], prismatic a distance [m], mimic
joints derived from their leader), and returns one array (N, len(frames), 4, 4):
``T_base_frame`` for each configuration and frame, unit m.

The kinematic tree is read once per robot (and per frame selection) from the
Pinocchio model into a :class:`BatchPlan`: the joints the requested frames
need, each with its parent, placement ``jointPlacements[j]``, motion type and
axis, and the column of ``Q`` (or the mimic leader's column with multiplier and
offset) that drives it. Two backends evaluate a plan and agree to float64
rounding:

* ``"numpy"``, always available: struct-of-arrays over a chunk of
  configurations; each joint is one small GEMM (``placement^T`` against the
  parent's 3x4 poses laid out column-major over the chunk) plus a handful of
  elementwise operations with the joint's (cos, sin) or displacement.
* ``"numba"``, when numba is installed (:mod:`kinechain.batch.kernels`): the same
  struct-of-arrays scheme compiled and vectorized over chunks of 128
  configurations, chunks in parallel, each frame's 4x4 written straight into
  ``out``. About 5x faster than numpy for all links, and the only path that
  meets the per-configuration targets (see ``benchmarks/bench_batch.py``).

``backend="auto"`` (the default) takes numba when it imports, else numpy.

Memory: besides the output (and a float64 copy of ``Q`` when it is not one
already), each backend holds only a per-chunk scratch whose size does not grow
with N: numba ``(joints + 1) x 12 x 128`` doubles per thread, numpy at most
``(joints + 3) x 12 x chunk`` doubles, the chunk sized to stay below the output.
``Q`` overlapping ``out`` is copied first.

Threads and processes (``docs/threads.md``): :func:`fk_batch` may be called from any
number of threads at once, and a process may fork, spawn or forkserver after any call.
Plans and limit bounds are cached in this module per robot (identity-keyed, dropped
with the robot), built under a lock and published whole; every call has its own
scratch. The numba backend's threading layer and its parallel-region guard are
described in :mod:`kinechain.batch.kernels`.

Drift: composing a rotation rounds by at most ~4e-15 in ``||R^T R - I||_F``
per joint in float64 (two 3x3 products, each ``<= 3 * 3u`` with ``u = 2^-53``,
plus the joint's own (cos, sin) rounding). The plan therefore measures
``||R^T R - I||_F`` of every joint pose whose depth is a multiple of
:data:`DRIFT_CHECK_DEPTH` and of every output frame at least that deep, and
re-projects (SVD) any past :data:`~kinechain.constants.REPROJECT_THRESHOLD`;
in between, at most ``DRIFT_CHECK_DEPTH`` compositions cannot reach it
(32 x 4e-15 = 1.3e-13). Placements themselves are re-projected when building
the plan if they drift past the threshold. No registry robot is deep enough
for a check to run; a long chain is.

Output in float32 (``dtype=np.float32``) is computed in float64 and rounded
once on the store, so its error is float32 rounding of each entry
(``<= 2^-24 |x|``, ~6e-8 relative).
"""

from __future__ import annotations

import threading
import time
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from kinechain import constants
from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import (
    ConfigurationError,
    JointLimitError,
    MissingDependencyError,
    NotRigidError,
    ShapeError,
)
from kinechain.transform import reproject_rotation

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.robot.model import Robot

__all__ = [
    "BACKENDS",
    "BatchPlan",
    "DRIFT_CHECK_DEPTH",
    "batch_plan",
    "bench",
    "fk_batch",
    "numba_available",
    "sensor_poses_batch",
]

#: Backends :func:`fk_batch` accepts.
BACKENDS = ("auto", "numpy", "numba")

#: Joint poses this many compositions deep (and multiples), and output frames at
#: least this deep, have their rotation drift measured and re-projected past
#: ``REPROJECT_THRESHOLD`` [compositions]. See the module docstring for the bound.
DRIFT_CHECK_DEPTH = 32

#: Configurations per chunk of the numpy backend (at most): its scratch stays a few MB.
NUMPY_CHUNK = 2048
#: The smallest chunk the numpy backend takes when N allows (fewer calls per configuration).
NUMPY_MIN_CHUNK = 256

#: Output dtypes :func:`fk_batch` writes.
_DTYPES = (np.dtype(np.float64), np.dtype(np.float32))

#: Cached plans per robot (frame selections) before the cache is cleared.
_MAX_CACHED_PLANS = 64

# Motion kinds. Revolute kinds 0-3, prismatic 4-7; an aligned axis is x, y, z = 0, 1, 2.
RX, RY, RZ, RU, PX, PY, PZ, PU, FREE = range(9)
_REVOLUTE = (RX, RY, RZ, RU)

#: Pinocchio joint model short names -> motion kind (continuous RUB* move like revolute;
#: their (cos, sin) configuration is built here from the angle directly).
_SHORTNAME_KIND = {
    "JointModelRX": RX,
    "JointModelRY": RY,
    "JointModelRZ": RZ,
    "JointModelRUBX": RX,
    "JointModelRUBY": RY,
    "JointModelRUBZ": RZ,
    "JointModelRevoluteUnaligned": RU,
    "JointModelRevoluteUnboundedUnaligned": RU,
    "JointModelPX": PX,
    "JointModelPY": PY,
    "JointModelPZ": PZ,
    "JointModelPrismaticUnaligned": PU,
    "JointModelFreeFlyer": FREE,
}
_AXIS_OF_KIND = {RX: 0, RY: 1, RZ: 2, PX: 0, PY: 1, PZ: 2}


# ------------------------------------------------------------------------- the plan


@dataclass(frozen=True, eq=False)
class BatchPlan:
    """What :func:`fk_batch` evaluates for one robot and frame selection.

    Joint arrays have one row per needed Pinocchio joint, parents before children
    (a "slot"); frame arrays one row per requested frame, in the order requested.

    Attributes:
        frames: the requested frame names.
        joint_ids: Pinocchio joint id of each slot.
        joint_names: Pinocchio joint name of each slot.
        parent: slot of each joint's parent, -1 for the universe (the base frame).
        kind: motion kind (``RX``..``PU``, ``FREE``) of each slot.
        placement: ``T_parent_joint`` of each slot, rows of its 3x4, shape (nj, 12) [m].
        axis: unit motion axis of each slot in its joint frame, shape (nj, 3).
        column: column of ``Q`` driving each slot (the leader's for a mimic joint),
            -1 for the free-flyer root (driven by ``base_poses``).
        multiplier, offset: joint value = multiplier * Q[:, column] + offset.
        depth: compositions from the base to each slot (1 for a child of the universe).
        check: slots whose rotation drift is measured (depth a multiple of DRIFT_CHECK_DEPTH).
        frame_slot: slot each frame is attached to, -1 for the universe.
        frame_placement: ``T_joint_frame`` of each frame, rows of its 3x4, (F, 12) [m].
        frame_identity: frames whose placement is exactly the identity.
        frame_check: frames whose rotation drift is measured (depth >= DRIFT_CHECK_DEPTH).
        unsupported: joints no column of ``Q`` drives (a URDF floating or planar joint).
    """

    frames: tuple[str, ...]
    joint_ids: np.ndarray
    joint_names: tuple[str, ...]
    parent: np.ndarray
    kind: np.ndarray
    placement: np.ndarray
    axis: np.ndarray
    column: np.ndarray
    multiplier: np.ndarray
    offset: np.ndarray
    depth: np.ndarray
    check: np.ndarray
    frame_slot: np.ndarray
    frame_placement: np.ndarray
    frame_identity: np.ndarray
    frame_check: np.ndarray
    unsupported: tuple[str, ...]
    cache: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def num_joints(self) -> int:
        """Number of slots."""
        return len(self.joint_ids)

    @property
    def max_depth(self) -> int:
        """Deepest slot (0 when no joint is needed)."""
        return int(self.depth.max()) if len(self.depth) else 0


def _drift(R: np.ndarray) -> float:
    return float(np.linalg.norm(R.T @ R - np.eye(3)))


def _clean_placement(T: np.ndarray) -> np.ndarray:
    """The 3x4 rows of a placement (4, 4), its rotation re-projected past the threshold."""
    T = np.array(T, dtype=float)
    if _drift(T[:3, :3]) > constants.REPROJECT_THRESHOLD:
        T[:3, :3] = reproject_rotation(T[:3, :3])
    return T[:3, :].reshape(12)


class _RobotCache:
    """Per-robot values, keyed by identity, dropped with the robot; thread-safe.

    Readers take one reference (a lock-free ``dict.get``); a value is built by
    ``build`` under the lock and published with one assignment, so no thread ever
    sees a half-built value. Nothing is stored on the robot itself.
    """

    def __init__(self) -> None:
        self._lock = threading.RLock()  # a weakref callback may run while it is held
        self._entries: dict[int, tuple[weakref.ref[Any], Any]] = {}

    def get(self, robot: Robot) -> Any:
        entry = self._entries.get(id(robot))
        if entry is None or entry[0]() is not robot:
            return None
        return entry[1]

    def put(self, robot: Robot, value: Any) -> None:
        key = id(robot)
        entries = self._entries

        def drop(ref: weakref.ref[Any], key: int = key) -> None:
            if entries.get(key, (None,))[0] is ref:
                entries.pop(key, None)

        with self._lock:
            entries[key] = (weakref.ref(robot, drop), value)

    def get_or_build(self, robot: Robot, valid: Any, build: Any) -> Any:
        """The cached value if ``valid(value)``, else ``build()`` stored (under the lock)."""
        value = self.get(robot)
        if value is not None and valid(value):
            return value
        with self._lock:
            value = self.get(robot)
            if value is None or not valid(value):
                value = build()
                self.put(robot, value)
            return value


#: robot -> (its frame placements array, drift settings, {frame key: BatchPlan}).
_PLANS = _RobotCache()
#: robot -> (its lower limits array, lower bound, upper bound) of Q values (see _bounds).
_LIMITS = _RobotCache()


def batch_plan(robot: Robot, frames: Sequence[str] | None = None) -> BatchPlan:
    """The (cached) :class:`BatchPlan` of ``robot`` for ``frames`` (default: its links).

    Raises :class:`FrameNotFoundError` for an unknown frame (via ``robot.frame_index``).
    The cache is thread-safe, lives in this module (keyed by the robot, dropped with
    it) and is rebuilt when the robot's frames change (a sensor attached later).
    """
    key = None if frames is None else tuple(frames)
    for f in key or ():
        if not isinstance(f, str):
            robot.frame_index(f)  # FrameNotFoundError (before hashing an odd key)
    settings = (DRIFT_CHECK_DEPTH, constants.REPROJECT_THRESHOLD)
    placements = robot._frame_placement  # replaced when a frame is added

    def valid(c: tuple[Any, ...]) -> bool:
        return c[0] is placements and c[1] == settings and len(c[2]) < _MAX_CACHED_PLANS

    cache = _PLANS.get_or_build(robot, valid, lambda: (placements, settings, {}))
    plan = cache[2].get(key)
    if plan is None:
        built = _build_plan(robot, robot.link_names if key is None else key)
        with _PLANS._lock:  # the first plan built for a key wins; every caller gets it
            plan = cache[2].setdefault(key, built)
    return plan


def _build_plan(robot: Robot, frames: tuple[str, ...]) -> BatchPlan:
    model = robot.model
    fidx = [robot.frame_index(f) for f in frames]  # FrameNotFoundError with suggestions
    parents = list(model.parents)
    needed: set[int] = set()
    for k in fidx:
        j = int(robot._frame_parent[k])
        while j > 0 and j not in needed:
            needed.add(j)
            j = parents[j]
    ids = sorted(needed)  # Pinocchio numbers parents before children
    slot = {j: s for s, j in enumerate(ids)}
    mimic = {n: i for i, n in enumerate(robot.mimic_joint_names)}
    nj = len(ids)
    parent = np.full(nj, -1, np.int64)
    kind = np.zeros(nj, np.int64)
    placement = np.zeros((nj, 12))
    axis = np.zeros((nj, 3))
    column = np.full(nj, -1, np.int64)
    mul = np.ones(nj)
    off = np.zeros(nj)
    depth = np.zeros(nj, np.int64)
    names: list[str] = []
    unsupported: list[str] = []
    for s, j in enumerate(ids):
        name = str(model.names[j])
        names.append(name)
        jm = model.joints[j]
        short = jm.shortname()
        p = parents[j]
        parent[s] = slot[p] if p > 0 else -1
        depth[s] = 1 + (depth[parent[s]] if p > 0 else 0)
        placement[s] = _clean_placement(model.jointPlacements[j].homogeneous)
        k = _SHORTNAME_KIND.get(short)
        if k is None:
            unsupported.append(f"{name} ({short})")
            continue
        kind[s] = k
        if k in _AXIS_OF_KIND:
            axis[s, _AXIS_OF_KIND[k]] = 1.0
        elif k in (RU, PU):
            # the joint's motion subspace S (6 x 1): angular part for revolute, linear for
            # prismatic (the Python bindings expose no .axis for every unaligned model)
            jd = jm.createData()
            jm.calc(jd, robot._q0)
            S = np.array(jd.S, dtype=float).reshape(6)
            a = S[3:] if k == RU else S[:3]
            axis[s] = a / np.linalg.norm(a)
        if k == FREE:
            if not (robot.floating_base and j == 1):
                unsupported.append(f"{name} (floating)")
            continue
        if name in robot._index:
            column[s] = robot._index[name]
        elif name in mimic:
            i = mimic[name]
            column[s] = int(robot._mm_k[i])
            mul[s] = float(robot._mm_mul[i])
            off[s] = float(robot._mm_off[i])
        else:  # pragma: no cover - every scalar Pinocchio joint is independent or mimic
            unsupported.append(f"{name} ({short})")
    fslot = np.array([slot.get(int(robot._frame_parent[k]), -1) for k in fidx], np.int64)
    fplace = np.array([_clean_placement(robot._frame_placement[k]) for k in fidx]).reshape(-1, 12)
    ident = np.array([np.array_equal(p, np.eye(4)[:3].reshape(12)) for p in fplace], bool)
    fdepth = np.array([depth[s] if s >= 0 else 0 for s in fslot], np.int64)
    check = (depth > 0) & (depth % DRIFT_CHECK_DEPTH == 0)
    fcheck = fdepth >= DRIFT_CHECK_DEPTH
    arrays = (parent, kind, placement, axis, column, mul, off, depth, check, fslot, fplace, ident)
    for a in arrays + (fcheck,):
        a.flags.writeable = False
    return BatchPlan(
        frames,
        np.array(ids, np.int64),
        tuple(names),
        parent,
        kind,
        placement,
        axis,
        column,
        mul,
        off,
        depth,
        check,
        fslot,
        fplace,
        ident,
        fcheck,
        tuple(unsupported),
    )


# ------------------------------------------------------------------- input checks


def _check_q(robot: Robot, Q: Any, check_limits: bool, compiled: bool = False) -> np.ndarray:
    """``Q`` as a C-contiguous float64 (N, dof) array, every value real, finite, within
    ``MAX_MAGNITUDE`` and (with ``check_limits``) within limits; ``compiled`` scans it
    with the numba kernel. The result may be ``Q`` itself: never write to it."""
    dof = robot.dof
    A = real_array(Q, f"{robot.name}: Q", f"shape (N, {dof}) in joint_names order")
    if A.ndim != 2 or A.shape[1] != dof:
        hint = " (one configuration: pass Q[None, :])" if A.shape == (dof,) else ""
        raise ConfigurationError(
            f"{robot.name}: Q must have shape (N, {dof}), joint values in joint_names order "
            f"{list(robot.joint_names)}; got shape {A.shape}{hint}"
        )
    _refuse_bool_items(robot, Q, A)
    A = np.ascontiguousarray(A, dtype=np.float64)
    if not A.flags.writeable:  # one array type for the compiled kernel (no recompilation)
        A = A.copy()
    if A.size == 0:
        return A
    lo, hi = _bounds(robot, check_limits)
    if compiled:
        from kinechain.batch.kernels import first_bad_value

        bad = first_bad_value(A, lo, hi) >= 0
    else:
        bad = not ((A >= lo) & (A <= hi)).all()  # NaN fails both comparisons
    if bad:
        _raise_bad_q(robot, A, check_limits)
    return A


#: numpy dtype kinds accepted as joint values: signed and unsigned integers, floats.
_REAL_KINDS = "iuf"
_KIND_NAMES = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes"}


def real_array(values: Any, what: str, want: str) -> np.ndarray:
    """``values`` as an array of real numbers (int or float dtype), not yet converted.

    Refuses (:class:`ConfigurationError`, naming ``what``) booleans, complex numbers,
    strings, objects and ragged sequences: none is silently converted (complex would
    lose its imaginary part, ``True`` would be 1.0, ``"0.5"`` parsed).
    """
    try:
        A = np.asarray(values)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(f"{what} must be numbers, {want}: {exc}") from None
    if A.dtype.kind not in _REAL_KINDS:
        kind = _KIND_NAMES.get(A.dtype.kind, f"{A.dtype} values")
        fix = "; pass values.real if the imaginary parts are zero" if A.dtype.kind == "c" else ""
        raise ConfigurationError(
            f"{what} must be real numbers (int or float), {want}; got {kind} (dtype {A.dtype}){fix}"
        )
    return A


def _refuse_bool_items(robot: Robot, Q: Any, A: np.ndarray) -> None:
    """A nested sequence mixing booleans with numbers converts them silently: refuse."""
    if isinstance(Q, np.ndarray) or A.size == 0:
        return
    items = np.asarray(Q, dtype=object).reshape(A.shape)
    flat = items.reshape(-1).tolist()
    for k, x in enumerate(flat):
        if isinstance(x, (bool, np.bool_)):
            i, j = divmod(k, A.shape[1])
            raise ConfigurationError(
                f'{robot.name}: Q row {i}: joint "{robot.joint_names[j]}" is the boolean {x}; '
                "joint values must be numbers [rad or m], not True/False"
            )


def _bounds(robot: Robot, check_limits: bool) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint bounds of Q values: the URDF limits (with ``LIMIT_SLACK``) when
    ``check_limits``, and always ``+-MAX_MAGNITUDE`` (as :meth:`Robot.values`)."""
    lower = robot._lower  # replaced, never written, when limits change

    def build() -> tuple[np.ndarray, ...]:
        from kinechain.robot.model import LIMIT_SLACK

        big = constants.MAX_MAGNITUDE
        lo = np.maximum(robot._lower - LIMIT_SLACK, -big)
        hi = np.minimum(robot._upper + LIMIT_SLACK, big)
        full = (np.full(robot.dof, -big), np.full(robot.dof, big))
        for a in (lo, hi) + full:
            a.flags.writeable = False
        return (lower, lo, hi) + full

    lim = _LIMITS.get_or_build(robot, lambda c: c[0] is lower, build)
    return (lim[1], lim[2]) if check_limits else (lim[3], lim[4])


def _raise_bad_q(robot: Robot, A: np.ndarray, check_limits: bool) -> None:
    """Raise for the first bad row: non-finite values first, then magnitude, then limits."""
    bad = ~np.isfinite(A)
    if bad.any():
        i, k, rows = _first_bad(bad)
        raise ConfigurationError(
            f'{robot.name}: Q row {i}: joint "{robot.joint_names[k]}" has value {A[i, k]}; '
            f"values must be finite{_more_rows(rows)}"
        )
    big = constants.MAX_MAGNITUDE
    bad = np.abs(A) > big
    if bad.any():
        i, k, rows = _first_bad(bad)
        raise ConfigurationError(
            f'{robot.name}: Q row {i}: joint "{robot.joint_names[k]}" = {A[i, k]:.6g} is '
            f"beyond MAX_MAGNITUDE = {big:g}; forward kinematics would overflow"
            f"{_more_rows(rows)}"
        )
    if check_limits:
        lo, hi = _bounds(robot, True)
        bad = (A < lo) | (A > hi)
        if bad.any():
            i, k, rows = _first_bad(bad)
            n = robot.joint_names[k]
            unit = "m" if robot.joints[n].type == "prismatic" else "rad"
            raise JointLimitError(
                f'{robot.name}: Q row {i}: joint "{n}" = {A[i, k]:.6g} is outside its limits '
                f"[{robot._lower[k]:.6g}, {robot._upper[k]:.6g}] ({unit}){_more_rows(rows)}; "
                "pass check_limits=False to accept it"
            )


def _first_bad(bad: np.ndarray) -> tuple[int, int, np.ndarray]:
    """(row, column) of the first True of ``bad`` (N, dof), and every row with one."""
    rows = np.flatnonzero(bad.any(axis=1))
    i = int(rows[0])
    return i, int(np.flatnonzero(bad[i])[0]), rows


def _more_rows(rows: np.ndarray) -> str:
    if len(rows) <= 1:
        return ""
    listed = ", ".join(str(int(r)) for r in rows[:10])
    more = ", ..." if len(rows) > 10 else ""
    return f" (rows with bad values: {listed}{more}; {len(rows)} in all)"


def _check_base(robot: Robot, base_poses: Any, n: int) -> np.ndarray | None:
    """``base_poses`` as (N, 12) rows of 3x4 ``T_base_root`` [m], or ``None`` (identity)."""
    if base_poses is None:
        return None
    if not robot.floating_base:
        raise ConfigurationError(
            f"{robot.name} has a fixed base; load it with floating_base=True to set base_poses"
        )
    what = f"{robot.name}: base_poses"
    try:
        B = np.asarray(base_poses, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(f"{what} must be numbers: {exc}") from None
    if B.shape == (n, 7):
        return _base_from_xyzquat(B, what)
    if B.shape != (n, 4, 4):
        raise ConfigurationError(
            f"{what} must have shape ({n}, 4, 4) (T_{robot.base_frame}_{robot.urdf.root}) or "
            f"({n}, 7) (x, y, z, qx, qy, qz, qw), got {B.shape}"
        )
    if n == 0:
        return np.zeros((0, 12))
    finite = np.isfinite(B).all(axis=(1, 2))
    if not finite.all():
        rows = np.flatnonzero(~finite)
        raise NotRigidError(f"{what} row {int(rows[0])} contains NaN or inf{_more_rows(rows)}")
    bottom = (B[:, 3] == (0.0, 0.0, 0.0, 1.0)).all(axis=1)
    if not bottom.all():
        rows = np.flatnonzero(~bottom)
        i = int(rows[0])
        raise NotRigidError(
            f"{what} row {i}: bottom row must be [0, 0, 0, 1], got {B[i, 3].tolist()}"
            f"{_more_rows(rows)}"
        )
    R = B[:, :3, :3]
    err = np.linalg.norm(np.swapaxes(R, 1, 2) @ R - np.eye(3), axis=(1, 2))
    det = np.linalg.det(R)
    bad = (err > ORTHOGONALITY_TOLERANCE) | ~(det > 0.0)
    if bad.any():
        rows = np.flatnonzero(bad)
        i = int(rows[0])
        raise NotRigidError(
            f"{what} row {i} is not rigid: ||R^T R - I||_F = {err[i]:.3e}, det R = {det[i]:.3g}"
            f"{_more_rows(rows)}",
            float(err[i]),
        )
    out = np.ascontiguousarray(B[:, :3, :]).reshape(n, 12)
    drifted = np.flatnonzero(err > constants.REPROJECT_THRESHOLD)
    if len(drifted):
        R = out.reshape(n, 3, 4)[drifted, :, :3]
        out.reshape(n, 3, 4)[drifted, :, :3] = reproject_rotation(R)
    return out


def _base_from_xyzquat(B: np.ndarray, what: str) -> np.ndarray:
    n = len(B)
    finite = np.isfinite(B).all(axis=1)
    if not finite.all():
        rows = np.flatnonzero(~finite)
        raise NotRigidError(f"{what} row {int(rows[0])} contains NaN or inf{_more_rows(rows)}")
    norm = np.linalg.norm(B[:, 3:], axis=1)
    if (norm < 1e-12).any():
        rows = np.flatnonzero(norm < 1e-12)
        raise NotRigidError(
            f"{what} row {int(rows[0])}: quaternion {B[rows[0], 3:].tolist()} has no rotation"
            f"{_more_rows(rows)}"
        )
    x, y, z, w = (B[:, 3:] / norm[:, None]).T
    out = np.empty((n, 3, 4))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    out[:, :, 3] = B[:, :3]
    return out.reshape(n, 12)


def _check_out(out: Any, shape: tuple[int, ...], dtype: np.dtype) -> np.ndarray:
    want = f"a writeable C-contiguous {dtype.name} array of shape {shape}"
    if not isinstance(out, np.ndarray):
        raise ShapeError(f"out must be {want}, got {type(out).__name__}")
    if out.shape != shape:
        raise ShapeError(f"out must be {want}, got shape {out.shape}")
    if out.dtype != dtype:
        raise ShapeError(
            f"out must be {want}, got dtype {out.dtype.name} (pass dtype=np.{out.dtype.name} "
            "to write that dtype)"
        )
    if not out.flags.c_contiguous:
        raise ShapeError(f"out must be {want}; it is not C-contiguous")
    if not out.flags.writeable:
        raise ShapeError(f"out must be {want}; it is read-only")
    return out


def _check_dtype(dtype: Any) -> np.dtype:
    try:
        dt = np.dtype(dtype)
    except TypeError:
        dt = None
    if dt not in _DTYPES:
        raise ShapeError(f"dtype must be float64 or float32, got {dtype!r}")
    return dt


# ------------------------------------------------------------------------ backends


_NUMBA: list[bool] = []


def numba_available() -> bool:
    """Whether the compiled backend can run (numba imports); checked once."""
    if not _NUMBA:
        try:
            from kinechain.batch import kernels as _batch_numba  # noqa: F401
        except ImportError:
            _NUMBA.append(False)
        else:
            _NUMBA.append(True)
    return _NUMBA[0]


def _resolve_backend(backend: str) -> str:
    if backend not in BACKENDS:
        raise ConfigurationError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
    if backend == "numpy":
        return backend
    if numba_available():
        return "numba"
    if backend == "numba":
        raise MissingDependencyError(
            'fk_batch(backend="numba") needs numba (pip install numba); backend="numpy" or '
            '"auto" works without it'
        )
    return "numpy"


def fk_batch(
    robot: Robot,
    Q: Any,
    frames: Sequence[str] | None = None,
    out: np.ndarray | None = None,
    dtype: Any = np.float64,
    base_poses: Any = None,
    check_limits: bool = True,
    backend: str = "auto",
) -> np.ndarray:
    """Poses ``T_base_frame`` of ``frames`` for N configurations, shape (N, len(frames), 4, 4).

    Args:
        robot: a loaded :class:`~kinechain.robot.model.Robot`.
        Q: joint values, shape (N, dof), in :attr:`Robot.joint_names` order [rad or m];
            continuous joints an angle, mimic joints derived, as :meth:`Robot.fk`.
        frames: frame names (links, sensors, the base), in the order wanted;
            ``None`` means :attr:`Robot.link_names`.
        out: where to write: a writeable C-contiguous array of exactly the result's
            shape and ``dtype``; returned. ``Q`` may be a view into it (it is copied
            first).
        dtype: ``np.float64`` or ``np.float32`` (computed in float64, rounded on store).
        base_poses: floating base only: ``T_base_root`` per row, shape (N, 4, 4), or
            (N, 7) ``(x, y, z, qx, qy, qz, qw)`` [m]; ``None`` is the identity.
        check_limits: reject values outside the URDF limits (``JointLimitError``).
        backend: ``"auto"`` (numba when installed, else numpy), ``"numpy"`` or ``"numba"``.

    Raises:
        ConfigurationError: Q of the wrong shape, not real numbers (complex, boolean,
            string, object), a NaN/inf or a value beyond ``MAX_MAGNITUDE`` even with
            ``check_limits=False`` (the first bad row and joint named), base_poses of the wrong shape or on a fixed base,
            an unknown backend, or a robot with floating/planar URDF joints.
        JointLimitError: a value outside its limits (the first bad row and joint named).
        NotRigidError: a base pose that is not a rigid transform (its row named).
        FrameNotFoundError: an unknown frame (with suggestions).
        ShapeError: ``out`` of the wrong shape, dtype, layout, or an unknown ``dtype``.
        MissingDependencyError: ``backend="numba"`` without numba installed.
    """
    dt = _check_dtype(dtype)
    if isinstance(frames, str):
        raise ConfigurationError(
            f"frames must be a sequence of frame names, got the string {frames!r}; "
            f"pass [{frames!r}] (or use sensor_poses_batch for one frame)"
        )
    plan = batch_plan(robot, frames)
    if plan.unsupported:
        raise ConfigurationError(
            f"{robot.name} has joints fk_batch cannot drive from Q: {', '.join(plan.unsupported)}; "
            "use robot.fk with a dict of joint values"
        )
    which = _resolve_backend(backend)
    A = _check_q(robot, Q, check_limits, compiled=which == "numba")
    n = A.shape[0]
    base = _check_base(robot, base_poses, n)
    shape = (n, len(plan.frames), 4, 4)
    result = np.empty(shape, dt) if out is None else _check_out(out, shape, dt)
    if n == 0 or not plan.frames:
        return result
    if out is not None and np.may_share_memory(A, result):
        A = A.copy()  # Q is (a view into) out: writing poses would change Q under the kernel
    if which == "numba":
        from kinechain.batch.kernels import fk_numba

        fk_numba(plan, A, base, result, constants.REPROJECT_THRESHOLD)
    else:
        _fk_numpy(plan, A, base, result)
    return result


def sensor_poses_batch(robot: Robot, Q: Any, frame: str, **kwargs: Any) -> np.ndarray:
    """``T_base_frame`` of one frame (a sensor, typically) for N configurations, (N, 4, 4).

    ``kwargs`` go to :func:`fk_batch` (``base_poses``, ``check_limits``, ``dtype``,
    ``backend``); ``out``, when given, has shape (N, 4, 4).
    """
    if not isinstance(frame, str):
        raise ConfigurationError(f"frame must be one frame name, got {frame!r}")
    out = kwargs.pop("out", None)
    if out is not None:
        dt = _check_dtype(kwargs.get("dtype", np.float64))
        if not isinstance(out, np.ndarray) or out.ndim != 3:
            shape = getattr(out, "shape", None)
            raise ShapeError(
                f"out must be a writeable C-contiguous {dt.name} array of shape (N, 4, 4), "
                f"got {type(out).__name__} of shape {shape}"
            )
        n = out.shape[0]
        _check_out(out, (n, 4, 4), dt)
        out = out.reshape(n, 1, 4, 4)
    return fk_batch(robot, Q, frames=(frame,), out=out, **kwargs)[:, 0]


# ---------------------------------------------------------------- numpy backend
#
# Layout: the 3x4 pose of a slot over a chunk of n configurations is a (4, 3, n)
# array P with P[m, r, i] = T_i[r, m] (column m of the 3x4, row r, configuration i).
# A constant right factor H (4x4 affine) then acts as one GEMM on P.reshape(4, 3n):
# (T H)[r, m] = sum_k T[r, k] H[k, m]  ->  P' = H^T @ P.


class _NumpyProgram:
    """A plan's constants for the numpy backend, computed once per plan."""

    def __init__(self, plan: BatchPlan) -> None:
        nj = plan.num_joints
        H = np.zeros((nj, 4, 4))
        H[:, :3, :] = plan.placement.reshape(-1, 3, 4)
        H[:, 3, 3] = 1.0
        HT = np.ascontiguousarray(np.swapaxes(H, 1, 2))  # P' = H^T @ P
        F = np.zeros((len(plan.frames), 4, 4))
        F[:, :3, :] = plan.frame_placement.reshape(-1, 3, 4)
        F[:, 3, 3] = 1.0
        self.FT = np.ascontiguousarray(np.swapaxes(F, 1, 2))
        self.driven = np.flatnonzero(plan.column >= 0)
        self.columns = plan.column[self.driven]
        self.mul = plan.multiplier[self.driven, None]
        self.off = plan.offset[self.driven, None]
        self.trivial_mimic = bool((self.mul == 1.0).all() and (self.off == 0.0).all())
        # row of each slot in the (driven, n) value array, -1 for the root free flyer
        row = np.full(nj, -1, np.int64)
        row[self.driven] = np.arange(len(self.driven))
        rev = [s for s in self.driven if plan.kind[s] in _REVOLUTE]
        self.rev_rows = row[rev]
        rev_row = {int(s): k for k, s in enumerate(rev)}
        self.steps = []
        for s in range(nj):
            k = int(plan.kind[s])
            extra: Any = None
            if k == RU:
                ax = plan.axis[s]
                K0 = np.outer(ax, ax)
                K2 = np.array([[0.0, -ax[2], ax[1]], [ax[2], 0.0, -ax[0]], [-ax[1], ax[0], 0.0]])
                extra = (K0.T.copy(), (np.eye(3) - K0).T.copy(), K2.T.copy())
            elif k in _PLANE:
                extra = _PLANE[k]
            elif k == PU:
                extra = plan.axis[s].copy()
            elif k == FREE:
                extra = plan.placement[s].reshape(3, 4)
            self.steps.append(
                (s, int(plan.parent[s]), k, HT[s], rev_row.get(s, -1), int(row[s]), extra,
                 bool(plan.check[s]))
            )  # fmt: skip
        self.frames = [
            (f, int(plan.frame_slot[f]), bool(plan.frame_identity[f]), bool(plan.frame_check[f]))
            for f in range(len(plan.frames))
        ]


def _numpy_program(plan: BatchPlan) -> _NumpyProgram:
    prog = plan.cache.get("numpy")
    if prog is None:  # built whole, then published; concurrent builders keep the first
        prog = plan.cache.setdefault("numpy", _NumpyProgram(plan))
    return prog


def _fk_numpy(plan: BatchPlan, Q: np.ndarray, base: np.ndarray | None, out: np.ndarray) -> None:
    N = Q.shape[0]
    prog = _numpy_program(plan)
    out[:, :, 3, :3] = 0.0
    out[:, :, 3, 3] = 1.0
    # chunk so the scratch (slots, universe, work: ~(nj + 3) x 12 x chunk doubles) stays
    # below the output's 16 x F x N doubles once N is large
    fit = (16 * len(plan.frames) * N) // (12 * (plan.num_joints + 3))
    chunk = max(NUMPY_MIN_CHUNK, min(NUMPY_CHUNK, fit))
    scratch: _Scratch | None = None
    for i0 in range(0, N, chunk):
        i1 = min(N, i0 + chunk)
        if scratch is None or scratch.n != i1 - i0:
            scratch = _Scratch(plan.num_joints, i1 - i0)
        _numpy_chunk(plan, prog, Q[i0:i1], base, i0, out[i0:i1], scratch)


class _Scratch:
    """Buffers of one chunk size n: every slot's pose, the universe, work space."""

    def __init__(self, nj: int, n: int) -> None:
        self.n = n
        self.slots = np.empty((nj, 4, 3, n))
        self.universe = np.zeros((4, 3, n))
        for r in range(3):
            self.universe[r, r] = 1.0
        self.work = np.empty((3, 3, n))
        self.frame = np.empty((4, 3, n))


def _numpy_chunk(
    plan: BatchPlan,
    prog: _NumpyProgram,
    Q: np.ndarray,
    base: np.ndarray | None,
    i0: int,
    out: np.ndarray,
    scratch: _Scratch,
) -> None:
    n = Q.shape[0]
    slots, universe, work = scratch.slots, scratch.universe, scratch.work
    thr = constants.REPROJECT_THRESHOLD
    # joint values of the driven slots, (driven, n); mimic joints from their leader's column
    vals = Q[:, prog.columns].T
    if not prog.trivial_mimic:
        vals = vals * prog.mul + prog.off
    rv = vals[prog.rev_rows]
    cos = np.cos(rv)
    sin = np.sin(rv)
    a, b, t = work[0], work[1], work[2]
    n3 = 3 * n
    for s, p, k, HT, rrow, vrow, extra, check in prog.steps:
        P = universe if p < 0 else slots[p]
        C = slots[s]
        np.matmul(HT, P.reshape(4, n3), out=C.reshape(4, n3))  # A = T_parent @ M
        if rrow >= 0:
            c, si = cos[rrow], sin[rrow]
            if k == RU:
                # columns of A @ R, R = K0 + c K1 + s K2 (Rodrigues)
                K0T, K1T, K2T = extra
                A = C[:3].reshape(3, n3)
                w = work.reshape(3, n3)
                np.matmul(K0T, A, out=w)
                w.reshape(3, 3, n)[...] += (K1T @ A).reshape(3, 3, n) * c
                w.reshape(3, 3, n)[...] += (K2T @ A).reshape(3, 3, n) * si
                C[:3] = work
            else:
                u, v = extra
                np.multiply(C[u], c, out=a)
                np.multiply(C[v], si, out=b)
                a += b  # new column u = c A_u + s A_v
                np.multiply(C[v], c, out=b)
                np.multiply(C[u], si, out=t)
                np.subtract(b, t, out=C[v])  # new column v = c A_v - s A_u
                C[u] = a
        elif k in (PX, PY, PZ):
            np.multiply(C[k - PX], vals[vrow], out=a)
            C[3] += a  # t = A_t + d A_axis
        elif k == PU:
            ax = extra
            C[3] += (ax[0] * C[0] + ax[1] * C[1] + ax[2] * C[2]) * vals[vrow]
        elif k == FREE and base is not None:  # parent: universe. child = placement @ base
            B = base[i0 : i0 + n].reshape(n, 3, 4).transpose(2, 1, 0)
            C[...] = np.einsum("rk,mki->mri", extra[:, :3], B)
            C[3] += extra[:, 3, None]
        if check:
            _guard(C, thr)
    G = scratch.frame
    for f, s, ident, check in prog.frames:
        P = universe if s < 0 else slots[s]
        if not ident or check:
            np.matmul(prog.FT[f], P.reshape(4, n3), out=G.reshape(4, n3))
            if check:
                _guard(G, thr)
            P = G
        out[:, f, :3, :] = P.transpose(2, 1, 0)


#: The plane an aligned revolute joint rotates: new u = c A_u + s A_v, new v = c A_v - s A_u.
_PLANE = {RX: (1, 2), RY: (2, 0), RZ: (0, 1)}


def _guard(P: np.ndarray, thr: float) -> None:
    """Measure ``||R^T R - I||_F`` of every pose in P (4, 3, n); re-project past ``thr``."""
    R = P[:3].transpose(2, 1, 0)  # (n, 3, 3): R[i, r, m]
    err = np.linalg.norm(np.swapaxes(R, 1, 2) @ R - np.eye(3), axis=(1, 2))
    bad = np.flatnonzero(err > thr)
    if len(bad):
        fixed = reproject_rotation(R[bad])
        P[:3, :, bad] = fixed.transpose(2, 1, 0)


# -------------------------------------------------------------------------- bench

#: Pinocchio's per-configuration loop is timed on at most this many configurations
#: (its cost per configuration does not depend on N).
BENCH_LOOP_MAX = 2000


def _best_time(fn: Any, budget_s: float = 0.25, max_reps: int = 50) -> float:
    """Best wall time of ``fn()`` [s] over repeats fitting in about ``budget_s`` (>= 3)."""
    fn()  # warm: compile, plan, caches, page faults of reused buffers
    t = time.perf_counter()
    fn()
    first = time.perf_counter() - t
    reps = int(min(max_reps, max(3, budget_s / max(first, 1e-9))))
    best = first
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


#: Seconds of repeats per timing in :func:`bench` (each timing is the best of them).
BENCH_BUDGET_S = 0.25


def bench(
    robot_name: str = "panda", n: int = 10_000, *, budget_s: float | None = None
) -> dict[str, Any]:
    """Time forward kinematics of every link for ``n`` random configurations.

    Side by side, in µs per configuration (best of repeats):

    * ``fk_batch`` with each backend (``numba`` when installed, ``numpy`` always): into a
      fresh array, into ``out=``, and the end effector (last link) alone;
    * Pinocchio's loop over configurations: ``framesForwardKinematics`` alone
      ("compute"), and with every link frame extracted by ``np.asarray(data.oMf[k])``
      (timed on at most :data:`BENCH_LOOP_MAX` configurations);
    * pytorch-kinematics on the CPU in float64, when it is installed (else ``None``);
    * ``robot.fk`` per call, for the N = 1 comparison.

    Returns a JSON-able dict: robot, n, sizes, ``us_per_config`` and ``ratios``
    (Pinocchio-with-extraction, pytorch-kinematics and robot.fk over the fastest
    kinechain path).
    """
    import pinocchio as pin

    from kinechain.robot.model import load

    if n < 1:
        raise ConfigurationError(f"bench needs n >= 1 configurations, got {n}")
    if budget_s is None:
        budget_s = BENCH_BUDGET_S
    robot = load(robot_name)
    rng = np.random.default_rng(0)
    Q = robot.random_values(rng, n)
    base = None
    if robot.floating_base:
        base = np.zeros((n, 7))
        base[:, :3] = rng.uniform(-1, 1, (n, 3))
        quat = rng.normal(size=(n, 4))
        base[:, 3:] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    links = robot.link_names
    ee = links[-1]
    have_numba = numba_available()
    result: dict[str, Any] = {
        "robot": robot_name,
        "n": n,
        "links": len(links),
        "dof": robot.dof,
        "joints": batch_plan(robot).num_joints,
        "output_bytes_per_config": len(links) * 16 * 8,
        "numba": have_numba,
        "threads": _numba_threads() if have_numba else 1,
    }
    us: dict[str, float | None] = {}
    per = 1e6 / n
    out = np.empty((n, len(links), 4, 4))
    for b in ["numba", "numpy"] if have_numba else ["numpy"]:
        us[f"kinechain[{b}]"] = per * _best_time(
            lambda b=b: fk_batch(robot, Q, base_poses=base, backend=b), budget_s
        )
        us[f"kinechain[{b}] out="] = per * _best_time(
            lambda b=b: fk_batch(robot, Q, out=out, base_poses=base, backend=b), budget_s
        )
        us[f"kinechain[{b}] ee only"] = per * _best_time(
            lambda b=b: fk_batch(robot, Q, frames=[ee], base_poses=base, backend=b), budget_s
        )
    out = np.empty(0)  # release the buffer before the slow loops
    model, data = robot.model, robot.model.createData()
    m = min(n, BENCH_LOOP_MAX)
    qs = [
        robot.q_from_values(Q[i], None if base is None else _base_matrix(base[i])) for i in range(m)
    ]
    fids = [model.getFrameId(link, pin.BODY) for link in links]

    def pin_compute() -> None:
        for q in qs:
            pin.framesForwardKinematics(model, data, q)

    def pin_extract() -> None:
        for q in qs:
            pin.framesForwardKinematics(model, data, q)
            [np.asarray(data.oMf[k]) for k in fids]

    us["pinocchio loop compute"] = 1e6 / m * _best_time(pin_compute, budget_s, 10)
    us["pinocchio loop + extract"] = 1e6 / m * _best_time(pin_extract, budget_s, 10)
    us["pytorch-kinematics"] = _bench_pytorch_kinematics(robot, Q, budget_s)
    v, bp = Q[0], None if base is None else _base_matrix(base[0])
    us["robot.fk (per call)"] = 1e6 * _best_time(lambda: robot.fk(v, base_pose=bp), 0.05, 50)
    result["us_per_config"] = us
    fastest = min(v for k, v in us.items() if k.startswith("kinechain") and "ee" not in k)
    ratios = {}
    for k in ("pinocchio loop + extract", "pytorch-kinematics", "robot.fk (per call)"):
        if us.get(k) is not None:
            ratios[f"{k} / kinechain"] = us[k] / fastest
    if have_numba:
        ratios["numpy / numba"] = us["kinechain[numpy]"] / us["kinechain[numba]"]  # type: ignore[operator]
    result["ratios"] = ratios
    return result


def _numba_threads() -> int:
    import numba

    return int(numba.get_num_threads())


def _bench_pytorch_kinematics(robot: Robot, Q: np.ndarray, budget_s: float) -> float | None:
    """µs per configuration of pytorch-kinematics (CPU, float64, every link), or None when
    it is not installed or cannot build this robot."""
    try:
        import pytorch_kinematics as pk  # type: ignore[import-not-found]
        import torch  # type: ignore[import-not-found]
    except ImportError:
        return None
    try:
        chain = pk.build_chain_from_urdf(robot.urdf.text).to(dtype=torch.float64)
        names = chain.get_joint_parameter_names()
        cols = [robot.joint_names.index(j) if j in robot.joint_names else -1 for j in names]
        th = np.zeros((len(Q), len(names)))
        for k, c in enumerate(cols):
            if c >= 0:
                th[:, k] = Q[:, c]
        theta = torch.from_numpy(th)

        def run() -> None:
            ret = chain.forward_kinematics(theta)
            [t.get_matrix() for t in ret.values()]

        return 1e6 / len(Q) * _best_time(run, budget_s, 20)
    except Exception:  # noqa: BLE001 - an optional comparison must not break the bench
        return None


def _base_matrix(xyzquat: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :] = _base_from_xyzquat(np.asarray(xyzquat, float)[None], "base").reshape(3, 4)
    return T
