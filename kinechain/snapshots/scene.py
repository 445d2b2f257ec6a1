"""The scene of a snapshot page: its node paths and colours, and the recording "window".

Scene paths (meshcat node paths, useful to inspect a page): the robot under
:data:`ROBOT_PATH`; frame ``F`` at ``FRAMES_PATH/F``; sensor ``S`` at ``SENSORS_PATH/S``
(frustum ``.../frustum``); detection ``i`` at ``DETECTIONS_PATH/i`` and its ghost at
``GHOST_PATH/i``; stand-ins under :data:`STAND_INS_PATH`. A ``/`` in a name becomes ``_``
in its path (:func:`node_name`).
"""

from __future__ import annotations

import base64
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from kinechain.errors import KinechainError
from kinechain.snapshots.meshcat_api import meshcat_modules, visualizer

__all__ = [
    "MESH_MODES",
    "ROBOT_PATH",
    "FRAMES_PATH",
    "SENSORS_PATH",
    "DETECTIONS_PATH",
    "GHOST_PATH",
    "GHOST_LINKS_PATH",
    "ELLIPSOIDS_PATH",
    "STAND_INS_PATH",
    "GROUND_PATH",
    "DETECTION_COLOR",
    "GHOST_COLOR",
    "STAND_IN_COLOR",
    "Recorder",
    "copy_tree",
    "send",
    "node_name",
    "translation",
]

#: What ``meshes=`` accepts.
MESH_MODES: tuple[str, ...] = ("visual", "collision", "shapes")

#: meshcat node paths of the scene's parts.
ROBOT_PATH = "/meshcat/robot"
FRAMES_PATH = "/meshcat/frames"
SENSORS_PATH = "/meshcat/sensors"
DETECTIONS_PATH = "/meshcat/points/detections"
GHOST_PATH = "/meshcat/points/ghost"
GHOST_LINKS_PATH = "/meshcat/points/ghost_links"
ELLIPSOIDS_PATH = "/meshcat/points/ellipsoids"
#: meshcat node path of the stand-ins drawn for meshes that were not embedded.
STAND_INS_PATH = "/meshcat/stand_ins"
GROUND_PATH = "/meshcat/ground"

#: Colours (0xRRGGBB) of detection points and of their ghost; drawn unlit, so a
#: rendered pixel has exactly this colour.
DETECTION_COLOR = 0x00E5FF
GHOST_COLOR = 0xFF1744
#: Colour (0xRRGGBB) of a stand-in box.
STAND_IN_COLOR = 0xFF6D00


class Recorder:
    """A meshcat "window" that records commands into a scene tree, in-process.

    The tree semantics are those of ``meshcat/servers/zmqserver.py``: per node the
    last object (which clears earlier properties), its properties, the last
    transform. Each command is stored msgpack-packed and base64-encoded.
    """

    def __init__(self) -> None:
        self.tree = meshcat_modules().SceneTree()

    def send(self, command: Any) -> None:
        """meshcat's window API: record one command object."""
        self.record(command.lower())

    def record(self, data: dict[str, Any]) -> None:
        """Record one command given as meshcat's dict (``type``, ``path``, ...)."""
        mc = meshcat_modules()
        kind = data["type"]
        parts = [p for p in str(data.get("path", "")).split("/") if p]
        if kind == "delete":
            if parts:
                parent = mc.find_node(self.tree, parts[:-1])
                parent.pop(parts[-1], None)
            else:
                self.tree = mc.SceneTree()
            return
        encoded = base64.b64encode(mc.umsgpack.packb(data)).decode("ascii")
        node = mc.find_node(self.tree, parts)
        if kind == "set_object":
            node.object = encoded
            node.properties = []
        elif kind == "set_transform":
            node.transform = encoded
        elif kind == "set_property":
            node.properties.append(encoded)
        elif kind == "set_animation":  # pragma: no cover - not used by snapshots
            node.animation = encoded
        else:  # pragma: no cover - meshcat sends nothing else
            raise KinechainError(f"snapshot: unsupported meshcat command {kind!r}")

    def commands(self) -> Iterator[str]:
        """Every command, base64, in the order meshcat-server replays a scene."""
        for node in meshcat_modules().walk(self.tree):
            if node.object is not None:
                yield node.object
            yield from node.properties
            if node.transform is not None:
                yield node.transform
            if node.animation is not None:  # pragma: no cover - not used
                yield node.animation

    def count_objects(self) -> int:
        """Number of scene objects recorded (meshes, markers, labels)."""
        return sum(node.object is not None for node in meshcat_modules().walk(self.tree))

    def get_scene(self) -> str:
        """The static page of what was recorded (meshcat's ``static_html`` API)."""
        from kinechain.snapshots.html_page import page_chunks

        return "".join(page_chunks(self.commands(), title="MeshCat", caption="", facts={}))

    # meshcat's Visualizer calls these on some code paths; there is no browser here.
    def open(self) -> Recorder:  # pragma: no cover
        return self

    def wait(self) -> str:  # pragma: no cover
        return ""


def copy_tree(src: Any, dst: Any) -> None:
    """Copy the object/properties/transform of scene tree ``src`` into ``dst`` (strings
    are shared, never copied)."""
    dst.object = src.object
    dst.properties = list(src.properties)
    dst.transform = src.transform
    dst.animation = src.animation
    for name, child in src.items():
        copy_tree(child, dst[name])


def node_name(name: str) -> str:
    """A name as one meshcat path element (``/`` becomes ``_``)."""
    return name.replace("/", "_") or "_"


def send(rec: Recorder, path: str, obj: Any = None, matrix: np.ndarray | None = None) -> None:
    """Record ``obj`` (a meshcat object) at ``path`` and/or its transform ``matrix`` (4x4 [m])."""
    vis = visualizer(rec)[path]
    if obj is not None:
        vis.set_object(obj)
    if matrix is not None:
        vis.set_transform(np.asarray(matrix, dtype=float))


def translation(p: Sequence[float]) -> np.ndarray:
    """The 4x4 translation by ``p`` [m]."""
    T = np.eye(4)
    T[:3, 3] = p
    return T
