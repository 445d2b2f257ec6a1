"""``<link>`` elements: the name strictly; inertials, visuals and collisions leniently.

None of ``<inertial>``, ``<visual>`` or ``<collision>`` moves a frame, so a malformed one
costs the user nothing but that element: it is dropped (or ignored) with a one-line
warning in the read's :class:`~kinechain.urdf.attributes.ReadContext`, as Pinocchio drops
it too.
"""

from __future__ import annotations

from kinechain.errors import URDFError, suggest
from kinechain.urdf.attributes import ReadContext, element_name, origin
from kinechain.urdf.elements import GEOMETRY_KINDS, UrdfGeometry, UrdfLink
from kinechain.urdf.xml_nodes import Node

__all__ = ["read_link"]

_SHAPES = ", ".join(f"<{k}>" for k in GEOMETRY_KINDS)


def _shape(ctx: ReadContext, element: Node, what: str) -> Node:
    """The shape element (``<mesh>``, ``<box>``, ...) of a ``<visual>``/``<collision>``."""
    geometry = element.first("geometry")
    if geometry is None:
        raise ctx.error(
            element.line, what, f"<{element.tag}> has no <geometry>; expected one of {_SHAPES}"
        )
    if not geometry.children:
        raise ctx.error(
            geometry.line,
            what,
            f"<geometry> of <{element.tag}> is empty; expected one of {_SHAPES}",
        )
    shape = geometry.children[0]
    if shape.tag not in GEOMETRY_KINDS:
        close = suggest(shape.tag, GEOMETRY_KINDS)
        hint = f"; did you mean <{close[0]}>?" if close else "."
        raise ctx.error(
            shape.line, what, f"<{shape.tag}> is not a URDF geometry{hint} Valid shapes: {_SHAPES}"
        )
    return shape


def _geometry(ctx: ReadContext, element: Node, what: str) -> UrdfGeometry:
    """The shape of a ``<visual>``/``<collision>`` element, its numbers checked."""
    where = f"{what} <{element.tag}>"
    origin(ctx, element, where)
    shape = _shape(ctx, element, what)
    filename = None
    if shape.tag == "mesh":
        filename = shape.attrib.get("filename")
        if filename is None or not filename.strip():
            raise ctx.error(
                shape.line,
                what,
                '<mesh> has no filename; expected filename="package://pkg/meshes/part.stl"',
            )
        if "scale" in shape.attrib:
            ctx.floats(shape, "scale", 3, where)
    elif shape.tag == "box":
        ctx.floats(shape, "size", 3, where)
    elif shape.tag == "sphere":
        ctx.required_number(shape, "radius", where)
    else:  # cylinder
        ctx.required_number(shape, "radius", where)
        ctx.required_number(shape, "length", where)
    return UrdfGeometry(kind=shape.tag, filename=filename, line=shape.line)


def _inertial(ctx: ReadContext, link: Node, what: str) -> None:
    """Validate ``<inertial>`` as urdfdom reads it (mass and all six inertias required)."""
    inertial = link.first("inertial")
    if inertial is None:
        return
    origin(ctx, inertial, f"{what} <inertial>")
    mass = inertial.first("mass")
    if mass is None:
        raise ctx.error(inertial.line, what, '<inertial> has no <mass value="..."/> [kg]')
    ctx.required_number(mass, "value", what)
    inertia = inertial.first("inertia")
    if inertia is None:
        raise ctx.error(
            inertial.line,
            what,
            '<inertial> has no <inertia ixx="..." ixy="..." ixz="..." iyy="..." iyz="..." '
            'izz="..."/> [kg m^2]',
        )
    for attr in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
        ctx.required_number(inertia, attr, what)


def read_link(ctx: ReadContext, node: Node) -> UrdfLink:
    """A ``<link>``: its name is strict; a malformed ``<inertial>``, ``<visual>`` or
    ``<collision>`` is dropped with a warning (none of them moves a frame)."""
    name = element_name(ctx, node)
    what = f'link "{name}"'
    try:
        _inertial(ctx, node, what)
    except URDFError as exc:
        ctx.warnings.append(f"{exc}; the <inertial> is ignored (kinematics are unaffected)")
    shapes: dict[str, list[UrdfGeometry]] = {"visual": [], "collision": []}
    dropped: dict[str, list[int]] = {"visual": [], "collision": []}
    for element in node.children:
        if element.tag not in shapes:
            continue
        try:
            shapes[element.tag].append(_geometry(ctx, element, what))
        except URDFError as exc:
            dropped[element.tag].append(element.line)
            ctx.warnings.append(
                f"{exc}; this <{element.tag}> (line {element.line}) is dropped "
                "(kinematics are unaffected)"
            )
    return UrdfLink(
        name=name,
        line=node.line,
        visuals=tuple(shapes["visual"]),
        collisions=tuple(shapes["collision"]),
        dropped_visuals=tuple(dropped["visual"]),
        dropped_collisions=tuple(dropped["collision"]),
    )
