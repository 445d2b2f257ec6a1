"""Joint values by name -> validated value vectors -> Pinocchio's configuration ``q``.

A :class:`ConfigurationMap` is built once per robot from its layout. It validates what
users give as joint values (``None``, a mapping by joint name, a sequence of ``dof``
numbers, or the name of a configuration the SRDF defines) into a float64 vector in
``joint_names`` order [rad or m], and maps such a vector to Pinocchio's ``q``:

* revolute and prismatic joints and their mimics are linear in the values:
  ``q = A v + b`` (``b`` holds the constant rest of ``pin.neutral``);
* continuous joints (and their mimics) take an angle ``a = C v + c`` stored as
  ``(cos a, sin a)`` at ``idx_q, idx_q + 1``;
* a floating base's ``q[:7]`` is ``(x, y, z, qx, qy, qz, qw)`` of ``base_pose``;
* a planar joint ``P`` takes three values, ``P:x`` [m], ``P:y`` [m] (linear, like
  prismatic joints) and ``P:yaw`` [rad] (stored as ``(cos, sin)``, like a continuous
  joint): Pinocchio's ``(x, y, cos yaw, sin yaw)``. By name they are given one by one, or
  together as ``{"P": (x, y, yaw)}``.

Defaults: a joint not given takes its neutral value (:attr:`RobotLayout.neutral`).
"""

from __future__ import annotations

import operator
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import ConfigurationError, FrameMismatchError, JointNotFoundError, ShapeError
from kinechain.layout.joint_types import JOINT_TYPES, value_names
from kinechain.layout.joint_values import (
    PLAIN_REALS,
    common_values,
    not_real,
    planar_value,
    scalar_value,
    shape_of,
)
from kinechain.layout.limits import LimitCheck
from kinechain.layout.robot_layout import RobotLayout, frozen
from kinechain.transform import Transform
from kinechain.urdf.reader import UrdfRobot

__all__ = ["JointInfo", "ConfigurationMap", "not_real"]
_MASKED = "pass joints.filled(x), or a dict of the joints you know"

_PLAIN_REALS = PLAIN_REALS
_F64 = np.dtype(np.float64)


@dataclass(frozen=True)
class JointInfo:
    """One URDF joint as kinechain presents it.

    Attributes:
        name: URDF joint name; for a planar joint ``P``, one of its coordinates ``P:x``,
            ``P:y``, ``P:yaw``.
        type: URDF joint type; for a planar coordinate the type it moves like
            (``"prismatic"`` for x and y [m], ``"continuous"`` for yaw [rad]).
        lower, upper: limits [rad] or [m]; ``-inf``/``inf`` where the URDF has none (a
            planar joint's coordinates always).
        mimic: ``(leader, multiplier, offset)`` for a mimic joint (its direct leader, as
            the URDF writes it), else ``None``.
        planar: the URDF planar joint a coordinate belongs to, else ``None``.
    """

    name: str
    type: str
    lower: float
    upper: float
    mimic: tuple[str, float, float] | None = None
    planar: str | None = None


def joint_infos(urdf: UrdfRobot, layout: RobotLayout) -> Mapping[str, JointInfo]:
    """:class:`JointInfo` of every moving joint, URDF document order (read-only)."""
    infos: dict[str, JointInfo] = {}
    for j in urdf.joints:
        for n in value_names(j.name, j.type) if j.type == "planar" else ():
            s = layout.joints[n]
            infos[n] = JointInfo(n, s.type, s.lower, s.upper, None, planar=j.name)
        if j.name not in layout.joints:
            continue
        s = layout.joints[j.name]
        mimic = (
            (j.mimic.joint, float(j.mimic.multiplier), float(j.mimic.offset)) if j.mimic else None
        )
        infos[j.name] = JointInfo(j.name, j.type, s.lower, s.upper, mimic)
    return MappingProxyType(infos)


class ConfigurationMap:
    """Validation of joint values and the map from values to Pinocchio's ``q``, for one robot.

    Read-only once built (every array is frozen): shared by every thread.

    Attributes:
        layout: the robot's layout (joints do not change when frames are added).
        joints: :class:`JointInfo` by joint name.
        named: SRDF named configurations, name -> {joint: value} (read-only).
    """

    def __init__(
        self,
        urdf: UrdfRobot,
        layout: RobotLayout,
        named: Mapping[str, Mapping[str, float]] | None = None,
    ) -> None:
        self.layout = layout
        self.name = layout.robot
        self.root = urdf.root
        self.fixed = frozenset(j.name for j in urdf.joints if j.type == "fixed")
        self.planar = {
            j.name: value_names(j.name, j.type) for j in urdf.joints if j.type == "planar"
        }
        self.joints = joint_infos(urdf, layout)
        self.index = {n: k for k, n in enumerate(layout.joint_names)}
        self.scalar = all(JOINT_TYPES[self.joints[n].type].nv == 1 for n in layout.joint_names)
        self.limits = LimitCheck(layout, self.joints)
        self.named: Mapping[str, Mapping[str, float]] = MappingProxyType(
            {k: MappingProxyType(dict(v)) for k, v in (named or {}).items()}
        )
        self._build_affine(layout)
        self._build_fast(layout)

    def _build_affine(self, layout: RobotLayout) -> None:
        """``q = A v + b`` for the entries linear in v; angles ``C v + c`` at rows ``cq``."""
        model = layout.model
        nv = layout.dof
        A, b = np.zeros((model.nq, nv)), np.array(pin.neutral(model), float)
        C, c, cq = [], [], []
        for s in layout.joints.values():
            if JOINT_TYPES[s.type].wraps:
                row = np.zeros(nv)
                row[s.column] = s.multiplier
                C.append(row), c.append(s.offset), cq.append(s.idx_q)
            else:
                A[s.idx_q, s.column], b[s.idx_q] = s.multiplier, s.offset
        self.q0 = frozen(np.array(pin.neutral(model), float))
        self.A, self.b = frozen(A), frozen(b)
        self.C = frozen(np.array(C, float) if C else np.zeros((0, nv)))
        self.c = frozen(np.array(c, float))
        self.cq = frozen(np.array(cq, int))

    def _build_fast(self, layout: RobotLayout) -> None:
        """Tables of the fast path (:meth:`fast_values`, :meth:`q`): the value getter of a
        full dict, and ``gather`` when ``q`` is ``v`` gathered (every row one value, x 1 + 0:
        no continuous joint, no floating base, every mimic a plain copy), else ``None``."""
        names = layout.joint_names
        self.shape = (len(names),) if self.scalar else None  # arrays: scalar joints only
        self._get = operator.itemgetter(*names) if len(names) >= 2 else None
        A, ok = self.A, not len(self.cq) and not layout.floating_base and not self.b.any()
        ok = ok and A.shape[0] >= 2 and bool(((A == 1.0).sum(1) == 1).all())
        ok = ok and int((A != 0.0).sum()) == A.shape[0]
        gather = np.argmax(A, axis=1) if ok else None
        self.gather = None if gather is None else frozen(gather)
        self._gather_items = None if gather is None else operator.itemgetter(*gather.tolist())

    # ------------------------------------------------------------------ values
    def values(
        self, joints: Any = None, *, check_limits: bool = True, strict: bool = False
    ) -> np.ndarray:
        """Joint values as a vector in ``joint_names`` order [rad or m], validated
        (see :meth:`kinechain.robot.model.Robot.values`)."""
        v = self.fast_values(joints, check_limits)
        if v is not None:  # never the caller's own array: a copy they cannot alias
            return v.copy() if v is joints else np.array(v, np.float64)
        layout = self.layout
        if joints is None:
            if strict and layout.dof:
                raise self._missing(layout.joint_names)
            return layout.neutral.copy()
        if isinstance(joints, str):
            joints = self.named_configuration(joints)
        if isinstance(joints, np.ma.MaskedArray):  # (its masked entries have no value)
            raise ConfigurationError(f"{self.name}: joint values as a masked array; {_MASKED}")
        if not isinstance(joints, np.ndarray) and isinstance(joints, Mapping):
            v = self._mapping_values(joints, strict)
        else:
            if not self.scalar:  # pragma: no cover - every value is one number (planar: three)
                raise ConfigurationError(
                    f"{self.name} has a joint of several values; give joint values by name"
                )
            if isinstance(joints, np.ndarray) and joints.dtype == np.float64:
                v = joints
            else:
                v = self._sequence_values(joints)
            if v.shape != layout.neutral.shape:
                raise ConfigurationError(
                    f"{self.name} takes {layout.dof} joint values "
                    f"{list(layout.joint_names)}, got shape {v.shape}"
                )
        self.limits.check(v, check_limits)
        return v.copy() if v is joints else v

    def fast_values(self, joints: Any, check_limits: bool = True) -> Any:
        """The two common inputs, validated cheaply, or ``None``.

        A float64 array of shape ``(dof,)`` comes back itself; a dict giving every joint
        by name, each value a plain int or float, comes back as a tuple in ``joint_names``
        order. Anything else, and any value out of bounds, NaN or infinite, gives ``None``:
        :meth:`values` then takes the full path, which raises its usual error.
        """
        got = common_values(joints, self.shape, self._get, len(self.index))
        if got is None:
            return None
        items = got.tolist() if type(got) is np.ndarray else got
        return got if self.limits.within(items, check_limits) else None

    def q(
        self,
        joints: Any = None,
        base_pose: Any = None,
        check_limits: bool = True,
        strict: bool = False,
    ) -> np.ndarray:
        """Pinocchio ``q`` (nq,) for these joint values (as :meth:`values`) and
        ``base_pose`` (as :meth:`q_from_values`); the common inputs take :meth:`fast_values`
        and, where ``q`` is the values gathered, skip the affine map."""
        gather = self.gather
        if base_pose is None and gather is not None and type(joints) is np.ndarray:
            if (  # fast_values inlined: the most common call of all
                joints.dtype is _F64
                and joints.shape == self.shape
                and self.limits.within(joints.tolist(), check_limits)
            ):
                return joints.take(gather)
        elif base_pose is None:
            v = self.fast_values(joints, check_limits)
            if v is not None:
                if gather is None:
                    return self.q_from_values(v if type(v) is np.ndarray else np.array(v, float))
                return np.array(self._gather_items(v), np.float64)
        v = self.values(joints, check_limits=check_limits, strict=strict)
        return self.q_from_values(v, base_pose)

    def named_configuration(self, name: str) -> Mapping[str, float]:
        """The SRDF named configuration ``name``; :class:`ConfigurationError` suggests."""
        try:
            return self.named[name]
        except KeyError:
            hint = (
                "the robot's SRDF defines none; pass load(..., srdf=PATH) to read one"
                if not self.named
                else "named configurations come from the SRDF (robot.named_configurations)"
            )
            raise ConfigurationError.for_name(
                name, self.name, self.named, kind="named configuration", hint=hint
            ) from None

    def _mapping_values(self, joints: Mapping[Any, Any], strict: bool) -> np.ndarray:
        v = self.layout.neutral.copy()
        for name, value in joints.items():
            k = self.index.get(name)
            if k is not None:
                v[k] = self.scalar_value(name, value)
            elif isinstance(name, str) and name in self.planar:
                self._whole_and_coordinate(name, joints)
                v[[self.index[n] for n in self.planar[name]]] = planar_value(
                    self.name, name, self.planar[name], value
                )
            else:
                raise self.bad_joint_name(name)
        if strict:
            given = {c for n in joints for c in self.planar.get(n, (n,))}
            if len(given) < len(self.index):
                raise self._missing([n for n in self.layout.joint_names if n not in given])
        return v

    def _whole_and_coordinate(self, name: str, joints: Mapping[Any, Any]) -> None:
        """Refuse planar joint ``name`` given whole beside one of its coordinates (one of
        the two would silently win)."""
        both = [c for c in self.planar[name] if c in joints]
        if both:
            raise ConfigurationError(
                f'{self.name}: joint "{name}" (planar) is given both whole and as "{both[0]}"; '
                "give one of them"
            )

    def _missing(self, names: Any) -> ConfigurationError:
        names = list(names)
        shown = ", ".join(f'"{n}"' for n in names[:10]) + (" ..." if len(names) > 10 else "")
        return ConfigurationError(
            f"{self.name}: strict=True needs every joint; missing {len(names)}: {shown} "
            "(pass them, or strict=False to take their neutral values)"
        )

    def bad_joint_name(self, name: Any) -> Exception:
        """The error for setting ``name``: a mimic joint, a fixed joint, or no joint at all."""
        info = self.joints.get(name) if isinstance(name, str) else None
        if info is not None and info.mimic:
            leader, mul, off = info.mimic
            return ConfigurationError(
                f'{self.name}: joint "{name}" is a mimic joint: it follows "{leader}" '
                f'(value = {mul:g} x {leader} + {off:g}); set "{leader}" instead'
            )
        if isinstance(name, str) and name in self.fixed:
            return ConfigurationError(f'{self.name}: joint "{name}" is fixed and takes no value')
        return JointNotFoundError.for_name(name, self.name, self.layout.joint_names)

    def _sequence_values(self, joints: Any) -> np.ndarray:
        """A float64 vector from a sequence or array of real numbers (not yet shape-checked):
        int/float arrays and lists of plain ints or floats convert directly; anything else
        goes item by item through :meth:`scalar_value`, which names the offending joint."""
        if isinstance(joints, (list, tuple)):
            if set(map(type, joints)) <= _PLAIN_REALS:
                try:
                    return np.array(joints, dtype=np.float64)
                except OverflowError:  # an int beyond float64: scalar_value names it
                    pass
            items: Any = joints
        else:
            try:
                a = np.asarray(joints)
            except (TypeError, ValueError):
                a = None
            if a is not None and a.dtype.kind in "fiu":
                return a.astype(np.float64)
            items = a.tolist() if a is not None and a.ndim == 1 else None
        names = self.layout.joint_names
        if items is None or len(items) != len(names):
            raise ConfigurationError(
                f"{self.name} takes {len(names)} joint values "
                f"{list(names)}, a sequence of numbers; got {shape_of(joints)}"
            )
        return np.array(
            [self.scalar_value(n, x, in_sequence=True) for n, x in zip(names, items)], np.float64
        )

    def scalar_value(self, name: str, value: Any, *, in_sequence: bool = False) -> float:
        """One joint value [rad or m] as a float: a real number, never a bool, complex or string."""
        return scalar_value(self.name, name, value, in_sequence=in_sequence)

    # ---------------------------------------------------------------------- q
    def q_from_values(self, v: np.ndarray, base_pose: Any = None) -> np.ndarray:
        """Pinocchio ``q`` (nq,) from a validated value vector (``joint_names`` order)."""
        q = np.dot(self.A, v)
        q += self.b
        if len(self.cq):
            a = self.C @ v + self.c
            q[self.cq] = np.cos(a)
            q[self.cq + 1] = np.sin(a)
        if self.layout.floating_base:
            q[:7] = self.base_xyzquat(base_pose)
        elif base_pose is not None:
            raise ConfigurationError(
                f"{self.name} has a fixed base; load it with floating_base=True to set base_pose"
            )
        return q

    def base_row(self, base_pose: Any) -> np.ndarray | None:
        """``base_pose`` as the kernels take it: ``None`` stays ``None`` (the identity), a
        floating base's pose becomes :meth:`base_xyzquat`; a fixed base refuses one."""
        if base_pose is None:
            return None
        if not self.layout.floating_base:
            raise ConfigurationError(
                f"{self.name} has a fixed base; load it with floating_base=True to set base_pose"
            )
        return self.base_xyzquat(base_pose)

    def base_xyzquat(self, base_pose: Any) -> np.ndarray:
        """``(x, y, z, qx, qy, qz, qw)`` of ``base_pose`` (``T_base_root``; None: identity)."""
        if base_pose is None:
            return np.array([0, 0, 0, 0, 0, 0, 1.0])
        base, root = self.layout.base_frame, self.root
        if isinstance(base_pose, Transform):
            if base_pose.to_frame != base or base_pose.from_frame != root:
                raise FrameMismatchError(
                    f"base_pose of {self.name} must be T_{base}_{root}, got {base_pose.name}"
                )
            T = base_pose.to_unit("m") if base_pose.unit != "m" else base_pose
        else:
            try:
                T = Transform.from_matrix(base_pose, to_frame=base, from_frame=root)
            except ShapeError as exc:
                raise ConfigurationError(f"{self.name}: base_pose: {exc}") from None
        if np.abs(T.translation).max() > MAX_MAGNITUDE:
            raise ConfigurationError(
                f"{self.name}: base_pose translation {T.translation.tolist()} is beyond "
                f"MAX_MAGNITUDE = {MAX_MAGNITUDE:g} m"
            )
        return np.concatenate([T.translation, T.quaternion_xyzw()])
