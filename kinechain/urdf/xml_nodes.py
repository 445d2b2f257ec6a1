"""XML with line numbers, as the URDF reader needs it (expat, no DTD, bounded depth).

:func:`parse_xml` turns XML bytes or text into a tree of :class:`Node` s, each with its
start-tag line and, where they differ, its attribute values as TinyXML2 (urdfdom's parser,
and so Pinocchio's) reads them. Malformed XML, a DTD and nesting deeper than
:data:`MAX_XML_DEPTH` are one-line :class:`~kinechain.errors.URDFError` s naming the
source and the line. :func:`space_after_declaration` lets whitespace before ``<?xml``
through, as TinyXML2 does.

This module depends on the standard library only.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from xml.parsers import expat

from kinechain.errors import URDFError

__all__ = ["MAX_XML_ATTRIBUTES", "MAX_XML_DEPTH", "Node", "parse_xml", "space_after_declaration"]

#: The deepest XML element nesting accepted [elements, ``<robot>`` is 1]. TinyXML2, which
#: urdfdom uses, refuses documents nested deeper than about 500 elements.
MAX_XML_DEPTH = 256

#: The most attributes one element may carry. URDF elements have at most a handful;
#: Pinocchio's XML reading is quadratic in them (100,000 in one 1 MB file stall it).
MAX_XML_ATTRIBUTES = 64

#: A start tag and its attributes, in the raw bytes (to see attribute values as TinyXML2
#: does: expat turns literal tabs and line breaks inside them into spaces, TinyXML2 not).
_RAW_TAG = re.compile(rb"""<[^\s/>!?]+((?:\s+[^\s=/>]+\s*=\s*(?:"[^"]*"|'[^']*'))*)\s*/?>""")
_RAW_ATTR = re.compile(rb"""([^\s=/>]+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_XML_REF = re.compile(r"&(?:#x([0-9a-fA-F]+)|#([0-9]+)|(lt|gt|amp|quot|apos));")
_XML_NAMED = {"lt": "<", "gt": ">", "amp": "&", "quot": '"', "apos": "'"}

#: The end of every DTD refusal: what to do about it.
_NO_DTD = "URDF needs no DTD; remove the DOCTYPE"

#: Expat errors that, with elements still open, mean the text stops inside one.
_TRUNCATED = (
    expat.errors.XML_ERROR_NO_ELEMENTS,
    expat.errors.XML_ERROR_UNCLOSED_TOKEN,
    expat.errors.XML_ERROR_UNCLOSED_CDATA_SECTION,
)


@dataclass
class Node:
    """A bare XML element: tag, attributes, start-tag line, child elements."""

    tag: str
    attrib: dict[str, str]
    line: int
    children: list[Node] = field(default_factory=list)
    #: Attribute values as TinyXML2 reads them, where they differ from ``attrib``
    #: (literal tabs or line breaks inside the value, which expat turns into spaces).
    raw: dict[str, str] = field(default_factory=dict)

    def first(self, tag: str) -> Node | None:
        """The first child element called ``tag``, or ``None``."""
        for child in self.children:
            if child.tag == tag:
                return child
        return None

    def all(self, tag: str) -> list[Node]:
        """Every child element called ``tag``, in document order."""
        return [child for child in self.children if child.tag == tag]


def _utf8(data: bytes | str, src: str) -> bytes:
    """``data`` as UTF-8 bytes; a lone surrogate (expat would raise) is a URDFError."""
    if isinstance(data, bytes):
        return data
    try:
        return data.encode("utf-8")
    except UnicodeEncodeError as exc:
        line = data.count("\n", 0, exc.start) + 1
        column = exc.start - data.rfind("\n", 0, exc.start)
        raise URDFError(
            f"{src}:{line}: character U+{ord(data[exc.start]):04X} (column {column}) is a "
            "lone surrogate, not a character; XML text must be valid Unicode"
        ) from None


def parse_xml(data: bytes | str, src: str) -> Node:
    """Parse ``data`` with expat into :class:`Node` s; malformed XML -> :class:`URDFError`.

    ``src`` names the source in messages (``robot.urdf:12: ...``).
    """
    parser = expat.ParserCreate()
    stack: list[Node] = []
    roots: list[Node] = []
    raw = _utf8(data, src)

    def start(tag: str, attrib: dict[str, str]) -> None:
        if len(attrib) > MAX_XML_ATTRIBUTES:
            raise URDFError(
                f"{src}:{parser.CurrentLineNumber}: <{tag}> has {len(attrib)} attributes; "
                f"kinechain accepts at most {MAX_XML_ATTRIBUTES} per element (a URDF element "
                "has a handful)"
            )
        node = Node(tag, attrib, parser.CurrentLineNumber)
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
        raise _expat_error(exc, data, src, stack, roots) from None
    return roots[0]


def _expat_error(
    exc: expat.ExpatError, data: bytes | str, src: str, stack: list[Node], roots: list[Node]
) -> URDFError:
    """The one-line message for an expat failure: empty, truncated, not XML, malformed."""
    reason = expat.errors.messages.get(exc.code, str(exc))
    where = f"{src}:{exc.lineno}"
    if not data.strip():
        return URDFError(f"{src}: the file is empty; expected a URDF (<robot ...>)")
    if stack and reason in _TRUNCATED:
        top = stack[-1]
        return URDFError(
            f"{where}: the XML ends inside <{top.tag}> opened on line {top.line} "
            f"({reason}); is the file truncated?"
        )
    if not roots and reason == expat.errors.XML_ERROR_NO_ELEMENTS:
        return URDFError(f"{where}: no XML element found; expected a URDF (<robot ...>)")
    if not roots and reason == expat.errors.XML_ERROR_SYNTAX and exc.lineno == 1:
        return URDFError(
            f"{where}: not XML ({reason} at column {exc.offset + 1}); expected a URDF (<robot ...>)"
        )
    return URDFError(f"{where}: not well-formed XML: {reason} (column {exc.offset + 1})")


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


def space_after_declaration(data: bytes | str) -> tuple[bytes | str, int]:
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
