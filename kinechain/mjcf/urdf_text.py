"""URDF text of an MJCF model's pieces (:class:`~kinechain.mjcf.pieces.Pieces`).

Numbers are written with ``repr`` (17 significant digits: the float itself), rotations as
URDF ``rpy`` from the ground's :func:`~kinechain.rotation.rpy_from_rotation` (which rebuilds
the rotation to 1e-12 in every entry, gimbal lock included). Names are XML-escaped.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np

from kinechain.mjcf.pieces import Joint, Pieces, Shape
from kinechain.rotation import rpy_from_rotation

__all__ = ["urdf_text"]


def _numbers(values) -> str:
    return " ".join(repr(float(v) + 0.0) for v in values)


def _origin(T: np.ndarray) -> str:
    return f'<origin xyz="{_numbers(T[:3, 3])}" rpy="{_numbers(rpy_from_rotation(T[:3, :3]))}"/>'


def _geometry(shape: Shape) -> str:
    if shape.kind == "box":
        return f'<box size="{_numbers(shape.size)}"/>'
    if shape.kind == "sphere":
        return f'<sphere radius="{shape.size[0]!r}"/>'
    if shape.kind == "cylinder":
        return f'<cylinder radius="{shape.size[0]!r}" length="{shape.size[1]!r}"/>'
    assert shape.filename is not None
    return f'<mesh filename={quoteattr(shape.filename)} scale="{_numbers(shape.scale)}"/>'


def _shape(tag: str, shape: Shape, k: int) -> list[str]:
    lines = [
        f"    <{tag}>",
        f"      {_origin(shape.T)}",
        f"      <geometry>{_geometry(shape)}</geometry>",
    ]
    if tag == "visual" and shape.rgba is not None:
        lines.append(
            f'      <material name="mjcf_rgba_{k}"><color rgba="{_numbers(shape.rgba)}"/></material>'
        )
    lines.append(f"    </{tag}>")
    return lines


def _joint(joint: Joint) -> list[str]:
    lines = [
        f'  <joint name={quoteattr(joint.name)} type="{joint.type}">',
        f"    <parent link={quoteattr(joint.parent)}/>",
        f"    <child link={quoteattr(joint.child)}/>",
        f"    {_origin(joint.T)}",
    ]
    if joint.type != "fixed":
        lines.append(f'    <axis xyz="{_numbers(joint.axis)}"/>')
    if joint.type in ("revolute", "prismatic"):
        bounds = (
            f'lower="{joint.lower!r}" upper="{joint.upper!r}" '
            if joint.lower is not None and joint.upper is not None
            else ""
        )
        lines.append(f'    <limit {bounds}effort="0" velocity="0"/>')
    if joint.mimic is not None:
        leader, multiplier, offset = joint.mimic
        lines.append(
            f'    <mimic joint={quoteattr(leader)} multiplier="{multiplier!r}" offset="{offset!r}"/>'
        )
    lines.append("  </joint>")
    return lines


def urdf_text(name: str, pieces: Pieces) -> str:
    """The URDF document of ``pieces``, robot ``name``."""
    lines = ['<?xml version="1.0"?>', f"<robot name={quoteattr(name)}>"]
    k = 0
    for link in pieces.links:
        lines.append(f"  <link name={quoteattr(link)}>")
        for shape in pieces.visuals[link]:
            lines += _shape("visual", shape, k)
            k += 1
        for shape in pieces.collisions[link]:
            lines += _shape("collision", shape, k)
        lines.append("  </link>")
    for joint in pieces.joints:
        lines += _joint(joint)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
