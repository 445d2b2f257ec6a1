"""MJCF default classes: the attributes an element takes from its class.

The top-level ``<default>`` is the class ``"main"``; a ``<default class="C">`` inside
another inherits every attribute of its parent and overrides some. An element's class is
its own ``class``, else the ``childclass`` of the nearest enclosing ``<body>`` or
``<frame>`` that has one, else ``"main"``. The element's own attributes override its
class's; an element that gives any orientation (``quat``, ``euler``, ...) or ``fromto``
drops the class's orientation, so that the two never combine.
"""

from __future__ import annotations

from kinechain.errors import MJCFError, suggest
from kinechain.mjcf.frames import ORIENTATIONS
from kinechain.mjcf.xml_tree import Element

__all__ = ["MAIN", "Defaults"]

#: The name of the top-level default class.
MAIN = "main"
#: The placement attributes an element's own placement replaces as a whole.
_PLACEMENT = (*ORIENTATIONS, "fromto")


class Defaults:
    """Every default class of a document: class -> element tag -> attributes."""

    def __init__(self, root: Element) -> None:
        self.classes: dict[str, dict[str, dict[str, str]]] = {MAIN: {}}
        self.lines: dict[str, str] = {}
        for element in root.all("default"):
            name = element.attrib.get("class", MAIN)
            self._read(element, name, {} if name == MAIN else self.classes[MAIN])

    def _read(self, element: Element, name: str, inherited: dict[str, dict[str, str]]) -> None:
        """Read class ``name`` (``element``) and, recursively, the classes inside it."""
        if name in self.lines and name != MAIN:
            raise MJCFError(
                f'{element.where()}: default class "{name}" is defined twice (first at '
                f"{self.lines[name]})"
            )
        self.lines[name] = f"{element.file}:{element.line}"
        own = self.classes.setdefault(name, {})
        for tag, attrs in inherited.items():
            own.setdefault(tag, dict(attrs))
        for child in element.children:
            if child.tag == "default":
                if "class" not in child.attrib:
                    raise MJCFError(f'{child.where()}: a nested <default> needs class="..."')
                self._read(child, child.attrib["class"], own)
            else:
                merged = own.setdefault(child.tag, {})
                if any(a in child.attrib for a in _PLACEMENT):
                    for a in _PLACEMENT:
                        merged.pop(a, None)
                merged.update(child.attrib)

    def attributes(self, element: Element, childclass: str | None) -> dict[str, str]:
        """The element's attributes with those of its class (``childclass``: the
        enclosing body's or frame's, or ``None``)."""
        name = element.attrib.get("class", childclass or MAIN)
        if name not in self.classes:
            close = suggest(name, self.classes)
            hint = f'; did you mean "{close[0]}"?' if close else ""
            raise MJCFError(f'{element.where()}: default class "{name}" does not exist{hint}')
        attrs = dict(self.classes[name].get(element.tag, {}))
        if any(a in element.attrib for a in _PLACEMENT):
            for a in _PLACEMENT:
                attrs.pop(a, None)
        attrs.update(element.attrib)
        return attrs
