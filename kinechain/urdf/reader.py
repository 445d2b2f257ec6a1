"""Strict reading of URDF files, before Pinocchio ever sees them.

Pinocchio's C++ URDF parser (urdfdom) prints to stderr, may crash, and accepts
some things the URDF format forbids. :func:`read_urdf` parses and validates a
URDF in pure Python, so every bad file becomes one clear
:class:`~kinechain.errors.URDFError` whose message names the file (its path, or
``<string>``), the line, the element and what would have been valid::

    robot.urdf:12: joint "j2": parent link "lnk1" does not exist; did you mean "link1"? Links: [...]

The result, a :class:`UrdfRobot`, gives joint order, limits, mimic relations and
mesh references, and keeps the XML text so the same text can be handed to
Pinocchio. :func:`resolve_mesh` turns a mesh reference into a file on disk.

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
  ``<gazebo>`` are not read. A file that looks like unexpanded xacro (``${``,
  ``$(`` in an attribute, ``<xacro:...>`` elements) gets a warning, or a hint
  in its error, to expand it first (``kc.load(..., xacro_args=...)``);
* ``revolute`` and ``prismatic`` joints must have a ``<limit>`` with
  ``effort`` and ``velocity`` (the URDF standard, and urdfdom, require them);
* a ``<mimic>`` on a ``fixed`` joint is ignored (``mimic`` is ``None``): a
  fixed joint has no coordinate, and reduced models such as example-robot-data's
  ``talos_reduced.urdf`` keep such leftovers; mimics that cannot work (missing
  or fixed leader, floating/planar follower, chains, cycles) are errors.

This module depends on the standard library only (no Pinocchio).
"""

from __future__ import annotations

import math
import os
import pathlib
import re
import stat
import urllib.parse
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from xml.parsers import expat

from kinechain.constants import MAX_URDF_BYTES
from kinechain.errors import (
    MAX_LISTED_CHOICES,
    FrameNotFoundError,
    JointNotFoundError,
    MeshNotFoundError,
    URDFError,
    suggest,
    unknown_name_message,
)

__all__ = [
    "JOINT_TYPES",
    "GEOMETRY_KINDS",
    "MAX_DOF",
    "MAX_TREE_DEPTH",
    "MAX_XML_DEPTH",
    "UrdfMimic",
    "UrdfJoint",
    "UrdfGeometry",
    "UrdfLink",
    "UrdfRobot",
    "read_urdf",
    "resolve_mesh",
]

#: The joint types the URDF format defines.
JOINT_TYPES: tuple[str, ...] = (
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
)

#: The geometry shapes the URDF format defines.
GEOMETRY_KINDS: tuple[str, ...] = ("mesh", "box", "cylinder", "sphere")

#: Joint types with one degree of freedom (the only ones a mimic may relate).
_ONE_DOF = frozenset({"revolute", "continuous", "prismatic"})

#: Joint types whose position limits are meaningful (and required by URDF).
_LIMITED = frozenset({"revolute", "prismatic"})

#: Joint types for which URDF ignores ``<axis>``.
_NO_AXIS = frozenset({"fixed", "floating"})

#: An axis shorter than this cannot be normalised [dimensionless, axis units].
_MIN_AXIS_NORM = 1e-9

#: An axis whose squared length exceeds this cannot be normalised: Pinocchio (Eigen)
#: sums the squares, which overflow to inf near 1.3e154 per component, and then uses a
#: zero axis [dimensionless, axis units squared].
_MAX_AXIS_NORM_SQUARED = 1e300

#: A decimal number as urdfdom's ``strToDouble`` accepts it (no ``nan``, ``inf``, ``1_0``).
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z", re.ASCII)

#: What C's ``isspace`` (and so urdfdom's number parsing) counts as whitespace.
_C_SPACE = " \t\n\v\f\r"

#: A start tag and its attributes, in the raw bytes (to see attribute values as TinyXML2
#: does: expat turns literal tabs and line breaks inside them into spaces, TinyXML2 not).
_RAW_TAG = re.compile(rb"""<[^\s/>!?]+((?:\s+[^\s=/>]+\s*=\s*(?:"[^"]*"|'[^']*'))*)\s*/?>""")
_RAW_ATTR = re.compile(rb"""([^\s=/>]+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_XML_REF = re.compile(r"&(?:#x([0-9a-fA-F]+)|#([0-9]+)|(lt|gt|amp|quot|apos));")
_XML_NAMED = {"lt": "<", "gt": ">", "amp": "&", "quot": '"', "apos": "'"}

#: What to do with a file that still holds xacro (``${...}``, ``$(...)``, ``<xacro:...>``).
_XACRO_HINT = 'expand it first: kc.load("robot.urdf.xacro", xacro_args={...}), or run xacro on it'

#: What a message shows for a source given as XML text.
_STRING_SOURCE = "<string>"

#: The deepest kinematic tree accepted [joints from the root to the deepest link].
#: Pinocchio's URDF parser recurses once per joint (about 2 KiB of C stack each) and
#: crashes the process (SIGSEGV) near 3,600 joints with an 8 MiB stack, ~950 with 2 MiB.
MAX_TREE_DEPTH = 1000

#: The most degrees of freedom accepted [joint coordinates: revolute, continuous and
#: prismatic 1, planar 3, floating 6]. Pinocchio's ``Data`` holds nv x nv x nv derivative
#: tensors, about 64 nv^3 bytes: 1.1 GB at 256, 64 GB (the process is killed) at 1000.
MAX_DOF = 256

#: Degrees of freedom of each joint type.
_DOF = {"revolute": 1, "continuous": 1, "prismatic": 1, "planar": 3, "floating": 6, "fixed": 0}

#: The deepest XML element nesting accepted [elements, ``<robot>`` is 1]. TinyXML2, which
#: urdfdom uses, refuses documents nested deeper than about 500 elements.
MAX_XML_DEPTH = 256

#: URDF format versions urdfdom (and so Pinocchio) reads: ``version="1.0"`` to ``"1.2"``.
_VERSIONS = ((1, 0), (1, 1), (1, 2))


# --------------------------------------------------------------------------- #
# Public data                                                                  #
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class UrdfMimic:
    """``<mimic>``: this joint's value is ``multiplier * q[joint] + offset``.

    ``offset`` is in the follower's unit ([rad] or [m]); ``multiplier`` is
    follower unit per leader unit.
    """

    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class UrdfJoint:
    """One top-level ``<joint>`` of a URDF.

    ``xyz`` [m] and ``rpy`` [rad] are the ``<origin>`` of the joint frame in the
    parent link frame. ``axis`` is a unit vector in the joint frame (the URDF
    default ``(1, 0, 0)`` when absent, and always for fixed/floating joints).
    ``lower``/``upper`` are the position limits [rad] or [m] of revolute and
    prismatic joints (``None`` for every other type, and ``None`` on a revolute or
    prismatic joint read as unlimited: see the module notes); ``velocity`` [rad/s or
    m/s] and ``effort`` [N m or N] come from ``<limit>`` when present.
    ``line`` is the line of the ``<joint`` start tag.
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None
    mimic: UrdfMimic | None
    line: int


@dataclass(frozen=True)
class UrdfGeometry:
    """The shape of a ``<visual>`` or ``<collision>``.

    ``kind`` is one of :data:`GEOMETRY_KINDS`; ``filename`` is the mesh
    reference exactly as written (``package://...``, ``file://...`` or a path)
    for meshes and ``None`` otherwise; ``line`` is the line of the shape
    element (``<mesh``, ``<box``, ...).
    """

    kind: str
    filename: str | None
    line: int


@dataclass(frozen=True)
class UrdfLink:
    """One top-level ``<link>`` of a URDF; ``line`` is that of its start tag.

    ``visuals`` and ``collisions`` hold the well-formed shapes; a malformed
    ``<visual>``/``<collision>`` (e.g. ``<mesh scale="1 1 1 1">``) is left out of them,
    its start-tag line recorded in ``dropped_visuals``/``dropped_collisions`` and a
    warning in :attr:`UrdfRobot.warnings` (Pinocchio drops such an element too).
    """

    name: str
    line: int
    visuals: tuple[UrdfGeometry, ...]
    collisions: tuple[UrdfGeometry, ...]
    dropped_visuals: tuple[int, ...] = ()
    dropped_collisions: tuple[int, ...] = ()


@dataclass(frozen=True)
class UrdfRobot:
    """A validated URDF: a tree of links joined by joints.

    ``source`` is the file path as given, or ``"<string>"``; ``links`` and
    ``joints`` are in document order (only top-level ``<joint>`` elements are
    kinematic joints; those inside ``<transmission>`` or ``<gazebo>`` are not);
    ``root`` is the one link that is the child of no joint; ``text`` is the XML
    text that was read. ``warnings`` are one-line messages
    (``file:line: element: what was wrong; what kinechain did``) about what was read
    leniently because it does not touch kinematics (see :func:`read_urdf`).
    """

    name: str
    source: str
    links: tuple[UrdfLink, ...]
    joints: tuple[UrdfJoint, ...]
    root: str
    text: str = field(repr=False)
    warnings: tuple[str, ...] = ()
    _joint_index: dict[str, UrdfJoint] = field(init=False, repr=False, compare=False)
    _link_index: dict[str, UrdfLink] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_joint_index", {j.name: j for j in self.joints})
        object.__setattr__(self, "_link_index", {lk.name: lk for lk in self.links})

    @property
    def link_names(self) -> tuple[str, ...]:
        """Link names in document order."""
        return tuple(lk.name for lk in self.links)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in document order."""
        return tuple(j.name for j in self.joints)

    def joint(self, name: str) -> UrdfJoint:
        """The joint called ``name``; :class:`JointNotFoundError` (with suggestions) if none."""
        try:
            return self._joint_index[name]
        except (KeyError, TypeError):
            raise JointNotFoundError(
                unknown_name_message("joint", str(name), self.name, self.joint_names)
            ) from None

    def link(self, name: str) -> UrdfLink:
        """The link called ``name``; :class:`FrameNotFoundError` (with suggestions) if none."""
        try:
            return self._link_index[name]
        except (KeyError, TypeError):
            raise FrameNotFoundError(
                unknown_name_message("link", str(name), self.name, self.link_names)
            ) from None

    def tree_order(self, *, siblings: str = "document") -> tuple[str, ...]:
        """Link names root first, every parent before its children.

        Depth-first pre-order. ``siblings="document"`` (default) visits the
        children of a link in the document order of their joints;
        ``siblings="name"`` visits them sorted by joint name, which is the order
        urdfdom, and so Pinocchio, builds its joints in.
        """
        if siblings not in ("document", "name"):
            raise ValueError(f'siblings must be "document" or "name", not {siblings!r}')
        children: dict[str, list[tuple[str, str]]] = {}
        for j in self.joints:
            children.setdefault(j.parent, []).append((j.name, j.child))
        if siblings == "name":
            for kids in children.values():
                kids.sort()
        order: list[str] = []
        stack = [self.root]
        while stack:
            name = stack.pop()
            order.append(name)
            stack.extend(child for _, child in reversed(children.get(name, ())))
        return tuple(order)


# --------------------------------------------------------------------------- #
# XML with line numbers                                                        #
# --------------------------------------------------------------------------- #


@dataclass
class _Node:
    """A bare XML element: tag, attributes, start-tag line, child elements."""

    tag: str
    attrib: dict[str, str]
    line: int
    children: list[_Node] = field(default_factory=list)
    #: Attribute values as TinyXML2 reads them, where they differ from ``attrib``
    #: (literal tabs or line breaks inside the value, which expat turns into spaces).
    raw: dict[str, str] = field(default_factory=dict)

    def first(self, tag: str) -> _Node | None:
        for child in self.children:
            if child.tag == tag:
                return child
        return None

    def all(self, tag: str) -> list[_Node]:
        return [child for child in self.children if child.tag == tag]


def _parse_xml(data: bytes | str, src: str) -> _Node:
    """Parse ``data`` with expat into :class:`_Node` s; malformed XML -> :class:`URDFError`."""
    parser = expat.ParserCreate()
    stack: list[_Node] = []
    roots: list[_Node] = []
    if isinstance(data, bytes):
        raw = data
    else:
        try:
            raw = data.encode("utf-8")
        except UnicodeEncodeError as exc:  # a lone surrogate: expat would raise this
            line = data.count("\n", 0, exc.start) + 1
            column = exc.start - data.rfind("\n", 0, exc.start)
            raise URDFError(
                f"{src}:{line}: character U+{ord(data[exc.start]):04X} (column {column}) is a "
                "lone surrogate, not a character; XML text must be valid Unicode"
            ) from None

    def start(tag: str, attrib: dict[str, str]) -> None:
        node = _Node(tag, attrib, parser.CurrentLineNumber)
        if attrib:
            node.raw = _raw_attributes(raw, parser.CurrentByteIndex)
        (stack[-1].children if stack else roots).append(node)
        stack.append(node)
        if len(stack) > MAX_XML_DEPTH:
            raise URDFError(
                f"{src}:{node.line}: <{tag}> is nested {len(stack)} elements deep; kinechain "
                f"accepts at most {MAX_XML_DEPTH} (Pinocchio's XML parser refuses deep nesting)"
            )

    def end(tag: str) -> None:
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    _refuse_dtd(parser, src)
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        reason = expat.errors.messages.get(exc.code, str(exc))
        where = f"{src}:{exc.lineno}"
        if not data.strip():
            raise URDFError(f"{src}: the file is empty; expected a URDF (<robot ...>)") from None
        if stack and reason in (
            expat.errors.XML_ERROR_NO_ELEMENTS,
            expat.errors.XML_ERROR_UNCLOSED_TOKEN,
            expat.errors.XML_ERROR_UNCLOSED_CDATA_SECTION,
        ):
            top = stack[-1]
            raise URDFError(
                f"{where}: the XML ends inside <{top.tag}> opened on line {top.line} "
                f"({reason}); is the file truncated?"
            ) from None
        if not roots and reason == expat.errors.XML_ERROR_NO_ELEMENTS:
            raise URDFError(
                f"{where}: no XML element found; expected a URDF (<robot ...>)"
            ) from None
        if not roots and reason == expat.errors.XML_ERROR_SYNTAX and exc.lineno == 1:
            raise URDFError(
                f"{where}: not XML ({reason} at column {exc.offset + 1}); "
                "expected a URDF (<robot ...>)"
            ) from None
        raise URDFError(
            f"{where}: not well-formed XML: {reason} (column {exc.offset + 1})"
        ) from None
    return roots[0]


#: The end of every DTD refusal: what to do about it.
_NO_DTD = "URDF needs no DTD; remove the DOCTYPE"


def _refuse_dtd(parser: expat.XMLParserType, src: str) -> None:
    """Make ``parser`` refuse any DTD: declarations, an internal subset, an external DTD.

    A DTD changes what the document says without being visible in it (attribute
    defaults, entities), and Pinocchio's parser (TinyXML2) ignores DTDs: the two would
    read different robots. A bare ``<!DOCTYPE robot>`` is harmless and accepted.
    """

    def refuse(found: str) -> URDFError:
        return URDFError(f"{src}:{parser.CurrentLineNumber}: {found}; {_NO_DTD}")

    def doctype(name: str, system_id: str | None, public_id: str | None, internal: int) -> None:
        if system_id is not None or public_id is not None:
            dtd = system_id if system_id is not None else public_id
            raise refuse(f'<!DOCTYPE {name}> names an external DTD "{dtd}"')
        if internal:
            state["internal"] = f"<!DOCTYPE {name} [...]>"

    def doctype_end() -> None:
        if state.get("internal"):  # an internal subset without declarations, e.g. "[]"
            raise refuse(f"{state['internal']} has an internal DTD subset")

    def entity(name: str, is_parameter: int, *args: object) -> None:
        kind = "parameter entity" if is_parameter else "XML entity"
        raise refuse(
            f'the DOCTYPE declares the {kind} "{name}" (<!ENTITY>; kinechain refuses DTD '
            "entities: Pinocchio does not expand them, and expansion can exhaust memory)"
        )

    def attlist(
        element: str, attribute: str, kind: str, default: str | None, required: int
    ) -> None:
        value = f' with the default "{default}"' if default is not None else ""
        raise refuse(
            f'the DOCTYPE declares attribute "{attribute}" of <{element}>{value} (<!ATTLIST>; '
            "kinechain's reader would apply DTD defaults, Pinocchio's parser would not)"
        )

    def element_decl(name: str, model: object) -> None:
        raise refuse(f"the DOCTYPE declares the element <{name}> (<!ELEMENT>)")

    def notation(name: str, *args: object) -> None:
        raise refuse(f'the DOCTYPE declares the notation "{name}" (<!NOTATION>)')

    state: dict[str, str] = {}
    parser.StartDoctypeDeclHandler = doctype
    parser.EndDoctypeDeclHandler = doctype_end
    parser.EntityDeclHandler = entity
    parser.AttlistDeclHandler = attlist
    parser.ElementDeclHandler = element_decl
    parser.NotationDeclHandler = notation


def _raw_attributes(raw: bytes, index: int) -> dict[str, str]:
    """Attribute values of the start tag at ``raw[index:]`` that hold literal tabs or line
    breaks, as TinyXML2 (urdfdom's parser) reads them: references decoded, whitespace kept."""
    m = _RAW_TAG.match(raw, index)
    if m is None or not any(c in m.group(1) for c in (b"\t", b"\n", b"\r")):
        return {}
    out = {}
    for a in _RAW_ATTR.finditer(m.group(1)):
        value = a.group(2) if a.group(2) is not None else a.group(3)
        if any(c in value for c in (b"\t", b"\n", b"\r")):
            text = value.decode("utf-8", errors="replace").replace("\r\n", "\n")
            out[a.group(1).decode("utf-8", errors="replace")] = _XML_REF.sub(
                _xml_char, text.replace("\r", "\n")
            )
    return out


def _xml_char(m: re.Match[str]) -> str:
    if m.group(3):
        return _XML_NAMED[m.group(3)]
    code = int(m.group(1), 16) if m.group(1) else int(m.group(2))
    return chr(code) if code <= 0x10FFFF else "\ufffd"


# --------------------------------------------------------------------------- #
# Reading the source                                                           #
# --------------------------------------------------------------------------- #


def _listing(names: Sequence[str]) -> str:
    listed = list(names[:MAX_LISTED_CHOICES])
    more = f", ... ({len(names) - len(listed)} more)" if len(names) > len(listed) else ""
    return "[" + ", ".join(listed) + more + "]"


def _quoted_choices(names: Iterable[str]) -> str:
    return " or ".join(f'"{n}"' for n in names)


def _missing_file_message(path: str, looks_like_text: bool) -> str:
    p = pathlib.Path(path)
    msg = f"{path}: file does not exist"
    parent = p.parent
    try:
        names = sorted(entry.name for entry in parent.iterdir())
    except OSError:
        names = None
    if names is None:
        msg += f" (nor does its directory {parent})"
    else:
        close = suggest(p.name, names)
        if close:
            msg += "; did you mean " + _quoted_choices(str(parent / c) for c in close) + "?"
        else:
            msg += "."
        urdfs = [n for n in names if n.lower().endswith(".urdf")]
        if urdfs:
            msg += f" URDF files in {parent}: {_listing(urdfs)}"
    if looks_like_text:
        msg += ' (a str is read as XML text only when it starts with "<")'
    return msg


def _file_kind(mode: int) -> str:
    """What a file that is not a regular file is, for messages (``"a FIFO (named pipe)"``)."""
    for test, kind in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return kind
    return f"a special file (mode {stat.filemode(mode)})"


def _too_big(src: str, size: int, max_bytes: int) -> URDFError:
    return URDFError(
        f"{src}: {size} bytes is larger than the limit of {max_bytes} bytes "
        f"(pass max_bytes=... to read_urdf to raise it)"
    )


def _load(source: str | os.PathLike[str], max_bytes: int) -> tuple[str, bytes | str]:
    """Return ``(name for messages, data)``: data is bytes from a file or the str itself."""
    if isinstance(source, str) and source.lstrip(" \t\r\n\ufeff").startswith("<"):
        size = len(source.encode("utf-8", errors="surrogatepass"))
        if size > max_bytes:
            raise _too_big(_STRING_SOURCE, size, max_bytes)
        return _STRING_SOURCE, source
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError(
            f"read_urdf expects a path or URDF XML text (str), not {type(source).__name__}"
        )
    path = os.fsdecode(os.fspath(source))
    if not path.strip():
        raise URDFError("read_urdf: the source is an empty string, neither XML text nor a file")
    looks_like_text = isinstance(source, str) and any(c in path for c in "<>=\n")
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise URDFError(_missing_file_message(path, looks_like_text)) from None
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        msg = f"{path[:200]}: cannot read the file: {reason}"
        if looks_like_text:
            msg += ' (a str is read as XML text only when it starts with "<")'
        raise URDFError(msg) from None
    if stat.S_ISDIR(st.st_mode):
        try:
            urdfs = sorted(n for n in os.listdir(path) if n.lower().endswith(".urdf"))
        except OSError:
            urdfs = []
        hint = f" URDF files in it: {_listing(urdfs)}" if urdfs else ""
        raise URDFError(f"{path}: is a directory, not a URDF file.{hint}")
    if not stat.S_ISREG(st.st_mode):  # never open it: a FIFO would block, a device stream
        raise URDFError(
            f"{path}: is {_file_kind(st.st_mode)}, not a regular file; "
            "read_urdf reads URDF files (or XML text) only"
        )
    if st.st_size > max_bytes:
        raise _too_big(path, st.st_size, max_bytes)
    try:
        data = _read_regular(path, max_bytes + 1)
    except OSError as exc:
        raise URDFError(f"{path}: cannot read the file: {exc.strerror or exc}") from None
    if len(data) > max_bytes:  # a file that grew since stat
        raise _too_big(path, len(data), max_bytes)
    return path, data


def _read_regular(path: str, limit: int) -> bytes:
    """At most ``limit`` bytes of the regular file ``path``.

    Opened without blocking, and checked again once open: a file swapped for a FIFO or
    a device after :func:`os.stat` raises :class:`URDFError` instead of hanging.
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(fd, "rb") as f:
        mode = os.fstat(f.fileno()).st_mode
        if not stat.S_ISREG(mode):
            raise URDFError(f"{path}: is {_file_kind(mode)}, not a regular file")
        return f.read(limit)


def _decode(data: bytes | str, src: str) -> str:
    if isinstance(data, str):
        return data
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        pass
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):  # a UTF-16 byte order mark (expat read it)
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError:
            pass
    m = re.match(rb"""\s*<\?xml[^>]*encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""", data)
    if m:
        try:
            return data.decode(m.group(1).decode("ascii"))
        except (LookupError, UnicodeDecodeError):
            pass
    raise URDFError(f"{src}: the file is not valid UTF-8 text")


# --------------------------------------------------------------------------- #
# Validation                                                                   #
# --------------------------------------------------------------------------- #


class _Ctx:
    """The source name, for ``file:line: element: message`` messages."""

    def __init__(self, src: str, warnings: list[str] | None = None) -> None:
        self.src = src
        self.version: tuple[int, int] = (1, 0)  # <robot version="...">, set by _robot
        #: One-line warnings (``file:line: element: message``), in document order.
        self.warnings: list[str] = [] if warnings is None else warnings
        #: Where the document looks like unexpanded xacro (``(line, what)``), or None.
        self.xacro: tuple[int, str] | None = None

    def message(self, line: int, what: str | None, message: str) -> str:
        text = f"{self.src}:{line}: " + (f"{what}: " if what else "") + message
        if self.xacro is not None and "xacro" not in message:
            text += f" (the file looks like unexpanded xacro: {self.xacro[1]} on line " + (
                f"{self.xacro[0]}; {_XACRO_HINT})"
            )
        return text

    def error(self, line: int, what: str | None, message: str) -> URDFError:
        return URDFError(self.message(line, what, message))

    def warn(self, line: int, what: str | None, message: str) -> None:
        self.warnings.append(self.message(line, what, message))

    def floats(
        self,
        node: _Node,
        attr: str,
        n: int,
        what: str,
        default: tuple[float, ...] | None = None,
    ) -> tuple[float, ...]:
        """``n`` finite numbers from ``node.attrib[attr]``; ``default`` when absent."""
        raw = node.attrib.get(attr)
        shown = f'<{node.tag} {attr}="{raw}">'
        if raw is None:
            if default is None:
                raise self.error(
                    node.line,
                    what,
                    f'<{node.tag}> has no {attr} attribute; expected {attr}="{_example(n)}"',
                )
            return default
        parts = raw.split()
        if len(parts) != n:
            count = "a number" if n == 1 else f"{n} numbers"
            raise self.error(
                node.line,
                what,
                f'{shown}: expected {count}, got {len(parts)} (for example {attr}="{_example(n)}")',
            )
        if "${" in raw or "$(" in raw:
            raise self.error(
                node.line, what, f"{shown}: unexpanded xacro expression; {_XACRO_HINT}"
            )
        values = []
        for part in parts:
            if not _NUMBER.match(part):
                try:
                    special = not math.isfinite(float(part))  # "nan", "inf", "-Infinity"
                except ValueError:
                    special = False
                reason = "is not a finite number" if special else "is not a number"
                raise self.error(node.line, what, f'{shown}: "{part}" {reason}')
            value = float(part)
            if not math.isfinite(value):  # overflow, e.g. "1e999"
                raise self.error(node.line, what, f'{shown}: "{part}" is not a finite number')
            values.append(value)
        # urdfdom splits vectors at spaces only and refuses whitespace after a number.
        seen = node.raw.get(attr, raw)
        pieces = [seen] if n == 1 else [p for p in seen.split(" ") if p]
        if len(pieces) != n or not all(_NUMBER.match(p.lstrip(_C_SPACE)) for p in pieces):
            visible = seen.encode("unicode_escape").decode("ascii")
            raise self.error(
                node.line,
                what,
                f'<{node.tag} {attr}="{visible}">: '
                + (
                    "whitespace after the number"
                    if n == 1
                    else "numbers must be separated by plain spaces"
                )
                + "; Pinocchio's URDF parser (urdfdom) refuses tabs, line breaks and other "
                "whitespace there",
            )
        return tuple(values)

    def number(
        self, node: _Node, attr: str, what: str, default: float | None = None
    ) -> float | None:
        """One finite number from ``node.attrib[attr]``; ``default`` when absent."""
        if attr not in node.attrib:
            if default is None:
                return None
            return default
        return self.floats(node, attr, 1, what)[0]

    def required_number(self, node: _Node, attr: str, what: str) -> float:
        return self.floats(node, attr, 1, what)[0]


def _example(n: int) -> str:
    return " ".join(["0"] * n)


def _name(ctx: _Ctx, node: _Node) -> str:
    name = node.attrib.get("name")
    if name is None or not name.strip():
        state = "has no name attribute" if name is None else "has an empty name"
        raise ctx.error(
            node.line,
            None,
            f'<{node.tag}> {state}; every {node.tag} needs a unique name="..."',
        )
    return name


def _origin(
    ctx: _Ctx, node: _Node, what: str
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    origin = node.first("origin")
    if origin is None:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if "quat_xyzw" in origin.attrib and ctx.version >= (1, 1):
        # urdfdom uses quat_xyzw from URDF 1.1 on (and ignores it in 1.0): a rotation
        # kinechain's reader and oracle would not see.
        raise ctx.error(
            origin.line,
            what,
            f'<origin quat_xyzw="{origin.attrib["quat_xyzw"]}">: kinechain reads orientations '
            'as rpy only; write the rotation as rpy="roll pitch yaw" [rad]',
        )
    xyz = ctx.floats(origin, "xyz", 3, what, (0.0, 0.0, 0.0))
    rpy = ctx.floats(origin, "rpy", 3, what, (0.0, 0.0, 0.0))
    return xyz, rpy  # type: ignore[return-value]


def _geometry(ctx: _Ctx, element: _Node, what: str) -> UrdfGeometry:
    """The shape of a ``<visual>``/``<collision>`` element."""
    where = f"{what} <{element.tag}>"
    _origin(ctx, element, where)
    geometry = element.first("geometry")
    if geometry is None:
        raise ctx.error(
            element.line,
            what,
            f"<{element.tag}> has no <geometry>; expected one of "
            + ", ".join(f"<{k}>" for k in GEOMETRY_KINDS),
        )
    if not geometry.children:
        raise ctx.error(
            geometry.line,
            what,
            f"<geometry> of <{element.tag}> is empty; expected one of "
            + ", ".join(f"<{k}>" for k in GEOMETRY_KINDS),
        )
    shape = geometry.children[0]
    if shape.tag not in GEOMETRY_KINDS:
        close = suggest(shape.tag, GEOMETRY_KINDS)
        hint = f"; did you mean <{close[0]}>?" if close else "."
        raise ctx.error(
            shape.line,
            what,
            f"<{shape.tag}> is not a URDF geometry{hint} Valid shapes: "
            + ", ".join(f"<{k}>" for k in GEOMETRY_KINDS),
        )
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


def _inertial(ctx: _Ctx, link: _Node, what: str) -> None:
    """Validate ``<inertial>`` as urdfdom reads it (mass and all six inertias required)."""
    inertial = link.first("inertial")
    if inertial is None:
        return
    _origin(ctx, inertial, f"{what} <inertial>")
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


def _link(ctx: _Ctx, node: _Node) -> UrdfLink:
    """A ``<link>``: its name is strict; a malformed ``<inertial>``, ``<visual>`` or
    ``<collision>`` is dropped with a warning (none of them moves a frame)."""
    name = _name(ctx, node)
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


def _link_ref(ctx: _Ctx, node: _Node, which: str, what: str) -> str:
    element = node.first(which)
    if element is None:
        raise ctx.error(node.line, what, f'has no <{which} link="..."/>')
    link = element.attrib.get("link")
    if link is None or not link.strip():
        raise ctx.error(element.line, what, f'<{which}> has no link attribute; expected link="..."')
    return link


def _joint(ctx: _Ctx, node: _Node) -> UrdfJoint:
    name = _name(ctx, node)
    what = f'joint "{name}"'
    jtype = node.attrib.get("type")
    valid = ", ".join(JOINT_TYPES)
    if jtype is None:
        raise ctx.error(node.line, what, f"has no type attribute; valid types: {valid}")
    if jtype not in JOINT_TYPES:
        close = suggest(jtype, JOINT_TYPES)
        hint = f"; did you mean {_quoted_choices(close)}?" if close else "."
        if jtype.lower() in ("spherical", "ball"):
            hint = (
                "; pybullet and SDF have ball joints, URDF has none: model one as three "
                "revolute joints with links between them."
            )
        raise ctx.error(
            node.line, what, f'type "{jtype}" is not a URDF joint type{hint} Valid types: {valid}'
        )
    parent = _link_ref(ctx, node, "parent", what)
    child = _link_ref(ctx, node, "child", what)
    xyz, rpy = _origin(ctx, node, what)

    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    axis_node = node.first("axis")
    if jtype not in _NO_AXIS and axis_node is not None:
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
        if norm < _MIN_AXIS_NORM:
            raise ctx.error(
                axis_node.line,
                what,
                f'<axis xyz="{axis_node.attrib.get("xyz")}">: the axis has zero length; '
                'give a direction, e.g. xyz="0 0 1"',
            )
        if not norm**2 <= _MAX_AXIS_NORM_SQUARED:
            raise ctx.error(
                axis_node.line,
                what,
                f'<axis xyz="{axis_node.attrib.get("xyz")}">: the axis is too long to normalise '
                "(its squared length overflows in Pinocchio); give a direction of moderate "
                'length, e.g. xyz="0 0 1"',
            )
        axis = (raw[0] / norm, raw[1] / norm, raw[2] / norm)

    lower = upper = velocity = effort = None
    limit = node.first("limit")
    if limit is None:
        if jtype in _LIMITED:
            raise ctx.error(
                node.line,
                what,
                f'a {jtype} joint must have <limit lower="..." upper="..." effort="..." '
                f'velocity="..."/> (URDF requires it; use type="continuous" for an unlimited '
                "revolute joint)",
            )
    else:
        lo = ctx.number(limit, "lower", what, 0.0)
        hi = ctx.number(limit, "upper", what, 0.0)
        for attr in ("effort", "velocity"):
            if attr not in limit.attrib:
                raise ctx.error(
                    limit.line,
                    what,
                    f'<limit> has no {attr} attribute; URDF requires {attr}="..." '
                    + ("[N m or N]" if attr == "effort" else "[rad/s or m/s]"),
                )
        effort = ctx.number(limit, "effort", what)
        velocity = ctx.number(limit, "velocity", what)
        magnitudes = ["effort", "velocity"]
        if ctx.version >= (1, 2):  # urdfdom reads and checks these from URDF 1.2 on
            for attr in ("acceleration", "deceleration", "jerk"):
                if attr in limit.attrib:
                    ctx.number(limit, attr, what)
                    magnitudes.append(attr)
        # Pinocchio takes [-effort, effort] and [-velocity, velocity] on 1-DoF joints;
        # URDF 1.2 (urdfdom) refuses negative values on every joint.
        if jtype in _ONE_DOF or ctx.version >= (1, 2):
            for attr in magnitudes:
                value = ctx.number(limit, attr, what)
                assert value is not None
                if value < 0.0:
                    raise ctx.error(
                        limit.line,
                        what,
                        f'<limit {attr}="{limit.attrib[attr]}">: {attr} is negative; it is a '
                        "magnitude (Pinocchio refuses a negative one)",
                    )
        if jtype in _LIMITED or ctx.version >= (1, 2):
            assert lo is not None and hi is not None
            if ctx.version >= (1, 2) and jtype in _LIMITED:
                for attr in ("lower", "upper"):
                    if attr not in limit.attrib:
                        raise ctx.error(
                            limit.line,
                            what,
                            f"<limit> has no {attr} attribute; from URDF 1.2 on, revolute and "
                            "prismatic joints need both lower and upper",
                        )
            given = "lower" in limit.attrib or "upper" in limit.attrib
            shown = (
                f'<limit lower="{limit.attrib.get("lower", "0")}" '
                f'upper="{limit.attrib.get("upper", "0")}">'
            )
            missing = (
                ""
                if "lower" in limit.attrib and "upper" in limit.attrib
                else (" (a missing lower or upper means 0)")
            )
            if lo > hi and ctx.version >= (1, 2):  # urdfdom 1.2 refuses it: Pinocchio would
                raise ctx.error(limit.line, what, f"{shown}: lower is above upper{missing}")
            if jtype in _LIMITED and not given:
                ctx.warn(
                    limit.line,
                    what,
                    "<limit> has neither lower nor upper; read as no position limit (as "
                    "PyBullet and yourdfpy do; the URDF default 0, 0 would lock the joint), so "
                    'joint values are not checked; give lower="..." upper="..." to limit it',
                )
            elif jtype in _LIMITED and lo > hi:
                ctx.warn(
                    limit.line,
                    what,
                    f"{shown}: lower is above upper{missing}; read as no position limit "
                    "(PyBullet's convention), so joint values are not checked; give "
                    "lower <= upper to limit it",
                )
            elif jtype in _LIMITED:
                lower, upper = lo, hi

    for tag, attrs in (
        ("dynamics", ("damping", "friction")),
        ("calibration", ("rising", "falling", "reference_position")),
        ("safety_controller", ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")),
    ):
        element = node.first(tag)
        if element is not None:
            for attr in attrs:
                ctx.number(element, attr, what)
            # urdfdom refuses these (and so Pinocchio cannot build the model)
            if tag == "dynamics" and not ({"damping", "friction"} & element.attrib.keys()):
                raise ctx.error(
                    element.line,
                    what,
                    '<dynamics> has neither damping nor friction; give damping="..." '
                    '[N m s/rad or N s/m] and/or friction="..." [N m or N], or remove it',
                )
            friction = ctx.number(element, "friction", what) if tag == "dynamics" else None
            if friction is not None and friction < 0.0 and jtype in _ONE_DOF:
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

    mimic = None
    mimic_node = node.first("mimic")
    if mimic_node is not None:
        leader = mimic_node.attrib.get("joint")
        if leader is None or not leader.strip():
            raise ctx.error(
                mimic_node.line, what, '<mimic> has no joint attribute; expected joint="..."'
            )
        multiplier = ctx.number(mimic_node, "multiplier", what, 1.0)
        offset = ctx.number(mimic_node, "offset", what, 0.0)
        assert multiplier is not None and offset is not None
        # A fixed joint has no coordinate to couple: its <mimic> is ignored, as
        # urdfdom and Pinocchio do (talos_reduced.urdf keeps such leftovers).
        if jtype != "fixed":
            mimic = UrdfMimic(joint=leader, multiplier=multiplier, offset=offset)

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


def _unknown(kind: str, name: str, choices: Sequence[str]) -> str:
    """``does not exist; did you mean "x"? Links: [...]``."""
    close = suggest(name, choices)
    msg = "does not exist"
    msg += f"; did you mean {_quoted_choices(close)}?" if close else "."
    return msg + f" {kind.capitalize()}s: {_listing(choices)}"


def _check_tree(ctx: _Ctx, links: Sequence[UrdfLink], joints: Sequence[UrdfJoint]) -> str:
    """Check that links and joints form one tree; return the root link."""
    names = [lk.name for lk in links]
    known = set(names)
    parent_joint: dict[str, UrdfJoint] = {}
    for j in joints:
        what = f'joint "{j.name}"'
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in known:
                raise ctx.error(
                    j.line, what, f'{role} link "{link}" ' + _unknown("link", link, names)
                )
        if j.parent == j.child:
            raise ctx.error(
                j.line, what, f'parent and child are the same link "{j.child}" (a cycle)'
            )
        other = parent_joint.get(j.child)
        if other is not None:
            raise ctx.error(
                j.line,
                what,
                f'link "{j.child}" is already the child of joint "{other.name}" (line '
                f"{other.line}); a link can be the child of only one joint (URDF is a tree; "
                "close loops outside the URDF)",
            )
        parent_joint[j.child] = j

    # Cycles: follow parents from every link; each link is walked once.
    state: dict[str, int] = {}  # 1: on the current walk, 2: known to reach a root
    for start in names:
        walk: list[str] = []
        link = start
        while state.get(link) is None and link in parent_joint:
            state[link] = 1
            walk.append(link)
            link = parent_joint[link].parent
        if state.get(link) == 1:  # came back onto the current walk
            loop = walk[walk.index(link) :]
            loop_joints = [parent_joint[lk] for lk in loop]
            first = min(loop_joints, key=lambda j: j.line)
            chain = " <- ".join([f'"{lk}"' for lk in loop] + [f'"{loop[0]}"'])
            raise ctx.error(
                first.line,
                f'joint "{first.name}"',
                "the joints "
                + ", ".join(f'"{j.name}"' for j in sorted(loop_joints, key=lambda j: j.line))
                + f" form a cycle (child <- parent: {chain}); a URDF must be a tree",
            )
        for lk in walk:
            state[lk] = 2

    roots = [lk for lk in links if lk.name not in parent_joint]
    if len(roots) > 1:
        listed = ", ".join(f'"{lk.name}" (line {lk.line})' for lk in roots[:MAX_LISTED_CHOICES])
        if len(roots) > MAX_LISTED_CHOICES:
            listed += f", ... ({len(roots) - MAX_LISTED_CHOICES} more)"
        raise ctx.error(
            roots[1].line,
            None,
            f"{len(roots)} root links (links that are the child of no joint): {listed}; "
            "a URDF has exactly one root; connect the others with joints",
        )
    _check_depth(ctx, roots[0].name, names, parent_joint)
    return roots[0].name


def _check_depth(
    ctx: _Ctx, root: str, names: Sequence[str], parent_joint: dict[str, UrdfJoint]
) -> None:
    """Refuse trees deeper than :data:`MAX_TREE_DEPTH` (they crash Pinocchio's parser)."""
    depth: dict[str, int] = {root: 0}
    for start in names:
        walk: list[str] = []
        link = start
        while link not in depth:
            walk.append(link)
            link = parent_joint[link].parent
        d = depth[link]
        for lk in reversed(walk):
            d += 1
            depth[lk] = d
    deepest = max(names, key=depth.__getitem__)
    if depth[deepest] <= MAX_TREE_DEPTH:
        return
    link = deepest
    while depth[link] > MAX_TREE_DEPTH + 1:
        link = parent_joint[link].parent
    j = parent_joint[link]
    raise ctx.error(
        j.line,
        f'joint "{j.name}"',
        f'the tree is {depth[deepest]} joints deep (root "{root}" to link "{deepest}"); '
        f"kinechain accepts at most {MAX_TREE_DEPTH} joints from the root to any link "
        "(deeper trees overflow the stack of Pinocchio's recursive URDF parser)",
    )


def _fmt(x: float) -> str:
    return f"{x:.12g}"


def _mimic_path(path: Sequence[UrdfJoint]) -> str:
    """``j3 mimics j2 which mimics j1``."""
    return f"{path[0].name} mimics " + " which mimics ".join(p.name for p in path[1:])


def _check_mimics(ctx: _Ctx, joints: Sequence[UrdfJoint]) -> None:
    """Leaders exist and are 1-DoF, followers are 1-DoF, no chains and no cycles."""
    by_name = {j.name: j for j in joints}
    names = [j.name for j in joints]
    for j in joints:
        if j.mimic is None:
            continue
        what = f'joint "{j.name}"'
        if j.type not in _ONE_DOF:
            raise ctx.error(
                j.line,
                what,
                f"a {j.type} joint cannot mimic another joint; only revolute, continuous and "
                "prismatic joints can",
            )
        leader = by_name.get(j.mimic.joint)
        if leader is None:
            raise ctx.error(
                j.line,
                what,
                f'mimics joint "{j.mimic.joint}", which ' + _unknown("joint", j.mimic.joint, names),
            )
        if leader is j:
            raise ctx.error(j.line, what, "mimics itself (a mimic cycle)")
        if leader.type not in _ONE_DOF:
            raise ctx.error(
                j.line,
                what,
                f'mimics joint "{leader.name}", which is {leader.type} (line {leader.line}); '
                "a mimic leader must be revolute, continuous or prismatic",
            )
    for j in joints:
        if j.mimic is None or by_name[j.mimic.joint].mimic is None:
            continue
        what = f'joint "{j.name}"'
        path = [j]
        seen = {j.name}
        while path[-1].mimic is not None:
            nxt = by_name[path[-1].mimic.joint]
            if nxt.name in seen:
                loop = path[[p.name for p in path].index(nxt.name) :]
                raise ctx.error(j.line, what, f"mimic cycle: {_mimic_path(loop + [nxt])}")
            path.append(nxt)
            seen.add(nxt.name)
        multiplier, offset = 1.0, 0.0
        for p in path[:-1]:
            assert p.mimic is not None
            offset += multiplier * p.mimic.offset
            multiplier *= p.mimic.multiplier
        raise ctx.error(
            j.line,
            what,
            f"mimic chains are not supported: {_mimic_path(path)}; "
            f"make {j.name} mimic {path[-1].name} with multiplier {_fmt(multiplier)} "
            f"and offset {_fmt(offset)}",
        )


def _robot(ctx: _Ctx, root: _Node, text: str) -> UrdfRobot:
    ctx.xacro = _find_xacro(root)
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

    links: list[UrdfLink] = []
    joints: list[UrdfJoint] = []
    link_lines: dict[str, int] = {}
    joint_lines: dict[str, int] = {}
    for node in root.children:
        if node.tag == "link":
            link = _link(ctx, node)
            if link.name in link_lines:
                raise ctx.error(
                    link.line,
                    f'link "{link.name}"',
                    f"duplicate link name (first defined on line {link_lines[link.name]})",
                )
            link_lines[link.name] = link.line
            links.append(link)
        elif node.tag == "joint":
            joint = _joint(ctx, node)
            if joint.name in joint_lines:
                raise ctx.error(
                    joint.line,
                    f'joint "{joint.name}"',
                    f"duplicate joint name (first defined on line {joint_lines[joint.name]})",
                )
            joint_lines[joint.name] = joint.line
            joints.append(joint)
    if not links:
        raise ctx.error(
            root.line, None, f'robot "{name}" has no <link>; a URDF needs at least one link'
        )
    root_link = _check_tree(ctx, links, joints)
    dof = sum(_DOF[j.type] for j in joints)
    if dof > MAX_DOF:
        raise ctx.error(
            root.line,
            None,
            f'robot "{name}" has {dof} degrees of freedom; kinechain accepts at most {MAX_DOF} '
            f"(Pinocchio's data for n degrees of freedom takes about 64 n^3 bytes: "
            f"{64 * dof**3 / 1e9:.3g} GB here)",
        )
    _check_mimics(ctx, joints)
    if ctx.xacro is not None:
        line, found = ctx.xacro
        ctx.warnings.insert(
            0,
            f"{ctx.src}:{line}: the file looks like unexpanded xacro ({found}); " + _XACRO_HINT,
        )
    return UrdfRobot(
        name=name,
        source=ctx.src,
        links=tuple(links),
        joints=tuple(joints),
        root=root_link,
        text=text,
        warnings=tuple(ctx.warnings),
    )


def _find_xacro(node: _Node) -> tuple[int, str] | None:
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


# --------------------------------------------------------------------------- #
# Public functions                                                             #
# --------------------------------------------------------------------------- #


def read_urdf(source: str | os.PathLike[str], *, max_bytes: int = MAX_URDF_BYTES) -> UrdfRobot:
    """Read and validate a URDF; every problem is a :class:`URDFError`.

    ``source`` is a path to a URDF file, or the XML text itself (a ``str`` that
    starts with ``<`` after leading whitespace). A ``str`` that is neither XML
    nor an existing file is an error that suggests near file names.
    ``max_bytes`` [bytes] bounds the size read; a larger file is refused
    before it is read.

    Only regular files are read: a directory, FIFO, device or socket is refused
    from :func:`os.stat`, before it is opened (a FIFO would block). A
    ``<!DOCTYPE>`` carrying a DTD (``<!ENTITY>``, ``<!ATTLIST>``, ``<!ELEMENT>``, an
    internal subset ``[...]`` or an external DTD) is refused: URDF needs none, and
    Pinocchio's parser would ignore what it declares. A bare ``<!DOCTYPE robot>``
    is accepted.

    Checked: well-formed XML; ``<robot name>``; at least one link; unique, named
    links and joints; URDF joint types; ``parent``/``child`` links that exist;
    a single tree (no link with two parent joints, no cycle, one root); finite
    numbers of the right count in origins, axes, limits and dynamics; a
    non-zero axis (normalised to unit length); ``<limit>`` (with ``effort`` and
    ``velocity``) on revolute and
    prismatic joints; mimics whose leader exists, whose follower and leader
    are revolute/continuous/prismatic, and that neither chain nor cycle (a
    mimic on a fixed joint is ignored); numbers spelt as urdfdom reads them
    (ASCII digits, vectors separated by plain spaces, no whitespace after a
    number); an ``<axis>`` with ``xyz`` whose squared length neither vanishes
    nor overflows; non-negative ``effort``, ``velocity`` and ``friction`` of
    1-DoF joints (Pinocchio refuses negative ones); a ``<dynamics>`` with
    damping or friction and a ``<safety_controller>`` with ``k_velocity`` (as
    urdfdom requires); a ``version`` of 1.0 to 1.2; from 1.1 on, no
    ``quat_xyzw`` orientation (urdfdom would use it, kinechain reads ``rpy``
    only); from 1.2 on, urdfdom's checks of every ``<limit>`` (lower <= upper,
    no negative effort, velocity, acceleration, deceleration or jerk; lower and
    upper given on revolute and prismatic joints). Limits that keep Pinocchio's
    parser and data (C++) within the process's stack and memory: at most
    :data:`MAX_TREE_DEPTH` joints between the root and any link, at most
    :data:`MAX_DOF` degrees of freedom, XML nested at most
    :data:`MAX_XML_DEPTH` elements deep. Mesh files are not checked here; see
    :func:`resolve_mesh`.

    Read leniently, each with a one-line ``file:line`` entry in
    :attr:`UrdfRobot.warnings`, because none of it moves a frame: a malformed
    ``<inertial>`` (ignored), ``<visual>`` or ``<collision>`` (dropped; see
    :attr:`UrdfLink.dropped_visuals`), e.g. ``<mesh scale="1 1 1 1">``; a revolute or
    prismatic ``<limit>`` with ``lower > upper`` or with neither bound (no position
    limit: ``lower = upper = None``); whitespace before ``<?xml``; and the signs of
    unexpanded xacro.
    """
    if not isinstance(max_bytes, int) or isinstance(max_bytes, bool) or max_bytes <= 0:
        raise ValueError(f"max_bytes must be a positive int [bytes], not {max_bytes!r}")
    src, data = _load(source, max_bytes)
    if isinstance(data, bytes) and data.startswith((b"\xff\xfe", b"\xfe\xff")):
        data = _decode(data, src)  # UTF-16: parse the text (raw attribute scans need ASCII)
    ctx = _Ctx(src)
    parsed, line = _space_after_declaration(data)
    if line:
        ctx.warn(
            line,
            None,
            "whitespace before the <?xml ...?> declaration (not well-formed XML, which "
            "TinyXML2, and so Pinocchio, accepts); read as if the declaration came first",
        )
    root = _parse_xml(parsed, src)
    text = _decode(data, src)
    return _robot(ctx, root, text)


def _space_after_declaration(data: bytes | str) -> tuple[bytes | str, int]:
    """Move whitespace before a leading ``<?xml ...?>`` to just after it.

    Expat refuses a declaration that is not at the very start; moving the whitespace
    behind it keeps every later line and byte offset where it was. Returns the data and
    the declaration's line (0 when nothing was moved).
    """
    if not data[:1].isspace():
        return data, 0
    # latin-1 maps bytes one to one onto characters and back: one code path for both
    text = data.decode("latin-1") if isinstance(data, bytes) else data
    stripped = text.lstrip(" \t\r\n")
    end = stripped.find("?>") + 2
    if not stripped.startswith("<?xml") or end < 2:
        return data, 0  # no declaration, or an unterminated one that expat reports
    prefix = text[: len(text) - len(stripped)]
    moved = stripped[:end] + prefix + stripped[end:]
    return (moved.encode("latin-1") if isinstance(data, bytes) else moved), prefix.count("\n") + 1


def resolve_mesh(
    filename: str,
    *,
    urdf_dir: str | os.PathLike[str] | None,
    package_dirs: Sequence[str | os.PathLike[str]],
    link: str | None = None,
) -> pathlib.Path:
    """The file a URDF mesh reference names, as an absolute path.

    * ``package://pkg/rest``: for each directory ``d`` of ``package_dirs`` in
      order, ``d/pkg/rest`` and then ``d/rest``; the first that is a file wins.
    * ``file:///abs/path`` is absolute; ``file://rel/path`` and plain relative
      paths are relative to ``urdf_dir`` (the current directory when
      ``urdf_dir`` is ``None``); absolute paths are used as they are.

    A mesh that is not found raises :class:`~kinechain.errors.MeshNotFoundError`
    naming the mesh, ``link`` (when given), every path tried, and near file
    names in the directory where the mesh was expected.
    """
    if isinstance(package_dirs, (str, os.PathLike)):
        package_dirs = [package_dirs]
    of_link = f' of link "{link}"' if link else ""
    base = pathlib.Path(urdf_dir) if urdf_dir is not None else pathlib.Path.cwd()
    base_note = "" if urdf_dir is not None else " (urdf_dir is None: the current directory)"
    candidates: list[pathlib.Path] = []
    note = ""
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        if not package or not rest.strip("/"):
            raise MeshNotFoundError(
                f'mesh "{filename}"{of_link}: malformed package URI; expected '
                '"package://<package>/<path inside the package>"'
            )
        for d in package_dirs:
            candidates += [pathlib.Path(d) / package / rest, pathlib.Path(d) / rest]
        if package_dirs:
            note = " (package directories: " + ", ".join(str(d) for d in package_dirs) + ")"
        else:
            note = (
                f" (no package directories were given: pass package_dirs=[...] with a directory "
                f'that contains the "{package}" folder)'
            )
    elif filename.startswith("file://"):
        path = pathlib.Path(urllib.parse.unquote(filename[len("file://") :]))
        candidates.append(path if path.is_absolute() else base / path)
        note = base_note if not path.is_absolute() else ""
    elif re.match(r"[A-Za-z][A-Za-z0-9+.-]*://", filename):
        scheme = filename.split("://", 1)[0]
        raise MeshNotFoundError(
            f'mesh "{filename}"{of_link}: the "{scheme}://" scheme is not supported; '
            "use package://, file:// or a path"
        )
    else:
        path = pathlib.Path(filename)
        candidates.append(path if path.is_absolute() else base / path)
        note = base_note if not path.is_absolute() else ""
    for cand in candidates:
        if cand.is_file():
            return cand.absolute()
    msg = f'mesh "{filename}"{of_link} not found; searched: ' + ", ".join(
        str(c) for c in candidates
    )
    msg += note
    for cand in candidates:
        try:
            names = sorted(entry.name for entry in cand.parent.iterdir())
        except OSError:
            continue
        close = suggest(cand.name, names)
        if close:
            msg += "; did you mean " + _quoted_choices(str(cand.parent / c) for c in close) + "?"
            break
    raise MeshNotFoundError(msg)
