"""The oracle's own URDF reader: ``<robot>`` text or file to links and joints, checked.

Part of the independent oracle (:mod:`kinechain.verify.oracle`): plain ElementTree, sharing
no code with :mod:`kinechain.urdf`, so that a parsing bug there cannot hide here.

* Only regular files are read (a directory, FIFO, device or socket is refused from
  ``os.stat``). A ``<!DOCTYPE>`` carrying a DTD is refused (ElementTree would apply its
  defaults and entities, Pinocchio would not). Whitespace before ``<?xml`` is skipped.
* Only top-level ``<link>``/``<joint>`` children of ``<robot>`` count; ``<robot name>`` is
  required. A ``<mimic>`` on a fixed joint is ignored (talos_reduced.urdf has such); on a
  floating or planar joint, or naming a missing joint, it is an error.
* ``<axis>`` is read only for joints that move along it, as urdfdom does (fixed joints
  often carry ``<axis xyz="0 0 0"/>``); missing, it is (1, 0, 0); without ``xyz`` or zero,
  an error. Joint limits are not read. Origins beyond ``MAX_MAGNITUDE`` are errors.
"""

from __future__ import annotations

import math
import os
import stat
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import NamedTuple

from kinechain.checks import file_kind
from kinechain.constants import MAX_MAGNITUDE, MAX_URDF_BYTES
from kinechain.errors import URDFError
from kinechain.verify.oracle_geometry import (
    AXIS_JOINT_TYPES,
    DEFAULT_AXIS,
    JOINT_TYPES,
    SCALAR_JOINT_TYPES,
    ZERO_AXIS_NORM,
    Vector3,
)

__all__ = ["OracleJoint", "OracleMimic", "ParsedURDF", "read_urdf"]


class OracleMimic(NamedTuple):
    """``value = multiplier * value(leader) + offset``."""

    leader: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class OracleJoint:
    """One URDF joint. ``xyz`` [m] and ``rpy`` [rad] are its ``<origin>`` in the parent link
    frame; ``axis`` is the unit axis in the joint frame ((1, 0, 0) for fixed/floating)."""

    name: str
    type: str
    parent: str
    child: str
    xyz: Vector3
    rpy: Vector3
    axis: Vector3
    mimic: OracleMimic | None = None


class ParsedURDF(NamedTuple):
    """What :func:`read_urdf` found: links and joints in tree order (parents first)."""

    name: str
    root: str
    links: tuple[str, ...]
    joints: tuple[OracleJoint, ...]
    #: Joint names in URDF document order.
    joint_order: tuple[str, ...]


def read_urdf(urdf: str | os.PathLike[str]) -> ParsedURDF:
    """Read a URDF file path, or the XML text itself (a str starting with "<"), and check
    it is one tree: named links, joints naming existing links, one root, no cycle, mimic
    joints that lead to scalar joints. Raises :class:`URDFError` naming the problem."""
    robot, where = _read_xml(urdf)
    if robot.tag != "robot":
        raise URDFError(f"{where}: the top element is <{robot.tag}>, not <robot>")
    name = robot.get("name")
    if not name:
        raise URDFError(f"{where}: <robot> has no name attribute (URDF requires one)")
    links = _read_links(robot, name, where)
    joints = [_parse_joint(element, where) for element in robot.findall("joint")]
    by_name = _check_joint_ends(joints, links, where)
    children = {joint.child for joint in joints}
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        if not roots:
            raise URDFError(f"{where}: robot {name} has no root link (the joints form a cycle)")
        raise URDFError(f"{where}: robot {name} has several root links {roots}; URDF is one tree")
    root = roots[0]
    tree_links, tree_joints = _tree_order(root, joints)
    if len(tree_links) != len(links):
        reached = set(tree_links)
        unreached = [link for link in links if link not in reached]
        raise URDFError(
            f"{where}: links {unreached} are not reached from root link "
            f'"{root}": the joints form a cycle'
        )
    _check_mimics(by_name, where)
    order = tuple(joint.name for joint in joints)
    return ParsedURDF(name, root, tuple(tree_links), tuple(tree_joints), order)


def _read_links(robot: ET.Element, name: str, where: str) -> dict[str, None]:
    """The ``<link>`` names, an ordered set in document order; each named once."""
    links: dict[str, None] = {}
    for element in robot.findall("link"):
        link = element.get("name")
        if not link:
            raise URDFError(f"{where}: a <link> has no name attribute")
        if link in links:
            raise URDFError(f'{where}: link "{link}" is defined twice')
        links[link] = None
    if not links:
        raise URDFError(f"{where}: robot {name} has no <link>")
    return links


def _check_joint_ends(
    joints: list[OracleJoint], links: dict[str, None], where: str
) -> dict[str, OracleJoint]:
    """``{name: joint}``; each joint named once, naming existing links, each link the
    child of at most one joint."""
    by_name: dict[str, OracleJoint] = {}
    parent_joint_of: dict[str, OracleJoint] = {}
    for joint in joints:
        if joint.name in by_name:
            raise URDFError(f'{where}: joint "{joint.name}" is defined twice')
        by_name[joint.name] = joint
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                raise URDFError(
                    f'{where}: joint "{joint.name}" names {role} link "{link}", '
                    "which is not a <link> of the robot"
                )
        if joint.child in parent_joint_of:
            raise URDFError(
                f'{where}: link "{joint.child}" is the child of two joints, '
                f'"{parent_joint_of[joint.child].name}" and "{joint.name}"'
            )
        parent_joint_of[joint.child] = joint
    return by_name


def _read_xml(urdf: str | os.PathLike[str]) -> tuple[ET.Element, str]:
    """The ``<robot>`` element and where it came from. Text may start with a BOM and declare
    any encoding (a str is decoded); XML namespaces are dropped, as the loader's reader does."""
    text = urdf.lstrip(" \t\r\n\ufeff") if isinstance(urdf, str) else None
    if text is not None and text.startswith("<"):
        where, data = "URDF text", text.encode("utf-8")
    else:
        text = None
        try:
            path = os.fspath(urdf)
        except TypeError:
            raise URDFError(
                f"expected a URDF path or XML text, not {type(urdf).__name__}"
            ) from None
        where = str(path)
        data = _read_file(path, where)
    if len(data) > MAX_URDF_BYTES:
        raise URDFError(f"{where}: larger than {MAX_URDF_BYTES} bytes")
    data = _skip_space_before_declaration(data)
    _refuse_doctype_with_dtd(data, where)
    try:
        root = ET.fromstring(data if text is None else text)
    except ET.ParseError as exc:
        raise URDFError(f"{where}: not well-formed XML: {exc}") from None
    for element in root.iter():
        if isinstance(element.tag, str) and element.tag.startswith("{"):
            element.tag = element.tag.split("}", 1)[1]
    return root, where


def _read_file(path: str | bytes, where: str) -> bytes:
    """The bytes of a regular file; anything else (directory, FIFO, device) is refused
    from ``os.stat`` alone, before it is opened (opening a FIFO blocks)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise URDFError(f"{where}: cannot read URDF file: {reason}") from None
    if not stat.S_ISREG(mode):
        raise URDFError(
            f"{where}: is {file_kind(mode)}, not a regular file; give the path of a URDF file"
        )
    try:
        with open(path, "rb") as handle:
            return handle.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise URDFError(f"{where}: cannot read URDF file: {exc.strerror or exc}") from None


def _skip_space_before_declaration(data: bytes) -> bytes:
    """Drop whitespace before a leading ``<?xml`` declaration (TinyXML2, and so Pinocchio,
    PyBullet and yourdfpy accept it; expat does not)."""
    stripped = data.lstrip(b" \t\r\n")
    return stripped if stripped.startswith(b"<?xml") else data


def _refuse_doctype_with_dtd(data: bytes, where: str) -> None:
    """Refuse a ``<!DOCTYPE>`` that carries a DTD (an internal subset ``[...]`` or an
    external ``SYSTEM``/``PUBLIC`` one); a bare ``<!DOCTYPE robot>`` passes.

    A DTD can add attributes (``<!ATTLIST>`` defaults) and entities that ElementTree
    applies and Pinocchio's parser ignores. Scans the prolog only (declaration, comments,
    processing instructions), by hand, in the text's own 8-bit or UTF-16 form.
    """
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        text = data.decode("utf-16", errors="replace")
    else:
        text = data.decode("latin-1")  # the prolog's markup is ASCII in every 8-bit encoding
    i = 3 if text.startswith("\xef\xbb\xbf") else 0  # a UTF-8 byte order mark
    while True:
        while i < len(text) and text[i] in " \t\r\n":
            i += 1
        if text.startswith("<?", i) or text.startswith("<!--", i):
            end = text.find("?>" if text[i + 1] == "?" else "-->", i + 2)
            if end < 0:
                return  # unterminated: ElementTree reports it
            i = end + 2
            continue
        if not text.startswith("<!DOCTYPE", i):
            return
        line = text.count("\n", 0, i) + 1
        quote, j = "", i + len("<!DOCTYPE")
        words = []
        while j < len(text):
            c = text[j]
            if quote:
                quote = "" if c == quote else quote
            elif c in "\"'":
                quote = c
            elif c == "[":
                raise URDFError(
                    f"{where}:{line}: the <!DOCTYPE> has an internal DTD subset ([...]: "
                    "<!ENTITY>, <!ATTLIST> or <!ELEMENT> declarations); "
                    "URDF needs no DTD; remove the DOCTYPE"
                )
            elif c == ">":
                break
            words.append(c)
            j += 1
        tokens = "".join(words).split()
        if "SYSTEM" in tokens or "PUBLIC" in tokens:
            raise URDFError(
                f"{where}:{line}: the <!DOCTYPE> names an external DTD; "
                "URDF needs no DTD; remove the DOCTYPE"
            )
        i = j + 1


def _parse_number(text: str, where: str, joint: str, attribute: str) -> float:
    """One finite float from an attribute, else URDFError naming joint and attribute."""
    try:
        number = float(text)
    except ValueError:
        number = math.nan
    if not math.isfinite(number):
        raise URDFError(f'{where}: joint "{joint}": {attribute}="{text}" is not a finite number')
    return number


def _parse_triple(
    text: str | None, default: Vector3, where: str, joint: str, attribute: str
) -> Vector3:
    """Three finite floats from an attribute like ``xyz="0 0 1"``; ``default`` if absent."""
    if text is None:
        return default
    parts = text.split()
    if len(parts) != 3:
        raise URDFError(
            f'{where}: joint "{joint}": {attribute}="{text}" must be three finite numbers'
        )
    try:
        x, y, z = (_parse_number(part, where, joint, attribute) for part in parts)
    except URDFError:
        raise URDFError(
            f'{where}: joint "{joint}": {attribute}="{text}" must be three finite numbers'
        ) from None
    return (x, y, z)


def _parse_joint(element: ET.Element, where: str) -> OracleJoint:
    """One top-level ``<joint>`` element."""
    name = element.get("name")
    if not name:
        raise URDFError(f"{where}: a <joint> has no name attribute")
    joint_type = element.get("type")
    if joint_type not in JOINT_TYPES:
        raise URDFError(
            f'{where}: joint "{name}" has type "{joint_type}", which is not a URDF '
            f"joint type; valid types: {', '.join(JOINT_TYPES)}"
        )
    ends = []
    for role in ("parent", "child"):
        end = element.find(role)
        link = None if end is None else end.get("link")
        if not link:
            raise URDFError(f'{where}: joint "{name}" has no <{role} link="..."/>')
        ends.append(link)
    origin = element.find("origin")
    origin_attributes = {} if origin is None else origin.attrib  # no <origin>: identity
    zero = (0.0, 0.0, 0.0)
    xyz = _parse_triple(origin_attributes.get("xyz"), zero, where, name, "origin xyz")
    if max(map(abs, xyz)) > MAX_MAGNITUDE:
        raise URDFError(
            f'{where}: joint "{name}": origin xyz {list(xyz)} is beyond MAX_MAGNITUDE = '
            f"{MAX_MAGNITUDE:g} m (forward kinematics would overflow float64)"
        )
    rpy = _parse_triple(origin_attributes.get("rpy"), zero, where, name, "origin rpy")
    axis = DEFAULT_AXIS
    axis_element = element.find("axis")
    if joint_type in AXIS_JOINT_TYPES and axis_element is not None:
        axis = _parse_axis(axis_element, where, name, joint_type)
    mimic = None
    mimic_element = element.find("mimic")
    if mimic_element is not None and joint_type != "fixed":  # fixed: no value to derive
        leader = mimic_element.get("joint")
        if not leader:
            raise URDFError(f'{where}: joint "{name}": <mimic> has no joint attribute')
        multiplier_text = mimic_element.get("multiplier", "1")
        offset_text = mimic_element.get("offset", "0")
        multiplier = _parse_number(multiplier_text, where, name, "mimic multiplier")
        offset = _parse_number(offset_text, where, name, "mimic offset")
        mimic = OracleMimic(leader, multiplier, offset)
    return OracleJoint(name, joint_type, ends[0], ends[1], xyz, rpy, axis, mimic)


def _parse_axis(element: ET.Element, where: str, joint: str, joint_type: str) -> Vector3:
    """The unit axis of an ``<axis xyz>`` element: three finite numbers, not zero."""
    if element.get("xyz") is None:
        raise URDFError(f'{where}: joint "{joint}": <axis> has no xyz attribute')
    raw = _parse_triple(element.get("xyz"), DEFAULT_AXIS, where, joint, "axis xyz")
    norm = math.sqrt(sum(c * c for c in raw))
    norm = math.hypot(*raw) if math.isinf(norm) else norm  # squares overflowed: hypot scales
    if math.isinf(norm):
        raise URDFError(f'{where}: joint "{joint}": axis xyz {list(raw)} is too long to normalise')
    if not norm > ZERO_AXIS_NORM:
        raise URDFError(f'{where}: joint "{joint}" ({joint_type}) has a zero axis {raw}')
    return (raw[0] / norm, raw[1] / norm, raw[2] / norm)


def _tree_order(root: str, joints: list[OracleJoint]) -> tuple[list[str], list[OracleJoint]]:
    """Links and joints depth-first from ``root`` (children in document order)."""
    children: dict[str, list[OracleJoint]] = {}
    for joint in joints:
        children.setdefault(joint.parent, []).append(joint)
    links, ordered = [root], []
    stack = list(reversed(children.get(root, [])))
    while stack:
        joint = stack.pop()
        ordered.append(joint)
        links.append(joint.child)
        stack.extend(reversed(children.get(joint.child, [])))
    return links, ordered


def _check_mimics(by_name: dict[str, OracleJoint], where: str) -> None:
    """Mimic joints and their leaders exist, are scalar, and form no cycle."""
    for joint in by_name.values():
        if joint.mimic is None:
            continue
        if joint.type not in SCALAR_JOINT_TYPES:
            raise URDFError(
                f'{where}: joint "{joint.name}" is {joint.type} and cannot mimic; '
                f"only {', '.join(SCALAR_JOINT_TYPES)} joints can"
            )
        seen = [joint.name]
        current: OracleJoint = joint
        while current.mimic is not None:
            leader = by_name.get(current.mimic.leader)
            if leader is None:
                raise URDFError(
                    f'{where}: joint "{current.name}" mimics "{current.mimic.leader}",'
                    " which is not a joint of the robot"
                )
            if leader.type not in SCALAR_JOINT_TYPES:
                raise URDFError(
                    f'{where}: joint "{current.name}" mimics "{leader.name}", a '
                    f"{leader.type} joint; only {', '.join(SCALAR_JOINT_TYPES)} can lead"
                )
            if leader.name in seen:
                raise URDFError(
                    f"{where}: mimic joints form a cycle: " + " -> ".join(seen + [leader.name])
                )
            seen.append(leader.name)
            current = leader
