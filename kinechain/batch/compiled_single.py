"""The compiled one-call kernels of single queries (:mod:`kinechain.batch.kernels_small`):
the fast step of :class:`~kinechain.batch.single.SingleKernels` for a robot built with numba.

Per layout the plan of every frame is packed once; plans with drift checks or joints the
kernels do not evaluate, base poses and out-of-bounds values are left to the validated step
(the batch path of one), which raises the usual errors. Poses equal ``fk_batch``'s.

Each kernel's typed entry is compiled (or loaded from numba's on-disk cache) on its first
use in a process, one kernel at a time, so a first ``robot.fk()`` compiles only the poses
kernel (one line on stderr on a compile, :mod:`kinechain.batch.notice`);
:func:`compile_kernels` compiles every one of them at once (``kinechain bench``).
"""

from __future__ import annotations

import operator
import time
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np

import kinechain.batch.plan as plan_module
import kinechain.compiling as compiling
from kinechain.batch.checks import bounds
from kinechain.batch.fk import SMALL_N, fk_batch
from kinechain.batch.jacobian import jacobian_batch
from kinechain.batch.kernels_small import (
    SmallProgram,
    fk_small,
    jacobian_small,
    pack,
    poses_inverses_small,
    poses_small,
    relative_items,
    relative_small,
)
from kinechain.batch.plan import BatchPlan, LayoutCache, batch_plan, frame_chain
from kinechain.batch.single import SingleKernels
from kinechain.errors import KinechainError
from kinechain.layout.joint_types import PRISMATIC_KINDS, REVOLUTE_KINDS
from kinechain.layout.joint_values import common_values
from kinechain.layout.robot_layout import RobotLayout

__all__ = [
    "CompiledSingle",
    "SingleProgram",
    "compile_dict_entry",
    "compile_kernels",
    "joint_vector",
    "program_for",
]


@dataclass(frozen=True)
class SingleProgram:
    """A layout's plan of every frame, packed; its frames' positions by name; the shape of
    its joint values; and a getter of every joint's value from a dict, in order."""

    program: SmallProgram
    index: dict[str, int]
    shape: tuple[int]
    dof: int
    getter: Any
    plan: BatchPlan
    #: frame position -> the slots of the driven joints between the base and the frame
    #: (filled on first use; each entry stored once, never changed)
    chains: dict[int, np.ndarray]

    def chain(self, f: int) -> np.ndarray:
        """The Jacobian's joints of output frame ``f``: driven revolute or prismatic slots."""
        c = self.chains.get(f)
        if c is None:
            plan = self.plan
            moving = REVOLUTE_KINDS + PRISMATIC_KINDS
            slots = [
                s for s in frame_chain(plan, f).tolist()
                if plan.column[s] >= 0 and plan.kind[s] in moving
            ]  # fmt: skip
            c = self.chains.setdefault(f, np.array(slots, np.int64))
        return c


_F64 = np.dtype(np.float64)
#: The module whose family the one-call kernels' notices name.
_MODULE = poses_small.py_func.__module__


def _dead() -> None:
    """A weak reference that is always dead (the memos' initial layout)."""
    return None


#: layout -> (DRIFT_CHECK_DEPTH, SingleProgram or False where the kernels do not apply).
_PROGRAMS = LayoutCache()


def _build(layout: RobotLayout) -> SingleProgram | bool:
    names = layout.joint_names
    plan = batch_plan(layout, layout.frame_names)
    if plan.unsupported or plan.check.any() or plan.frame_check.any() or plan.dof != len(names):
        return False  # drift checks, or a joint no column drives (planar: three columns)
    program = pack(plan, bounds(layout, True), bounds(layout, False))
    getter = operator.itemgetter(*names) if len(names) >= 2 else None
    index = {n: k for k, n in enumerate(plan.frames)}
    return SingleProgram(program, index, (plan.dof,), plan.dof, getter, plan, {})


def program_for(layout: RobotLayout) -> SingleProgram | None:
    """The packed program of ``layout`` (built once per ``DRIFT_CHECK_DEPTH``), or ``None``
    where it does not apply."""
    depth = plan_module.DRIFT_CHECK_DEPTH
    entry = _PROGRAMS.get_or_build(
        layout, lambda c: c[0] == depth, lambda: (depth, _build(layout))
    )  # fmt: skip
    return entry[1] or None


def joint_vector(p: SingleProgram, joints: Any, items: bool = False) -> Any:
    """``joints`` as a float64 vector (dof,), NOT checked (the kernels check), for the two
    common inputs: a float64 array of shape (dof,) (itself, any strides) and a dict of
    every joint's plain int or float (a new array; with ``items``, the tuple of values in
    ``joint_names`` order when a kernel for tuples of this length is compiled); anything
    else ``None``."""
    got = common_values(joints, p.shape, p.getter, p.dof)
    if got is None or type(got) is np.ndarray:
        return got
    if items and p.dof in _ITEMS:
        return got
    try:
        return np.array(got, _F64)
    except OverflowError:  # an int beyond float64: the full path says so
        return None


#: What :func:`_frame_key` gives for frames the engine leaves to the full path.
_NOT_SERVED = ("",)
_STR = frozenset({str})


def _frame_key(frames: Any) -> tuple[str, ...] | None:
    """``frames`` as a tuple of names (``None`` stays ``None``: the links), or
    :data:`_NOT_SERVED` for anything but a non-empty list or tuple of ``str`` (the full
    path then names the problem)."""
    if frames is None:
        return None
    if type(frames) in (list, tuple) and frames and _STR.issuperset(map(type, frames)):
        return tuple(frames)
    return _NOT_SERVED


def _small_program(layout: RobotLayout, key: tuple[str, ...] | None) -> SmallProgram | None:
    """The packed one-call program of ``fk_batch(Q, frames=key)``, or ``None`` where the
    one-call kernel does not apply (drift checks, an unsupported joint, an unknown frame)."""
    try:
        plan = batch_plan(layout, key)
    except KinechainError:
        return None
    if plan.unsupported or plan.check.any() or plan.frame_check.any():
        return None
    return plan.derived("small", lambda: pack(plan, bounds(layout, True), bounds(layout, False)))


class CompiledSingle(SingleKernels):
    """:class:`~kinechain.batch.single.SingleKernels` whose fast step runs the compiled
    one-call kernels (one per robot: its memos are the last layout it served)."""

    backend = "numba"
    #: The batch path of one takes ``"auto"``: compiled once its kernels are cached.
    batch_backend = "auto"

    def __init__(self) -> None:
        #: (a weak reference to the last layout served, its program, the DRIFT_CHECK_DEPTH
        #: it was built under): one tuple, read lock-free, replaced in one assignment
        self._last: tuple[Any, Any, int] = (_dead, None, -1)
        #: (layout, frames key, packed program, dof, frames, one row's output shape) of the
        #: last small batch served
        self._batch_last: tuple[Any, ...] = (_dead, None, None, -1, 0, (), -1)

    def warm_up(self, layout: RobotLayout) -> float:
        """Compile (or load from numba's cache) every kernel ``layout``'s queries use, now:
        :func:`compile_kernels`; the seconds it took [s]."""
        return compile_kernels(layout)

    def _program(self, layout: RobotLayout) -> SingleProgram | None:
        """``layout``'s program (the memo's when it is still the one to use)."""
        last = self._last
        depth = plan_module.DRIFT_CHECK_DEPTH
        if last[0]() is layout and last[2] == depth:
            return last[1]
        p = program_for(layout)
        self._last = (weakref.ref(layout), p, depth)
        return p

    def _all_frames(
        self, layout: RobotLayout, joints: Any, check_limits: bool, kernel: int, lead: tuple
    ) -> np.ndarray | None:
        """Every frame's result of ``_KERNELS[kernel]``, shape ``lead + (F, 4, 4)``."""
        p = self._program(layout)
        v = None if p is None else joint_vector(p, joints)
        if v is None:
            return None
        prog = p.program
        out = np.empty(lead + (prog.frames, 4, 4))
        if _KERNELS[kernel](v, prog.limited if check_limits else prog.finite, out) >= 0:
            return None
        return out

    def poses(self, layout: RobotLayout, joints: Any, check_limits: bool) -> np.ndarray | None:
        """``T_base_frame`` of every frame (F, 4, 4) [m], or ``None`` (Pinocchio's turn)."""
        return self._all_frames(layout, joints, check_limits, 0, ())

    def poses_and_inverses(
        self, layout: RobotLayout, joints: Any, check_limits: bool
    ) -> np.ndarray | None:
        """``T_base_frame`` of every frame and their inverses, (2, F, 4, 4) [m], or ``None``."""
        return self._all_frames(layout, joints, check_limits, 4, (2,))

    def relative(
        self, layout: RobotLayout, joints: Any, target: str, source: str, check_limits: bool
    ) -> np.ndarray | None:
        """``T_target_source`` (4, 4) [m], or ``None`` (Pinocchio's turn)."""
        last = self._last  # (memo and array checks here, not in calls: the hottest path)
        if last[0]() is layout and last[2] == plan_module.DRIFT_CHECK_DEPTH:
            p = last[1]
        else:
            p = self._program(layout)
        if p is None:
            return None
        try:  # before any kernel is touched: a bad name starts no compile
            ft, fs = p.index[target], p.index[source]
        except (KeyError, TypeError):
            return None  # Pinocchio's path names the frame
        if type(joints) is np.ndarray and joints.dtype is _F64 and joints.shape == p.shape:
            v = joints
        else:
            if p.dof not in _ITEMS_TRIED and type(joints) is dict:
                _items_entry(p.dof)
            v = joint_vector(p, joints, True)
        if v is None:
            return None
        prog = p.program
        out = np.empty((4, 4))
        bounds_ = prog.limited if check_limits else prog.finite
        if type(v) is np.ndarray:
            bad = _KERNELS[1](v, bounds_, ft, fs, out)
        else:
            try:
                bad = _ITEMS[p.dof](v, bounds_, ft, fs, out)
            except (TypeError, OverflowError):  # numpy scalars, or an int beyond float64
                try:
                    a = np.array(v, _F64)
                except OverflowError:  # the full path names the joint
                    return None
                bad = _KERNELS[1](a, bounds_, ft, fs, out)
        return None if bad >= 0 else out

    def jacobian(
        self, layout: RobotLayout, joints: Any, frame: str, expressed_in: str, check_limits: bool
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """``(J, poses)``: the (6, dof) Jacobian of ``frame``'s origin expressed in
        ``expressed_in`` and every frame's pose (F, 4, 4) [m], or ``None``."""
        p = self._program(layout)
        v = None if p is None else joint_vector(p, joints)
        if v is None:
            return None
        try:
            f, e = p.index[frame], p.index[expressed_in]
        except (KeyError, TypeError):
            return None
        prog = p.program
        if expressed_in == layout.base_frame:
            e = -1
        poses, J = np.empty((prog.frames, 4, 4)), np.empty((6, p.dof))
        bounds_ = prog.limited if check_limits else prog.finite
        if _KERNELS[3](v, bounds_, p.chain(f), f, e, poses, J) >= 0:
            return None
        return J, poses

    def batch(
        self, layout: RobotLayout, Q: Any, frames: Any, check_limits: bool
    ) -> np.ndarray | None:
        """``fk_batch`` of at most ``SMALL_N`` float64 rows (N, dof), shape
        (N, len(frames), 4, 4) [m], or ``None`` (the batch layer's full path)."""
        if type(Q) is not np.ndarray or Q.dtype is not _F64:
            return None
        shape = Q.shape
        if len(shape) != 2 or shape[0] > SMALL_N:
            return None
        key = _frame_key(frames)
        if key is _NOT_SERVED:
            return None
        memo = self._batch_last  # (layout ref, key, program, dof, frames, a row's shape, depth)
        if memo[0]() is not layout or memo[1] != key or memo[6] != plan_module.DRIFT_CHECK_DEPTH:
            small = _small_program(layout, key)
            depth = plan_module.DRIFT_CHECK_DEPTH
            ref = weakref.ref(layout)
            memo = (ref, key, small, -1, 0, (), depth) if small is None else (
                ref, key, small, int(small.limited[2]), small.frames, (1, small.frames, 4, 4),
                depth,
            )  # fmt: skip
            self._batch_last = memo
        if shape[1] != memo[3]:
            return None
        small = memo[2]
        out = np.empty(memo[5] if shape[0] == 1 else (shape[0], memo[4], 4, 4))
        if _KERNELS[2](Q, small.limited if check_limits else small.finite, out) >= 0:
            return None
        return out


#: (poses, relative, fk_small, jacobian, poses and inverses): the kernels' numba dispatchers.
_DISPATCHERS = (poses_small, relative_small, fk_small, jacobian_small, poses_inverses_small)


class _FirstUse:
    """Stands in :data:`_KERNELS` for kernel ``k`` until its first call that may run it
    compiled (:func:`_ready`), which loads the kernel's typed entry from numba's cache (or
    compiles it, by the compile policy), puts it in its place and runs it. Until then each
    call answers "not served" (0, as a bad value would), so the caller takes the validated
    step, served by the numpy path while the compiled kernels are built."""

    def __init__(self, k: int) -> None:
        self.k = k

    def __call__(self, *args: Any) -> int:
        if not _ready(self.k, int(np.shape(args[0])[-1])):
            return 0
        entry = _typed_entry(self.k)
        _KERNELS[self.k] = entry  # one list store: other threads see the stub or the entry
        return entry(*args)


def _ready(k: int, dof: int) -> bool:
    """Whether kernel ``k``'s typed entry may be loaded (or compiled) now; a build started
    from here includes the dict entry for ``dof`` joints."""
    kernel = _DISPATCHERS[k]
    try:
        argtypes = _argtypes(k)
    except Exception:  # noqa: BLE001 - another numba: today's behaviour
        return True
    return compiling.ready(_MODULE, (kernel,), lambda: [argtypes], (dof,), exact=True)


#: The kernels' compiled entries (each one a :class:`_FirstUse` until first called).
_KERNELS: list[Any] = [_FirstUse(k) for k in range(len(_DISPATCHERS))]


#: dof -> the compiled entry of ``relative_items`` for tuples of dof floats (a dict's
#: values), compiled on the first dict of that many joints.
_ITEMS: dict[int, Any] = {}
#: dofs whose ``relative_items`` entry was tried (compiled or left out).
_ITEMS_TRIED: set[int] = set()


def _entry(kernel: Any, argtypes: tuple[Any, ...]) -> Any:
    """The compiled entry of ``kernel`` for exactly ``argtypes``: a call without numba's
    per-call type dispatch (a large share of a single query). Callers pass exactly these types
    (float64 joint values of any strides, the read-only program, the output array); the
    values are typed read-only, so writeable ones take the same entry (never written)."""
    kernel.compile(argtypes)
    return kernel.overloads[argtypes].entry_point


def _argtypes(k: int) -> tuple[Any, ...]:
    """The argument types of kernel ``k``'s typed entry: float64 joint values of any strides
    and the program typed read-only (writeable ones take the same entry, never written),
    the outputs C-contiguous."""
    from numba import types

    f64, i64 = types.float64, types.int64
    vec, rows = types.Array(f64, 1, "A", readonly=True), types.Array(f64, 2, "A", readonly=True)
    prg = types.Array(f64, 1, "C", readonly=True)
    out2, out3, out4 = (types.Array(f64, n, "C") for n in (2, 3, 4))
    return (
        (vec, prg, out3),
        (vec, prg, i64, i64, out2),
        (rows, prg, out4),
        (vec, prg, types.Array(i64, 1, "C"), i64, i64, out3, out2),
        (vec, prg, out4),
    )[k]


def _typed_entry(k: int) -> Any:
    """Kernel ``k``'s compiled entry (a call without numba's per-call type dispatch, a large
    share of a single query), or its dispatcher if numba lacks (or changed) ``compile`` /
    ``overloads`` / ``entry_point``."""
    kernel = _DISPATCHERS[k]
    try:
        return _entry(kernel, _argtypes(k))
    except (AttributeError, KeyError, TypeError):  # pragma: no cover - another numba
        return kernel


def _items_entry(dof: int, now: bool = False) -> None:
    """Compile ``relative_items`` for tuples of ``dof`` floats, once per dof (left out if
    numba lacks the entry API: the array kernel then serves dicts); unless ``now``, only
    when the compile policy lets it load or compile now (else a later call tries again)."""
    from numba import types

    f64 = types.float64
    argtypes = (
        types.UniTuple(f64, dof), types.Array(f64, 1, "C", readonly=True), types.int64,
        types.int64, types.Array(f64, 2, "C"),
    )  # fmt: skip
    if not now and not compiling.ready(
        _MODULE, (relative_items,), lambda: [argtypes], (dof,), exact=True
    ):
        return
    _ITEMS_TRIED.add(dof)
    try:
        _ITEMS[dof] = _entry(relative_items, argtypes)
    except (AttributeError, KeyError, TypeError):  # pragma: no cover - another numba
        return


def compile_dict_entry(dof: int) -> None:
    """Compile (or load from numba's cache) the entry ``transform`` takes for a dict of
    ``dof`` joints, now (without it, the array kernel serves dicts)."""
    if dof not in _ITEMS:
        _items_entry(dof, now=True)


def compile_kernels(layout: RobotLayout) -> float:
    """Compile (or load from numba's cache) every single-query kernel now, with the entry
    for dicts of ``layout``'s dof, and ``fk_batch``'s and ``jacobian_batch``'s kernels (the
    one-call kernel and the chunked ones) for ``layout``; the seconds it took [s]. Without
    this, each kernel is compiled on its first use (``Robot.warm_up`` and ``kinechain bench``
    call it so that no later call, and no timing, includes a compile)."""
    t0 = time.perf_counter()
    for k, kernel in enumerate(_KERNELS):
        if isinstance(kernel, _FirstUse):
            _KERNELS[k] = _typed_entry(k)
    if layout.dof not in _ITEMS_TRIED:
        _items_entry(layout.dof, now=True)
    if program_for(layout) is not None:
        rows = np.repeat(layout.neutral[None, :], SMALL_N + 1, axis=0)
        fk_batch(layout, rows[:1], backend="numba")
        fk_batch(layout, rows, backend="numba")
        jacobian_batch(layout, rows, layout.link_names[-1], backend="numba")
    return time.perf_counter() - t0
