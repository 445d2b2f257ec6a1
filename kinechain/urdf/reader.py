"""Strict reading of URDF files, before Pinocchio ever sees them.

Pinocchio's C++ URDF parser (urdfdom) prints to stderr, may crash, and accepts
some things the URDF format forbids. :func:`read_urdf` parses and validates a
URDF in pure Python, so every bad file becomes one clear
:class:`~kinechain.errors.URDFError` whose message names the file (its path, the
``name=`` given, or ``<string>``), the line, the element and what would have been valid::

    robot.urdf:12: joint "j2": parent link "lnk1" does not exist; did you mean "link1"? Links: [...]

The result, a :class:`~kinechain.urdf.document.UrdfRobot`, gives joint order, limits,
mimic relations and mesh references, and keeps the XML text so the same text can be
handed to Pinocchio. :func:`kinechain.urdf.mesh_paths.resolve_mesh` turns a mesh
reference into a file on disk.

Conventions (see also ``docs/errors.md``):

* lengths in metres [m], angles in radians [rad], velocities in [m/s] or
  [rad/s], efforts in [N] or [N m], exactly as the URDF states them;
* a joint axis that is not of unit length is **normalised** (``"0 0 2"`` reads
  as ``(0, 0, 1)``); an axis of (near) zero length, or an ``<axis>`` without
  ``xyz`` (urdfdom reads that as a zero axis), is an error;
* ``fixed`` and ``floating`` joints have no axis (URDF ignores it): their
  ``axis`` is the URDF default ``(1, 0, 0)``;
* ``lower``/``upper`` are reported for ``revolute`` and ``prismatic`` joints
  only (``None`` otherwise). ``None`` on such a joint means *no position limit*
  (joint values are not checked), in two cases, each with a warning: a
  ``<limit>`` with neither ``lower`` nor ``upper`` (PyBullet reads them as 0 and
  -1, i.e. free; yourdfpy as ``None``; the URDF default 0, 0, which urdfdom
  stores in Pinocchio's model, would lock the joint), and ``lower > upper``
  (PyBullet's documented "no limit"). One bound left out keeps the URDF default
  ``0`` for that side (as urdfdom, and PyBullet for ``lower``). From URDF 1.2 on
  urdfdom refuses both, and so does kinechain;
* strict on kinematics, lenient elsewhere: what moves a frame (joints, their
  origins, axes, types, mimics, the tree) is validated strictly; a malformed
  ``<inertial>``, ``<visual>`` or ``<collision>`` is dropped with a warning
  (:attr:`UrdfRobot.warnings`; Pinocchio drops it too), and whitespace before
  ``<?xml`` is accepted with a warning. ``<material>``, ``<transmission>`` and
  ``<gazebo>`` are not read. A file that looks like unexpanded xacro
  (:func:`kinechain.urdf.xacro_files.looks_like_xacro`) gets a warning, or a hint in
  its error, to expand it first (``kc.load(..., xacro_args=...)``);
* a mesh reference ``package:///pkg/path`` (three slashes, as Talos's
  ``talos_full_v2.urdf`` writes them) reads as ``package://pkg/path``, the path inside
  the package directories, as Pinocchio reads it (ROS's resource_retriever refuses
  the empty package name); one warning per file says so;
* ``revolute`` and ``prismatic`` joints must have a ``<limit>`` with
  ``effort`` and ``velocity`` (the URDF standard, and urdfdom, require them);
* a ``<mimic>`` on a ``fixed`` joint is ignored (``mimic`` is ``None``): a
  fixed joint has no coordinate, and reduced models such as example-robot-data's
  ``talos_reduced.urdf`` keep such leftovers; mimics that cannot work (missing
  or fixed leader, floating/planar follower, chains, cycles) are errors.

Checked: well-formed XML; ``<robot name>``; at least one link; unique, named links and
joints; URDF joint types; ``parent``/``child`` links that exist; a single tree (no link
with two parent joints, no cycle, one root); finite numbers of the right count in
origins, axes, limits and dynamics; ``<limit>`` (with ``effort`` and ``velocity``) on
revolute and prismatic joints; mimics as above; numbers spelt as urdfdom reads them
(ASCII digits, vectors separated by plain spaces, no whitespace after a number); an
``<axis>`` with ``xyz`` whose squared length neither vanishes nor overflows;
non-negative ``effort``, ``velocity`` and ``friction`` of 1-DoF joints (Pinocchio
refuses negative ones); a ``<dynamics>`` with damping or friction and a
``<safety_controller>`` with ``k_velocity`` (as urdfdom requires); a ``version`` of 1.0
to 1.2; from 1.1 on, no ``quat_xyzw`` orientation (urdfdom would use it, kinechain
reads ``rpy`` only); from 1.2 on, urdfdom's checks of every ``<limit>`` (lower <= upper,
no negative effort, velocity, acceleration, deceleration or jerk; lower and upper given
on revolute and prismatic joints). Limits that keep Pinocchio's parser and data (C++)
within the process's stack and memory: at most :data:`MAX_TREE_DEPTH` joints between
the root and any link, at most :data:`MAX_DOF` degrees of freedom, XML nested at most
:data:`MAX_XML_DEPTH` elements deep. Only regular files are read, and no DTD.

Nothing here imports Pinocchio (the reading modules use the standard library; the mesh
modules numpy).
"""

from __future__ import annotations

import os
import re

from kinechain.constants import MAX_URDF_BYTES
from kinechain.errors import URDFError
from kinechain.urdf.attributes import XACRO_HINT, ReadContext, refuse_control_characters
from kinechain.urdf.document import UrdfRobot
from kinechain.urdf.elements import JOINT_DOF, UrdfJoint, UrdfLink
from kinechain.urdf.joints import read_joint
from kinechain.urdf.links import read_link
from kinechain.urdf.mesh_paths import split_package_uri
from kinechain.urdf.sources import decode_text, load_source
from kinechain.urdf.tree import MAX_TREE_DEPTH, check_mimics, check_tree
from kinechain.urdf.xacro_files import looks_like_xacro
from kinechain.urdf.xml_nodes import MAX_XML_DEPTH, Node, parse_xml, space_after_declaration

__all__ = ["MAX_DOF", "MAX_TREE_DEPTH", "MAX_XML_DEPTH", "UrdfRobot", "read_urdf"]

#: The most degrees of freedom accepted [joint coordinates: revolute, continuous and
#: prismatic 1, planar 3, floating 6]. Pinocchio's ``Data`` holds nv x nv x nv derivative
#: tensors, about 64 nv^3 bytes: 1.1 GB at 256, 64 GB (the process is killed) at 1000.
MAX_DOF = 256

#: URDF format versions urdfdom (and so Pinocchio) reads: ``version="1.0"`` to ``"1.2"``.
_VERSIONS = ((1, 0), (1, 1), (1, 2))


def read_urdf(
    source: str | os.PathLike[str], *, max_bytes: int = MAX_URDF_BYTES, name: str | None = None
) -> UrdfRobot:
    """Read and validate a URDF; every problem is a :class:`URDFError`.

    ``source`` is a path to a URDF file, or the XML text itself (a ``str`` that
    starts with ``<`` after leading whitespace). A ``str`` that is neither XML
    nor an existing file is an error that suggests near file names.
    ``max_bytes`` [bytes] bounds the size read; a larger file is refused
    before it is read. ``name`` is what errors and warnings call the source instead of
    its path or ``<string>`` (e.g. ``"robot.urdf.xacro (expanded)"`` for the text of an
    expanded xacro file); it becomes :attr:`UrdfRobot.display_name`, while
    :attr:`UrdfRobot.source` stays the path or ``"<string>"``.

    What is checked strictly, and what is read leniently with a one-line ``file:line``
    entry in :attr:`UrdfRobot.warnings` (a malformed ``<inertial>``, ``<visual>`` or
    ``<collision>``; a ``<limit>`` with ``lower > upper`` or neither bound; whitespace
    before ``<?xml``; ``package:///`` mesh references; signs of unexpanded xacro), is
    listed in the module docstring. Mesh files are not opened here.
    """
    if not isinstance(max_bytes, int) or isinstance(max_bytes, bool) or max_bytes <= 0:
        raise ValueError(f"max_bytes must be a positive int [bytes], not {max_bytes!r}")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise URDFError(
            f"read_urdf: name must be a non-empty str, the source's name in messages (e.g. "
            f'name="robot.urdf.xacro (expanded)"), not {name!r}'
        )
    path, data = load_source(source, max_bytes, name)
    src = path if name is None else name
    if isinstance(data, bytes) and data.startswith((b"\xff\xfe", b"\xfe\xff")):
        data = decode_text(data, src)  # UTF-16: parse the text (raw attribute scans need ASCII)
    ctx = ReadContext(src)
    parsed, line = space_after_declaration(data)
    if line:
        ctx.warn(
            line,
            None,
            "whitespace before the <?xml ...?> declaration (not well-formed XML, which "
            "TinyXML2, and so Pinocchio, accepts); read as if the declaration came first",
        )
    root = parse_xml(parsed, src)
    return _validated(ctx, root, decode_text(data, src), path, name)


def _validated(ctx: ReadContext, root: Node, text: str, path: str, name: str | None) -> UrdfRobot:
    """The :class:`UrdfRobot` of a parsed document, every check done."""
    robot_name, links, joints = _document(ctx, root, text)
    root_link = check_tree(ctx, links, joints)
    _check_dof(ctx, root, robot_name, joints)
    check_mimics(ctx, joints)
    _package_uri_warning(ctx, links)
    if ctx.xacro is not None:
        line, found = ctx.xacro
        ctx.warnings.insert(
            0, f"{ctx.src}:{line}: the file looks like unexpanded xacro ({found}); " + XACRO_HINT
        )
    return UrdfRobot(
        name=robot_name,
        source=path,
        links=tuple(links),
        joints=tuple(joints),
        root=root_link,
        text=text,
        warnings=tuple(ctx.warnings),
        display_name=name,
    )


def _robot_element(ctx: ReadContext, root: Node) -> str:
    """Check ``<robot name="..." version="...">``; return the name, set ``ctx.version``."""
    if root.tag != "robot":
        hint = " (this looks like an SDF file; convert it to URDF)" if root.tag == "sdf" else ""
        raise ctx.error(
            root.line,
            None,
            f'the root element is <{root.tag}>; a URDF\'s root element is <robot name="...">'
            + hint,
        )
    name = root.attrib.get("name")
    if name is None or not name.strip():
        state = "has no name attribute" if name is None else "has an empty name"
        raise ctx.error(root.line, None, f'<robot> {state}; URDF requires <robot name="...">')
    refuse_control_characters(ctx, root, name)
    version = root.attrib.get("version")
    if version is not None:
        m = re.fullmatch(r"(\d+)\.(\d+)", version)
        if m is None or (int(m.group(1)), int(m.group(2))) not in _VERSIONS:
            raise ctx.error(
                root.line,
                None,
                f'<robot version="{version}">: unsupported URDF version; '
                'Pinocchio (urdfdom) reads version="1.0", "1.1" or "1.2"',
            )
        ctx.version = (int(m.group(1)), int(m.group(2)))
    return name


def _document(
    ctx: ReadContext, root: Node, text: str
) -> tuple[str, list[UrdfLink], list[UrdfJoint]]:
    """The robot's name and its top-level links and joints, each unique by name."""
    ctx.xacro = _xacro_sign(root) if looks_like_xacro(text) else None
    name = _robot_element(ctx, root)
    links: list[UrdfLink] = []
    joints: list[UrdfJoint] = []
    lines: dict[tuple[str, str], int] = {}
    for node in root.children:
        if node.tag not in ("link", "joint"):
            continue
        item = read_link(ctx, node) if node.tag == "link" else read_joint(ctx, node)
        key = (node.tag, item.name)
        if key in lines:
            raise ctx.error(
                item.line,
                f'{node.tag} "{item.name}"',
                f"duplicate {node.tag} name (first defined on line {lines[key]})",
            )
        lines[key] = item.line
        (links if node.tag == "link" else joints).append(item)  # type: ignore[arg-type]
    if not links:
        raise ctx.error(
            root.line, None, f'robot "{name}" has no <link>; a URDF needs at least one link'
        )
    return name, links, joints


def _check_dof(ctx: ReadContext, root: Node, name: str, joints: list[UrdfJoint]) -> None:
    """At most :data:`MAX_DOF` degrees of freedom (Pinocchio's data grows as nv^3)."""
    dof = sum(JOINT_DOF[j.type] for j in joints)
    if dof > MAX_DOF:
        raise ctx.error(
            root.line,
            None,
            f'robot "{name}" has {dof} degrees of freedom; kinechain accepts at most {MAX_DOF} '
            f"(Pinocchio's data for n degrees of freedom takes about 64 n^3 bytes: "
            f"{64 * dof**3 / 1e9:.3g} GB here)",
        )


def _package_uri_warning(ctx: ReadContext, links: list[UrdfLink]) -> None:
    """One warning for the ``package:///pkg/path`` mesh references of a file, if any."""
    found = [
        (lk.name, g)
        for lk in links
        for g in (*lk.visuals, *lk.collisions)
        if g.filename is not None and g.filename.startswith("package:///")
    ]
    if not found:
        return
    link, g = found[0]
    assert g.filename is not None
    parts = split_package_uri(g.filename)
    read_as = f"package://{parts[0]}/{parts[1]}" if parts else "a malformed package URI"
    more = f" ({len(found)} mesh references in all)" if len(found) > 1 else ""
    ctx.warn(
        g.line,
        f'link "{link}"',
        f'<mesh filename="{g.filename}">{more}: "package:///" has an empty package name; read '
        f'as "{read_as}", the path inside the package directories, as Pinocchio reads it '
        "(ROS's resource_retriever refuses it); write package://<package>/<path>",
    )


def _xacro_sign(node: Node) -> tuple[int, str] | None:
    """The first sign, in document order, that ``node`` holds unexpanded xacro:
    an ``<xacro:...>`` element, or ``${...}`` / ``$(...)`` in an attribute."""
    stack = [node]
    while stack:
        n = stack.pop()
        if n.tag.startswith("xacro:"):
            return n.line, f"<{n.tag}>"
        for attr, value in n.attrib.items():
            if "${" in value or "$(" in value:
                shown = value if len(value) <= 40 else value[:37] + "..."
                return n.line, f'<{n.tag} {attr}="{shown}">'
        stack.extend(reversed(n.children))
    return None
