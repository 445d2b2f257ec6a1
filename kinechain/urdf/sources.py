"""Where URDF text comes from: a file (regular files only, size-bounded) or a str of XML.

:func:`load_source` returns the name messages use and the data; every problem with the
source itself (missing file with near names, a directory, a FIFO, too big, unreadable)
is a one-line :class:`~kinechain.errors.URDFError`. :func:`decode_text` turns the bytes
into text (UTF-8, UTF-16 with a byte order mark, or the declared encoding).

This module depends on the standard library only.
"""

from __future__ import annotations

import os
import pathlib
import re
import stat

from kinechain.checks import file_kind
from kinechain.errors import URDFError, suggest
from kinechain.urdf.attributes import STRING_SOURCE, listing, quoted_choices

__all__ = ["load_source", "decode_text", "looks_like_xml_text"]

#: What a missing-file message adds when the str looked like XML meant as text.
_TEXT_NOTE = ' (a str is read as XML text only when it starts with "<")'


def looks_like_xml_text(source: object) -> bool:
    """Whether ``source`` is a ``str`` of XML text (it starts with ``<`` after whitespace)."""
    return isinstance(source, str) and source.lstrip(" \t\r\n\ufeff").startswith("<")


def _missing_file_message(path: str, looks_like_text: bool) -> str:
    p = pathlib.Path(path)
    msg = f"{path}: file does not exist"
    parent = p.parent
    try:
        names = sorted(entry.name for entry in parent.iterdir())
    except OSError:
        names = None
    if names is None:
        msg += f" (nor does its directory {parent})"
    else:
        close = suggest(p.name, names)
        if close:
            msg += "; did you mean " + quoted_choices(str(parent / c) for c in close) + "?"
        else:
            msg += "."
        urdfs = [n for n in names if n.lower().endswith(".urdf")]
        if urdfs:
            msg += f" URDF files in {parent}: {listing(urdfs)}"
    if looks_like_text:
        msg += _TEXT_NOTE
    return msg


def _too_big(src: str, size: int, max_bytes: int) -> URDFError:
    return URDFError(
        f"{src}: {size} bytes is larger than the limit of {max_bytes} bytes "
        f"(pass max_bytes=... to read_urdf to raise it)"
    )


def _stat(path: str, looks_like_text: bool) -> os.stat_result:
    """``os.stat(path)``; a missing or unreadable path is a URDFError."""
    try:
        return os.stat(path)
    except FileNotFoundError:
        raise URDFError(_missing_file_message(path, looks_like_text)) from None
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        msg = f"{path[:200]}: cannot read the file: {reason}"
        raise URDFError(msg + (_TEXT_NOTE if looks_like_text else "")) from None


def _refuse_non_regular(path: str, mode: int) -> None:
    """A directory (with the URDFs in it) or a FIFO, device, socket: never opened."""
    if stat.S_ISDIR(mode):
        try:
            urdfs = sorted(n for n in os.listdir(path) if n.lower().endswith(".urdf"))
        except OSError:
            urdfs = []
        hint = f" URDF files in it: {listing(urdfs)}" if urdfs else ""
        raise URDFError(f"{path}: is a directory, not a URDF file.{hint}")
    if not stat.S_ISREG(mode):  # never open it: a FIFO would block, a device stream
        raise URDFError(
            f"{path}: is {file_kind(mode)}, not a regular file; "
            "read_urdf reads URDF files (or XML text) only"
        )


def load_source(
    source: str | os.PathLike[str], max_bytes: int, name: str | None = None
) -> tuple[str, bytes | str]:
    """Return ``(the file path or "<string>", data)``: bytes from a file, or the str itself.

    ``name`` [optional] replaces the path, or ``"<string>"``, in the messages of a file
    that is too big or unreadable.
    """
    if looks_like_xml_text(source):
        assert isinstance(source, str)
        size = len(source.encode("utf-8", errors="surrogatepass"))
        if size > max_bytes:
            raise _too_big(STRING_SOURCE if name is None else name, size, max_bytes)
        return STRING_SOURCE, source
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError(
            f"read_urdf expects a path or URDF XML text (str), not {type(source).__name__}"
        )
    path = os.fsdecode(os.fspath(source))
    if not path.strip():
        raise URDFError("read_urdf: the source is an empty string, neither XML text nor a file")
    looks_like_text = isinstance(source, str) and any(c in path for c in "<>=\n")
    st = _stat(path, looks_like_text)
    _refuse_non_regular(path, st.st_mode)
    src = path if name is None else name
    if st.st_size > max_bytes:
        raise _too_big(src, st.st_size, max_bytes)
    try:
        data = _read_regular(path, max_bytes + 1)
    except OSError as exc:
        raise URDFError(f"{src}: cannot read the file: {exc.strerror or exc}") from None
    if len(data) > max_bytes:  # a file that grew since stat
        raise _too_big(src, len(data), max_bytes)
    return path, data


def _read_regular(path: str, limit: int) -> bytes:
    """At most ``limit`` bytes of the regular file ``path``.

    Opened without blocking, and checked again once open: a file swapped for a FIFO or
    a device after :func:`os.stat` raises :class:`URDFError` instead of hanging.
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(fd, "rb") as f:
        mode = os.fstat(f.fileno()).st_mode
        if not stat.S_ISREG(mode):
            raise URDFError(f"{path}: is {file_kind(mode)}, not a regular file")
        return f.read(limit)


def decode_text(data: bytes | str, src: str) -> str:
    """The text of ``data``: UTF-8 (BOM allowed), UTF-16 with a BOM, or the encoding its
    ``<?xml encoding=...?>`` declares; anything else is a URDFError."""
    if isinstance(data, str):
        return data
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        pass
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):  # a UTF-16 byte order mark (expat read it)
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError:
            pass
    m = re.match(rb"""\s*<\?xml[^>]*encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""", data)
    if m:
        try:
            return data.decode(m.group(1).decode("ascii"))
        except (LookupError, UnicodeDecodeError):
            pass
    raise URDFError(f"{src}: the file is not valid UTF-8 text")
