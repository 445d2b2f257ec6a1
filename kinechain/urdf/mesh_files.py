"""Reading a located mesh and what it pulls in: COLLADA ``<init_from>`` textures, OBJ
``mtllib`` material libraries and their ``map_*`` images, each read only from under the
roots of the mesh that names it (plus ``mesh_roots``) and checked to be what it claims.

:func:`load` returns a :class:`LoadedMesh`, or a :class:`~kinechain.urdf.mesh_refusals.Refusal`
for a mesh that is unreadable or not what its suffix claims; refused textures become
:data:`~kinechain.urdf.mesh_formats.BLANK_PNG_URI`. :func:`unchanged` tells whether files
read before are still the same (device, inode, mtime, size).
"""

from __future__ import annotations

import base64
import os
import urllib.parse
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass

from kinechain.urdf.mesh_formats import (
    BLANK_PNG_URI,
    MIME_TYPES,
    MTL_WORDS,
    TEXTURE_FORMATS,
    collada,
    sniff_image,
    sniff_mesh,
    statements,
    text_of,
)
from kinechain.urdf.mesh_paths import SCHEME, Located, is_under
from kinechain.urdf.mesh_refusals import Refusal, outside, read_file, regular_stat

__all__ = ["LoadedMesh", "load", "unchanged"]


@dataclass(frozen=True)
class LoadedMesh:
    """A mesh file read and checked, with the textures it pulls in.

    Attributes:
        reference: the URDF reference.
        real: the file read (symlinks resolved).
        fmt: ``"stl"``, ``"obj"`` or ``"dae"`` (checked against the content).
        data: the file's bytes.
        resources: COLLADA textures, ``(reference as written, data: URI)``; a refused
            texture maps to :data:`BLANK_PNG_URI`.
        refusals: textures and material libraries that were not read.
        signatures: ``(path, device, inode, mtime [ns], size [bytes])`` of every
            file read besides the mesh itself (to notice a changed texture).
    """

    reference: str
    real: str
    fmt: str
    data: bytes
    resources: tuple[tuple[str, str], ...] = ()
    refusals: tuple[Refusal, ...] = ()
    signatures: tuple[tuple[str, int, int, int, int], ...] = ()


def _resolve_dependency(
    ref: str, base_dir: str, roots: tuple[str, ...], kind: str, parent: str
) -> tuple[str, tuple[int, int, int, int]] | Refusal:
    """A file named inside a mesh (relative to ``base_dir``), checked against ``roots``."""
    if ref.startswith("file://"):
        path = urllib.parse.unquote(ref[len("file://") :])
    elif SCHEME.match(ref):
        return Refusal(
            ref, None, "is a URL, which is never fetched", "embed the file in the package",
            kind=kind, parent=parent,
        )  # fmt: skip
    else:
        path = urllib.parse.unquote(ref)
    full = path if os.path.isabs(path) else os.path.join(base_dir, path)
    if not os.path.exists(full):
        return Refusal(ref, full, "was not found", "fix the path", True, kind, parent)
    real = os.path.realpath(full)
    if not any(is_under(real, r) for r in roots):
        return outside(ref, real, roots, kind, parent)
    st = regular_stat(ref, real, kind, parent)
    if isinstance(st, Refusal):
        return st
    return real, st


def _texture(ref: str, base_dir: str, roots: tuple[str, ...], parent: str):
    """``(data URI, signature)`` of a texture, or a Refusal."""
    got = _resolve_dependency(ref, base_dir, roots, "texture", parent)
    if isinstance(got, Refusal):
        return got
    real, sig = got
    if os.path.splitext(real)[1].lower() not in TEXTURE_FORMATS:
        return Refusal(
            ref, real, "is not a PNG or JPEG image", "convert it to PNG",
            kind="texture", parent=parent, detail=" (by its suffix)",
        )  # fmt: skip
    data = read_file(ref, real, "texture", parent)
    if isinstance(data, Refusal):
        return data
    fmt = sniff_image(data)
    if fmt is None or fmt != TEXTURE_FORMATS[os.path.splitext(real)[1].lower()]:
        return Refusal(
            ref, real, "is not a PNG or JPEG image", "convert it to PNG",
            kind="texture", parent=parent, detail=" (by its content)",
        )  # fmt: skip
    uri = f"data:{MIME_TYPES[fmt]};base64," + base64.b64encode(data).decode("ascii")
    return uri, (real, *sig)


def _collada_images(root: ET.Element) -> list[str]:
    """The text of every ``<init_from>`` of an ``<image>`` (as the browser reads it)."""
    out: list[str] = []
    for el in root.iter():
        if el.tag.rsplit("}", 1)[-1] != "image":
            continue
        for sub in el.iter():
            if sub.tag.rsplit("}", 1)[-1] in ("init_from", "ref"):
                text = "".join(sub.itertext()) if sub.tag.endswith("init_from") else sub.text
                if text and text.strip() and text not in out:
                    out.append(text)
    return out


def _dae_resources(loc: Located, root: ET.Element):
    resources, refusals, sigs = [], [], []
    base = os.path.dirname(os.path.abspath(loc.path))
    for key in _collada_images(root):
        ref = key.strip()
        if ref.startswith("data:"):  # inline in the COLLADA file itself: nothing is read
            continue
        got = _texture(ref, base, loc.roots, loc.reference)
        if isinstance(got, Refusal):
            refusals.append(got)
            uri = BLANK_PNG_URI
        else:
            uri, sig = got
            sigs.append(sig)
        for k in dict.fromkeys((key, ref)):
            resources.append((k, uri))
    return tuple(resources), tuple(refusals), tuple(sigs)


def _mtl_lines(text: str, word: str) -> list[str]:
    out = []
    for line in text.splitlines():
        s = line.strip()
        if s.lower().startswith(word) and len(s.split(None, 1)) == 2:
            out.append(s.split(None, 1)[1].strip())
    return out


def _obj_materials(loc: Located, text: str):
    """Check each ``mtllib`` of an OBJ and each ``map_*`` image of those libraries.

    The page draws an OBJ with the URDF's colour (meshcat reads no material library), so
    nothing is embedded from them; a library or image outside the roots is reported.
    """
    refusals, sigs = [], []
    base = os.path.dirname(os.path.abspath(loc.path))
    for lib in (n for line in _mtl_lines(text, "mtllib") for n in line.split()):
        got = _resolve_dependency(lib, base, loc.roots, "material library", loc.reference)
        if isinstance(got, Refusal):
            if not got.missing:  # a missing library changes nothing: none is embedded
                refusals.append(got)
            continue
        real, sig = got
        mtl = read_file(lib, real, "material library", loc.reference)
        mtl_text = None if isinstance(mtl, Refusal) else text_of(mtl)
        if mtl_text is None or not statements(mtl_text, MTL_WORDS, lower=True, prefix="map_"):
            refusals.append(
                mtl if isinstance(mtl, Refusal) else Refusal(
                    lib, real, "is not a material library", "fix the mtllib line",
                    kind="material library", parent=loc.reference,
                )
            )  # fmt: skip
            continue
        sigs.append((real, *sig))
        for line in mtl_text.splitlines():
            s = line.split()
            if s and s[0].lower().startswith("map_") and len(s) > 1:
                tex = _texture(s[-1], os.path.dirname(real), loc.roots, loc.reference)
                if isinstance(tex, Refusal):
                    if not tex.missing:
                        refusals.append(tex)
                else:
                    sigs.append(tex[1])
    return tuple(refusals), tuple(sigs)


def load(loc: Located) -> LoadedMesh | Refusal:
    """Read a located mesh, check its content, and resolve what it pulls in.

    Returns a :class:`LoadedMesh` (its ``refusals`` list refused textures and material
    libraries, drawn without), or a :class:`Refusal` when the mesh itself is unreadable
    or not what its suffix claims.
    """
    data = read_file(loc.reference, loc.real, "mesh", None)
    if isinstance(data, Refusal):
        return data
    root = collada(data) if loc.fmt == "dae" else None
    if not (root is not None if loc.fmt == "dae" else sniff_mesh(data, loc.fmt)):
        names = {"stl": "an STL", "obj": "an OBJ", "dae": "a COLLADA"}
        return Refusal(
            loc.reference,
            loc.real,
            f"is not {names[loc.fmt]} file",
            'fix or convert the file, or pass meshes="shapes"',
            detail=" (by its content)",
        )
    if loc.fmt == "dae":
        resources, refusals, sigs = _dae_resources(loc, root)
        return LoadedMesh(loc.reference, loc.real, "dae", data, resources, refusals, sigs)
    if loc.fmt == "obj":
        refusals, sigs = _obj_materials(loc, text_of(data) or "")
        return LoadedMesh(loc.reference, loc.real, "obj", data, (), refusals, sigs)
    return LoadedMesh(loc.reference, loc.real, loc.fmt, data)


def unchanged(signatures: Iterable[tuple[str, int, int, int, int]]) -> bool:
    """Whether every file of ``signatures`` still has that device, inode, mtime and size."""
    for path, *sig in signatures:
        try:
            st = os.stat(path)
        except OSError:
            return False
        if (st.st_dev, st.st_ino, st.st_mtime_ns, st.st_size) != tuple(sig):
            return False
    return True
