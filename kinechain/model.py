"""Robots loaded into Pinocchio, with joint values given by joint name.

:func:`load` takes a registry name, a URDF path or URDF text. The URDF is read
and validated by :mod:`kinechain.urdf` first (so a bad file is a clear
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
import math
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

from .chain import Poses, forward_kinematics, relative_transform
from .constants import MAX_MAGNITUDE
from .errors import (
    ConfigurationError,
    FrameMismatchError,
    FrameNotFoundError,
    JointLimitError,
    JointNotFoundError,
    RobotLoadError,
    RobotNotFoundError,
    ShapeError,
    URDFError,
    suggest,
    unknown_name_message,
)
from .robots import RobotEntry, get_entry, registry
from .transform import Transform
from .urdf import UrdfRobot, read_urdf

__all__ = ["Robot", "load", "JointInfo", "LIMIT_SLACK"]

#: Joint values this far outside a URDF limit are still accepted [rad or m].
LIMIT_SLACK = 1e-9

#: Sampling range for joints without finite limits: continuous [rad] and prismatic [m].
_UNBOUNDED_ANGLE = math.pi
_UNBOUNDED_LENGTH_M = 1.0

_SCALAR_TYPES = ("revolute", "continuous", "prismatic")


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
def _captured_stderr() -> Iterator[list[str]]:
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


class Robot:
    """A robot model: Pinocchio underneath, URDF names on top.

    Attributes:
        name: registry name, or the URDF robot name.
        base_frame: frame every ``fk`` pose is expressed in: the URDF root link, or
            ``"world"`` for a floating-base robot (whose root link pose is ``base_pose``).
        joint_names: the independent joints a user sets, in URDF document order.
        link_names: URDF links, root first, parents before children.
        frame_names: links, then sensors (and ``"world"`` for a floating base).
        floating_base: whether a free-flyer root joint was added.
        urdf: the validated URDF (:class:`kinechain.urdf.UrdfRobot`).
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
        self.model = _build_model(urdf, self.floating_base)
        self._data = self.model.createData()
        self._layout_joints()
        self._layout_frames()
        self.sensors: dict[str, Any] = {}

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
        self._frame_pin_id = pin_ids
        self._set_frames(names, parents, placements)

    def _set_frames(
        self, names: list[str], parents: list[int], placements: list[np.ndarray]
    ) -> None:
        self.frame_names: tuple[str, ...] = tuple(names)
        self._frame_index = {n: k for k, n in enumerate(names)}
        self._frame_parent = np.array(parents, int)
        self._frame_placement = np.array(placements, float).reshape(-1, 4, 4)
        self._frame_placement.flags.writeable = False

    def _add_frame(self, name: str, parent_frame: str, T_parent_frame: np.ndarray) -> None:
        """Append a frame rigidly attached to ``parent_frame`` (used by sensors)."""
        k = self.frame_index(parent_frame)
        parent_id = self._frame_pin_id[k]
        parent = self.model.frames[parent_id]
        placement = pin.SE3(parent.placement.homogeneous @ T_parent_frame)
        fid = self.model.addFrame(
            pin.Frame(name, parent.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
        )
        self._data = self.model.createData()
        self._frame_pin_id = self._frame_pin_id + [int(fid)]
        names = list(self.frame_names) + [name]
        parents = list(self._frame_parent) + [int(self._frame_parent[k])]
        placements = list(self._frame_placement) + [self._frame_placement[k] @ T_parent_frame]
        self._set_frames(names, parents, placements)

    def frame_index(self, frame: str) -> int:
        """Index of ``frame`` in :attr:`frame_names`; :class:`FrameNotFoundError` suggests."""
        try:
            return self._frame_index[frame]
        except (KeyError, TypeError):
            raise FrameNotFoundError(
                unknown_name_message("frame", str(frame), self.name, self.frame_names)
            ) from None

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
                try:
                    v = np.array(joints, dtype=float)
                except (TypeError, ValueError) as exc:
                    raise ConfigurationError(
                        f"{self.name}: joint values must be numbers in joint_names order: {exc}"
                    ) from None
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

    def _scalar_value(self, name: str, value: Any) -> float:
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                arr = None
            if arr is None or arr.shape != ():
                raise ConfigurationError(
                    f'{self.name}: joint "{name}" takes one number, got {value!r}'
                )
            value = float(arr)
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
        """Attach a sensor frame; see :func:`kinechain.sensors.attach_sensor`."""
        from .sensors import attach_sensor

        return attach_sensor(self, name, parent, T_parent_sensor, **kwargs)

    def resolve(self, points: Any, *, sensor: str, **kwargs: Any) -> Any:
        """Detections in a sensor frame, in ``target``; see :func:`kinechain.sensors.resolve`."""
        from .sensors import resolve

        return resolve(self, points, sensor=sensor, **kwargs)

    def resolve_batch(self, points: Any, Q: Any, *, sensor: str, **kwargs: Any) -> Any:
        """N detections with N configurations; see :func:`kinechain.sensors.resolve_batch`."""
        from .sensors import resolve_batch

        return resolve_batch(self, points, Q, sensor=sensor, **kwargs)

    def resolve_pixels(self, uv: Any, depth: Any, *, sensor: str, **kwargs: Any) -> Any:
        """Pixel detections with depth, in ``target``; see :func:`kinechain.sensors.resolve_pixels`."""
        from .sensors import resolve_pixels

        return resolve_pixels(self, uv, depth, sensor=sensor, **kwargs)

    def fk_batch(self, Q: Any, frames: Any = None, out: Any = None, **kwargs: Any) -> np.ndarray:
        """Poses of ``frames`` for N configurations; see :func:`kinechain.batch.fk_batch`."""
        from .batch import fk_batch

        return fk_batch(self, Q, frames=frames, out=out, **kwargs)

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, dof={self.dof}, links={len(self.link_names)}, "
            f"base_frame={self.base_frame!r}, floating_base={self.floating_base})"
        )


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
    with _captured_stderr() as err:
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


def _is_file(text: str) -> bool:
    try:
        return Path(text).is_file()
    except (OSError, ValueError):  # a name too long for the file system, a NUL byte
        return False


def load(name_or_path: str | os.PathLike[str], *, floating_base: bool | None = None) -> Robot:
    """Load a robot by registry name, URDF file path, or URDF XML text.

    Args:
        name_or_path: a registry name (``kinechain robots`` lists them), a path to a
            ``.urdf`` file, or the XML text itself.
        floating_base: add a free-flyer root joint; ``None`` takes the registry
            entry's default (False for files and text).

    Raises:
        RobotNotFoundError: neither a registry name nor an existing file (with the
            nearest names).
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
    elif _is_file(text):
        source = Path(text)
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
        from .sensors import attach_declared_sensors

        attach_declared_sensors(robot, entry)
        return robot
    pkgs: tuple[Path, ...] = ()
    if isinstance(source, Path):
        pkgs = (source.resolve().parent,)
    return Robot(urdf, name=urdf.name, floating_base=bool(floating_base), package_dirs=pkgs)
