"""Ways into and out of :class:`~kinechain.transform.Transform`: URDF ``xyz``/``rpy``,
quaternions, ``pinocchio.SE3`` and ``scipy.spatial.transform.Rotation``.

A mixin, so the class keeps one small core (:mod:`kinechain.transform`) and these builders are
written once, in terms of the core constructor ``cls(rotation, translation, ...)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from kinechain.rotation import rotation_from_quaternion, rotation_from_rpy

if TYPE_CHECKING:  # pragma: no cover
    import pinocchio
    from scipy.spatial.transform import Rotation

__all__ = ["TransformInterop"]


class TransformInterop:
    """Builders and conversions of :class:`~kinechain.transform.Transform`."""

    __slots__ = ()

    @classmethod
    def from_xyz_rpy(
        cls,
        xyz: Sequence[float],
        rpy: Sequence[float],
        *,
        to_frame: str,
        from_frame: str,
        unit: str = "m",
    ) -> Any:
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
    ) -> Any:
        """From a translation and a quaternion ``(x, y, z, w)`` (normalised; must be nonzero)."""
        R = rotation_from_quaternion(quat_xyzw, f"T_{to_frame}_{from_frame}: quaternion")
        return cls(R, xyz, to_frame=to_frame, from_frame=from_frame, unit=unit)

    @classmethod
    def from_se3(
        cls, se3: pinocchio.SE3, *, to_frame: str, from_frame: str, unit: str = "m"
    ) -> Any:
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
    ) -> Any:
        """From a single ``scipy.spatial.transform.Rotation`` and a translation."""
        return cls(
            rotation.as_matrix(), translation, to_frame=to_frame, from_frame=from_frame, unit=unit
        )

    # -------------------------------------------------------------- conversions
    def to_se3(self) -> pinocchio.SE3:
        """A new ``pinocchio.SE3`` in metres (converted from ``unit`` if needed)."""
        import pinocchio

        m = self.to_unit("m").matrix  # type: ignore[attr-defined]
        return pinocchio.SE3(m[:3, :3].copy(), m[:3, 3].copy())

    def to_rotation(self) -> Rotation:
        """The rotation block as a ``scipy.spatial.transform.Rotation``."""
        from scipy.spatial.transform import Rotation

        return Rotation.from_matrix(self.rotation)
