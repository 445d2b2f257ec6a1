"""Where a URDF's mesh references point, and whether a file there may be read.

**Resolution** (one implementation for both :func:`resolve_mesh` and :func:`locate`):

* ``package://pkg/rest``: for each directory ``d`` of the package directories in order,
  ``d/pkg/rest`` and then ``d/rest`` (``d`` may hold package folders, or be the package
  itself); :func:`locate` also tries the URDF's own package root when its
  ``package.xml`` names ``pkg``. ``package:///pkg/rest`` (three slashes, as Talos's
  ``talos_full_v2.urdf`` writes it) reads as ``package://pkg/rest``: Pinocchio appends
  what follows ``package://`` to each package directory, so the extra slash is
  harmless there, while ROS's resource_retriever refuses the empty package name;
  :func:`kinechain.urdf.reader.read_urdf` warns about it once per file.
* ``file:///abs/path`` is absolute; ``file://rel/path`` and plain relative paths are
  relative to the URDF's directory (the current directory for URDF text); absolute
  paths are used as they are. Any other ``scheme://`` is never read.

**Roots.** A mesh reference is read only from under the robot's own roots: for
``package://NAME/...`` the resolved directory of package ``NAME``; for a plain, relative
or ``file://`` path the nearest ancestor of the URDF file that holds a ``package.xml``,
or else the URDF file's own directory; plus the roots the caller adds (``mesh_roots``).
Paths are compared after resolving symlinks and ``..`` (:func:`os.path.realpath`).

Nothing is raised for a refused file by :func:`locate`: it returns a :class:`Refusal`
that says which file, why, and which option would allow it. :func:`resolve_mesh` raises
:class:`~kinechain.errors.MeshNotFoundError`.
"""

from __future__ import annotations

import os
import pathlib
import re
import urllib.parse
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from kinechain.errors import MeshNotFoundError, suggest
from kinechain.urdf.mesh_formats import MESH_FORMATS
from kinechain.urdf.mesh_refusals import Refusal, outside, regular_stat

__all__ = [
    "MeshRoots",
    "Located",
    "split_package_uri",
    "package_candidates",
    "robot_roots",
    "urdf_root",
    "locate",
    "resolve_mesh",
    "is_under",
]

#: Largest ``package.xml`` read to learn a package's name [bytes].
_MAX_PACKAGE_XML_BYTES = 1024 * 1024

SCHEME = re.compile(r"[A-Za-z][A-Za-z0-9+.-]*://")
_PACKAGE = "package://"
_MALFORMED = 'expected "package://<package>/<path inside the package>"'


def split_package_uri(reference: str) -> tuple[str, str] | None:
    """``(package, path inside it)`` of a ``package://`` URI, ``None`` when malformed.

    ``package:///pkg/rest`` gives ``("pkg", "rest")`` (see the module docstring);
    ``package://pkg`` and ``package:///rest.stl`` (no path after the package) are
    malformed.
    """
    if not reference.startswith(_PACKAGE):
        return None
    package, _, rest = reference[len(_PACKAGE) :].lstrip("/").partition("/")
    rest = rest.lstrip("/")  # as Pinocchio's d + "/" + path: never an absolute path
    if not package or not rest.strip("/"):
        return None
    return package, rest


def package_candidates(
    package: str, rest: str, package_dirs: Iterable[str | os.PathLike[str]]
) -> list[tuple[str, str]]:
    """``[(candidate file, its root)]`` in search order: for each directory ``d``,
    ``d/package/rest`` (root ``d/package``) then ``d/rest`` (root ``d``); roots with
    symlinks resolved."""
    out: list[tuple[str, str]] = []
    for d in package_dirs:
        d = os.fspath(d)
        pkg = os.path.join(d, package)
        out.append((os.path.join(pkg, rest), os.path.realpath(pkg)))
        out.append((os.path.join(d, rest), os.path.realpath(d)))
    return out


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


def is_under(path: str, root: str) -> bool:
    """Whether the real path ``path`` lies under the real directory ``root``."""
    try:
        return os.path.commonpath([path, root]) == root
    except ValueError:  # different drives
        return False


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
    if reference.startswith(_PACKAGE):
        parts = split_package_uri(reference)
        if parts is None:
            return [], "is a malformed package URI", ' (expected "package://<package>/<path>")'
        name, rest = parts
        out: list[tuple[str, str | None]] = list(package_candidates(name, rest, roots.package_dirs))
        if roots.urdf_root is not None and roots.package_name == name:
            out.append((os.path.join(roots.urdf_root, rest), roots.urdf_root))
        dirs = ", ".join(roots.package_dirs) or "none"
        return out, "was not found", f" (package directories: {dirs})"
    if reference.startswith("file://"):
        path = urllib.parse.unquote(reference[len("file://") :])
    elif SCHEME.match(reference):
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
    if not any(is_under(real, r) for r in allowed):
        return outside(reference, real, allowed, "mesh", None)
    fmt = MESH_FORMATS.get(os.path.splitext(real)[1].lower())
    if fmt is None or MESH_FORMATS.get(os.path.splitext(path)[1].lower()) != fmt:
        return Refusal(
            reference,
            real,
            "is not a mesh file",
            'convert it to STL, OBJ or COLLADA, or pass meshes="shapes"',
            detail=" (only .stl, .obj and .dae are embedded)",
        )
    st = regular_stat(reference, real)
    if isinstance(st, Refusal):
        return st
    return Located(reference, path, real, allowed, fmt, st)


def _reference_candidates(
    filename: str,
    urdf_dir: str | os.PathLike[str] | None,
    package_dirs: Sequence[str | os.PathLike[str]],
    of_link: str,
) -> tuple[list[pathlib.Path], str]:
    """The files ``filename`` may name, and the note a not-found message adds."""
    if filename.startswith(_PACKAGE):
        parts = split_package_uri(filename)
        if parts is None:
            raise MeshNotFoundError(
                f'mesh "{filename}"{of_link}: malformed package URI; {_MALFORMED}'
            )
        found = [pathlib.Path(p) for p, _ in package_candidates(*parts, package_dirs)]
        if package_dirs:
            return found, " (package directories: " + ", ".join(map(str, package_dirs)) + ")"
        return found, (
            " (no package directories were given: pass package_dirs=[...] with a directory "
            f'that contains the "{parts[0]}" folder)'
        )
    if filename.startswith("file://"):
        path = pathlib.Path(urllib.parse.unquote(filename[len("file://") :]))
    elif SCHEME.match(filename):
        scheme = filename.split("://", 1)[0]
        raise MeshNotFoundError(
            f'mesh "{filename}"{of_link}: the "{scheme}://" scheme is not supported; '
            "use package://, file:// or a path"
        )
    else:
        path = pathlib.Path(filename)
    if path.is_absolute():
        return [path], ""
    if urdf_dir is None:
        return [pathlib.Path.cwd() / path], " (urdf_dir is None: the current directory)"
    return [pathlib.Path(urdf_dir) / path], ""


def resolve_mesh(
    filename: str,
    *,
    urdf_dir: str | os.PathLike[str] | None,
    package_dirs: Sequence[str | os.PathLike[str]],
    link: str | None = None,
) -> pathlib.Path:
    """The file a URDF mesh reference names, as an absolute path (see the module docstring
    for the search order; ``urdf_dir`` ``None`` means the current directory).

    A mesh that is not found raises :class:`~kinechain.errors.MeshNotFoundError`
    naming the mesh, ``link`` (when given), every path tried, and near file
    names in the directory where the mesh was expected.
    """
    if isinstance(package_dirs, (str, os.PathLike)):
        package_dirs = [package_dirs]
    of_link = f' of link "{link}"' if link else ""
    candidates, note = _reference_candidates(filename, urdf_dir, package_dirs, of_link)
    for cand in candidates:
        if cand.is_file():
            return cand.absolute()
    raise MeshNotFoundError(_not_found(filename, of_link, candidates, note))


def _not_found(filename: str, of_link: str, candidates: list[pathlib.Path], note: str) -> str:
    msg = f'mesh "{filename}"{of_link} not found; searched: ' + ", ".join(
        str(c) for c in candidates
    )
    msg += note
    folders = [c for c in candidates if c.is_dir()]
    if folders:
        return msg + f"; {folders[0]} is a directory, not a mesh file"
    for cand in candidates:
        try:
            names = sorted(entry.name for entry in cand.parent.iterdir() if entry.is_file())
        except OSError:
            continue
        close = suggest(cand.name, names)
        if close:
            msg += "; did you mean " + " or ".join(f'"{cand.parent / c}"' for c in close) + "?"
            break
    return msg
