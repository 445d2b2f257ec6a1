"""kinechain.snapshots: self-contained HTML pages of a robot at a configuration.

Modules: :mod:`~kinechain.snapshots.page` (:func:`snapshot`, :class:`Snapshot`),
:mod:`~kinechain.snapshots.ghost` (:func:`wrong_order_ghost`),
:mod:`~kinechain.snapshots.geometry` (the robot's meshes), :mod:`~kinechain.snapshots.markers`
(frames, sensors, detections, ellipsoids, frustums), :mod:`~kinechain.snapshots.stand_ins`,
:mod:`~kinechain.snapshots.legend`, :mod:`~kinechain.snapshots.view`,
:mod:`~kinechain.snapshots.scene` (paths, colours, the recording window),
:mod:`~kinechain.snapshots.html_page` and :mod:`~kinechain.snapshots.writing` (the safe
output-path writer).
"""

from kinechain.snapshots.ghost import GHOST_BUGS, wrong_order_ghost
from kinechain.snapshots.page import BasePoints, Meshes, Snapshot, snapshot
from kinechain.snapshots.scene import MESH_MODES

__all__ = [
    "Snapshot",
    "snapshot",
    "Meshes",
    "BasePoints",
    "wrong_order_ghost",
    "MESH_MODES",
    "GHOST_BUGS",
]
