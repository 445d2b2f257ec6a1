"""Named tolerances and unit scales. Every tolerance states its unit."""

from __future__ import annotations

from types import MappingProxyType

#: Largest accepted ``||R^T R - I||_F`` of a rotation block [dimensionless].
ORTHOGONALITY_TOLERANCE = 1e-6

#: Largest accepted round-trip error ``||T^-1 (T p) - p||_2`` of a resolved point [m].
ROUND_TRIP_TOLERANCE_M = 1e-6

#: Largest accepted ``||T T^-1 - I_4||_F`` [dimensionless].
IDENTITY_TOLERANCE = 1e-6

#: Cross-check tolerance between Pinocchio and the oracle, translation [m].
CHECK_TRANSLATION_TOLERANCE_M = 1e-9

#: Cross-check tolerance between Pinocchio and the oracle, rotation angle [rad].
CHECK_ROTATION_TOLERANCE_RAD = 1e-9

#: Metres per unit, for every length unit kinechain accepts.
UNIT_SCALE_M: MappingProxyType[str, float] = MappingProxyType({"m": 1.0, "cm": 1e-2, "mm": 1e-3})

#: Where kinechain composes long chains itself (the oracle, the batch path), a
#: composed rotation block whose ``||R^T R - I||_F`` exceeds this is re-projected
#: onto SO(3) by SVD [dimensionless]. Far below ORTHOGONALITY_TOLERANCE on purpose.
REPROJECT_THRESHOLD = 1e-12

#: Largest URDF kinechain reads [bytes]; the largest example-robot-data URDF is far smaller.
MAX_URDF_BYTES = 16 * 1024 * 1024

#: Wall-time bound of one xacro expansion [s], the child process's start included; real
#: robot files expand in a few seconds at most.
XACRO_TIMEOUT_S = 60.0

#: Address-space bound of the process that expands xacro [bytes] (RLIMIT_AS).
XACRO_MAX_MEMORY_BYTES = 2 * 1024 * 1024 * 1024

#: What that process may write beside the expanded text (at most MAX_URDF_BYTES) [bytes]:
#: its report of warnings and included files.
XACRO_MAX_REPORT_BYTES = 4 * 1024 * 1024

#: Largest magnitude accepted for a URDF origin coordinate [m], a base-pose translation
#: [m], or a joint value when limits are not checked [rad or m]. Far beyond any robot,
#: and far enough below float64's 1.8e308 that no chain of at most MAX_TREE_DEPTH
#: joints can overflow: forward kinematics never returns NaN or inf.
MAX_MAGNITUDE = 1e100
