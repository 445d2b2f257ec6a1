"""Checked mesh bytes into meshcat objects, and the URDF text Pinocchio reads for them.

Pinocchio reads a URDF's placements, scales and colours; every mesh file it would open
is replaced in the text by a one-triangle placeholder (:data:`PLACEHOLDER_STL`, so assimp
never opens a URDF's file), and the visualizer (:func:`visualizer_class`) draws each
placeholder from the checked bytes of its real file
(:class:`~kinechain.urdf.meshes.LoadedMesh`). The ``<visual>``/``<collision>`` elements
the URDF reader dropped as malformed are cut out of that text (:func:`without_elements`):
Pinocchio's parser would otherwise drop every shape of their link.
"""

from __future__ import annotations

import atexit
import functools
import html
import re
import shutil
import tempfile
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from xml.parsers import expat
from xml.sax.saxutils import quoteattr

import numpy as np

from kinechain.errors import MissingDependencyError
from kinechain.snapshots.meshcat_api import meshcat_modules
from kinechain.urdf.meshes import LoadedMesh

__all__ = [
    "PLACEHOLDER_STL",
    "placeholders",
    "urdf_with_placeholders",
    "without_elements",
    "meshcat_mesh",
    "visualizer_class",
]

#: A one-triangle mesh that Pinocchio loads in place of each real mesh file: the
#: page embeds the checked bytes of the real file, so Pinocchio (assimp) never opens it.
PLACEHOLDER_STL = (
    "solid kinechain_placeholder\nfacet normal 0 0 1\nouter loop\n"
    "vertex 0 0 0\nvertex 0.001 0 0\nvertex 0 0.001 0\nendloop\nendfacet\n"
    "endsolid kinechain_placeholder\n"
)

_MESH_FILENAME = re.compile(r"(<mesh\b[^>]*?\bfilename\s*=\s*)(\"[^\"]*\"|'[^']*')", re.S)


@functools.cache
def _placeholder_dir() -> Path:
    """A per-process temporary directory, removed at exit."""
    d = Path(tempfile.mkdtemp(prefix="kinechain-snapshot-"))
    atexit.register(shutil.rmtree, d, True)
    return d


def placeholders(n: int) -> list[Path]:
    """``n`` distinct placeholder mesh files (in a per-process temporary directory)."""
    d = _placeholder_dir()
    if not d.is_dir():  # removed under us (a tmp cleaner): make a new one
        _placeholder_dir.cache_clear()
        d = _placeholder_dir()
    paths = [d / f"{k}.stl" for k in range(n)]
    for p in paths:
        if not p.is_file():
            p.write_text(PLACEHOLDER_STL)
    return paths


def urdf_with_placeholders(text: str, meshes: Mapping[str, Path]) -> str:
    """The URDF text with each mesh reference in ``meshes`` replaced by ``meshes[ref]``
    (references compared after XML's entities and character references are resolved)."""

    def sub(m: re.Match[str]) -> str:
        value = html.unescape(m.group(2)[1:-1])
        path = meshes.get(value)
        return m.group(0) if path is None else m.group(1) + quoteattr(str(path))

    return _MESH_FILENAME.sub(sub, text)


def _element_spans(data: bytes, cut: Mapping[str, frozenset[int]]) -> list[tuple[int, int]]:
    """Byte spans of ``<visual>``/``<collision>`` children of top-level links whose
    start tag is on a line in ``cut[tag]``."""
    parser = expat.ParserCreate()
    stack: list[str] = []
    spans: list[tuple[int, int]] = []
    starts: list[int | None] = []

    def start(tag: str, _attrs: Any) -> None:
        inside_link = len(stack) == 2 and stack[1] == "link"
        hit = inside_link and parser.CurrentLineNumber in cut.get(tag, frozenset())
        starts.append(parser.CurrentByteIndex if hit else None)
        stack.append(tag)

    def end(_tag: str) -> None:
        stack.pop()
        begin = starts.pop()
        if begin is not None:
            spans.append((begin, data.index(b">", parser.CurrentByteIndex) + 1))

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.Parse(data, True)
    return spans


def without_elements(text: str, cut: Mapping[str, frozenset[int]]) -> str:
    """``text`` without the link children ``<visual>``/``<collision>`` that start on the
    lines ``cut["visual"]``/``cut["collision"]`` (1-based). ``text`` unchanged when there
    is nothing to cut or it is not plain XML to expat (Pinocchio then reads it as is)."""
    if not any(cut.values()):
        return text
    data = text.encode("utf-8")
    lead = len(data) - len(data.lstrip())  # the URDF reader accepts whitespace before <?xml
    shift = data[:lead].count(b"\n")  # expat counts lines from the first byte it reads
    lines = {tag: frozenset(n - shift for n in v) for tag, v in cut.items()}
    try:
        spans = _element_spans(data[lead:], lines)
    except (expat.ExpatError, ValueError):
        return text
    out, at = bytearray(), 0
    for a, b in sorted(spans):
        out += data[at : lead + a]
        at = lead + b
    out += data[at:]
    return out.decode("utf-8")


def _decode_text(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def meshcat_mesh(mesh: LoadedMesh) -> Any:
    """meshcat's object for a checked mesh: its bytes, never a path to read again."""
    mc = meshcat_modules()
    if mesh.fmt == "stl":
        _, extcode = mc.mg.threejs_type(np.uint8)
        return mc.mg.MeshGeometry(mc.umsgpack.Ext(extcode, mesh.data), "stl")
    if mesh.fmt == "obj":
        return mc.mg.MeshGeometry(_decode_text(mesh.data), "obj")
    from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry

    obj = DaeMeshGeometry.__new__(DaeMeshGeometry)  # its __init__ would read files itself
    mc.mg.ReferenceSceneElement.__init__(obj)
    obj.path = None
    obj.material = None
    obj.intrinsic_transform = mc.tf.identity_matrix()
    obj.dae_raw = _decode_text(mesh.data)
    obj.img_resources = dict(mesh.resources)
    return obj


@functools.cache
def visualizer_class() -> type:
    """Pinocchio's MeshcatVisualizer, drawing only the meshes kinechain checked
    (``checked``: placeholder path -> :class:`~kinechain.urdf.meshes.LoadedMesh`)."""
    try:
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as exc:  # pragma: no cover - meshcat is a dependency
        raise MissingDependencyError(f"pinocchio.visualize.MeshcatVisualizer: {exc}") from None

    class CheckedMeshVisualizer(MeshcatVisualizer):  # type: ignore[misc, valid-type]
        checked: dict[str, LoadedMesh] = {}

        def loadMeshFromFile(self, geometry_object: Any) -> Any:  # noqa: N802 (Pinocchio's)
            mesh = self.checked.get(geometry_object.meshPath)
            if mesh is None:  # pragma: no cover - every mesh is a checked placeholder
                warnings.warn(
                    f"mesh {geometry_object.name} was not checked", UserWarning, stacklevel=2
                )
                return None
            return meshcat_mesh(mesh)

    return CheckedMeshVisualizer
