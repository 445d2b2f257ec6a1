"""Reading URDF attributes: numbers as urdfdom reads them, names, origins, and the
``file:line: element: message`` messages every URDF error and warning has.

:class:`ReadContext` carries the source name, the URDF version and the warnings of one
read; its :meth:`~ReadContext.floats` reads ``n`` finite numbers exactly as urdfdom's
``strToDouble`` would accept them (ASCII decimal numbers, vectors separated by plain
spaces), so kinechain refuses what Pinocchio's parser would misread.

This module depends on the standard library only.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence

from kinechain.errors import MAX_LISTED_CHOICES, URDFError, suggest
from kinechain.urdf.xml_nodes import Node

__all__ = [
    "STRING_SOURCE",
    "XACRO_HINT",
    "ReadContext",
    "listing",
    "quoted_choices",
    "unknown",
    "element_name",
    "origin",
]

#: What a message shows for a source given as XML text.
STRING_SOURCE = "<string>"

#: What to do with a file that still holds xacro (``${...}``, ``$(...)``, ``<xacro:...>``).
XACRO_HINT = 'expand it first: kc.load("robot.urdf.xacro", xacro_args={...}), or run xacro on it'

#: A decimal number as urdfdom's ``strToDouble`` accepts it (no ``nan``, ``inf``, ``1_0``).
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z", re.ASCII)

#: The longest beginning of a word that reads as a number (where a misspelt one goes wrong).
_NUMBER_HEAD = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)

#: What C's ``isspace`` (and so urdfdom's number parsing) counts as whitespace.
_C_SPACE = " \t\n\v\f\r"

Xyz = tuple[float, float, float]


def listing(names: Sequence[str]) -> str:
    """``[a, b, ... (3 more)]``: at most ``MAX_LISTED_CHOICES`` names."""
    listed = list(names[:MAX_LISTED_CHOICES])
    more = f", ... ({len(names) - len(listed)} more)" if len(names) > len(listed) else ""
    return "[" + ", ".join(listed) + more + "]"


def quoted_choices(names: Iterable[str]) -> str:
    """``"a" or "b"``."""
    return " or ".join(f'"{n}"' for n in names)


def unknown(kind: str, name: str, choices: Sequence[str]) -> str:
    """``does not exist; did you mean "x"? Links: [...]``."""
    close = suggest(name, choices)
    msg = "does not exist"
    msg += f"; did you mean {quoted_choices(close)}?" if close else "."
    return msg + f" {kind.capitalize()}s: {listing(choices)}"


def _bad_character(part: str, start: int) -> str:
    """Why ``part`` (at index ``start`` of its attribute value) is not a number: the first
    character past its longest number-shaped beginning, and its column in the value
    (1-based), so ``-1.57.`` and ``0.07,`` point at the ``.`` and the ``,``."""
    head = _NUMBER_HEAD.match(part)
    at = head.end() if head else 0
    char = part[at] if at < len(part) else part[-1]
    hint = "; separate the numbers with spaces, not commas" if char == "," else ""
    return f'is not a number: "{char}" at column {start + at + 1} of the value is not part of a number{hint}'


def _example(n: int) -> str:
    return " ".join(["0"] * n)


class ReadContext:
    """The state of one read: the source name (for ``file:line: element: message``
    messages), the URDF version, the warnings so far, and where the file looks like
    unexpanded xacro."""

    def __init__(self, src: str, warnings: list[str] | None = None) -> None:
        self.src = src
        self.version: tuple[int, int] = (1, 0)  # <robot version="...">, set by the reader
        #: One-line warnings (``file:line: element: message``), in document order.
        self.warnings: list[str] = [] if warnings is None else warnings
        #: Where the document looks like unexpanded xacro (``(line, what)``), or None.
        self.xacro: tuple[int, str] | None = None

    def message(self, line: int, what: str | None, message: str) -> str:
        """``src:line: what: message``, with the xacro hint when the file looks like xacro."""
        text = f"{self.src}:{line}: " + (f"{what}: " if what else "") + message
        if self.xacro is not None and "xacro" not in message:
            text += f" (the file looks like unexpanded xacro: {self.xacro[1]} on line " + (
                f"{self.xacro[0]}; {XACRO_HINT})"
            )
        return text

    def error(self, line: int, what: str | None, message: str) -> URDFError:
        """A :class:`URDFError` with :meth:`message`'s text."""
        return URDFError(self.message(line, what, message))

    def warn(self, line: int, what: str | None, message: str) -> None:
        """Record a one-line warning."""
        self.warnings.append(self.message(line, what, message))

    def floats(
        self, node: Node, attr: str, n: int, what: str, default: tuple[float, ...] | None = None
    ) -> tuple[float, ...]:
        """``n`` finite numbers from ``node.attrib[attr]``; ``default`` when absent."""
        raw = node.attrib.get(attr)
        if raw is None:
            if default is None:
                raise self.error(
                    node.line,
                    what,
                    f'<{node.tag}> has no {attr} attribute; expected {attr}="{_example(n)}"',
                )
            return default
        values = self._numbers(node, attr, raw, n, what)
        self._check_spacing(node, attr, node.raw.get(attr, raw), n, what)
        return values

    def _numbers(self, node: Node, attr: str, raw: str, n: int, what: str) -> tuple[float, ...]:
        """The ``n`` numbers of ``raw``: the count, xacro, and each number's spelling."""
        shown = f'<{node.tag} {attr}="{raw}">'
        parts = raw.split()
        if len(parts) != n:
            count = "a number" if n == 1 else f"{n} numbers"
            raise self.error(
                node.line,
                what,
                f'{shown}: expected {count}, got {len(parts)} (for example {attr}="{_example(n)}")'
                + ("; separate the numbers with spaces, not commas" if "," in raw else ""),
            )
        if "${" in raw or "$(" in raw:
            raise self.error(node.line, what, f"{shown}: unexpanded xacro expression; {XACRO_HINT}")
        values = []
        for start, part in ((m.start(), m.group()) for m in re.finditer(r"\S+", raw)):
            if not _NUMBER.match(part):
                try:
                    special = not math.isfinite(float(part))  # "nan", "inf", "-Infinity"
                except ValueError:
                    special = False
                reason = "is not a finite number" if special else _bad_character(part, start)
                raise self.error(node.line, what, f'{shown}: "{part}" {reason}')
            value = float(part)
            if not math.isfinite(value):  # overflow, e.g. "1e999"
                raise self.error(node.line, what, f'{shown}: "{part}" is not a finite number')
            values.append(value)
        return tuple(values)

    def _check_spacing(self, node: Node, attr: str, seen: str, n: int, what: str) -> None:
        """urdfdom splits vectors at spaces only and refuses whitespace after a number."""
        pieces = [seen] if n == 1 else [p for p in seen.split(" ") if p]
        if len(pieces) == n and all(_NUMBER.match(p.lstrip(_C_SPACE)) for p in pieces):
            return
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

    def number(
        self, node: Node, attr: str, what: str, default: float | None = None
    ) -> float | None:
        """One finite number from ``node.attrib[attr]``; ``default`` when absent."""
        if attr not in node.attrib:
            return default
        return self.floats(node, attr, 1, what)[0]

    def required_number(self, node: Node, attr: str, what: str) -> float:
        """One finite number from ``node.attrib[attr]``; absent is an error."""
        return self.floats(node, attr, 1, what)[0]


#: Control characters (C0, DEL, C1): a name holding one would reach terminals and labels as
#: a line break or an escape sequence (``&#10;``, ``&#x9b;``: XML normalises literal ones).
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")


def refuse_control_characters(ctx: ReadContext, node: Node, name: str) -> None:
    """Refuse a ``name`` attribute holding a control character, naming it and its position."""
    m = _CONTROL.search(name)
    if m is not None:
        raise ctx.error(
            node.line,
            None,
            f"<{node.tag} name={ascii(name)}>: the name holds the control character "
            f"U+{ord(m.group()):04X} at position {m.start()}; names are frame labels printed "
            "on terminals and in files: write it without control characters",
        )


def element_name(ctx: ReadContext, node: Node) -> str:
    """The non-empty ``name`` attribute of a ``<link>``/``<joint>``, without control
    characters."""
    name = node.attrib.get("name")
    if name is None or not name.strip():
        state = "has no name attribute" if name is None else "has an empty name"
        raise ctx.error(
            node.line, None, f'<{node.tag}> {state}; every {node.tag} needs a unique name="..."'
        )
    refuse_control_characters(ctx, node, name)
    return name


def origin(ctx: ReadContext, node: Node, what: str) -> tuple[Xyz, Xyz]:
    """``(xyz [m], rpy [rad])`` of ``node``'s ``<origin>`` (zeros when absent)."""
    element = node.first("origin")
    if element is None:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if "quat_xyzw" in element.attrib and ctx.version >= (1, 1):
        # urdfdom uses quat_xyzw from URDF 1.1 on (and ignores it in 1.0): a rotation
        # kinechain's reader and oracle would not see.
        raise ctx.error(
            element.line,
            what,
            f'<origin quat_xyzw="{element.attrib["quat_xyzw"]}">: kinechain reads orientations '
            'as rpy only; write the rotation as rpy="roll pitch yaw" [rad]',
        )
    xyz = ctx.floats(element, "xyz", 3, what, (0.0, 0.0, 0.0))
    rpy = ctx.floats(element, "rpy", 3, what, (0.0, 0.0, 0.0))
    return xyz, rpy  # type: ignore[return-value]
