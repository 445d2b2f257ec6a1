"""SRDF named states: the ``<group_state>`` configurations robot packages ship.

An SRDF (MoveIt's Semantic Robot Description Format) names configurations of a
robot, ``half_sitting`` for Talos, ``standing`` for the quadrupeds, ``default``
for arms::

    <group_state name="half_sitting" group="all">
        <joint name="root_joint" value="0. 0. 1.01927 0. 0. 0. 1." />
        <joint name="arm_left_1_joint" value="0.25847" />
    </group_state>

:func:`read_srdf` reads those states (and nothing that only concerns planning:
``<disable_collisions>``, ``<end_effector>``, ``<rotor_params>`` are skipped).
:func:`kinechain.urdf.srdf_states.named_configurations` turns them into joint values
by name for one robot, with one-line warnings for what does not fit it. :func:`find_srdf`
finds the SRDF that ships beside a URDF.

Semantics, as kinechain reads them:

* A state is identified by its ``name`` alone. Several ``<group_state>`` elements
  of one name (one per group, e.g. a ``tuck`` state for each arm) are merged in
  document order into one state; when two of them give the same joint different
  values, the later element wins and :attr:`Srdf.warnings` says so (file:line).
* A joint whose ``value`` holds one number is a scalar joint value [rad] or [m]
  (revolute, continuous and prismatic joints; a continuous joint's value is its
  angle). A joint whose ``value`` holds several numbers is a multi-DOF joint: for
  the floating ``root_joint`` of a free-flying robot, ``x y z qx qy qz qw``
  (Pinocchio's layout: position [m] then a unit quaternion, scalar last). Those
  are kept apart in :attr:`Srdf.base_states`; :func:`~kinechain.urdf.srdf_states.base_pose`
  turns a 7-number
  value into the 4x4 pose ``T_world_root``.
* ``group`` is optional here (the SRDF spec requires it; four example-robot-data
  files omit it).

Only the standard library is used; XML is read with expat (DTD entity
declarations are refused, as for URDFs).
"""

from __future__ import annotations

import math
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.parsers import expat

from kinechain.checks import file_kind
from kinechain.constants import MAX_MAGNITUDE, MAX_URDF_BYTES
from kinechain.errors import URDFError
from kinechain.urdf.srdf_document import FrozenMapping, Srdf

__all__ = ["Srdf", "read_srdf", "find_srdf"]

_STRING_SOURCE = "<string>"
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z")


# --------------------------------------------------------------------------- #
# Reading                                                                      #
# --------------------------------------------------------------------------- #


@dataclass
class _El:
    tag: str
    attrib: dict[str, str]
    line: int
    parent: str | None


def _read_source(path_or_text: str | os.PathLike[str]) -> tuple[str, str]:
    """``(name for messages, text)`` of an SRDF path or SRDF XML text."""
    if isinstance(path_or_text, str) and path_or_text.lstrip(" \t\r\n\ufeff").startswith("<"):
        return _STRING_SOURCE, path_or_text
    if not isinstance(path_or_text, (str, os.PathLike)):
        raise TypeError(
            f"read_srdf expects a path or SRDF XML text (str), not {type(path_or_text).__name__}"
        )
    path = os.fsdecode(os.fspath(path_or_text))
    try:
        _refuse_special(path, os.stat(path).st_mode)
        # opened without blocking and checked again once open: a FIFO (or a file swapped
        # for one after stat) would block a plain open() forever
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as f:
            st = os.fstat(f.fileno())
            _refuse_special(path, st.st_mode)
            if st.st_size > MAX_URDF_BYTES:
                raise URDFError(
                    f"{path}: {st.st_size} bytes is larger than the limit of {MAX_URDF_BYTES} "
                    "bytes for an SRDF (MAX_URDF_BYTES)"
                )
            data = f.read(MAX_URDF_BYTES + 1)
    except FileNotFoundError:
        raise URDFError(
            f'SRDF file "{path}" does not exist; pass srdf= the path of an existing .srdf file'
        ) from None
    except IsADirectoryError:
        raise URDFError(f"{path}: is a directory, not an SRDF file") from None
    except OSError as exc:
        raise URDFError(f"{path}: cannot read the SRDF: {exc.strerror or exc}") from None
    try:
        return path, data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise URDFError(f"{path}: the SRDF is not valid UTF-8 text") from None


def _refuse_special(path: str, mode: int) -> None:
    """A FIFO, socket or device is refused before it is read (a FIFO would block)."""
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):  # a directory: IsADirectoryError below
        return
    raise URDFError(
        f"{path}: is {file_kind(mode)}, not an SRDF file; kinechain reads an SRDF only from a regular "
        "file (or pass the XML text as srdf=...)"
    )


def _elements(text: str, src: str) -> tuple[str, list[_El]]:
    """The root tag and every element (tag, attributes, line, parent tag), with expat."""
    parser = expat.ParserCreate()
    stack: list[str] = []
    out: list[_El] = []

    def start(tag: str, attrib: dict[str, str]) -> None:
        out.append(_El(tag, attrib, parser.CurrentLineNumber, stack[-1] if stack else None))
        stack.append(tag)

    def end(tag: str) -> None:
        stack.pop()

    def entity_decl(name: str, *args: object) -> None:
        raise URDFError(
            f'{src}:{parser.CurrentLineNumber}: the SRDF declares the XML entity "{name}"; '
            "kinechain refuses DTD entities (entity expansion can exhaust memory)"
        )

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.EntityDeclHandler = entity_decl
    try:
        parser.Parse(text.lstrip(" \t\r\n\ufeff"), True)
    except expat.ExpatError as exc:
        reason = expat.errors.messages.get(exc.code, str(exc))
        raise URDFError(
            f"{src}:{exc.lineno}: not well-formed XML: {reason} (column {exc.offset + 1}); "
            "expected an SRDF (<robot name=...>)"
        ) from None
    root = out[0].tag if out else ""
    if root != "robot":
        raise URDFError(
            f"{src}:{out[0].line if out else 1}: the root element is <{root}>, not <robot>; "
            "an SRDF is <robot name=...> with <group_state> elements"
        )
    return root, out


def _parse_value(src: str, el: _El, state: str) -> tuple[float, ...]:
    joint = el.attrib.get("name", "")
    raw = el.attrib.get("value")
    where = f'{src}:{el.line}: state "{state}", joint "{joint}"'
    if raw is None:
        raise URDFError(f'{where}: <joint> has no value; expected value="0.5"')
    parts = raw.split()
    if not parts or not all(_NUMBER.match(p) for p in parts):
        raise URDFError(
            f'{where}: value="{raw}" is not a list of numbers; expected e.g. value="0.5"'
        )
    values = tuple(float(p) for p in parts)
    bad = [v for v in values if not math.isfinite(v) or abs(v) > MAX_MAGNITUDE]
    if bad:
        raise URDFError(
            f'{where}: value="{raw}" holds {bad[0]!r}; values must be finite and at most '
            f"MAX_MAGNITUDE = {MAX_MAGNITUDE:g} in magnitude"
        )
    return values


class _Builder:
    """Accumulates the states of one SRDF while its elements stream by."""

    def __init__(self, src: str) -> None:
        self.src = src
        self.scalar: dict[str, dict[str, float]] = {}
        self.multi: dict[str, dict[str, tuple[float, ...]]] = {}
        self.groups: dict[str, list[str]] = {}
        self.lines: dict[str, int] = {}
        self.joint_lines: dict[str, dict[str, int]] = {}
        self.warnings: list[str] = []

    def state(self, el: _El) -> str:
        name = el.attrib.get("name", "").strip()
        if not name:
            raise URDFError(
                f'{self.src}:{el.line}: <group_state> has no name; expected name="home"'
            )
        self.scalar.setdefault(name, {})
        self.joint_lines.setdefault(name, {})
        self.lines.setdefault(name, el.line)
        group = el.attrib.get("group", "").strip()
        if group and group not in self.groups.setdefault(name, []):
            self.groups[name].append(group)
        self.groups.setdefault(name, [])
        return name

    def joint(self, el: _El, state: str) -> None:
        joint = el.attrib.get("name", "").strip()
        if not joint:
            raise URDFError(
                f'{self.src}:{el.line}: state "{state}": <joint> has no name; '
                'expected <joint name="..." value="..."/>'
            )
        values = _parse_value(self.src, el, state)
        table: dict[str, Any] = (
            self.scalar[state] if len(values) == 1 else self.multi.setdefault(state, {})
        )
        new = values[0] if len(values) == 1 else values
        old_line = self.joint_lines[state].get(joint)
        if old_line is not None:
            old = self.scalar[state].get(joint, self.multi.get(state, {}).get(joint))
            if old != new:
                self.warnings.append(
                    f'{self.src}:{el.line}: state "{state}" sets joint "{joint}" to {_fmt(new)} '
                    f"after line {old_line} set {_fmt(old)}; the later value is used"
                )
            self.scalar[state].pop(joint, None)
            self.multi.get(state, {}).pop(joint, None)
        table[joint] = new
        self.joint_lines[state][joint] = el.line


def _fmt(value: Any) -> str:
    if isinstance(value, tuple):
        return '"' + " ".join(f"{v:g}" for v in value) + '"'
    return f"{value:g}" if isinstance(value, float) else repr(value)


def read_srdf(path_or_text: str | os.PathLike[str]) -> Srdf:
    """Read the named states of an SRDF file (or SRDF XML text).

    Args:
        path_or_text: a path to a ``.srdf`` file, or the XML text itself (a ``str``
            that starts with ``<``).

    Returns:
        The :class:`Srdf`; see the module docstring for how states are merged and
        how multi-number values are kept.

    Raises:
        URDFError: missing or unreadable file, malformed XML, a root other than
            ``<robot>``, a ``<group_state>`` or ``<joint>`` without a name, a value
            that is not a list of finite numbers (``file:line`` named).
    """
    src, text = _read_source(path_or_text)
    _, elements = _elements(text, src)
    b = _Builder(src)
    virtual: dict[str, str] = {}
    passive: list[str] = []
    state: str | None = None
    for el in elements:
        if el.tag == "group_state" and el.parent == "robot":
            state = b.state(el)
        elif el.tag == "joint" and el.parent == "group_state" and state is not None:
            b.joint(el, state)
        elif el.tag == "virtual_joint" and el.parent == "robot":
            virtual[el.attrib.get("name", "")] = el.attrib.get("type", "")
        elif el.tag == "passive_joint" and el.parent == "robot":
            passive.append(el.attrib.get("name", ""))
        if el.parent == "robot" and el.tag != "group_state":
            state = None
    return Srdf(
        robot=elements[0].attrib.get("name", ""),
        source=src,
        group_states=FrozenMapping((k, FrozenMapping(v)) for k, v in b.scalar.items()),
        base_states=FrozenMapping((k, FrozenMapping(v)) for k, v in b.multi.items() if v),
        state_groups=FrozenMapping((k, tuple(v)) for k, v in b.groups.items()),
        lines=FrozenMapping(b.lines),
        joint_lines=FrozenMapping((k, FrozenMapping(v)) for k, v in b.joint_lines.items()),
        virtual_joints=FrozenMapping(virtual),
        passive_joints=tuple(passive),
        warnings=tuple(b.warnings),
    )


# --------------------------------------------------------------------------- #
# Finding                                                                      #
# --------------------------------------------------------------------------- #


def _stem(path: Path) -> str:
    """``robot`` for ``robot.urdf``, ``robot.urdf.xacro``, ``robot.xacro``, ``robot.srdf``."""
    name = path.name
    for suffix in (".xacro", ".urdf", ".srdf", ".xml"):
        name = name.removesuffix(suffix)
    return name


def _pick(urdf_stem: str, srdfs: list[Path]) -> Path | None:
    by_stem = {_stem(p): p for p in srdfs}
    if urdf_stem in by_stem:
        return by_stem[urdf_stem]
    prefixes = [
        s for s in by_stem if urdf_stem.startswith(s) and urdf_stem[len(s) : len(s) + 1] in "_-."
    ]
    if prefixes:
        return by_stem[max(prefixes, key=len)]
    return srdfs[0] if len(srdfs) == 1 else None


def find_srdf(urdf_path: str | os.PathLike[str]) -> Path | None:
    """The SRDF that ships beside a URDF, or ``None``.

    Searched, first match wins: ``<stem>.srdf`` in the URDF's own folder; then the
    ``srdf/`` folder beside the URDF's folder (example-robot-data's layout,
    ``pkg/robots/talos_reduced.urdf`` and ``pkg/srdf/talos.srdf``), where the SRDF
    whose stem equals the URDF's stem wins, then the longest SRDF stem that the
    URDF's stem starts with, followed by ``_``, ``-`` or ``.`` (``ur5_robot.urdf`` ->
    ``ur5.srdf``), then the folder's only SRDF. Several SRDFs none of which matches
    give ``None``. Stems drop ``.urdf``/``.xacro`` (``robot.urdf.xacro`` -> ``robot``).
    """
    path = Path(urdf_path)
    stem = _stem(path)
    beside = path.parent / f"{stem}.srdf"
    if beside.is_file():
        return beside
    folder = path.parent.parent / "srdf"
    if not folder.is_dir():
        return None
    srdfs = sorted(p for p in folder.iterdir() if p.suffix == ".srdf" and p.is_file())
    return _pick(stem, srdfs)
