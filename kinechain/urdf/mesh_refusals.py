"""Files a robot's meshes pull in, read safely: a :class:`Refusal` says which file is not
read and why; :func:`regular_stat` and :func:`read_file` open regular files only (no FIFO,
device or symlink), of bounded size (:data:`~kinechain.urdf.mesh_formats.MAX_MESH_FILE_BYTES`).

Nothing here raises for a refused file: the caller draws a stand-in or raises
``Refusal.error()`` (:class:`~kinechain.errors.UnsafeMeshError` or
:class:`~kinechain.errors.MeshNotFoundError`).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Sequence
from dataclasses import dataclass

from kinechain.errors import MeshNotFoundError, UnsafeMeshError
from kinechain.urdf.mesh_formats import MAX_MESH_FILE_BYTES

__all__ = ["Refusal", "outside", "regular_stat", "read_file"]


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


def outside(ref: str, real: str, roots: Sequence[str], kind: str, parent: str | None) -> Refusal:
    """The refusal of ``ref`` (resolved to ``real``) for lying outside ``roots``."""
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


def regular_stat(
    ref: str, real: str, kind: str = "mesh", parent: str | None = None
) -> tuple[int, int, int, int] | Refusal:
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


def read_file(ref: str, real: str, kind: str, parent: str | None) -> bytes | Refusal:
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
