"""``<joint>`` elements, read strictly: everything here moves a frame.

:func:`read_joint` checks the type (the URDF specification's :data:`JOINT_TYPES`), the
parent and child references, the origin, the axis (normalised; zero or overflowing
lengths refused), ``<limit>`` (as urdfdom reads it, per URDF version), ``<dynamics>``,
``<calibration>``, ``<safety_controller>`` and ``<mimic>``. The two lenient readings of
``<limit>`` (no bounds at all, and ``lower > upper``) are warnings: see
:mod:`kinechain.urdf.reader`.
"""

from __future__ import annotations

import math

from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import suggest
from kinechain.urdf.attributes import ReadContext, element_name, origin, quoted_choices
from kinechain.urdf.elements import (
    JOINT_TYPES,
    LIMITED_TYPES,
    NO_AXIS_TYPES,
    ONE_DOF_TYPES,
    UrdfJoint,
    UrdfMimic,
)
from kinechain.urdf.xml_nodes import Node

__all__ = ["read_joint"]

#: An axis shorter than this cannot be normalised [dimensionless, axis units].
_MIN_AXIS_NORM = 1e-9

#: An axis whose squared length exceeds this cannot be normalised: Pinocchio (Eigen)
#: sums the squares, which overflow to inf near 1.3e154 per component, and then uses a
#: zero axis [dimensionless, axis units squared].
_MAX_AXIS_NORM_SQUARED = 1e300

#: Elements whose numbers urdfdom reads (and refuses when malformed), and their attributes.
_EXTRAS = (
    ("dynamics", ("damping", "friction")),
    ("calibration", ("rising", "falling", "reference_position")),
    ("safety_controller", ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")),
)

Limits = tuple[float | None, float | None, float | None, float | None]


def _joint_type(ctx: ReadContext, node: Node, what: str) -> str:
    """The ``type`` attribute, one of :data:`JOINT_TYPES` (with suggestions otherwise)."""
    jtype = node.attrib.get("type")
    valid = ", ".join(JOINT_TYPES)
    if jtype is None:
        raise ctx.error(node.line, what, f"has no type attribute; valid types: {valid}")
    if jtype in JOINT_TYPES:
        return jtype
    close = suggest(jtype, JOINT_TYPES)
    hint = f"; did you mean {quoted_choices(close)}?" if close else "."
    if jtype.lower() in ("spherical", "ball"):
        hint = (
            "; pybullet and SDF have ball joints, URDF has none: model one as three "
            "revolute joints with links between them."
        )
    raise ctx.error(
        node.line, what, f'type "{jtype}" is not a URDF joint type{hint} Valid types: {valid}'
    )


def _link_ref(ctx: ReadContext, node: Node, which: str, what: str) -> str:
    element = node.first(which)
    if element is None:
        raise ctx.error(node.line, what, f'has no <{which} link="..."/>')
    link = element.attrib.get("link")
    if link is None or not link.strip():
        raise ctx.error(element.line, what, f'<{which}> has no link attribute; expected link="..."')
    return link


def _axis(ctx: ReadContext, node: Node, jtype: str, what: str) -> tuple[float, float, float]:
    """The unit axis in the joint frame; the URDF default ``(1, 0, 0)`` when absent."""
    axis_node = node.first("axis")
    if jtype in NO_AXIS_TYPES or axis_node is None:
        return (1.0, 0.0, 0.0)
    if "xyz" not in axis_node.attrib:
        # urdfdom then leaves the axis at (0, 0, 0): Pinocchio's joint would not move
        # (prismatic) or scale instead of rotate (revolute); not the URDF default (1, 0, 0)
        raise ctx.error(
            axis_node.line,
            what,
            "<axis> has no xyz attribute (Pinocchio would take a zero axis); "
            'give a direction, e.g. xyz="0 0 1", or remove <axis> for the default "1 0 0"',
        )
    raw = ctx.floats(axis_node, "xyz", 3, what)
    norm = math.sqrt(sum(v * v for v in raw))
    shown = f'<axis xyz="{axis_node.attrib.get("xyz")}">'
    if norm < _MIN_AXIS_NORM:
        raise ctx.error(
            axis_node.line,
            what,
            f'{shown}: the axis has zero length; give a direction, e.g. xyz="0 0 1"',
        )
    if not norm**2 <= _MAX_AXIS_NORM_SQUARED:
        raise ctx.error(
            axis_node.line,
            what,
            f"{shown}: the axis is too long to normalise (its squared length overflows in "
            'Pinocchio); give a direction of moderate length, e.g. xyz="0 0 1"',
        )
    return (raw[0] / norm, raw[1] / norm, raw[2] / norm)


def _require(ctx: ReadContext, limit: Node, what: str, needs: dict[str, str]) -> None:
    """Each attribute of ``needs`` is on ``<limit>``, else an error ending in its text."""
    for attr, why in needs.items():
        if attr not in limit.attrib:
            raise ctx.error(limit.line, what, f"<limit> has no {attr} attribute; {why}")


def _magnitudes(ctx: ReadContext, limit: Node, jtype: str, what: str) -> tuple[float, float]:
    """``(effort, velocity)``, both required; the magnitudes urdfdom checks are >= 0."""
    units = {"effort": "[N m or N]", "velocity": "[rad/s or m/s]"}
    _require(ctx, limit, what, {a: f'URDF requires {a}="..." {u}' for a, u in units.items()})
    effort = ctx.required_number(limit, "effort", what)
    velocity = ctx.required_number(limit, "velocity", what)
    magnitudes = ["effort", "velocity"]
    if ctx.version >= (1, 2):  # urdfdom reads and checks these from URDF 1.2 on
        for attr in ("acceleration", "deceleration", "jerk"):
            if attr in limit.attrib:
                ctx.number(limit, attr, what)
                magnitudes.append(attr)
    # Pinocchio takes [-effort, effort] and [-velocity, velocity] on 1-DoF joints;
    # URDF 1.2 (urdfdom) refuses negative values on every joint.
    if jtype in ONE_DOF_TYPES or ctx.version >= (1, 2):
        for attr in magnitudes:
            if ctx.required_number(limit, attr, what) < 0.0:
                raise ctx.error(
                    limit.line,
                    what,
                    f'<limit {attr}="{limit.attrib[attr]}">: {attr} is negative; it is a '
                    "magnitude (Pinocchio refuses a negative one)",
                )
    return effort, velocity


def _position_limits(
    ctx: ReadContext, limit: Node, jtype: str, lo: float, hi: float, what: str
) -> tuple[float | None, float | None]:
    """``(lower, upper)`` of a revolute/prismatic joint; ``(None, None)`` when unlimited."""
    if ctx.version >= (1, 2) and jtype in LIMITED_TYPES:
        why = "from URDF 1.2 on, revolute and prismatic joints need both lower and upper"
        _require(ctx, limit, what, {"lower": why, "upper": why})
    given = "lower" in limit.attrib or "upper" in limit.attrib
    both = "lower" in limit.attrib and "upper" in limit.attrib
    shown = (
        f'<limit lower="{limit.attrib.get("lower", "0")}" upper="{limit.attrib.get("upper", "0")}">'
    )
    missing = "" if both else " (a missing lower or upper means 0)"
    if lo > hi and ctx.version >= (1, 2):  # urdfdom 1.2 refuses it: Pinocchio would
        raise ctx.error(limit.line, what, f"{shown}: lower is above upper{missing}")
    if jtype not in LIMITED_TYPES:
        return None, None
    if not given:
        ctx.warn(
            limit.line,
            what,
            "<limit> has neither lower nor upper; read as no position limit (as "
            "PyBullet and yourdfpy do; the URDF default 0, 0 would lock the joint), so "
            'joint values are not checked; give lower="..." upper="..." to limit it',
        )
        return None, None
    if lo > hi:
        ctx.warn(
            limit.line,
            what,
            f"{shown}: lower is above upper{missing}; read as no position limit "
            "(PyBullet's convention), so joint values are not checked; give "
            "lower <= upper to limit it",
        )
        return None, None
    return lo, hi


def _limits(ctx: ReadContext, node: Node, jtype: str, what: str) -> Limits:
    """``(lower, upper, velocity, effort)`` from ``<limit>`` (``None`` where not given)."""
    limit = node.first("limit")
    if limit is None:
        if jtype in LIMITED_TYPES:
            raise ctx.error(
                node.line,
                what,
                f'a {jtype} joint must have <limit lower="..." upper="..." effort="..." '
                f'velocity="..."/> (URDF requires it; use type="continuous" for an unlimited '
                "revolute joint)",
            )
        return None, None, None, None
    lo = ctx.number(limit, "lower", what, 0.0)
    hi = ctx.number(limit, "upper", what, 0.0)
    if max(abs(lo or 0.0), abs(hi or 0.0)) > MAX_MAGNITUDE:
        raise ctx.error(
            limit.line,
            what,
            f'<limit lower="{limit.attrib.get("lower", "0")}" upper="{limit.attrib.get("upper", "0")}">'
            f" is beyond MAX_MAGNITUDE = {MAX_MAGNITUDE:g}: no joint value there can be computed; "
            'use type="continuous" (or leave out lower/upper) for an unlimited joint',
        )
    effort, velocity = _magnitudes(ctx, limit, jtype, what)
    lower = upper = None
    if jtype in LIMITED_TYPES or ctx.version >= (1, 2):
        assert lo is not None and hi is not None
        lower, upper = _position_limits(ctx, limit, jtype, lo, hi, what)
    return lower, upper, velocity, effort


def _extras(ctx: ReadContext, node: Node, jtype: str, what: str) -> None:
    """``<dynamics>``, ``<calibration>``, ``<safety_controller>`` as urdfdom checks them
    (it refuses these malformed, and so Pinocchio cannot build the model)."""
    for tag, attrs in _EXTRAS:
        element = node.first(tag)
        if element is None:
            continue
        for attr in attrs:
            ctx.number(element, attr, what)
        if tag == "dynamics" and not ({"damping", "friction"} & element.attrib.keys()):
            raise ctx.error(
                element.line,
                what,
                '<dynamics> has neither damping nor friction; give damping="..." '
                '[N m s/rad or N s/m] and/or friction="..." [N m or N], or remove it',
            )
        friction = ctx.number(element, "friction", what) if tag == "dynamics" else None
        if friction is not None and friction < 0.0 and jtype in ONE_DOF_TYPES:
            raise ctx.error(
                element.line,
                what,
                f'<dynamics friction="{element.attrib["friction"]}">: friction is negative; '
                "it is a magnitude (Pinocchio refuses a negative one)",
            )
        if tag == "safety_controller" and "k_velocity" not in element.attrib:
            raise ctx.error(
                element.line,
                what,
                '<safety_controller> has no k_velocity attribute; URDF requires k_velocity="..."',
            )


def _mimic(ctx: ReadContext, node: Node, jtype: str, what: str) -> UrdfMimic | None:
    """The ``<mimic>``; ``None`` when absent, and on a fixed joint (no coordinate to couple:
    urdfdom and Pinocchio ignore it; talos_reduced.urdf keeps such leftovers)."""
    mimic_node = node.first("mimic")
    if mimic_node is None:
        return None
    leader = mimic_node.attrib.get("joint")
    if leader is None or not leader.strip():
        raise ctx.error(
            mimic_node.line, what, '<mimic> has no joint attribute; expected joint="..."'
        )
    multiplier = ctx.number(mimic_node, "multiplier", what, 1.0)
    offset = ctx.number(mimic_node, "offset", what, 0.0)
    assert multiplier is not None and offset is not None
    if jtype == "fixed":
        return None
    return UrdfMimic(joint=leader, multiplier=multiplier, offset=offset)


def read_joint(ctx: ReadContext, node: Node) -> UrdfJoint:
    """A top-level ``<joint>``, validated (see the module docstring)."""
    name = element_name(ctx, node)
    what = f'joint "{name}"'
    jtype = _joint_type(ctx, node, what)
    parent = _link_ref(ctx, node, "parent", what)
    child = _link_ref(ctx, node, "child", what)
    xyz, rpy = origin(ctx, node, what)
    axis = _axis(ctx, node, jtype, what)
    lower, upper, velocity, effort = _limits(ctx, node, jtype, what)
    _extras(ctx, node, jtype, what)
    mimic = _mimic(ctx, node, jtype, what)
    return UrdfJoint(
        name=name,
        type=jtype,
        parent=parent,
        child=child,
        xyz=xyz,
        rpy=rpy,
        axis=axis,
        lower=lower,
        upper=upper,
        velocity=velocity,
        effort=effort,
        mimic=mimic,
        line=node.line,
    )
