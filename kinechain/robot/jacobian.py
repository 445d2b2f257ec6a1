"""Frame-labelled Jacobians at one configuration, and the twists they give.

A :class:`Jacobian` says which point it is taken at (the origin of :attr:`Jacobian.frame`),
which frame both its halves are expressed in (:attr:`Jacobian.expressed_in`) and which
joint each column belongs to (:attr:`Jacobian.columns`). Rows are ``(vx, vy, vz, wx, wy,
wz)``: the velocity [m/s] of the origin of ``frame`` and the angular velocity [rad/s] of
``frame``, per unit joint rate ([rad/s] for revolute and continuous joints, [m/s] for
prismatic ones). ``J @ qdot`` is a :class:`Twist` with the same labels.

Pinocchio's reference frames, for readers who know them: ``expressed_in`` = the base
frame (the default) is ``LOCAL_WORLD_ALIGNED``; ``expressed_in=frame`` is ``LOCAL`` (the
body Jacobian); any other frame ``E`` of the robot rotates both halves by ``R_E_base``
(the point stays the origin of ``frame``: re-expressing is the adjoint of a pure rotation).

Columns: one per independent joint in ``robot.joint_names`` order; a mimic joint adds
``multiplier`` times its own column to its leader's (Pinocchio's velocity map
of the layout, :attr:`RobotLayout.velocity_map`); a continuous joint's column is its angle
rate; a planar joint's three columns are the rates of its coordinates ``x``, ``y`` [m/s]
and ``yaw`` [rad/s] (:mod:`kinechain.layout.planar`). For a floating base,
``include_base=True`` puts six columns first, :data:`BASE_COLUMNS`: the base twist
``(v_b, w_b)``, the linear velocity of the root link's origin and its angular velocity,
both expressed in the root link's frame, i.e. Pinocchio's free-flyer velocity ``v[:6]``
(the convention of :meth:`kinechain.verify.oracle.OracleTree.jacobian`).

``Robot.jacobian`` computes with the robot's kernels (:mod:`kinechain.batch.single`) and
labels the result with :func:`labelled_jacobian`; the Pinocchio reference is
:func:`kinechain.layout.reference.frame_jacobian`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinechain.arrays import array_protocol
from kinechain.checks import real_floats
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import (
    ConfigurationError,
    FrameMismatchError,
    JointNotFoundError,
    ShapeError,
)
from kinechain.layout.frames import frame_index
from kinechain.transform import Transform

__all__ = ["BASE_COLUMNS", "TWIST_ROWS", "Jacobian", "Twist", "labelled_jacobian"]

#: Row labels: linear velocity [unit/s], then angular velocity [rad/s].
TWIST_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")
#: Labels of the six base columns of ``include_base=True`` (root-link twist, root frame).
BASE_COLUMNS = tuple(f"base:{c}" for c in TWIST_ROWS)


def _bounded(rates: np.ndarray, robot: str) -> np.ndarray:
    """Joint rates, each finite and within ``MAX_MAGNITUDE`` (else the twist overflows)."""
    bad = ~(np.abs(rates) <= MAX_MAGNITUDE)  # NaN fails too
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ShapeError(
            f"{robot}: J @ qdot: rate {k} = {rates[k]:.6g} must be finite and within "
            f"MAX_MAGNITUDE = {MAX_MAGNITUDE:g}"
        )
    return rates


def _readonly(a: Any, shape: tuple[int, ...] | None = None, what: str = "array") -> np.ndarray:
    """A read-only float64 copy of ``a``, of ``shape`` when given, finite (ShapeError
    otherwise; also for strings, complex numbers, booleans: never converted)."""
    out = real_floats(a, what)
    if shape is not None and out.shape != shape:
        raise ShapeError(f"{what} must have shape {shape}, got {out.shape}")
    if not np.isfinite(out).all():
        raise ShapeError(f"{what} must be finite, got {out.tolist()!r:.80}")
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class Twist:
    """The velocity of the origin of :attr:`frame` and the angular velocity of that frame,
    both expressed in :attr:`expressed_in`.

    Attributes:
        linear: (3,) read-only, [unit/s].
        angular: (3,) read-only, [rad/s].
        frame: the frame whose origin moves (and which rotates).
        expressed_in: the frame both vectors are given in.
        unit: length unit of :attr:`linear` ("m").
    """

    linear: np.ndarray
    angular: np.ndarray
    frame: str
    expressed_in: str
    unit: str = "m"

    def __post_init__(self) -> None:
        object.__setattr__(self, "linear", _readonly(self.linear, (3,), "linear"))
        object.__setattr__(self, "angular", _readonly(self.angular, (3,), "angular"))

    @property
    def vector(self) -> np.ndarray:
        """``(vx, vy, vz, wx, wy, wz)``, a new (6,) array."""
        return np.concatenate([self.linear, self.angular])

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle and copy by value (arrays read-only again on the other side)."""
        args = (np.array(self.linear), np.array(self.angular), self.frame, self.expressed_in)
        return (Twist, (*args, self.unit))

    def __repr__(self) -> str:
        lin = np.array2string(self.linear, precision=6, separator=", ", suppress_small=True)
        ang = np.array2string(self.angular, precision=6, separator=", ", suppress_small=True)
        return (
            f"Twist(origin of {self.frame!r} in {self.expressed_in!r}: linear={lin} "
            f"{self.unit}/s, angular={ang} rad/s)"
        )


@dataclass(frozen=True, eq=False)
class Jacobian:
    """The geometric Jacobian of the origin of :attr:`frame` (see the module docstring).

    Attributes:
        matrix: (6, n) read-only; rows :data:`TWIST_ROWS`, columns :attr:`columns`.
        frame: the frame whose origin's velocity the rows give.
        expressed_in: the frame both halves are expressed in.
        joint_names: the robot's independent joints (``robot.joint_names``).
        include_base: whether the six :data:`BASE_COLUMNS` come first.
        unit: length unit of the linear rows ("m").
        robot: the robot's name, for messages.
        frame_names: the frames :meth:`to` accepts (every frame of the robot).
        rotations: (F, 3, 3) read-only, ``R_base_f`` of each of :attr:`frame_names` at the
            configuration the Jacobian was taken at (what :meth:`to` rotates by).
    """

    matrix: np.ndarray
    frame: str
    expressed_in: str
    joint_names: tuple[str, ...]
    include_base: bool = False
    unit: str = "m"
    robot: str = ""
    frame_names: tuple[str, ...] = ()
    rotations: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 3)), repr=False)

    def __post_init__(self) -> None:
        n = len(self.joint_names) + (6 if self.include_base else 0)
        object.__setattr__(self, "matrix", _readonly(self.matrix, (6, n), "matrix"))
        F = len(self.frame_names)
        object.__setattr__(self, "rotations", _readonly(self.rotations, (F, 3, 3), "rotations"))

    @property
    def columns(self) -> tuple[str, ...]:
        """A label per column: :data:`BASE_COLUMNS` (``include_base``), then joint names."""
        return (BASE_COLUMNS if self.include_base else ()) + tuple(self.joint_names)

    def __matmul__(self, qdot: Any) -> Twist:
        """The :class:`Twist` for joint rates ``qdot``: shape (n,) in :attr:`columns` order
        ([rad/s] or [m/s]), or a mapping joint name -> rate (joints not given: 0)."""
        rates = self._rates(qdot)
        v = self.matrix @ rates
        return Twist(v[:3], v[3:], self.frame, self.expressed_in, self.unit)

    def _rates(self, qdot: Any) -> np.ndarray:
        n = self.matrix.shape[1]
        if isinstance(qdot, Mapping):
            if self.include_base:
                raise ConfigurationError(
                    f"{self.robot}: a Jacobian with include_base=True takes qdot as an array "
                    f"of {n} rates (6 base twist components, then {list(self.joint_names)})"
                )
            rates = np.zeros(n)
            index = {name: k for k, name in enumerate(self.joint_names)}
            for name, value in qdot.items():
                if name not in index:
                    raise JointNotFoundError.for_name(name, self.robot, self.joint_names)
                rates[index[name]] = real_floats(value, f'{self.robot}: J @ qdot: "{name}"')
            return _bounded(rates, self.robot)
        rates = real_floats(qdot, f"{self.robot}: J @ qdot: joint rates")
        if rates.shape != (n,):
            raise ShapeError(
                f"{self.robot}: J @ qdot takes {n} joint rates {list(self.columns)}, "
                f"got shape {rates.shape}"
            )
        return _bounded(rates, self.robot)

    def to(self, target: str | Transform) -> Jacobian:
        """This Jacobian with both halves re-expressed in ``target`` (same point, same columns).

        ``target``: a frame of the robot (its rotation at this Jacobian's configuration
        is stored in :attr:`rotations`), or a :class:`Transform` ``T_new_old`` whose
        ``from_frame`` is :attr:`expressed_in` (:class:`FrameMismatchError` otherwise;
        only its rotation matters).
        """
        if isinstance(target, Transform):
            if target.from_frame != self.expressed_in:
                raise FrameMismatchError(
                    f'Cannot re-express a Jacobian expressed in "{self.expressed_in}" with '
                    f'{target.name}: it maps from "{target.from_frame}"; pass '
                    f"T_{target.to_frame}_{self.expressed_in}"
                )
            R, new = target.rotation, target.to_frame
        else:
            R, new = self.rotation(target, self.expressed_in), target
        m = self.matrix
        matrix = np.vstack((R @ m[:3], R @ m[3:]))
        return Jacobian(
            matrix, self.frame, new, self.joint_names, self.include_base, self.unit,
            self.robot, self.frame_names, self.rotations,
        )  # fmt: skip

    def rotation(self, to_frame: str, from_frame: str) -> np.ndarray:
        """``R_to_from`` (3, 3) between two frames at this Jacobian's configuration."""
        return self._R_base(to_frame).T @ self._R_base(from_frame)

    def _R_base(self, frame: str) -> np.ndarray:
        return self.rotations[frame_index(self.robot, self.frame_names).position(frame)]

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> np.ndarray:
        """``np.asarray(J)``: :attr:`matrix`, (6, n), rows :data:`TWIST_ROWS`, as a read-only
        copy (labels are lost); ``np.array(J)`` a writable copy; ``copy=False`` the read-only
        matrix itself (:func:`~kinechain.arrays.array_protocol`)."""
        return array_protocol(self.matrix, dtype, copy, f"Jacobian of {self.frame!r}")

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle and copy by value (arrays read-only again on the other side)."""
        args = (
            np.array(self.matrix), self.frame, self.expressed_in, tuple(self.joint_names),
            self.include_base, self.unit, self.robot, tuple(self.frame_names),
            np.array(self.rotations),
        )  # fmt: skip
        return (Jacobian, args)

    def __repr__(self) -> str:
        return (
            f"Jacobian(origin of {self.frame!r}, expressed_in={self.expressed_in!r}, "
            f"shape={self.matrix.shape}, include_base={self.include_base})"
        )


def labelled_jacobian(
    matrix: np.ndarray, frame: str, out: str, layout: Any, include_base: bool, rotations: Any
) -> Jacobian:
    """A Jacobian the kernels computed (float64, finite, of the right shapes): built
    without the public constructor's checks, its arrays read-only copies all the same.
    ``out``: the frame it is expressed in; ``rotations``: (F, 3, 3) ``R_base_f``."""
    J = object.__new__(Jacobian)
    fields = {
        "matrix": np.array(matrix), "frame": frame, "expressed_in": out,
        "joint_names": layout.joint_names, "include_base": include_base, "unit": "m",
        "robot": layout.robot, "frame_names": layout.frame_names,
        "rotations": np.array(rotations),
    }  # fmt: skip
    for key, value in fields.items():
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
        object.__setattr__(J, key, value)
    return J
