"""Where a robot came from: the validated description it was built from, its SRDF, its
registry entry and the directories its ``package://`` URIs resolve against.

:class:`RobotSource` is the provenance half of a :class:`~kinechain.robot.model.Robot`
(``robot.source``), kept apart from the model's names, frames and kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from kinechain.robot.registry import RobotEntry
from kinechain.urdf.reader import UrdfRobot
from kinechain.urdf.srdf import Srdf

__all__ = ["RobotSource"]


@dataclass(frozen=True)
class RobotSource:
    """A robot's provenance (immutable).

    Attributes:
        urdf: the validated kinematic description the Pinocchio model and the kernels were
            built from (:class:`kinechain.urdf.reader.UrdfRobot`): the URDF as read, the
            expansion of a xacro file, or kinechain's own translation of an MJCF file.
        format: the format that read the file: the name of its row in
            :data:`kinechain.loading.FORMATS`, lower case (``"urdf"``, ``"xacro"``).
        srdf: the SRDF read at load (:class:`kinechain.urdf.srdf.Srdf`), or ``None``.
        entry: the registry entry, or ``None`` for a file or text.
        package_dirs: directories ``package://`` URIs resolve against.
    """

    urdf: UrdfRobot
    format: str = "urdf"
    srdf: Srdf | None = None
    entry: RobotEntry | None = None
    package_dirs: tuple[Path, ...] = ()

    @property
    def path(self) -> str:
        """The file that was read, or ``"<string>"`` for text (as the description says)."""
        return str(self.urdf.source)
