"""What an MJCF model becomes: URDF links, joints and shapes, and camera declarations.

Plain values, filled by :mod:`kinechain.mjcf.bodies` and written out as URDF text by
:mod:`kinechain.mjcf.urdf_text`. Every placement ``T`` is a 4x4 float64 matrix
``T_parent_child`` (lengths [m]).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Joint", "Names", "Pieces", "Shape"]


@dataclass
class Shape:
    """A geom as a URDF shape on its body's link: ``kind`` box (``size`` full edge
    lengths), sphere (radius), cylinder (radius, length) or mesh (``filename``, ``scale``);
    ``T`` places it in the link; ``rgba`` its colour or ``None``."""

    kind: str
    T: np.ndarray
    size: tuple[float, ...] = ()
    filename: str | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    rgba: tuple[float, float, float, float] | None = None


@dataclass
class Joint:
    """A URDF joint: ``type`` revolute, continuous, prismatic or fixed; ``T`` its origin in
    the parent link; ``axis`` a unit vector; ``lower``/``upper`` [rad or m] or ``None``;
    ``mimic`` ``(leader, multiplier, offset)`` or ``None``; ``ref`` [rad or m] MuJoCo's
    reference value (``qpos0``) of an MJCF joint; ``where`` the MJCF file:line."""

    name: str
    type: str
    parent: str
    child: str
    T: np.ndarray
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float | None = None
    upper: float | None = None
    mimic: tuple[str, float, float] | None = None
    ref: float = 0.0
    where: str = ""


@dataclass
class Names:
    """Unique names: MJCF's own names are reserved first, generated ones then take the
    first free of ``base``, ``base_``, ``base__`` ..."""

    taken: set[str] = field(default_factory=set)

    def reserve(self, name: str) -> str:
        self.taken.add(name)
        return name

    def fresh(self, base: str) -> str:
        name = base
        while name in self.taken:
            name += "_"
        self.taken.add(name)
        return name


@dataclass
class Pieces:
    """The URDF of a model: links (root first) with their visual and collision shapes,
    joints, cameras (sensors.json-style declarations), the root, whether the root is a
    free body (a floating base), and the reading's warnings."""

    root: str = "world"
    links: list[str] = field(default_factory=list)
    visuals: dict[str, list[Shape]] = field(default_factory=dict)
    collisions: dict[str, list[Shape]] = field(default_factory=dict)
    joints: list[Joint] = field(default_factory=list)
    cameras: list[dict[str, Any]] = field(default_factory=list)
    floating: bool = False
    warnings: list[str] = field(default_factory=list)

    def add_link(self, name: str) -> None:
        self.links.append(name)
        self.visuals[name] = []
        self.collisions[name] = []
