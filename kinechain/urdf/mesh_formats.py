"""What a mesh or texture file is, by its content: STL (ASCII or binary), OBJ, COLLADA,
PNG, JPEG; nothing else is read.

A file is taken for what its suffix claims only when its content agrees: a binary STL
whose size matches its triangle count (and whose numbers are finite), an ASCII STL made
only of STL statements, an OBJ made only of OBJ statements, XML with a ``COLLADA`` root
and no DTD, PNG/JPEG magic bytes.

This module imports only the standard library and numpy.
"""

from __future__ import annotations

import base64
import re
import struct
import xml.etree.ElementTree as ET
import zlib

import numpy as np

__all__ = [
    "MESH_FORMATS",
    "TEXTURE_FORMATS",
    "MIME_TYPES",
    "MAX_MESH_FILE_BYTES",
    "MTL_WORDS",
    "BLANK_PNG",
    "BLANK_PNG_URI",
    "text_of",
    "statements",
    "collada",
    "sniff_mesh",
    "sniff_image",
]

#: Mesh formats read, by file suffix (lower case).
MESH_FORMATS: dict[str, str] = {".stl": "stl", ".obj": "obj", ".dae": "dae"}

#: Texture formats read, by file suffix (lower case), and their MIME types.
TEXTURE_FORMATS: dict[str, str] = {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg"}
MIME_TYPES = {"png": "image/png", "jpeg": "image/jpeg"}

#: Largest mesh, texture or material file read [bytes] (the Panda's largest is ~3 MB).
MAX_MESH_FILE_BYTES = 128 * 1024 * 1024

_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_JPEG_MAGIC = b"\xff\xd8\xff"
_BINARY_STL_HEADER = 80
_BINARY_STL_TRIANGLE = 50  # 12 float32 + a uint16 attribute count [bytes]

_STL_WORDS = frozenset({"solid", "facet", "outer", "vertex", "endloop", "endfacet", "endsolid"})
_OBJ_WORDS = frozenset(
    "v vt vn vp f l p o g s usemtl mtllib cstype deg curv curv2 surf parm trim hole scrv sp "
    "end con mg bevel c_interp d_interp lod shadow_obj trace_obj ctech stech bmat step call "
    "csh maplib usemap".split()
)
MTL_WORDS = frozenset(
    "newmtl ka kd ks ke ns ni d tr tf illum sharpness bump disp decal refl norm pr pm ps pc "
    "pcr aniso anisor".split()
)


def _blank_png() -> bytes:
    """A 1x1 mid-grey PNG: the texture drawn in place of a refused one."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", 1, 1, 8, 0, 0, 0, 0)  # 1x1, 8-bit greyscale
    idat = zlib.compress(b"\x00\x80")
    return _PNG_MAGIC + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


#: The texture drawn in place of a refused one (1x1 grey PNG).
BLANK_PNG = _blank_png()
#: :data:`BLANK_PNG` as a ``data:`` URI.
BLANK_PNG_URI = "data:image/png;base64," + base64.b64encode(BLANK_PNG).decode("ascii")


def text_of(data: bytes) -> str | None:
    """``data`` as text (UTF-8, or ASCII), ``None`` when it is binary."""
    if b"\x00" in data:
        return None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        try:
            return data.decode("latin-1") if data.isascii() else None
        except UnicodeDecodeError:  # pragma: no cover - latin-1 decodes anything
            return None


def statements(text: str, words: frozenset[str], *, lower: bool = False, prefix: str = "") -> bool:
    """Every non-blank, non-comment line starts with one of ``words`` (or ``prefix``)."""
    for line in text.splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        w = s.split(None, 1)[0]
        w = w.lower() if lower else w
        if w not in words and not (prefix and w.startswith(prefix)):
            return False
    return True


def _is_binary_stl(data: bytes) -> bool:
    if len(data) < _BINARY_STL_HEADER + 4:
        return False
    (n,) = struct.unpack_from("<I", data, _BINARY_STL_HEADER)
    if len(data) != _BINARY_STL_HEADER + 4 + _BINARY_STL_TRIANGLE * n or n == 0:
        return False
    tri = np.dtype([("f", "<f4", (12,)), ("attr", "<u2")])
    values = np.frombuffer(data, dtype=tri, count=n, offset=_BINARY_STL_HEADER + 4)["f"]
    return bool(np.isfinite(values).all())


def _is_ascii_stl(data: bytes) -> bool:
    text = text_of(data)
    low = None if text is None else text.lower()
    if low is None or not low.lstrip().startswith("solid"):
        return False
    if "endsolid" not in low or "vertex" not in low:
        return False
    return statements(text, _STL_WORDS, lower=True)


def _is_obj(text: str | None) -> bool:
    if text is None or not statements(text, _OBJ_WORDS):
        return False
    return any(line.lstrip().startswith("v ") for line in text.splitlines())


def collada(data: bytes) -> ET.Element | None:
    """The parsed COLLADA document, or ``None`` when ``data`` is not one."""
    if re.search(rb"<!(doctype|entity)", data, re.I):
        return None  # no DTD: no entity expansion, no external entity
    try:
        root = ET.fromstring(data)
    except ET.ParseError:
        return None
    return root if root.tag.rsplit("}", 1)[-1] == "COLLADA" else None


def sniff_mesh(data: bytes, fmt: str) -> bool:
    """Whether ``data`` is a mesh of ``fmt`` (``"stl"``, ``"obj"``, ``"dae"``)."""
    if fmt == "stl":
        return _is_binary_stl(data) or _is_ascii_stl(data)
    if fmt == "obj":
        return _is_obj(text_of(data))
    if fmt == "dae":
        return collada(data) is not None
    return False


def sniff_image(data: bytes) -> str | None:
    """``"png"`` or ``"jpeg"`` by magic bytes, else ``None``."""
    if data.startswith(_PNG_MAGIC) and data[12:16] == b"IHDR":
        return "png"
    if data.startswith(_JPEG_MAGIC):
        return "jpeg"
    return None
