"""Robots loaded into Pinocchio, with joint values given by joint name.

:func:`load` takes a registry name, a URDF path or URDF text. The URDF is read
and validated by :mod:`kinechain.urdf.reader` first (so a bad file is a clear
:class:`~kinechain.errors.URDFError`, and nothing Pinocchio prints reaches the
user), then built with Pinocchio.

A :class:`Robot` hides Pinocchio's configuration layout: users give joint values
by name (or as a sequence in :attr:`Robot.joint_names` order); continuous joints
take an angle [rad] although Pinocchio stores (cos, sin); mimic joints follow
their leader (value = multiplier x leader + offset) and are not set by the user;
a floating base is set by a pose (``base_pose``).

Pinocchio is built *without* its mimic option: it then treats mimic joints as
ordinary joints, and kinechain derives their values itself, which presents the
URDF's semantics for every mimic relation (and works on Pinocchio versions
without mimic support).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import numbers
import os
import stat
import tempfile
import threading
import zlib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import (
    ConfigurationError,
    FrameMismatchError,
    FrameNotFoundError,
    JointLimitError,
    JointNotFoundError,
    RobotLoadError,
    RobotNotFoundError,
    SensorError,
    ShapeError,
    URDFError,
    suggest,
    unknown_name_message,
)
from kinechain.robot.chain import Poses, forward_kinematics, relative_transform
from kinechain.robot.registry import RobotEntry, get_entry, registry
from kinechain.sensing.covariance import velocity_map
from kinechain.transform import Transform
from kinechain.urdf.reader import UrdfRobot, read_urdf

__all__ = ["Robot", "load", "JointInfo", "LIMIT_SLACK"]

#: Joint values this far outside a URDF limit are still accepted [rad or m].
LIMIT_SLACK = 1e-9

#: Sampling range for joints without finite limits: continuous [rad] and prismatic [m].
_UNBOUNDED_ANGLE = math.pi
_UNBOUNDED_LENGTH_M = 1.0

_SCALAR_TYPES = ("revolute", "continuous", "prismatic")

#: Types taken as joint values without a closer look (bool is not among them).
_PLAIN_REALS = frozenset({float, int, np.float64, np.float32, np.int64, np.int32})


def _not_real(value: Any) -> str:
    """Why ``value`` is not one real number ("" when it is one): bools, complex numbers,
    strings, arrays of more than one element and objects that are not numbers are not."""
    if isinstance(value, (bool, np.bool_)):
        return "a bool, not an angle or a length"
    if isinstance(value, (str, bytes)):
        return "a string; convert it with float() where that is meant"
    if isinstance(value, np.ndarray):
        if value.shape != ():
            return f"an array of shape {value.shape}"
        return "" if value.dtype.kind in "fiu" else f"a 0-d array of dtype {value.dtype}"
    if isinstance(value, numbers.Real):
        return ""
    if isinstance(value, numbers.Complex):
        return "a complex number"
    return f"a {type(value).__name__}, not a real number"


@dataclass(frozen=True)
class JointInfo:
    """One URDF joint as kinechain presents it.

    Attributes:
        name: URDF joint name.
        type: URDF joint type.
        lower, upper: limits [rad] or [m]; ``-inf``/``inf`` where the URDF has none.
        mimic: ``(leader, multiplier, offset)`` for a mimic joint, else ``None``.
    """

    name: str
    type: str
    lower: float
    upper: float
    mimic: tuple[str, float, float] | None = None


@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Redirect the process's file descriptor 2 (C++ ``std::cerr`` too) into a buffer."""
    out: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # pragma: no cover - no fd 2
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


class _FrameTable:
    """One immutable version of a robot's frames, and the Pinocchio model that has them.

    A :class:`Robot` holds one table and replaces it whole (one assignment, under
    the robot's lock) when a sensor is attached, so a caller that reads
    ``robot._frames`` once sees names, parents, placements, Pinocchio frame ids,
    sensors and model that belong together. Frames are only ever appended: an
    index valid in one table is valid, for the same frame, in every later one.

    Pinocchio's ``Data`` is scratch memory that every algorithm writes; each thread
    gets its own, created on first use (:meth:`data`), so threads never share one.

    Attributes:
        model: the ``pinocchio.Model`` with every frame (never mutated once shared).
        names: frame names; ``index``: name -> position in ``names``.
        parent: Pinocchio joint id each frame is attached to, shape (F,), read-only.
        placement: ``T_joint_frame`` of each frame, shape (F, 4, 4) [m], read-only.
        pin_id: Pinocchio frame id of each frame.
        sensors: sensor name -> :class:`~kinechain.sensing.sensors.Sensor`, in attach order.
    """

    __slots__ = ("model", "names", "index", "parent", "placement", "pin_id", "sensors", "local")

    def __init__(
        self,
        model: pin.Model,
        names: Sequence[str],
        parents: Sequence[int],
        placements: Sequence[np.ndarray],
        pin_id: Sequence[int],
        sensors: Mapping[str, Any],
    ) -> None:
        self.model = model
        self.names: tuple[str, ...] = tuple(names)
        self.index: dict[str, int] = {n: k for k, n in enumerate(self.names)}
        self.parent = _frozen(np.array(parents, int))
        self.placement = _frozen(np.array(placements, float).reshape(-1, 4, 4))
        self.pin_id: tuple[int, ...] = tuple(int(i) for i in pin_id)
        self.sensors: dict[str, Any] = dict(sensors)
        self.local = threading.local()

    def data(self) -> pin.Data:
        """This thread's Pinocchio ``Data`` for :attr:`model` (created on first use)."""
        try:
            return self.local.data
        except AttributeError:
            data = self.local.data = self.model.createData()
            return data

    def find(self, frame: Any, owner: str) -> int:
        """Position of ``frame`` in :attr:`names`; :class:`FrameNotFoundError` suggests."""
        try:
            return self.index[frame]
        except (KeyError, TypeError):
            raise FrameNotFoundError(
                unknown_name_message("frame", str(frame), owner, self.names)
            ) from None


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class Robot:
    """A robot model: Pinocchio underneath, URDF names on top.

    Every method may be called from any number of threads at once: each thread
    computes in its own Pinocchio ``Data``, and :meth:`attach_sensor` publishes a
    new frame table in one assignment (readers see the old or the new one, never
    a mix). A Robot pickles and deep-copies as its URDF text, options and sensors;
    Pinocchio is rebuilt on the other side.

    Attributes:
        name: registry name, or the URDF robot name.
        base_frame: frame every ``fk`` pose is expressed in: the URDF root link, or
            ``"world"`` for a floating-base robot (whose root link pose is ``base_pose``).
        joint_names: the independent joints a user sets, in URDF document order.
        link_names: URDF links, root first, parents before children.
        frame_names: links, then sensors (and ``"world"`` for a floating base).
        floating_base: whether a free-flyer root joint was added.
        urdf: the validated URDF (:class:`kinechain.urdf.reader.UrdfRobot`).
        entry: the registry entry, or ``None`` for a file or text.
        model: the ``pinocchio.Model`` (treat as read-only).
    """

    def __init__(
        self,
        urdf: UrdfRobot,
        *,
        name: str,
        floating_base: bool,
        entry: RobotEntry | None = None,
        package_dirs: Sequence[Path] = (),
    ) -> None:
        self.urdf = urdf
        self.name = name
        self.entry = entry
        self.floating_base = bool(floating_base)
        self.package_dirs = tuple(Path(p) for p in package_dirs)
        self._attach_lock = threading.Lock()  # serialises attach_sensor only
        self._frames = _FrameTable(_build_model(urdf, self.floating_base), (), (), (), (), {})
        self._layout_joints()
        self._layout_frames()
        #: (nv, dof): Pinocchio velocity of each joint per unit rate of each user joint.
        self._velocity_map = _frozen(velocity_map(self))

    # ----------------------------------------------------------- frame table
    @property
    def model(self) -> pin.Model:
        """The ``pinocchio.Model`` (read-only; replaced, not changed, by :meth:`attach_sensor`)."""
        return self._frames.model

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Links, then sensors (and the base frame first for a floating base)."""
        return self._frames.names

    @property
    def sensors(self) -> Mapping[str, Any]:
        """Attached sensors by name (read-only; :meth:`attach_sensor` adds one)."""
        return MappingProxyType(self._frames.sensors)

    @property
    def _frame_index(self) -> dict[str, int]:
        return self._frames.index

    @property
    def _frame_parent(self) -> np.ndarray:
        return self._frames.parent

    @property
    def _frame_placement(self) -> np.ndarray:
        return self._frames.placement

    @property
    def _frame_pin_id(self) -> tuple[int, ...]:
        return self._frames.pin_id

    # ------------------------------------------------------------------ layout
    def _layout_joints(self) -> None:
        model = self.model
        infos: dict[str, JointInfo] = {}
        for j in self.urdf.joints:
            if j.type == "fixed":
                continue
            lower = -math.inf if j.lower is None or j.type == "continuous" else float(j.lower)
            upper = math.inf if j.upper is None or j.type == "continuous" else float(j.upper)
            mimic = (
                (j.mimic.joint, float(j.mimic.multiplier), float(j.mimic.offset))
                if j.mimic
                else None
            )
            infos[j.name] = JointInfo(j.name, j.type, lower, upper, mimic)
        self.joints: Mapping[str, JointInfo] = MappingProxyType(infos)
        self.joint_names: tuple[str, ...] = tuple(n for n, i in infos.items() if i.mimic is None)
        self.mimic_joint_names: tuple[str, ...] = tuple(n for n, i in infos.items() if i.mimic)

        def pin_joint(name: str) -> Any:
            jid = model.getJointId(name)
            if jid >= model.njoints:  # pragma: no cover - Pinocchio dropped a joint
                raise RobotLoadError(f"{self.name}: Pinocchio has no joint {name!r}")
            return model.joints[jid]

        # scalar joints: (index into the value vector, idx_q, is_continuous)
        self._index = {n: k for k, n in enumerate(self.joint_names)}
        self._scalar = all(infos[n].type in _SCALAR_TYPES for n in self.joint_names)
        sc_k, sc_q, ct_k, ct_q = [], [], [], []
        for k, n in enumerate(self.joint_names):
            info = infos[n]
            if info.type not in _SCALAR_TYPES:
                continue
            jm = pin_joint(n)
            if info.type == "continuous":
                ct_k.append(k)
                ct_q.append(jm.idx_q)
            else:
                sc_k.append(k)
                sc_q.append(jm.idx_q)
        self._sc_k, self._sc_q = np.array(sc_k, int), np.array(sc_q, int)
        self._ct_k, self._ct_q = np.array(ct_k, int), np.array(ct_q, int)
        # mimic joints, resolved to their ultimate independent leader
        mk, mq, mmul, moff, mct = [], [], [], [], []
        for n in self.mimic_joint_names:
            leader, mul, off = infos[n].mimic  # type: ignore[misc]
            seen = {n}
            while infos[leader].mimic is not None:
                if leader in seen:  # pragma: no cover - the URDF reader rejects cycles
                    raise URDFError(f"{self.urdf.source}: mimic cycle through {leader!r}")
                seen.add(leader)
                l2, m2, o2 = infos[leader].mimic  # type: ignore[misc]
                mul, off, leader = mul * m2, mul * o2 + off, l2
            mk.append(self._index[leader])
            mq.append(pin_joint(n).idx_q)
            mmul.append(mul)
            moff.append(off)
            mct.append(infos[n].type == "continuous")
        self._mm_k, self._mm_q = np.array(mk, int), np.array(mq, int)
        self._mm_mul, self._mm_off = np.array(mmul, float), np.array(moff, float)
        self._mm_ct = np.array(mct, bool)
        self._lower = np.array([infos[n].lower for n in self.joint_names], float)
        self._upper = np.array([infos[n].upper for n in self.joint_names], float)
        # bounds for the one-pass check: NaN fails every comparison, +-inf fails these
        big = MAX_MAGNITUDE
        self._lo_check = np.where(np.isfinite(self._lower), self._lower - LIMIT_SLACK, -big)
        self._hi_check = np.where(np.isfinite(self._upper), self._upper + LIMIT_SLACK, big)
        self._bounds_list = (self._lo_check.tolist(), self._hi_check.tolist())
        self._finite_list = ([-big] * len(self.joint_names), [big] * len(self.joint_names))
        self._q0 = pin.neutral(model)
        with np.errstate(invalid="ignore"):  # inf + -inf where unlimited; masked below
            mid = 0.5 * (self._lower + self._upper)
        self._neutral = np.where((self._lower <= 0.0) & (self._upper >= 0.0), 0.0, mid)
        # q = A v + b for every entry that is linear in v (revolute, prismatic, their
        # mimics, and the constant rest of pin.neutral); angles of continuous joints
        # (and their mimics) are C v + c, stored as (cos, sin) at idx_q, idx_q + 1.
        nq, nv = model.nq, len(self.joint_names)
        A, b = np.zeros((nq, nv)), self._q0.copy()
        C, c, cq = [], [], []
        for k, qi in zip(self._sc_k, self._sc_q):
            A[qi, k], b[qi] = 1.0, 0.0
        for k, qi in zip(self._ct_k, self._ct_q):
            row = np.zeros(nv)
            row[k] = 1.0
            C.append(row), c.append(0.0), cq.append(qi)
        for k, qi, mul, off, cont in zip(
            self._mm_k, self._mm_q, self._mm_mul, self._mm_off, self._mm_ct
        ):
            if cont:
                row = np.zeros(nv)
                row[k] = mul
                C.append(row), c.append(off), cq.append(qi)
            else:
                A[qi, k], b[qi] = mul, off
        self._A, self._b = A, b
        self._C = np.array(C, float) if C else np.zeros((0, nv))
        self._c = np.array(c, float)
        self._cq = np.array(cq, int)
        # shared by every thread: read-only, so no caller can change them
        for key in (
            "_sc_k", "_sc_q", "_ct_k", "_ct_q", "_mm_k", "_mm_q", "_mm_mul", "_mm_off",
            "_mm_ct", "_lower", "_upper", "_lo_check", "_hi_check", "_neutral", "_A", "_b",
            "_C", "_c", "_cq",
        ):  # fmt: skip
            _frozen(getattr(self, key))

    def _layout_frames(self) -> None:
        model = self.model
        self.base_frame = self.urdf.root
        names: list[str] = []
        parents: list[int] = []
        placements: list[np.ndarray] = []
        pin_ids: list[int] = []
        if self.floating_base:
            self.base_frame = "universe" if "world" in self.urdf.link_names else "world"
            names.append(self.base_frame)
            parents.append(0)
            placements.append(np.eye(4))
            pin_ids.append(0)  # Pinocchio's universe frame
        for link in self.urdf.tree_order():
            fid = model.getFrameId(link, pin.BODY)
            if fid >= model.nframes:  # pragma: no cover - Pinocchio dropped a link
                raise RobotLoadError(f"{self.name}: Pinocchio has no body frame {link!r}")
            frame = model.frames[fid]
            names.append(link)
            parents.append(int(frame.parentJoint))
            placements.append(np.array(frame.placement.homogeneous))
            pin_ids.append(fid)
        self.link_names: tuple[str, ...] = tuple(self.urdf.tree_order())
        self._frames = _FrameTable(model, names, parents, placements, pin_ids, {})

    def _add_sensor_frame(self, sensor: Any) -> None:
        """Append the frame of ``sensor`` (a validated :class:`~kinechain.sensing.sensors.Sensor`),
        rigidly attached to ``sensor.parent`` by ``sensor.T_parent_sensor`` [m].

        The frame goes into a copy of the Pinocchio model and a new frame table,
        published in one assignment under the robot's lock: callers computing
        meanwhile keep the table they started with, and see every existing frame
        unchanged in both. Raises :class:`SensorError` when the name is taken.
        """
        name = sensor.name
        T = np.array(sensor.T_parent_sensor.matrix)
        with self._attach_lock:
            old = self._frames
            if name in old.index:
                kind = "sensor" if name in old.sensors else "frame"
                raise SensorError(
                    f'sensor "{name}" collides with an existing {kind} of {self.name}; '
                    "choose another name"
                )
            k = old.find(sensor.parent, self.name)
            model = pin.Model(old.model)  # a copy: the shared model is never changed
            parent_id = old.pin_id[k]
            parent = model.frames[parent_id]
            placement = pin.SE3(parent.placement.homogeneous @ T)
            fid = model.addFrame(
                pin.Frame(name, parent.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
            )
            self._frames = _FrameTable(
                model,
                old.names + (name,),
                [*old.parent.tolist(), int(old.parent[k])],
                [*old.placement, old.placement[k] @ T],
                old.pin_id + (int(fid),),
                {**old.sensors, name: sensor},
            )

    def frame_index(self, frame: str) -> int:
        """Index of ``frame`` in :attr:`frame_names`; :class:`FrameNotFoundError` suggests."""
        return self._frames.find(frame, self.name)

    # ------------------------------------------------------------ joint values
    @property
    def dof(self) -> int:
        """Number of independent joints a user sets (a floating base adds 6 more)."""
        return len(self.joint_names)

    @property
    def limits(self) -> Mapping[str, tuple[float, float]]:
        """``joint -> (lower, upper)`` [rad] or [m]; ``(-inf, inf)`` where unlimited."""
        return MappingProxyType(
            {
                n: (float(lo), float(hi))
                for n, lo, hi in zip(self.joint_names, self._lower, self._upper)
            }
        )

    def neutral(self) -> dict[str, float]:
        """Joint values at 0, or at mid-range where the limits exclude 0."""
        return {n: float(v) for n, v in zip(self.joint_names, self._neutral)}

    def random_configuration(
        self, seed: int | np.random.Generator | None = None
    ) -> dict[str, float]:
        """Uniform joint values within limits (unlimited: +-pi rad or +-1 m); a dict by name."""
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        return dict(zip(self.joint_names, self.random_values(rng).tolist()))

    def random_values(self, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
        """Uniform joint values within limits, shape (dof,) or (n, dof), ``joint_names`` order."""
        lo, hi = self.sampling_bounds()
        size = (len(lo),) if n is None else (n, len(lo))
        return rng.uniform(lo, hi, size=size)

    def sampling_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` arrays used for sampling: limits, finite stand-ins where unlimited."""
        span = np.array(
            [
                _UNBOUNDED_LENGTH_M if self.joints[n].type == "prismatic" else _UNBOUNDED_ANGLE
                for n in self.joint_names
            ],
            float,
        ).reshape(-1)
        lo = np.where(np.isfinite(self._lower), self._lower, -span)
        hi = np.where(np.isfinite(self._upper), self._upper, span)
        return lo, hi

    def values(self, joints: Any = None, *, check_limits: bool = True) -> np.ndarray:
        """Joint values as a vector in :attr:`joint_names` order [rad or m], validated.

        ``joints``: ``None`` (neutral), a mapping by joint name (missing joints at
        neutral), or a sequence of ``dof`` numbers. Raises
        :class:`JointNotFoundError`, :class:`ConfigurationError` (mimic or fixed
        joint set, wrong length, non-numeric, NaN/inf) and :class:`JointLimitError`.
        """
        if joints is None:
            return self._neutral.copy()
        if not isinstance(joints, np.ndarray) and isinstance(joints, Mapping):
            v = self._neutral.copy()
            for name, value in joints.items():
                k = self._index.get(name)
                if k is None:
                    raise self._bad_joint_name(name)
                v[k] = self._scalar_value(name, value)
        else:
            if not self._scalar:  # pragma: no cover - no registry robot has these
                raise ConfigurationError(
                    f"{self.name} has floating or planar joints; give joint values as a dict by name"
                )
            if isinstance(joints, np.ndarray) and joints.dtype == np.float64:
                v = joints
            else:
                v = self._sequence_values(joints)
            if v.shape != self._neutral.shape:
                raise ConfigurationError(
                    f"{self.name} takes {len(self.joint_names)} joint values "
                    f"{list(self.joint_names)}, got shape {v.shape}"
                )
        lo, hi = self._bounds_list if check_limits else self._finite_list
        # a plain loop beats three numpy calls for a robot's handful of joints; NaN
        # fails both comparisons and +-inf fails the finite stand-in bounds
        for x, lo_k, hi_k in zip(v.tolist(), lo, hi):
            if not lo_k <= x <= hi_k:
                self._raise_bad_values(v)
        return v

    def _raise_bad_values(self, v: np.ndarray) -> None:
        finite = np.isfinite(v)
        if not finite.all():
            k = int(np.flatnonzero(~finite)[0])
            raise ConfigurationError(
                f'{self.name}: joint "{self.joint_names[k]}" has value {v[k]}; values must be finite'
            )
        huge = np.abs(v) > MAX_MAGNITUDE
        if huge.any():
            k = int(np.flatnonzero(huge)[0])
            raise ConfigurationError(
                f'{self.name}: joint "{self.joint_names[k]}" = {v[k]:.6g} is beyond '
                f"MAX_MAGNITUDE = {MAX_MAGNITUDE:g}; forward kinematics would overflow"
            )
        k = int(np.flatnonzero((v < self._lo_check) | (v > self._hi_check))[0])
        n = self.joint_names[k]
        raise JointLimitError(
            f'{self.name}: joint "{n}" = {v[k]:.6g} is outside its limits '
            f"[{self._lower[k]:.6g}, {self._upper[k]:.6g}] "
            f"({'rad' if self.joints[n].type != 'prismatic' else 'm'}); "
            "pass check_limits=False to accept it"
        )

    def _bad_joint_name(self, name: Any) -> Exception:
        if name in self.joints and self.joints[name].mimic:
            leader, mul, off = self.joints[name].mimic  # type: ignore[misc]
            return ConfigurationError(
                f'{self.name}: joint "{name}" is a mimic joint: it follows "{leader}" '
                f'(value = {mul:g} x {leader} + {off:g}); set "{leader}" instead'
            )
        if any(j.name == name for j in self.urdf.joints):
            return ConfigurationError(f'{self.name}: joint "{name}" is fixed and takes no value')
        return JointNotFoundError(
            unknown_name_message("joint", str(name), self.name, self.joint_names)
        )

    def _sequence_values(self, joints: Any) -> np.ndarray:
        """A float64 vector from a sequence or array of real numbers (not yet shape-checked).

        Integer and float arrays (and array-likes) convert directly; a list or tuple
        whose items are all plain ints or floats too. Anything else (bools, complex,
        strings, objects) goes item by item through :meth:`_scalar_value`, which
        names the offending joint.
        """
        if isinstance(joints, (list, tuple)):
            if set(map(type, joints)) <= _PLAIN_REALS:
                return np.array(joints, dtype=np.float64)
            items: Any = joints
        else:
            try:
                a = np.asarray(joints)
            except (TypeError, ValueError):
                a = None
            if a is not None and a.dtype.kind in "fiu":
                return a.astype(np.float64)
            items = a.tolist() if a is not None and a.ndim == 1 else None
        if items is None or len(items) != len(self.joint_names):
            try:
                got = f"shape {np.shape(joints)}"
            except ValueError:  # a ragged nest of sequences
                got = "a ragged sequence"
            if isinstance(joints, (str, bytes)):
                got = f"the string {joints!r}"
            raise ConfigurationError(
                f"{self.name} takes {len(self.joint_names)} joint values "
                f"{list(self.joint_names)}, a sequence of numbers; got {got}"
            )
        return np.array(
            [self._scalar_value(n, x, in_sequence=True) for n, x in zip(self.joint_names, items)],
            np.float64,
        )

    def _scalar_value(self, name: str, value: Any, *, in_sequence: bool = False) -> float:
        """One joint value [rad or m] as a float: a real number, never a bool, complex or string."""
        if type(value) not in _PLAIN_REALS:
            bad = _not_real(value)
            if bad:
                where = "joint values must be numbers in joint_names order; " if in_sequence else ""
                raise ConfigurationError(
                    f'{self.name}: {where}joint "{name}" takes one number [rad or m], got '
                    f"{value!r} ({bad}); pass a float"
                )
        x = float(value)
        if not math.isfinite(x):
            raise ConfigurationError(
                f'{self.name}: joint "{name}" has value {x}; values must be finite'
            )
        return x

    def q(
        self, joints: Any = None, *, base_pose: Any = None, check_limits: bool = True
    ) -> np.ndarray:
        """Pinocchio's configuration vector (shape ``(model.nq,)``) for these joint values."""
        return self.q_from_values(self.values(joints, check_limits=check_limits), base_pose)

    def q_from_values(self, v: np.ndarray, base_pose: Any = None) -> np.ndarray:
        """Pinocchio ``q`` from a validated value vector (``joint_names`` order)."""
        q = np.dot(self._A, v)
        q += self._b
        if len(self._cq):
            a = self._C @ v + self._c
            q[self._cq] = np.cos(a)
            q[self._cq + 1] = np.sin(a)
        if self.floating_base:
            q[:7] = self._base_xyzquat(base_pose)
        elif base_pose is not None:
            raise ConfigurationError(
                f"{self.name} has a fixed base; load it with floating_base=True to set base_pose"
            )
        return q

    def _base_xyzquat(self, base_pose: Any) -> np.ndarray:
        if base_pose is None:
            return np.array([0, 0, 0, 0, 0, 0, 1.0])
        root = self.urdf.root
        if isinstance(base_pose, Transform):
            if base_pose.to_frame != self.base_frame or base_pose.from_frame != root:
                raise FrameMismatchError(
                    f"base_pose of {self.name} must be T_{self.base_frame}_{root}, got {base_pose.name}"
                )
            if base_pose.unit != "m":
                base_pose = base_pose.to_unit("m")
            T = base_pose
        else:
            try:
                T = Transform.from_matrix(base_pose, to_frame=self.base_frame, from_frame=root)
            except ShapeError as exc:
                raise ConfigurationError(f"{self.name}: base_pose: {exc}") from None
        if np.abs(T.translation).max() > MAX_MAGNITUDE:
            raise ConfigurationError(
                f"{self.name}: base_pose translation {T.translation.tolist()} is beyond "
                f"MAX_MAGNITUDE = {MAX_MAGNITUDE:g} m"
            )
        return np.concatenate([T.translation, T.quaternion_xyzw()])

    # -------------------------------------------------------------- kinematics
    def fk(self, joints: Any = None, *, base_pose: Any = None, check_limits: bool = True) -> Poses:
        """Every frame's pose ``T_base_frame`` (``to_frame=base_frame``, unit m).

        Returns an immutable mapping ``frame name -> Transform`` over
        :attr:`frame_names` (links, sensors, and the base).
        """
        v = self.values(joints, check_limits=check_limits)
        return forward_kinematics(self, self.q_from_values(v, base_pose))

    def transform(
        self,
        target: str,
        source: str,
        joints: Any = None,
        *,
        base_pose: Any = None,
        check_limits: bool = True,
    ) -> Transform:
        """``T_target_source``: maps points given in ``source`` into ``target`` (tf2's lookup)."""
        v = self.values(joints, check_limits=check_limits)
        return relative_transform(self, target, source, self.q_from_values(v, base_pose))

    # ----------------------------------------------------------------- sensors
    def attach_sensor(
        self, name: str, parent: str, T_parent_sensor: Transform, **kwargs: Any
    ) -> Any:
        """Attach a sensor frame; see :func:`kinechain.sensing.sensors.attach_sensor`."""
        from kinechain.sensing.sensors import attach_sensor

        return attach_sensor(self, name, parent, T_parent_sensor, **kwargs)

    def resolve(self, points: Any, *, sensor: str, **kwargs: Any) -> Any:
        """Detections in a sensor frame, in ``target``; see :func:`kinechain.sensing.sensors.resolve`."""
        from kinechain.sensing.sensors import resolve

        return resolve(self, points, sensor=sensor, **kwargs)

    def resolve_batch(self, points: Any, Q: Any, *, sensor: str, **kwargs: Any) -> Any:
        """N detections with N configurations; see :func:`kinechain.sensing.sensors.resolve_batch`."""
        from kinechain.sensing.sensors import resolve_batch

        return resolve_batch(self, points, Q, sensor=sensor, **kwargs)

    def resolve_pixels(self, uv: Any, depth: Any, *, sensor: str, **kwargs: Any) -> Any:
        """Pixel detections with depth, in ``target``; see :func:`kinechain.sensing.sensors.resolve_pixels`."""
        from kinechain.sensing.sensors import resolve_pixels

        return resolve_pixels(self, uv, depth, sensor=sensor, **kwargs)

    def fk_batch(self, Q: Any, frames: Any = None, out: Any = None, **kwargs: Any) -> np.ndarray:
        """Poses of ``frames`` for N configurations; see :func:`kinechain.batch.fk.fk_batch`."""
        from kinechain.batch.fk import fk_batch

        return fk_batch(self, Q, frames=frames, out=out, **kwargs)

    # ------------------------------------------------------ pickle and copy
    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle (and deep-copy) as the URDF text, the options and the sensors.

        The URDF text travels zlib-compressed; the Pinocchio model, its data and
        every derived table are rebuilt by :func:`_unpickle_robot`, which validates
        the text again. The copy computes exactly what the original does.
        """
        state = {
            "version": _PICKLE_VERSION,
            "urdf": zlib.compress(self.urdf.text.encode("utf-8")),
            "source": self.urdf.source,
            "name": self.name,
            "floating_base": self.floating_base,
            "package_dirs": tuple(str(p) for p in self.package_dirs),
            "entry": self.entry,
            "sensors": tuple(self._frames.sensors.values()),
        }
        return (_unpickle_robot, (state,))

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, dof={self.dof}, links={len(self.link_names)}, "
            f"base_frame={self.base_frame!r}, floating_base={self.floating_base})"
        )


#: Layout of a pickled :class:`Robot` (see :meth:`Robot.__reduce__`).
_PICKLE_VERSION = 1


def _unpickle_robot(state: Mapping[str, Any]) -> Robot:
    """Rebuild a pickled :class:`Robot`: validate its URDF text, build Pinocchio, re-attach sensors."""
    if state.get("version") != _PICKLE_VERSION:
        raise RobotLoadError(
            f"cannot unpickle a Robot of pickle layout {state.get('version')!r}; this kinechain "
            f"reads layout {_PICKLE_VERSION} (pickle and unpickle with the same kinechain)"
        )
    urdf = read_urdf(zlib.decompress(state["urdf"]).decode("utf-8"))
    if state["source"] != urdf.source:  # keep the file name in messages
        urdf = dataclasses.replace(urdf, source=state["source"])
    robot = Robot(
        urdf,
        name=state["name"],
        floating_base=state["floating_base"],
        entry=state["entry"],
        package_dirs=[Path(p) for p in state["package_dirs"]],
    )
    for sensor in state["sensors"]:
        robot._add_sensor_frame(sensor)
    return robot


#: Joint types a :class:`Robot` drives from joint values (floating bases come from
#: ``floating_base=True``, whose pose is ``base_pose``).
SUPPORTED_JOINT_TYPES = ("fixed", "revolute", "continuous", "prismatic")

#: Names Pinocchio reserves for its own root joint and frame.
_RESERVED_NAMES = ("universe",)


def _check_for_pinocchio(urdf: UrdfRobot) -> None:
    """Refuse what Pinocchio would model differently from the URDF (a clear error, not a wrong pose)."""
    for j in urdf.joints:
        where = f'{urdf.source}:{j.line}: joint "{j.name}"'
        if j.type not in SUPPORTED_JOINT_TYPES:
            hint = (
                "; for a free-flying root, remove the joint and load with floating_base=True"
                if j.type == "floating"
                else ""
            )
            raise URDFError(
                f"{where}: kinechain's Robot does not support {j.type} joints (Pinocchio's planar "
                "joint ignores the URDF axis, and neither takes a single joint value); supported: "
                f"{', '.join(SUPPORTED_JOINT_TYPES)}{hint}"
            )
        if j.name in _RESERVED_NAMES:
            raise URDFError(
                f"{where}: the name is reserved by Pinocchio for its root; rename the joint"
            )
        if max(map(abs, j.xyz)) > MAX_MAGNITUDE:
            raise URDFError(
                f"{where}: origin xyz {list(j.xyz)} is beyond MAX_MAGNITUDE = {MAX_MAGNITUDE:g} m "
                "(forward kinematics would overflow float64)"
            )
    for link in urdf.links:
        if link.name in _RESERVED_NAMES:
            raise URDFError(
                f'{urdf.source}:{link.line}: link "{link.name}": the name is reserved by Pinocchio '
                "for its root frame; rename the link"
            )


def _build_model(urdf: UrdfRobot, floating_base: bool) -> pin.Model:
    _check_for_pinocchio(urdf)
    with captured_stderr() as err:
        try:
            if floating_base:
                taken = set(urdf.joint_names)
                root = next(n for n in ("root_joint", "kinechain_root_joint") if n not in taken)
                root = root if root not in taken else "kinechain_root_joint_" + str(len(taken))
                model = pin.buildModelFromXML(urdf.text, pin.JointModelFreeFlyer(), root)
            else:
                model = pin.buildModelFromXML(urdf.text)
        except (RuntimeError, ValueError) as exc:
            failure: Exception | None = exc
        else:
            failure = None
    if failure is not None:
        detail = (err[0].strip() + " ") if err and err[0].strip() else ""
        raise RobotLoadError(f"{urdf.source}: Pinocchio cannot build this URDF: {detail}{failure}")
    return model


#: What a path that exists but is not a regular file is, by ``stat`` file type.
_NOT_REGULAR = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


def _path_kind(text: str) -> str | None:
    """``"file"`` for a regular file (symlinks followed), what else it is for another
    existing path (``"a directory"``, ``"a FIFO (named pipe)"`` ...), ``None`` when
    nothing is there. Only ``stat``: nothing is opened, so a FIFO cannot block."""
    try:
        mode = os.stat(text).st_mode
    except (OSError, ValueError):  # missing, a name too long for the file system, a NUL byte
        return None
    if stat.S_ISREG(mode):
        return "file"
    return next((what for test, what in _NOT_REGULAR if test(mode)), "not a regular file")


def load(name_or_path: str | os.PathLike[str], *, floating_base: bool | None = None) -> Robot:
    """Load a robot by registry name, URDF file path, or URDF XML text.

    Args:
        name_or_path: a registry name (``kinechain robots`` lists them), a path to a
            ``.urdf`` file, or the XML text itself.
        floating_base: add a free-flyer root joint; ``None`` takes the registry
            entry's default (False for files and text).

    Raises:
        RobotNotFoundError: neither a registry name nor an existing file (with the
            nearest names), or a path that is a directory, FIFO, socket or device
            (refused without opening it).
        URDFError: the URDF is malformed (file, line and element named).
        RobotLoadError: Pinocchio cannot build a URDF that passed validation.
    """
    text = os.fspath(name_or_path)
    entry: RobotEntry | None = None
    if text.lstrip("\ufeff \t\r\n").startswith("<"):
        source: str | os.PathLike[str] = text
    elif text in registry():
        entry = get_entry(text)
        source = entry.urdf
    elif (kind := _path_kind(text)) == "file":
        source = Path(text)
    elif kind is not None:
        hint = (
            "; pass the path of the .urdf file inside it"
            if kind == "a directory"
            else "; kinechain reads a URDF only from a regular file (or pass the XML text)"
        )
        raise RobotNotFoundError(f'"{text}" is {kind}, not a URDF file{hint}')
    else:
        looks_like_path = os.sep in text or text.endswith((".urdf", ".xml"))
        if looks_like_path:
            raise RobotNotFoundError(f'URDF file "{text}" does not exist')
        close = suggest(text, registry())
        hint = ("; did you mean " + " or ".join(f'"{c}"' for c in close) + "?") if close else ""
        raise RobotNotFoundError(
            f'Robot "{text}" is neither a registry robot nor a URDF file{hint} '
            "(`kinechain robots` lists the registry)"
        )
    urdf = read_urdf(source)
    if entry is not None:
        ff = entry.floating_base if floating_base is None else floating_base
        robot = Robot(
            urdf, name=entry.name, floating_base=ff, entry=entry, package_dirs=entry.package_dirs
        )
        from kinechain.sensing.sensors import attach_declared_sensors

        attach_declared_sensors(robot, entry)
        return robot
    pkgs: tuple[Path, ...] = ()
    if isinstance(source, Path):
        pkgs = (source.resolve().parent,)
    return Robot(urdf, name=urdf.name, floating_base=bool(floating_base), package_dirs=pkgs)
