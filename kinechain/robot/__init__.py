"""kinechain.robot: the registry, the joint-type table, the public layout, the Pinocchio
model and :class:`Robot`, joint values -> Pinocchio ``q``, and the single-configuration
chain (``fk``, ``transform``).

``registry()`` is ``kinechain.registry()`` (``kinechain.robot.registry`` is the module: a
package never binds a name of one of its modules to something else).

Siblings import each other by full module path (``from kinechain.robot.layout import
RobotLayout``), never through this package, so importing it creates no cycle.
"""

from kinechain.robot.chain import Poses
from kinechain.robot.configuration import ConfigurationMap, JointInfo
from kinechain.robot.joint_types import JOINT_TYPES, SHORTNAME_KIND, SUPPORTED_JOINT_TYPES
from kinechain.robot.layout import FrameSlot, JointSlot, RobotLayout
from kinechain.robot.limits import LIMIT_SLACK
from kinechain.robot.model import Robot
from kinechain.robot.registry import RobotEntry, get_entry

__all__ = [
    "Robot",
    "Poses",
    "RobotLayout",
    "JointSlot",
    "FrameSlot",
    "JointInfo",
    "ConfigurationMap",
    "JOINT_TYPES",
    "SHORTNAME_KIND",
    "SUPPORTED_JOINT_TYPES",
    "LIMIT_SLACK",
    "RobotEntry",
    "get_entry",
]
