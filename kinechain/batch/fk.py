"""Batched forward kinematics: poses of chosen frames for N configurations at once.

:func:`fk_batch` takes ``Q`` of shape (N, dof), joint values in
:attr:`Robot.joint_names` order with the meaning :meth:`Robot.fk` gives them
(revolute and continuous joints an angle [rad], prismatic a distance [m], mimic
joints derived from their leader), and returns one array (N, len(frames), 4, 4):
``T_base_frame`` for each configuration and frame, unit m. By default the frames are
:attr:`Robot.link_names` (links only, tree order); ``frames=robot.frame_names`` gives
every frame :meth:`Robot.fk` returns, sensors included.

The kinematic tree is read once per robot layout (and frame selection) into a
:class:`~kinechain.batch.plan.BatchPlan`. Two backends evaluate a plan and agree to
float64 rounding:

* ``"numpy"`` (:mod:`kinechain.batch.numpy_backend`), always available;
* ``"numba"`` (:mod:`kinechain.batch.kernels`), when numba is installed: chunks of 128
  configurations vectorized, chunks in parallel, each frame's 4x4 written straight into
  ``out``; much faster than numpy for all links. A few configurations (N <=
  :data:`SMALL_N`) take a one-call kernel (:mod:`kinechain.batch.kernels_small`) with the
  same arithmetic, so a single configuration costs about what Pinocchio's
  ``framesForwardKinematics`` alone does (``benchmarks/bench_batch.py``).

``backend="auto"`` (the default) takes numba when it imports, else numpy. The first
call in a fresh install compiles the kernels it needs (seconds per kernel; one line on
stderr, :mod:`kinechain.batch.notice`); later processes load them from numba's cache.

Memory: besides the output (and a float64 copy of ``Q`` when it is not one already),
each backend holds only a per-chunk scratch whose size does not grow with N. ``Q``
overlapping ``out`` is copied first.

Threads and processes (``docs/threads.md``): :func:`fk_batch` may be called from any
number of threads at once, and a process may fork, spawn or forkserver after any call.
Plans are cached per layout (:data:`kinechain.batch.plan.PLANS`); every call has its own
scratch.

Drift: see :mod:`kinechain.batch.plan`. Output in float32 (``dtype=np.float32``) is
computed in float64 and rounded once on the store (``<= 2^-24 |x|``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

import kinechain.batch.backend as backend_module
import kinechain.batch.plan as plan_module
import kinechain.constants as constants
from kinechain.batch.backend import choose, numba_available
from kinechain.batch.checks import bounds, check_base, check_dtype, check_out, check_q
from kinechain.batch.numpy_backend import fk_numpy
from kinechain.batch.plan import PLANS, BatchPlan, batch_plan
from kinechain.errors import ConfigurationError, ShapeError
from kinechain.layout.robot_layout import RobotLayout

__all__ = ["SMALL_N", "fk_batch", "numba_available", "sensor_poses_batch"]

#: Batches up to this many configurations take the one-call kernel (numba backend).
SMALL_N = 8

_F64 = np.dtype(np.float64)
#: :func:`kinechain.batch.kernels.ready`, once the compiled backend was first asked for.
_READY: list[Any] = []


def fk_batch(
    robot: Any,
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
        robot: a loaded :class:`~kinechain.robot.model.Robot`, or its
            :class:`~kinechain.layout.robot_layout.RobotLayout` (read once).
        Q: joint values, shape (N, dof), in :attr:`Robot.joint_names` order [rad or m];
            continuous joints an angle, mimic joints derived, as :meth:`Robot.fk`.
        frames: frame names (links, sensors, the base), in the order wanted. ``None``
            (the default) means :attr:`Robot.link_names`, links only, in that order;
            pass ``robot.frame_names`` for every frame :meth:`Robot.fk` gives (sensors too).
        out: where to write: a writeable C-contiguous array of exactly the result's
            shape and ``dtype``; returned. ``Q`` may be a view into it (it is copied first).
        dtype: ``np.float64`` or ``np.float32`` (computed in float64, rounded on store).
        base_poses: floating base only: ``T_base_root`` per row, shape (N, 4, 4), or
            (N, 7) ``(x, y, z, qx, qy, qz, qw)`` [m]; ``None`` is the identity.
        check_limits: reject values outside the URDF limits (``JointLimitError``).
        backend: ``"auto"`` (numba when installed, else numpy), ``"numpy"`` or ``"numba"``.

    ``benchmarks/bench_batch.py`` times it against Pinocchio's loop and :meth:`Robot.fk`,
    and finds the N from which one call beats a loop of ``robot.fk``.

    Raises:
        ConfigurationError: Q of the wrong shape, not real numbers (complex, boolean,
            string, object), a NaN/inf or a value beyond ``MAX_MAGNITUDE`` even with
            ``check_limits=False`` (the first bad row and joint named), base_poses of the
            wrong shape or on a fixed base, an unknown backend, or a joint no column of
            ``Q`` drives (none a Robot builds: a planar joint has three).
        JointLimitError: a value outside its limits (the first bad row and joint named).
        NotRigidError: a base pose that is not a rigid transform (its row named).
        FrameNotFoundError: an unknown frame (with suggestions).
        ShapeError: ``out`` of the wrong shape, dtype, layout, or an unknown ``dtype``.
        MissingDependencyError: ``backend="numba"`` without numba installed.
    """
    layout = robot if isinstance(robot, RobotLayout) else robot.layout
    frames = frames if frames is None or type(frames) in (list, tuple) else frame_sequence(frames)
    if (
        type(Q) is np.ndarray
        and out is None
        and base_poses is None
        and dtype is np.float64
        and (backend == "auto" or backend == "numba")
        and backend_module.numba_available()
    ):
        result = _fast(layout, Q, frames, check_limits)
        if result is not None:
            return result
    return _general(layout, Q, frames, out, dtype, base_poses, check_limits, backend)


def frame_sequence(frames: Any) -> Any:
    """``frames`` that are not a list or tuple: a string as it is (refused later with its
    fix), any other iterable of names as a list, read once (a generator read twice is
    empty the second time); a set, a dict or a non-iterable is refused."""
    if isinstance(frames, str):
        return frames
    if isinstance(frames, (set, frozenset, dict)):
        raise ConfigurationError(
            f"frames must be a list or tuple of frame names in the order wanted, got a "
            f"{type(frames).__name__} (no order); pass sorted(...) or a list"
        )
    try:
        return list(frames)
    except TypeError:
        raise ConfigurationError(
            f"frames must be a list or tuple of frame names, got {type(frames).__name__}"
        ) from None


def _fast(layout: Any, Q: np.ndarray, frames: Any, check_limits: bool) -> np.ndarray | None:
    """The one-call kernel's result for a small float64 batch whose plan is cached and
    packed, or ``None`` (the caller takes the general path, which raises for bad values)."""
    shape = Q.shape
    if Q.dtype is not _F64 or len(shape) != 2 or shape[0] > SMALL_N:
        return None
    cached = PLANS.get(layout)
    if cached is None:
        return None
    settings = cached[0]
    if settings[0] != plan_module.DRIFT_CHECK_DEPTH or settings[1] != constants.REPROJECT_THRESHOLD:
        return None
    if frames is None:
        plan = cached[1].get(None)
    elif isinstance(frames, str):
        return None
    else:
        try:
            plan = cached[1].get(tuple(frames))
        except TypeError:  # an unhashable frame: the general path names it
            return None
    small = None if plan is None else plan.cache.get("small")
    if small is None or shape[1] != plan.dof:
        return None
    flags = Q.flags  # the kernel's one compiled signature: C-contiguous, writeable
    if not (flags.c_contiguous and flags.writeable):
        return None
    result = np.empty((shape[0], small.frames, 4, 4))
    if small.kernel(Q, small.limited if check_limits else small.finite, result) >= 0:
        return None
    return result


def _general(
    layout: Any,
    Q: Any,
    frames: Any,
    out: Any,
    dtype: Any,
    base_poses: Any,
    check_limits: bool,
    backend: str,
) -> np.ndarray:
    """Every check, then the chosen backend (see :func:`fk_batch`)."""
    dt = check_dtype(dtype)
    if isinstance(frames, str):
        raise ConfigurationError(
            f"frames must be a sequence of frame names, got the string {frames!r}; "
            f"pass [{frames!r}] (or use sensor_poses_batch for one frame)"
        )
    plan = batch_plan(layout, frames)
    if plan.unsupported:
        raise ConfigurationError(
            f"{layout.robot} has joints fk_batch cannot drive from Q: "
            f"{', '.join(plan.unsupported)}; use robot.fk with a dict of joint values"
        )
    which = choose(backend)
    if which == "numba" and backend == "auto":
        which = _auto(layout, plan, Q, dt, base_poses is None)
    A = check_q(layout, Q, check_limits, compiled=which == "numba")
    n = A.shape[0]
    base = check_base(layout, base_poses, n)
    shape = (n, len(plan.frames), 4, 4)
    result = np.empty(shape, dt) if out is None else check_out(out, shape, dt)
    if n == 0 or not plan.frames:
        return result
    if out is not None and np.may_share_memory(A, result):
        A = A.copy()  # Q is (a view into) out: writing poses would change Q under the kernel
    if which == "numba":
        _run_numba(layout, plan, A, base, result)
    else:
        fk_numpy(plan, A, base, result)
    return result


def _auto(layout: Any, plan: BatchPlan, Q: Any, dt: np.dtype, no_base: bool) -> str:
    """``"numba"`` when the compiled kernels of this call can run now (loaded, cached, or
    compiled now by the compile policy, :mod:`kinechain.compiling`), else ``"numpy"``."""
    try:
        n = len(Q)
    except TypeError:  # not a sequence: check_q refuses it
        n = 0
    small = (
        n <= SMALL_N and no_base and dt == _F64
        and not plan.check.any() and not plan.frame_check.any()
    )  # fmt: skip
    if not _READY:  # bound once: importing the kernels needs numba
        from kinechain.batch.kernels import ready

        _READY.append(ready)
    return "numba" if _READY[0](plan, n, dt, lambda: bounds(layout, True), small) else "numpy"


def _run_numba(
    layout: Any, plan: BatchPlan, A: np.ndarray, base: np.ndarray | None, out: np.ndarray
) -> None:
    """The compiled backend; a small float64 batch without base poses takes the one-call
    kernel (and packs the plan for later calls' fast path)."""
    small = (
        len(A) <= SMALL_N
        and base is None
        and out.dtype == _F64
        and not plan.check.any()
        and not plan.frame_check.any()
    )
    if small:
        from kinechain.batch.kernels_small import pack

        small = plan.derived(
            "small", lambda: pack(plan, bounds(layout, True), bounds(layout, False))
        )
        # A is checked already: the kernel checks again, cheaply, against the same bounds
        if small.kernel(A, small.finite, out) < 0:
            return
    from kinechain.batch.kernels import fk_numba

    fk_numba(plan, A, base, out, constants.REPROJECT_THRESHOLD)


def sensor_poses_batch(robot: Any, Q: Any, frame: str, **kwargs: Any) -> np.ndarray:
    """``T_base_frame`` of one frame (a sensor, typically) for N configurations, (N, 4, 4).

    ``kwargs`` go to :func:`fk_batch` (``base_poses``, ``check_limits``, ``dtype``,
    ``backend``); ``out``, when given, has shape (N, 4, 4).
    """
    if not isinstance(frame, str):
        raise ConfigurationError(f"frame must be one frame name, got {frame!r}")
    out = kwargs.pop("out", None)
    if out is not None:
        dt = check_dtype(kwargs.get("dtype", np.float64))
        if not isinstance(out, np.ndarray) or out.ndim != 3:
            shape = getattr(out, "shape", None)
            raise ShapeError(
                f"out must be a writeable C-contiguous {dt.name} array of shape (N, 4, 4), "
                f"got {type(out).__name__} of shape {shape}"
            )
        n = out.shape[0]
        check_out(out, (n, 4, 4), dt)
        out = out.reshape(n, 1, 4, 4)
    return fk_batch(robot, Q, frames=(frame,), out=out, **kwargs)[:, 0]
