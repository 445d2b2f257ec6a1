"""kinechain.layout: what a robot is made of, below the kernels and :class:`Robot`.

The one joint-type table (:mod:`~kinechain.layout.joint_types`), the Pinocchio model built
from a validated URDF (:mod:`~kinechain.layout.building`, planar joints turned to their
axis by :mod:`~kinechain.layout.planar`), the frozen :class:`RobotLayout` (joints with
their q/v slots and mimic relations, frames with parents and placements:
:mod:`~kinechain.layout.robot_layout`), joint values by name <-> Pinocchio ``q``
(:mod:`~kinechain.layout.configuration`, :mod:`~kinechain.layout.joint_values`) and the
limits (:mod:`~kinechain.layout.limits`). Nothing here imports the kernels or the robot.

Siblings import each other by full module path, never through this package.
"""

from kinechain.layout.configuration import ConfigurationMap, JointInfo
from kinechain.layout.joint_types import JOINT_TYPES, SHORTNAME_KIND, SUPPORTED_JOINT_TYPES
from kinechain.layout.limits import LIMIT_SLACK
from kinechain.layout.robot_layout import FrameSlot, JointSlot, RobotLayout

__all__ = [
    "RobotLayout",
    "JointSlot",
    "FrameSlot",
    "JointInfo",
    "ConfigurationMap",
    "JOINT_TYPES",
    "SHORTNAME_KIND",
    "SUPPORTED_JOINT_TYPES",
    "LIMIT_SLACK",
]
