"""Frame-labelled rigid transforms.

Convention (the source document's, Lynch & Park's, Murray's): ``T_A_B`` is
``A_from_B``. It maps a point given in frame B into frame A::

    p_A = T_A_B @ p_B = R_A_B p_B + t_A_B

``t_A_B`` is the origin of B expressed in A. Composition is legal only when the
inner frames cancel: ``T_A_C = T_A_B @ T_B_C``. Anything else raises
:class:`~kinechain.errors.FrameMismatchError`, never a number. Every transform
also carries the length unit of its translation; mixing units raises
:class:`~kinechain.errors.UnitMismatchError` and conversion is explicit
(:meth:`Transform.to_unit`).

The checks a transform makes of what it is built from live here with it: frame labels, the
length unit, and a homogeneous matrix that is finite, within ``MAX_MAGNITUDE``, a proper
rotation (det R > 0) and orthonormal to ``ORTHOGONALITY_TOLERANCE`` (unless drift is allowed);
tolerances given by callers; and what the constructor says when it is handed a 4x4 instead of
a rotation and a translation. So do the ways in and out: URDF ``xyz``/``rpy``, quaternions,
``pinocchio.SE3`` and ``scipy.spatial.transform.Rotation``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from kinechain.arrays import array_protocol, as_points, readonly
from kinechain.checks import real_floats, real_scalar
from kinechain.constants import (
    IDENTITY_TOLERANCE,
    MAX_MAGNITUDE,
    ORTHOGONALITY_TOLERANCE,
    UNIT_SCALE_M,
)
from kinechain.errors import FrameMismatchError, NotRigidError, ShapeError, UnitMismatchError
from kinechain.rotation import (
    orthogonality_error,
    quaternion_wxyz,
    quaternion_xyzw,
    reproject_rotation,
    rotation_from_quaternion,
    rotation_from_rpy,
    rpy_from_rotation,
)

if TYPE_CHECKING:  # pragma: no cover
    import pinocchio
    from scipy.spatial.transform import Rotation

__all__ = ["Transform"]

_EYE4 = np.eye(4)
_BOTTOM = np.array([0.0, 0.0, 0.0, 1.0])

# ------------------------------------------------------ what a Transform is built from
#: Where a homogeneous 4x4 goes: the builder the constructor's messages point to.
FROM_MATRIX_HINT = "Transform.from_matrix(M, to_frame=..., from_frame=...)"


def no_translation_message(given: Any) -> str:
    """What ``Transform(...)`` without a translation says: the 4x4 builder, or the signature."""
    try:
        shape = np.shape(given)
    except ValueError:  # a ragged list
        shape = None
    signature = "Transform(rotation, translation, to_frame=..., from_frame=...)"
    if shape == (4, 4):
        return (
            f"Transform(M) with a homogeneous 4x4 M: use {FROM_MATRIX_HINT}; {signature} takes "
            "a (3, 3) rotation and a (3,) translation"
        )
    return (
        f"{signature} needs a translation of shape (3,); for a homogeneous 4x4 use "
        f"{FROM_MATRIX_HINT}"
    )


def check_unit(unit: Any) -> str:
    """``unit`` if it is one of ``UNIT_SCALE_M``'s names, else :class:`UnitMismatchError`."""
    if not isinstance(unit, str) or unit not in UNIT_SCALE_M:
        shown = f'"{unit}"' if isinstance(unit, str) else repr(unit)
        raise UnitMismatchError(f"Unknown length unit {shown}; valid units: {sorted(UNIT_SCALE_M)}")
    return unit


def check_label(label: object, what: str) -> str:
    """A non-empty frame name, else :class:`FrameMismatchError` naming ``what``."""
    if not isinstance(label, str) or not label:
        raise FrameMismatchError(f"{what} must be a non-empty frame name, got {label!r}")
    return label


def check_tolerance(value: Any, what: str) -> float:
    """A tolerance: one finite real number >= 0 (ShapeError otherwise, naming ``what``)."""
    x = real_scalar(value, what)
    if not (math.isfinite(x) and x >= 0.0):
        raise ShapeError(f"{what} must be a finite number >= 0, got {x}")
    return x


def check_rigid(
    m: np.ndarray, to_frame: Any, from_frame: Any, unit: Any, allow_drift: bool
) -> None:
    """Labels, unit and the 4x4 ``m`` of ``T_to_from``: finite, translation within
    ``MAX_MAGNITUDE`` [unit], ``det R > 0``, ``||R^T R - I||_F <= ORTHOGONALITY_TOLERANCE``
    unless ``allow_drift``. Raises FrameMismatchError, UnitMismatchError, NotRigidError
    (carrying the measured error) or ShapeError."""
    check_label(to_frame, "to_frame")
    check_label(from_frame, "from_frame")
    check_unit(unit)
    name = f"T_{to_frame}_{from_frame}"
    if not np.isfinite(m).all():
        raise NotRigidError(f"{name} contains NaN or inf: {m.tolist()}")
    reach = float(np.abs(m[:3, 3]).max())
    if reach > MAX_MAGNITUDE:
        raise ShapeError(
            f"{name}: translation {reach:.3g} {unit} is beyond MAX_MAGNITUDE = "
            f"{MAX_MAGNITUDE:g}; products of such transforms would overflow"
        )
    R = m[:3, :3]
    err = orthogonality_error(R)
    det = float(np.linalg.det(R))
    if det <= 0.0:
        raise NotRigidError(
            f"{name} is not a rotation: det R = {det:.3g} (a reflection or singular)", err
        )
    if err > ORTHOGONALITY_TOLERANCE and not allow_drift:
        raise NotRigidError(
            f"{name} is not rigid: ||R^T R - I||_F = {err:.3e} > "
            f"{ORTHOGONALITY_TOLERANCE:g}; pass allow_drift=True to measure it and "
            "reprojected() to repair it",
            err,
        )


class Transform:
    """An immutable rigid transform ``T_to_from`` with frame labels and a length unit.

    Attributes:
        rotation: ``R_to_from``, shape (3, 3), read-only, in SO(3).
        translation: ``t_to_from``, shape (3,), read-only, in ``unit``.
        to_frame: the frame points are mapped into (A of ``T_A_B``).
        from_frame: the frame points are given in (B of ``T_A_B``).
        unit: length unit of ``translation``: "m", "cm" or "mm".
        matrix: the homogeneous 4x4, read-only.

    Construction checks rigidity: any NaN/inf, ``||R^T R - I||_F >
    ORTHOGONALITY_TOLERANCE`` or ``det R <= 0`` raises
    :class:`~kinechain.errors.NotRigidError` carrying the measured error, unless
    ``allow_drift=True`` (then only finiteness and ``det R > 0`` are required, so a
    drifted block can be measured with :meth:`orthogonality_error` and repaired
    with :meth:`reprojected`).
    """

    __slots__ = ("_m", "to_frame", "from_frame", "unit")

    _m: np.ndarray
    to_frame: str
    from_frame: str
    unit: str

    def __new__(cls, *args: Any, **kwargs: Any) -> Transform:
        # without a translation, ``Transform(M)`` would die in argument binding with a bare
        # TypeError; a 4x4 there is the usual slip, so say where the 4x4 builder is
        if len(args) < 2 and "translation" not in kwargs:
            given = args[0] if args else kwargs.get("rotation")
            raise ShapeError(no_translation_message(given))
        return super().__new__(cls)

    def __init__(
        self,
        rotation: Any,
        translation: Any,
        *,
        to_frame: str,
        from_frame: str,
        unit: str = "m",
        allow_drift: bool = False,
    ) -> None:
        R = real_floats(rotation, "rotation")
        t = real_floats(translation, "translation")
        if R.shape != (3, 3):
            hint = f"; for a homogeneous 4x4 use {FROM_MATRIX_HINT}" if R.shape == (4, 4) else ""
            raise ShapeError(f"rotation must have shape (3, 3), got {R.shape}{hint}")
        if t.shape != (3,):
            raise ShapeError(f"translation must have shape (3,), got {t.shape}")
        m = np.empty((4, 4))
        m[:3, :3] = R
        m[:3, 3] = t
        m[3] = _BOTTOM
        self._init(m, to_frame, from_frame, unit, allow_drift)

    def _init(
        self, m: np.ndarray, to_frame: str, from_frame: str, unit: str, allow_drift: bool
    ) -> None:
        check_rigid(m, to_frame, from_frame, unit, allow_drift)
        set_ = object.__setattr__
        set_(self, "_m", readonly(m))
        set_(self, "to_frame", to_frame)
        set_(self, "from_frame", from_frame)
        set_(self, "unit", unit)

    @classmethod
    def from_rigid(
        cls, m: np.ndarray, to_frame: str, from_frame: str, unit: str, read_only: bool = False
    ) -> Transform:
        """Wrap a matrix already known rigid (a product or inverse of checked transforms),
        not copied: it is made read-only here, or ``read_only=True`` says it already is."""
        self = object.__new__(cls)
        if not read_only:
            m.setflags(write=False)
        _SET_M(self, m)
        _SET_TO(self, to_frame)
        _SET_FROM(self, from_frame)
        _SET_UNIT(self, unit)
        return self

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError(f"Transform is immutable; cannot set {key!r}")

    def __delattr__(self, key: str) -> None:
        raise AttributeError(f"Transform is immutable; cannot delete {key!r}")

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle and copy as the matrix and labels; a drifted transform (made with
        ``allow_drift=True``) comes back drifted, exactly as it was."""
        drifted = orthogonality_error(self._m[:3, :3]) > ORTHOGONALITY_TOLERANCE
        return (
            _rebuild,
            (self._m.copy(), self.to_frame, self.from_frame, self.unit, drifted),
        )

    # ----------------------------------------------------------------- builders
    @classmethod
    def from_matrix(
        cls,
        matrix: Any,
        *,
        to_frame: str,
        from_frame: str,
        unit: str = "m",
        allow_drift: bool = False,
    ) -> Transform:
        """From a homogeneous 4x4 ``T_to_from`` (bottom row must be ``[0, 0, 0, 1]``)."""
        m = real_floats(matrix, "matrix")
        if m.shape != (4, 4):
            raise ShapeError(f"matrix must have shape (4, 4), got {m.shape}")
        if np.isfinite(m).all() and not np.array_equal(m[3], _BOTTOM):
            raise NotRigidError(
                f"T_{to_frame}_{from_frame}: bottom row must be [0, 0, 0, 1], got {m[3].tolist()}"
            )
        self = object.__new__(cls)
        self._init(m, to_frame, from_frame, unit, allow_drift)
        return self

    @classmethod
    def identity(cls, frame: str, unit: str = "m") -> Transform:
        """``T_frame_frame``: the identity on one frame."""
        check_label(frame, "frame")
        check_unit(unit)
        return cls.from_rigid(_EYE4.copy(), frame, frame, unit)

    @classmethod
    def from_xyz_rpy(
        cls,
        xyz: Sequence[float],
        rpy: Sequence[float],
        *,
        to_frame: str,
        from_frame: str,
        unit: str = "m",
    ) -> Transform:
        """URDF ``<origin xyz rpy>``: fixed-axis roll, pitch, yaw, ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

        ``xyz`` in ``unit``, ``rpy`` [rad].
        """
        R = rotation_from_rpy(rpy)
        return cls(R, xyz, to_frame=to_frame, from_frame=from_frame, unit=unit)

    @classmethod
    def from_xyz_quat(
        cls,
        xyz: Sequence[float],
        quat_xyzw: Sequence[float],
        *,
        to_frame: str,
        from_frame: str,
        unit: str = "m",
    ) -> Transform:
        """From a translation and a quaternion ``(x, y, z, w)`` (normalised; must be nonzero)."""
        R = rotation_from_quaternion(quat_xyzw, f"T_{to_frame}_{from_frame}: quaternion")
        return cls(R, xyz, to_frame=to_frame, from_frame=from_frame, unit=unit)

    @classmethod
    def from_se3(
        cls, se3: pinocchio.SE3, *, to_frame: str, from_frame: str, unit: str = "m"
    ) -> Transform:
        """From a ``pinocchio.SE3`` (copied: Pinocchio's objects are mutable references)."""
        return cls.from_matrix(
            np.array(se3.homogeneous), to_frame=to_frame, from_frame=from_frame, unit=unit
        )

    @classmethod
    def from_rotation(
        cls,
        rotation: Rotation,
        translation: Sequence[float] = (0.0, 0.0, 0.0),
        *,
        to_frame: str,
        from_frame: str,
        unit: str = "m",
    ) -> Transform:
        """From a single ``scipy.spatial.transform.Rotation`` and a translation."""
        return cls(
            rotation.as_matrix(), translation, to_frame=to_frame, from_frame=from_frame, unit=unit
        )

    def to_unit(self, unit: str) -> Transform:
        """The same transform with its translation expressed in ``unit``."""
        check_unit(unit)
        if unit == self.unit:
            return self
        m = self._m.copy()
        m[:3, 3] *= UNIT_SCALE_M[self.unit] / UNIT_SCALE_M[unit]
        return Transform.from_rigid(m, self.to_frame, self.from_frame, unit)

    def quaternion_xyzw(self) -> np.ndarray:
        """Unit quaternion ``(x, y, z, w)`` of the rotation (scipy's, Pinocchio's, ROS's order),
        ``w >= 0``; shape (4,)."""
        return quaternion_xyzw(self.rotation)

    def quaternion_wxyz(self) -> np.ndarray:
        """Unit quaternion ``(w, x, y, z)`` (pytransform3d's, MuJoCo's order), ``w >= 0``."""
        return quaternion_wxyz(self.rotation)

    def rpy(self) -> tuple[float, float, float]:
        """``(roll, pitch, yaw)`` [rad], URDF's convention: the inverse of :meth:`from_xyz_rpy`;
        pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi], rebuilding the rotation to
        ``RPY_RECONSTRUCTION_TOLERANCE`` near gimbal lock too (:func:`rpy_from_rotation`)."""
        return rpy_from_rotation(self.rotation)

    def to_se3(self) -> pinocchio.SE3:
        """A new ``pinocchio.SE3`` in metres (converted from ``unit`` if needed)."""
        import pinocchio

        m = self.to_unit("m").matrix
        return pinocchio.SE3(m[:3, :3].copy(), m[:3, 3].copy())

    def to_rotation(self) -> Rotation:
        """The rotation block as a ``scipy.spatial.transform.Rotation``."""
        from scipy.spatial.transform import Rotation

        return Rotation.from_matrix(self.rotation)

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> np.ndarray:
        """``np.asarray(T)``: the homogeneous 4x4 as a read-only copy (labels are lost);
        ``np.array(T)`` a writable copy; ``copy=False`` the read-only matrix itself
        (:func:`~kinechain.arrays.array_protocol`)."""
        return array_protocol(self._m, dtype, copy, self.name)

    #: numpy defers ``ndarray @ T`` (and other operators) to :meth:`__rmatmul__`
    __array_ufunc__ = None

    def __rmatmul__(self, other: Any) -> Any:
        raise ShapeError(
            f"{type(other).__name__} @ {self.name} is not defined: an unlabelled matrix cannot "
            f"compose with a labelled transform; use {self.name} @ points (points (N, 3) in "
            f'"{self.from_frame}"), or np.asarray(T) / T.matrix for the plain 4x4'
        )

    # ---------------------------------------------------------------- accessors
    @property
    def matrix(self) -> np.ndarray:
        """Homogeneous 4x4 ``T_to_from`` (read-only)."""
        return self._m

    @property
    def rotation(self) -> np.ndarray:
        """``R_to_from``, shape (3, 3), read-only."""
        return self._m[:3, :3]

    @property
    def translation(self) -> np.ndarray:
        """``t_to_from`` in ``unit``, shape (3,), read-only."""
        return self._m[:3, 3]

    @property
    def name(self) -> str:
        """``"T_<to_frame>_<from_frame>"``."""
        return f"T_{self.to_frame}_{self.from_frame}"

    # --------------------------------------------------------------- the group
    def inverse(self) -> Transform:
        """``T_from_to``: the labels swap, ``R^T`` and ``-R^T t``."""
        m = np.empty((4, 4))
        Rt = self._m[:3, :3].T
        m[:3, :3] = Rt
        m[:3, 3] = -(Rt @ self._m[:3, 3])
        m[3] = _BOTTOM
        return Transform.from_rigid(m, self.from_frame, self.to_frame, self.unit)

    def __matmul__(self, other: Any) -> Any:
        """``T_A_B @ T_B_C -> T_A_C``; ``T_A_B @ p_B -> p_A`` for points (3,) or (N, 3)."""
        if isinstance(other, Transform):
            if self.from_frame != other.to_frame:
                raise FrameMismatchError(_mismatch_message(self, other))
            if self.unit != other.unit:
                raise UnitMismatchError(
                    f"Cannot compose {self.name} [{self.unit}] @ {other.name} [{other.unit}]: "
                    f'units differ; convert one explicitly, e.g. .to_unit("{self.unit}")'
                )
            return Transform.from_rigid(
                self._m @ other._m, self.to_frame, other.from_frame, self.unit
            )
        if isinstance(other, (np.ndarray, list, tuple)):
            return self.apply(other)
        if other is None or isinstance(other, (int, float, complex, str, np.number)):
            raise ShapeError(
                f"{self.name} @ {type(other).__name__}: a Transform composes with a Transform "
                "and maps points of shape (3,) or (N, 3)"
            )
        return NotImplemented

    def apply(
        self, points: Any, *, frame: str | None = None, unit: str | None = None
    ) -> np.ndarray:
        """Map points given in ``from_frame`` into ``to_frame``: ``p @ R.T + t``.

        Args:
            points: shape (3,) or (N, 3), in ``unit`` (vectorised; no Python loop).
            frame: if given, the frame the points are declared in; it must be
                ``from_frame`` or :class:`FrameMismatchError` is raised.
            unit: if given, the unit the points are declared in; it must be this
                transform's unit or :class:`UnitMismatchError` is raised.

        Returns:
            A new array of the same shape, in ``to_frame``, in ``unit``.
        """
        if frame is not None and frame != self.from_frame:
            raise FrameMismatchError(
                f'Points are given in frame "{frame}" but {self.name} maps points from '
                f'"{self.from_frame}"; use T_{self.to_frame}_{frame} instead'
            )
        if unit is not None and unit != self.unit:
            raise UnitMismatchError(
                f"Points are in [{unit}] but {self.name} is in [{self.unit}]; convert one "
                f'explicitly, e.g. .to_unit("{unit}")'
            )
        p = as_points(points)
        out = np.matmul(p, self._m[:3, :3].T)
        out += self._m[:3, 3]
        return out

    # --------------------------------------------- the source document's checks
    def orthogonality_error(self) -> float:
        """``||R^T R - I||_F`` of the rotation block [dimensionless]."""
        return orthogonality_error(self._m[:3, :3])

    def reprojected(self) -> Transform:
        """The nearest proper rigid transform (rotation re-projected by SVD), same labels."""
        m = self._m.copy()
        m[:3, :3] = reproject_rotation(m[:3, :3])
        return Transform.from_rigid(m, self.to_frame, self.from_frame, self.unit)

    def identity_error(self) -> float:
        """``||T T^-1 - I_4||_F`` with ``T^-1`` from a general matrix inverse [dimensionless]."""
        return float(np.linalg.norm(self._m @ np.linalg.inv(self._m) - _EYE4))

    def round_trip_error(self, points: Any) -> float:
        """``max_i ||T^-1 (T p_i) - p_i||_2`` [``unit``]; the source document's epsilon."""
        p = as_points(points)
        if p.size == 0:
            return 0.0  # no point, no error
        forward = self.apply(p)
        back = self.inverse().apply(forward)
        return float(np.max(np.linalg.norm(np.atleast_2d(back - p), axis=1)))

    def is_trusted(self, tolerance: float = IDENTITY_TOLERANCE) -> bool:
        """True when ``identity_error() <= tolerance`` (a number >= 0)."""
        return self.identity_error() <= check_tolerance(tolerance, "tolerance")

    # ------------------------------------------------------------- comparisons
    def allclose(self, other: Transform, atol: float = 1e-9) -> bool:
        """Same labels and unit, matrices equal to ``atol`` (a number >= 0, in ``unit`` /
        dimensionless)."""
        if not isinstance(other, Transform):
            raise ShapeError(f"allclose compares two Transforms, got {type(other).__name__}")
        atol = check_tolerance(atol, "atol")
        return (
            self.to_frame == other.to_frame
            and self.from_frame == other.from_frame
            and self.unit == other.unit
            and bool(np.allclose(self._m, other._m, atol=atol, rtol=0.0))
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Transform):
            return NotImplemented
        return (
            self.to_frame == other.to_frame
            and self.from_frame == other.from_frame
            and self.unit == other.unit
            and bool(np.array_equal(self._m, other._m))
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        t = np.array2string(self.translation, precision=6, separator=", ", suppress_small=True)
        q = np.array2string(
            self.quaternion_xyzw(), precision=6, separator=", ", suppress_small=True
        )
        return f"Transform({self.name}, translation={t} {self.unit}, quat_xyzw={q})"


# slot setters, bypassing the immutability guard of __setattr__ (fast path of from_rigid)
_SET_M = Transform._m.__set__  # type: ignore[attr-defined]
_SET_TO = Transform.to_frame.__set__  # type: ignore[attr-defined]
_SET_FROM = Transform.from_frame.__set__  # type: ignore[attr-defined]
_SET_UNIT = Transform.unit.__set__  # type: ignore[attr-defined]


def _rebuild(
    m: np.ndarray, to_frame: str, from_frame: str, unit: str, allow_drift: bool = False
) -> Transform:
    """Unpickle a :class:`Transform` (labels, unit and rigidity checked again)."""
    return Transform.from_matrix(
        m, to_frame=to_frame, from_frame=from_frame, unit=unit, allow_drift=allow_drift
    )


def _mismatch_message(left: Transform, right: Transform) -> str:
    msg = (
        f"Cannot compose {left.name} @ {right.name}: the inner frames do not cancel "
        f'("{left.from_frame}" != "{right.to_frame}"); {left.name} maps points from '
        f'"{left.from_frame}" but {right.name} maps them into "{right.to_frame}".'
    )
    if right.from_frame == left.from_frame:
        msg += f" Did you mean {left.name} @ {right.name}.inverse()?"
    elif right.from_frame == left.to_frame:
        msg += f" Did you mean {right.name} @ {left.name}?"
    elif left.to_frame == right.to_frame:
        msg += f" Did you mean {left.name}.inverse() @ {right.name}?"
    return msg
