"""kinechain.robot: the registry and :class:`Robot` (the model: names, limits, frames,
sensors as data, joint values <-> ``q``, and the kinematics through the kernels layer), the
single-configuration chain on Pinocchio (the reference path), :class:`RobotState` and
:class:`Jacobian`. The layout below it is :mod:`kinechain.layout`.

``registry()`` is ``kinechain.registry()`` (``kinechain.robot.registry`` is the module: a
package never binds a name of one of its modules to something else).

Siblings import each other by full module path (``from kinechain.layout.robot_layout import
RobotLayout``), never through this package, so importing it creates no cycle.
"""

from kinechain.robot.model import Robot
from kinechain.robot.registry import RobotEntry, get_entry

__all__ = [
    "Robot",
    "RobotEntry",
    "get_entry",
]
