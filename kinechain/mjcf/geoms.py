"""MJCF geoms as URDF shapes, at their MJCF placements (snapshots draw them).

A geom never stops a load: what URDF cannot draw (a plane, a height field, an ellipsoid,
a mesh given by its vertices in the file) is left out. A capsule is drawn as its cylinder
and two end spheres. MuJoCo's sizes are half-lengths (a box's ``size`` is its half edges,
a cylinder's second number its half length); URDF's are full lengths. A ``fromto`` places a
capsule, cylinder or box at the segment's middle, z along it, half length the half segment.
Mesh geoms are placed at their written ``pos``/``quat``: MuJoCo moves a mesh's vertices to
its inertial frame and the geom's frame with them, which leaves the drawn mesh where the
file's own coordinates put it, as here. A geom with ``contype`` and ``conaffinity`` both 0
is visual only; the others collide (URDF ``<collision>``) and are also drawn when the model
has no visual-only geom.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kinechain.mjcf.defaults import Defaults
from kinechain.mjcf.frames import Compiler, numbers, translation
from kinechain.mjcf.pieces import Shape
from kinechain.mjcf.xml_tree import Element

__all__ = ["Assets", "assets_of", "geom_shapes"]


@dataclass
class Assets:
    """Mesh assets by name: ``(file path, scale)``; whether any geom is visual only."""

    meshes: dict[str, tuple[str, tuple[float, float, float]]] = field(default_factory=dict)
    any_visual_only: bool = False


def assets_of(root: Element, compiler: Compiler, defaults: Defaults, folder: Path | None) -> Assets:
    """The mesh files of every ``<asset><mesh file=...>`` (relative to the compiler's
    ``meshdir``, itself relative to the model's folder), and whether the model has a
    visual-only geom."""
    assets = Assets()
    base = Path(folder or ".") / compiler.meshdir
    for asset in root.all("asset"):
        for mesh in asset.all("mesh"):
            attrs = defaults.attributes(mesh, None)
            file = attrs.get("file")
            if not file:
                continue  # a mesh of inline vertices: nothing for URDF to draw
            name = attrs.get("name") or Path(file).stem
            scale = numbers(mesh, attrs, "scale", 3) if "scale" in attrs else np.ones(3)
            assets.meshes[name] = (os.fspath(base / file), tuple(float(s) for s in scale))
    assets.any_visual_only = _has_visual_only(root, defaults)
    return assets


def _has_visual_only(root: Element, defaults: Defaults) -> bool:
    """Whether a default class or geom sets contype and conaffinity both to 0."""
    for attrs in (d.get("geom", {}) for d in defaults.classes.values()):
        if attrs.get("contype") == "0" and attrs.get("conaffinity") == "0":
            return True
    stack = [root]
    while stack:
        element = stack.pop()
        if element.tag == "geom" and element.attrib.get("contype") == "0":
            if element.attrib.get("conaffinity") == "0":
                return True
        stack.extend(element.children)
    return False


def _rgba(element: Element, attrs: dict[str, str]) -> tuple[float, float, float, float] | None:
    if "rgba" not in attrs:
        return None
    r, g, b, a = numbers(element, attrs, "rgba", 4)
    return (float(r), float(g), float(b), float(a))


def _sizes(element: Element, attrs: dict[str, str]) -> np.ndarray:
    """The geom's ``size`` numbers (one to three), or ``[]``."""
    text = attrs.get("size", "").split()
    try:
        values = np.array([float(t) for t in text[:3]], dtype=float)
    except ValueError:
        return np.zeros(0)
    return values if np.all(np.isfinite(values)) else np.zeros(0)


def geom_shapes(
    element: Element, attrs: dict[str, str], T: np.ndarray, assets: Assets
) -> tuple[list[Shape], list[Shape]]:
    """``(visual shapes, collision shapes)`` of one geom placed at ``T`` in its body."""
    kind = attrs.get("type", "sphere")
    size = _sizes(element, attrs)
    half = None
    if "fromto" in attrs:
        ft = numbers(element, attrs, "fromto", 6)
        half = float(np.linalg.norm(ft[3:] - ft[:3])) / 2.0
    rgba = _rgba(element, attrs)
    shapes = _shapes(kind, size, half, T, attrs, assets)
    for shape in shapes:
        shape.rgba = rgba
    collides = not (attrs.get("contype", "1") == "0" and attrs.get("conaffinity", "1") == "0")
    visual = shapes if (not collides or not assets.any_visual_only) else []
    return visual, (shapes if collides else [])


def _shapes(
    kind: str,
    size: np.ndarray,
    half: float | None,
    T: np.ndarray,
    attrs: dict[str, str],
    assets: Assets,
) -> list[Shape]:
    """The URDF shapes of one geom (none for what URDF cannot draw)."""
    if kind == "mesh":
        found = assets.meshes.get(attrs.get("mesh", ""))
        return [] if found is None else [Shape("mesh", T, filename=found[0], scale=found[1])]
    n = len(size)
    if kind == "sphere" and n >= 1:
        return [Shape("sphere", T, (float(size[0]),))]
    if kind == "box" and (n >= 3 or (half is not None and n >= 2)):
        hz = half if half is not None else float(size[2])
        return [Shape("box", T, (2 * float(size[0]), 2 * float(size[1]), 2 * hz))]
    if kind in ("cylinder", "capsule") and n >= 1 and (half is not None or n >= 2):
        r = float(size[0])
        h = half if half is not None else float(size[1])
        out = [Shape("cylinder", T, (r, 2 * h))]
        if kind == "capsule":
            out += [Shape("sphere", T @ translation((0.0, 0.0, z)), (r,)) for z in (-h, h)]
        return out
    return []
