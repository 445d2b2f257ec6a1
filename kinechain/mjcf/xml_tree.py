"""An MJCF document as a tree of elements, each with its file and line, includes spliced in.

:func:`read_document` reads a ``<mujoco>`` file (or its XML text) with the URDF layer's
strict XML reading (:func:`kinechain.urdf.xml_nodes.parse_xml`: line numbers, no DTD,
bounded depth), then replaces every ``<include file="...">`` by the children of the included
file's root element (``<mujoco>``, or any other tag such as ``<mujocoinclude>``),
recursively, as MuJoCo does. An include's path is relative to the
*main* model file's folder (MuJoCo's rule, for nested includes too) and must stay inside
that folder's tree, or one of the directories the caller allows (``roots``: ``kc.load``'s
``package_dirs``), after symlinks are followed; at most :data:`MAX_INCLUDE_DEPTH` includes
deep and :data:`MAX_MJCF_FILES` files in all. Nothing is fetched from a network.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from kinechain.constants import MAX_URDF_BYTES
from kinechain.errors import MJCFError, URDFError
from kinechain.urdf.attributes import STRING_SOURCE
from kinechain.urdf.sources import load_source
from kinechain.urdf.xml_nodes import Node, parse_xml

__all__ = [
    "MAX_INCLUDE_DEPTH",
    "MAX_MJCF_FILES",
    "Document",
    "Element",
    "looks_like_mjcf",
    "read_document",
]

#: The deepest chain of ``<include>`` s followed [files].
MAX_INCLUDE_DEPTH = 16
#: The most files one model may read, the main file and its includes [files].
MAX_MJCF_FILES = 256


@dataclass
class Element:
    """One MJCF element: tag, attributes, the file and line of its start tag, children."""

    tag: str
    attrib: dict[str, str]
    file: str
    line: int
    children: list[Element] = field(default_factory=list)

    def where(self) -> str:
        """``FILE:LINE: <tag name="...">``, the start of every message about it."""
        name = self.attrib.get("name")
        shown = f'<{self.tag} name="{name}">' if name is not None else f"<{self.tag}>"
        return f"{self.file}:{self.line}: {shown}"

    def all(self, tag: str) -> list[Element]:
        """Every child element called ``tag``, in document order."""
        return [c for c in self.children if c.tag == tag]


@dataclass(frozen=True)
class Document:
    """The spliced tree, the main file (a path or ``"<string>"``) and its folder."""

    root: Element
    source: str
    folder: Path | None
    files: tuple[str, ...]


def looks_like_mjcf(data: bytes | str) -> bool:
    """Whether the first element of ``data`` (a file's first bytes, or text) is ``<mujoco>``;
    whitespace, the XML declaration and comments may come before it. One pass, linear in
    the length of ``data``."""
    text = data.decode("utf-8", "replace") if isinstance(data, bytes) else data
    text = text.lstrip("\ufeff")
    i, n = 0, len(text)
    while True:
        while i < n and text[i].isspace():
            i += 1
        if text.startswith("<?", i):
            end, step = text.find("?>", i), 2
        elif text.startswith("<!--", i):
            end, step = text.find("-->", i), 3
        else:
            break
        if end < 0:
            return False
        i = end + step
    return text.startswith("<mujoco", i) and (i + 7 == n or text[i + 7] in " \t\r\n>/")


def _converted(node: Node, src: str) -> Element:
    """The :class:`Element` tree of an expat :class:`Node` tree read from ``src``."""
    out = Element(node.tag, dict(node.attrib), src, node.line)
    out.children = [_converted(c, src) for c in node.children]
    return out


def _parse(source: str | os.PathLike[str]) -> tuple[str, Element]:
    """``(path or "<string>", root element)`` of one file or text; any failure an MJCFError."""
    try:
        path, data = load_source(source, MAX_URDF_BYTES)
        root = parse_xml(data, path)
    except MJCFError:
        raise
    except URDFError as exc:
        text = str(exc).replace("URDF needs no DTD", "MJCF needs no DTD")
        text = text.replace("expected a URDF (<robot ...>)", "expected MJCF (<mujoco>)")
        raise MJCFError(text) from None
    return path, _converted(root, path)


def read_document(source: str | os.PathLike[str], roots: tuple[Path, ...] = ()) -> Document:
    """The MJCF document at ``source`` (a path, or XML text starting with ``<``), includes
    spliced in; :class:`MJCFError` for malformed XML, a root other than ``<mujoco>``, or an
    include that is missing, outside the model's folder and ``roots``, or too deep."""
    path, root = _parse(source)
    if root.tag != "mujoco":
        raise MJCFError(f"{root.where()}: the root element of an MJCF file is <mujoco>")
    folder = None if path == STRING_SOURCE else Path(path).resolve().parent
    files = [path]
    allowed = (folder, *(Path(r).resolve() for r in roots)) if folder is not None else ()
    _splice(root, folder, allowed, files, 0)
    return Document(root, path, folder, tuple(files))


def _splice(
    element: Element, folder: Path | None, allowed: tuple[Path, ...], files: list[str], depth: int
) -> None:
    """Replace each ``<include>`` below ``element`` by its file's top-level children."""
    children: list[Element] = []
    for child in element.children:
        if child.tag != "include":
            _splice(child, folder, allowed, files, depth)
            children.append(child)
            continue
        included = _included(child, folder, allowed, files, depth)
        _splice(included, folder, allowed, files, depth + 1)
        children.extend(included.children)
    element.children = children


def _included(
    include: Element, folder: Path | None, allowed: tuple[Path, ...], files: list[str], depth: int
) -> Element:
    """The ``<mujoco>`` root of the file an ``<include>`` names, checked and parsed."""
    name = include.attrib.get("file")
    if not name:
        raise MJCFError(f'{include.where()}: an include needs file="..."')
    if folder is None:
        raise MJCFError(
            f'{include.where()}: <include file="{name}"> in MJCF text: includes are read '
            "relative to the model file's folder; load the file by its path"
        )
    if depth + 1 > MAX_INCLUDE_DEPTH:
        raise MJCFError(
            f"{include.where()}: includes nested deeper than {MAX_INCLUDE_DEPTH} files (an "
            "include cycle?)"
        )
    if len(files) >= MAX_MJCF_FILES:
        raise MJCFError(f"{include.where()}: the model reads more than {MAX_MJCF_FILES} files")
    target = (folder / name).resolve()
    if not any(target.is_relative_to(root) for root in allowed):
        raise MJCFError(
            f'{include.where()}: <include file="{name}"> resolves to {target}, outside the '
            f"model's folder {folder}; kinechain reads includes only inside it, or inside "
            "the directories given as package_dirs=[...]"
        )
    if not target.is_file():
        raise MJCFError(
            f'{include.where()}: <include file="{name}">: no such file {target} (includes are '
            "relative to the main model file's folder)"
        )
    path, root = _parse(target)
    files.append(path)
    return root  # whatever its tag (<mujoco>, <mujocoinclude>): MuJoCo keeps its children
