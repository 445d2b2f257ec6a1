"""Mesh and texture files a URDF names: where they may be read from, and what they are.

A page kinechain writes (a snapshot) is shared, so it may carry only files that belong to
the robot. This module decides that, without drawing anything:

* **Roots.** A mesh reference is read only from under the robot's own roots: for
  ``package://NAME/...`` the resolved directory of package ``NAME``; for a plain, relative
  or ``file://`` path the nearest ancestor of the URDF file that holds a ``package.xml``,
  or else the URDF file's own directory; plus the roots the caller adds (``mesh_roots``).
  Paths are compared after resolving symlinks and ``..`` (:func:`os.path.realpath`). The
  same rule holds for every file a mesh pulls in: COLLADA ``<init_from>`` textures, OBJ
  ``mtllib`` material libraries and their ``map_*`` images (each against the root of the
  mesh that names it, plus ``mesh_roots``).
* **Content.** Only STL (ASCII or binary), OBJ and COLLADA (``.dae``) meshes and PNG or
  JPEG textures are read, each only when it is a regular file that is what its suffix
  claims: a binary STL whose size matches its triangle count (and whose numbers are
  finite), an ASCII STL made only of STL statements, an OBJ made only of OBJ statements,
  XML with a ``COLLADA`` root and no DTD, PNG/JPEG magic bytes.

Nothing is raised for a refused file: :func:`locate` and :func:`load` return a
:class:`Refusal` that says which file, why, and which option would allow it; the caller
draws a stand-in or raises ``Refusal.error()`` (:class:`~kinechain.errors.UnsafeMeshError`
or :class:`~kinechain.errors.MeshNotFoundError`).

This module imports only the standard library, numpy, :mod:`kinechain.errors` and
:mod:`kinechain.constants`.
"""

from __future__ import annotations

import base64
import os
import re
import stat
import struct
import urllib.parse
import xml.etree.ElementTree as ET
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from kinechain.errors import MeshNotFoundError, UnsafeMeshError

__all__ = [
    "MESH_FORMATS",
    "TEXTURE_FORMATS",
    "MAX_MESH_FILE_BYTES",
    "MeshRoots",
    "Located",
    "LoadedMesh",
    "Refusal",
    "robot_roots",
    "urdf_root",
    "locate",
    "load",
    "sniff_mesh",
    "sniff_image",
    "BLANK_PNG",
]

#: Mesh formats read, by file suffix (lower case).
MESH_FORMATS: dict[str, str] = {".stl": "stl", ".obj": "obj", ".dae": "dae"}

#: Texture formats read, by file suffix (lower case), and their MIME types.
TEXTURE_FORMATS: dict[str, str] = {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg"}
_MIME = {"png": "image/png", "jpeg": "image/jpeg"}

#: Largest mesh, texture or material file read [bytes] (the Panda's largest is ~3 MB).
MAX_MESH_FILE_BYTES = 128 * 1024 * 1024

#: Largest ``package.xml`` read to learn a package's name [bytes].
_MAX_PACKAGE_XML_BYTES = 1024 * 1024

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
_MTL_WORDS = frozenset(
    "newmtl ka kd ks ke ns ni d tr tf illum sharpness bump disp decal refl norm pr pm ps pc "
    "pcr aniso anisor".split()
)
_SCHEME = re.compile(r"[A-Za-z][A-Za-z0-9+.-]*://")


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
BLANK_PNG_URI = "data:image/png;base64," + base64.b64encode(BLANK_PNG).decode("ascii")


# --------------------------------------------------------------------------- #
# Roots                                                                        #
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class MeshRoots:
    """Where a robot's mesh references resolve and may be read from.

    Attributes:
        urdf_dir: the URDF file's directory (symlinks resolved); ``None`` for URDF text.
        urdf_root: the root of plain and relative references (``None`` for URDF text).
        package_name: the ``<name>`` of ``urdf_root/package.xml``, if there is one.
        package_dirs: the directories ``package://`` references resolve against.
        extra: the caller's ``mesh_roots`` (symlinks resolved).
    """

    urdf_dir: str | None
    urdf_root: str | None
    package_name: str | None
    package_dirs: tuple[str, ...]
    extra: tuple[str, ...]


def urdf_root(urdf_file: str | os.PathLike[str]) -> str:
    """The nearest ancestor of ``urdf_file`` that holds a ``package.xml``, else its directory.

    Symlinks are resolved first; the result is a real absolute path.
    """
    here = os.path.dirname(os.path.realpath(urdf_file))
    d = here
    while True:
        if os.path.isfile(os.path.join(d, "package.xml")):
            return d
        parent = os.path.dirname(d)
        if parent == d:
            return here
        d = parent


def _package_name(root: str) -> str | None:
    """The ``<name>`` of ``root/package.xml`` (``None`` if absent or unreadable)."""
    path = os.path.join(root, "package.xml")
    try:
        with open(path, "rb") as f:
            data = f.read(_MAX_PACKAGE_XML_BYTES + 1)
        if len(data) > _MAX_PACKAGE_XML_BYTES or b"<!ENTITY" in data:
            return None
        name = ET.fromstring(data).findtext("name")
    except (OSError, ET.ParseError):
        return None
    return name.strip() if name and name.strip() else None


def robot_roots(
    urdf_source: str | os.PathLike[str] | None,
    package_dirs: Iterable[str | os.PathLike[str]] = (),
    mesh_roots: Iterable[str | os.PathLike[str]] = (),
) -> MeshRoots:
    """The roots of a robot read from ``urdf_source`` (a file path; ``None`` or
    ``"<string>"`` for URDF text), with ``package_dirs`` and the caller's ``mesh_roots``."""
    if isinstance(mesh_roots, (str, os.PathLike)):
        mesh_roots = [mesh_roots]
    extra = tuple(os.path.realpath(os.fspath(r)) for r in mesh_roots)
    dirs = tuple(os.path.abspath(os.fspath(d)) for d in package_dirs)
    if urdf_source is None or os.fspath(urdf_source) == "<string>":
        return MeshRoots(None, None, None, dirs, extra)
    udir = os.path.dirname(os.path.realpath(urdf_source))
    root = urdf_root(urdf_source)
    return MeshRoots(udir, root, _package_name(root), dirs, extra)


def _under(path: str, root: str) -> bool:
    try:
        return os.path.commonpath([path, root]) == root
    except ValueError:  # different drives
        return False


# --------------------------------------------------------------------------- #
# Refusals                                                                     #
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class Refusal:
    """A file that is not read, and why.

    Attributes:
        reference: the reference as written (in the URDF, the COLLADA or OBJ/MTL file).
        path: the file it resolves to (symlinks resolved), or ``None``.
        reason: why it is refused, a phrase without local paths (``"is outside the
            robot's roots"``): what a shared page may show.
        detail: the local particulars (the roots, the paths searched), or ``""``.
        hint: the option that would allow it (``'pass mesh_roots=["/dir"]'``).
        missing: ``True`` when the file does not exist or cannot be read
            (:class:`MeshNotFoundError`), ``False`` when it is refused
            (:class:`UnsafeMeshError`).
        kind: ``"mesh"``, ``"texture"`` or ``"material library"``.
        parent: for a texture or material library, the reference of the mesh naming it.
    """

    reference: str
    path: str | None
    reason: str
    hint: str
    missing: bool = False
    kind: str = "mesh"
    parent: str | None = None
    detail: str = ""

    def describe(self) -> str:
        """``texture "x.png" (/abs/x.png) of mesh "m.dae" is outside ...``, one line."""
        where = f" ({self.path})" if self.path and self.path != self.reference else ""
        of = f' of mesh "{self.parent}"' if self.parent else ""
        return f'{self.kind} "{self.reference}"{where}{of} {self.reason}{self.detail}'

    def short(self) -> str:
        """:meth:`describe` without local paths (what a shared page may show)."""
        of = f' of mesh "{self.parent}"' if self.parent else ""
        return f'{self.kind} "{self.reference}"{of} {self.reason}'

    def error(self, prefix: str = "") -> MeshNotFoundError:
        """The exception ``strict=True`` raises (``prefix``: e.g. ``'robot.urdf:4: link "a": '``)."""
        cls = MeshNotFoundError if self.missing else UnsafeMeshError
        return cls(f"{prefix}{self.describe()}; {self.hint}")


def _outside(ref: str, real: str, roots: Sequence[str], kind: str, parent: str | None) -> Refusal:
    shown = ", ".join(roots) if roots else "none: the URDF was given as text"
    return Refusal(
        ref,
        real,
        "is outside the robot's roots",
        f'pass mesh_roots=["{os.path.dirname(real)}"] to allow it',
        kind=kind,
        parent=parent,
        detail=f" ({shown})",
    )


# --------------------------------------------------------------------------- #
# Locating a URDF mesh reference                                              #
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class Located:
    """A URDF mesh reference that resolved to a file under its roots.

    Attributes:
        reference: as written in the URDF.
        path: the file as it was found (not resolved; relative textures start here).
        real: ``path`` with symlinks and ``..`` resolved.
        roots: the roots it was checked against (its own root, then ``mesh_roots``).
        fmt: the format its suffix claims: ``"stl"``, ``"obj"`` or ``"dae"``.
        signature: ``(device, inode, mtime [ns], size [bytes])`` when located.
    """

    reference: str
    path: str
    real: str
    roots: tuple[str, ...]
    fmt: str
    signature: tuple[int, int, int, int]


def _candidates(reference: str, roots: MeshRoots) -> tuple[list[tuple[str, str | None]], str, str]:
    """``[(candidate path, its own root)]`` for ``reference``; reason and detail if none is."""
    if reference.startswith("package://"):
        name, _, rest = reference[len("package://") :].partition("/")
        if not name or not rest.strip("/"):
            return [], "is a malformed package URI", ' (expected "package://<package>/<path>")'
        out: list[tuple[str, str | None]] = []
        for d in roots.package_dirs:
            pkg = os.path.join(d, name)
            if os.path.isdir(pkg):
                out.append((os.path.join(pkg, rest), os.path.realpath(pkg)))
            else:  # d is the package itself (resolve_mesh's second candidate)
                out.append((os.path.join(d, rest), os.path.realpath(d)))
        if roots.urdf_root is not None and roots.package_name == name:
            out.append((os.path.join(roots.urdf_root, rest), roots.urdf_root))
        dirs = ", ".join(roots.package_dirs) or "none"
        return out, "was not found", f" (package directories: {dirs})"
    if reference.startswith("file://"):
        path = urllib.parse.unquote(reference[len("file://") :])
    elif _SCHEME.match(reference):
        scheme = reference.split("://", 1)[0]
        return [], f'uses the "{scheme}://" scheme, which is never read', ""
    else:
        path = reference
    if os.path.isabs(path):
        return [(path, roots.urdf_root)], "was not found", ""
    if roots.urdf_dir is None:
        return (
            [(os.path.abspath(path), None)],
            "was not found",
            " (URDF text: relative to the current directory)",
        )
    return [(os.path.join(roots.urdf_dir, path), roots.urdf_root)], "was not found", ""


def locate(reference: str, roots: MeshRoots) -> Located | Refusal:
    """Resolve a URDF mesh reference and check it against ``roots``; reads no file content.

    Returns a :class:`Located`, or a :class:`Refusal`: not found, outside its roots, not a
    regular file, or a suffix other than ``.stl``, ``.obj``, ``.dae``.
    """
    cands, reason, detail = _candidates(reference, roots)
    found = next(((p, r) for p, r in cands if os.path.exists(p)), None)
    if found is None:
        tried = "; searched: " + ", ".join(p for p, _ in cands) if cands else ""
        return Refusal(
            reference,
            None,
            reason,
            'fix the path, or pass meshes="shapes" to draw without mesh files',
            missing=True,
            detail=detail + tried,
        )
    path, own = found
    real = os.path.realpath(path)
    allowed = tuple(r for r in (own, *roots.extra) if r is not None)
    if not any(_under(real, r) for r in allowed):
        return _outside(reference, real, allowed, "mesh", None)
    fmt = MESH_FORMATS.get(os.path.splitext(real)[1].lower())
    if fmt is None or MESH_FORMATS.get(os.path.splitext(path)[1].lower()) != fmt:
        return Refusal(
            reference,
            real,
            "is not a mesh file",
            'convert it to STL, OBJ or COLLADA, or pass meshes="shapes"',
            detail=" (only .stl, .obj and .dae are embedded)",
        )
    st = _regular_stat(reference, real)
    if isinstance(st, Refusal):
        return st
    return Located(reference, path, real, allowed, fmt, st)


def _regular_stat(ref: str, real: str, kind: str = "mesh", parent: str | None = None):
    """``(dev, ino, mtime_ns, size)`` of a regular file, or a Refusal."""
    try:
        st = os.stat(real)
    except OSError as exc:
        return Refusal(
            ref, real, f"cannot be read ({exc.strerror})", "check the file", True, kind, parent
        )
    if not stat.S_ISREG(st.st_mode):
        return Refusal(
            ref, real, "is not a regular file", "point it at a mesh file", False, kind, parent
        )
    if st.st_size > MAX_MESH_FILE_BYTES:
        return Refusal(
            ref,
            real,
            f"is larger than {MAX_MESH_FILE_BYTES} bytes",
            "simplify the mesh",
            False,
            kind,
            parent,
            f" ({st.st_size} bytes)",
        )
    return (st.st_dev, st.st_ino, st.st_mtime_ns, st.st_size)


def _read(ref: str, real: str, kind: str, parent: str | None) -> bytes | Refusal:
    """The bytes of the regular file ``real`` (no FIFO, device or symlink is opened)."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(real, flags)
    except OSError as exc:
        return Refusal(
            ref, real, f"cannot be read ({exc.strerror})", "check the file", True, kind, parent
        )
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_MESH_FILE_BYTES:
            return Refusal(
                ref, real, "is not a regular file of a readable size", "check the file",
                False, kind, parent,
            )  # fmt: skip
        chunks = []
        while True:
            b = os.read(fd, 1 << 20)
            if not b:
                break
            chunks.append(b)
            if sum(map(len, chunks)) > MAX_MESH_FILE_BYTES:  # pragma: no cover - grew
                return Refusal(ref, real, "grew while read", "check the file", False, kind, parent)
        return b"".join(chunks)
    except OSError as exc:
        return Refusal(
            ref, real, f"cannot be read ({exc.strerror})", "check the file", True, kind, parent
        )
    finally:
        os.close(fd)


# --------------------------------------------------------------------------- #
# Content checks                                                               #
# --------------------------------------------------------------------------- #


def _text(data: bytes) -> str | None:
    if b"\x00" in data:
        return None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        try:
            return data.decode("latin-1") if data.isascii() else None
        except UnicodeDecodeError:  # pragma: no cover - latin-1 decodes anything
            return None


def _statements(text: str, words: frozenset[str], *, lower: bool = False, prefix: str = "") -> bool:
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
    text = _text(data)
    low = None if text is None else text.lower()
    if low is None or not low.lstrip().startswith("solid"):
        return False
    if "endsolid" not in low or "vertex" not in low:
        return False
    return _statements(text, _STL_WORDS, lower=True)


def _is_obj(text: str | None) -> bool:
    if text is None or not _statements(text, _OBJ_WORDS):
        return False
    return any(line.lstrip().startswith("v ") for line in text.splitlines())


def _collada(data: bytes) -> ET.Element | None:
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
        return _is_obj(_text(data))
    if fmt == "dae":
        return _collada(data) is not None
    return False


def sniff_image(data: bytes) -> str | None:
    """``"png"`` or ``"jpeg"`` by magic bytes, else ``None``."""
    if data.startswith(_PNG_MAGIC) and data[12:16] == b"IHDR":
        return "png"
    if data.startswith(_JPEG_MAGIC):
        return "jpeg"
    return None


# --------------------------------------------------------------------------- #
# Loading a located mesh and what it pulls in                                  #
# --------------------------------------------------------------------------- #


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
    elif _SCHEME.match(ref):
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
    if not any(_under(real, r) for r in roots):
        return _outside(ref, real, roots, kind, parent)
    st = _regular_stat(ref, real, kind, parent)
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
    data = _read(ref, real, "texture", parent)
    if isinstance(data, Refusal):
        return data
    fmt = sniff_image(data)
    if fmt is None or fmt != TEXTURE_FORMATS[os.path.splitext(real)[1].lower()]:
        return Refusal(
            ref, real, "is not a PNG or JPEG image", "convert it to PNG",
            kind="texture", parent=parent, detail=" (by its content)",
        )  # fmt: skip
    uri = f"data:{_MIME[fmt]};base64," + base64.b64encode(data).decode("ascii")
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
        mtl = _read(lib, real, "material library", loc.reference)
        mtl_text = None if isinstance(mtl, Refusal) else _text(mtl)
        if mtl_text is None or not _statements(mtl_text, _MTL_WORDS, lower=True, prefix="map_"):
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
    data = _read(loc.reference, loc.real, "mesh", None)
    if isinstance(data, Refusal):
        return data
    root = _collada(data) if loc.fmt == "dae" else None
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
        refusals, sigs = _obj_materials(loc, _text(data) or "")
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
