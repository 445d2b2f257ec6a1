"""The safe output-path writer of snapshot pages.

A page is written only to a regular file or a new path (a symlink is followed to its
target): a directory, device node, FIFO or socket is refused before any work, with a
one-line :class:`~kinechain.errors.OutputPathError`. The page goes to a temporary file
beside it, then ``os.replace``; the temporary, ``.NAME.kinechain-tmp-PID-N``, is removed on
every error path, and one left by a killed run is removed by the next write beside it. A
``NAME`` too long for that to fit the file system's limit on a file name is cut and tagged
with a hash of the whole name (:func:`tmp_prefix`), so any page name that fits can be written.
An existing file keeps its permission bits; a new one gets the umask's.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import os
import stat as stat_module
from collections.abc import Iterable
from pathlib import Path

from kinechain.checks import file_kind
from kinechain.errors import KinechainError, OutputPathError

__all__ = [
    "write_atomically",
    "output_target",
    "remove_stale_temporaries",
    "tmp_prefix",
    "TMP_PREFIX",
]

#: Name of a temporary file beside the page ``NAME`` (the PID and a counter follow).
TMP_PREFIX = ".{name}.kinechain-tmp-"
_TMP_SERIAL = itertools.count()
#: Bytes a temporary's name keeps free after its prefix for ``PID-N`` (a 7-digit PID, the
#: largest Linux allows, a dash and a 16-digit counter) [bytes].
_TMP_SERIAL_ROOM = 24
#: File-name limit where the directory does not say (ext4, xfs, btrfs, tmpfs) [bytes].
_DEFAULT_NAME_MAX = 255
#: Hex digits of the SHA-256 of a long page name that tag its cut temporary's name.
_NAME_TAG_DIGITS = 16


def tmp_prefix(target: Path) -> str:
    """``.NAME.kinechain-tmp-`` for the page ``target`` (``NAME`` its file name), the part of
    its temporaries' names before ``PID-N``. When that, plus ``PID-N``, would exceed the
    directory's file-name limit [bytes], ``NAME`` is cut to fit and tagged ``~HASH`` (of the
    whole name): the same prefix for every write of ``target``, so a killed run's temporary
    is still found, and different for two long names that share their first 200 bytes."""
    limit = _name_max(target.parent)
    prefix = TMP_PREFIX.format(name=target.name)
    if len(os.fsencode(prefix)) + _TMP_SERIAL_ROOM <= limit:
        return prefix
    tag = hashlib.sha256(os.fsencode(target.name)).hexdigest()[:_NAME_TAG_DIGITS]
    fixed = len(os.fsencode(TMP_PREFIX.format(name=f"~{tag}")))
    stem = target.name
    while stem and len(os.fsencode(stem)) + fixed + _TMP_SERIAL_ROOM > limit:
        stem = stem[:-1]  # whole characters, so a multi-byte one is never split
    return TMP_PREFIX.format(name=f"{stem}~{tag}")


def _name_max(directory: Path) -> int:
    """The longest file name ``directory``'s file system accepts [bytes]."""
    try:
        return int(os.pathconf(directory, "PC_NAME_MAX"))
    except (OSError, ValueError):  # pragma: no cover - no pathconf there
        return _DEFAULT_NAME_MAX


@functools.cache
def file_mode() -> int:
    """Permissions a newly created file gets under the current umask."""
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def write_atomically(path: Path, chunks: Iterable[str]) -> int:
    """Write ``chunks`` to a temporary file beside ``path``, then ``os.replace`` it.

    ``path`` must be a regular file or a new path (:func:`output_target`). The
    temporary file, ``.NAME.kinechain-tmp-PID-N`` (:func:`tmp_prefix`), is removed on every
    error path (an exception while the chunks are generated, ``KeyboardInterrupt`` too); one
    left by a killed run (its PID no longer running) is removed by the next write
    beside it. An existing file keeps its permission bits. Returns the size [bytes].
    """
    target, mode = output_target(path)
    remove_stale_temporaries(target)
    tmp = target.parent / f"{tmp_prefix(target)}{os.getpid()}-{next(_TMP_SERIAL)}"
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(tmp, flags, 0o600)
    except OSError as exc:
        raise OutputPathError(
            f'snapshot: cannot write in "{target.parent}": {exc.strerror}; '
            "choose a directory you can write to"
        ) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            for chunk in chunks:
                f.write(chunk)
            f.flush()
            os.fsync(f.fileno())
            os.fchmod(f.fileno(), mode)
            size = os.fstat(f.fileno()).st_size
        output_target(target)  # still a regular file or absent (nothing replaced a FIFO)
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:  # pragma: no cover - already gone
            pass
        if isinstance(exc, OSError) and not isinstance(exc, KinechainError):
            raise OutputPathError(f'snapshot: cannot write "{target}": {exc}') from None
        raise
    return size


def output_target(path: Path) -> tuple[Path, int]:
    """The file to write for ``path`` (a symlink is followed) and the mode it gets.

    Raises OutputPathError (before anything is written) for a directory, device node,
    FIFO or socket, a missing or non-directory parent, or an existing file this process
    may not write.
    """
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    if not target.parent.is_dir():
        raise OutputPathError(
            f'snapshot: directory "{target.parent}" does not exist; create it or choose '
            "another path"
        )
    try:
        st = os.stat(target)
    except FileNotFoundError:
        return target, file_mode()
    except OSError as exc:
        raise OutputPathError(f'snapshot: cannot use "{target}": {exc.strerror}') from None
    if not stat_module.S_ISREG(st.st_mode):
        kind = file_kind(st.st_mode)
        fix = (
            f'pass a file path such as "{target}/snapshot.html"'
            if kind == "a directory"
            else "choose another path"
        )
        raise OutputPathError(
            f'snapshot: "{target}" is {kind}; a snapshot is written only to a regular file '
            f"or a new path: {fix}"
        )
    if not os.access(target, os.W_OK):
        raise OutputPathError(
            f'snapshot: "{target}" is not writable; change its permissions or choose another path'
        )
    return target, stat_module.S_IMODE(st.st_mode)


def pid_running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: it runs, as someone else
        return True
    return True


def remove_stale_temporaries(target: Path) -> list[Path]:
    """Remove ``.NAME.kinechain-tmp-PID-N`` files (:func:`tmp_prefix`) beside ``target`` whose
    PID is not running."""
    prefix = tmp_prefix(target)
    removed = []
    try:
        names = [n for n in os.listdir(target.parent) if n.startswith(prefix)]
    except OSError:
        return removed
    for name in names:
        pid_text = name[len(prefix) :].split("-", 1)[0]
        if not pid_text.isdigit() or pid_running(int(pid_text)):
            continue
        p = target.parent / name
        try:
            if stat_module.S_ISREG(os.lstat(p).st_mode):
                os.unlink(p)
                removed.append(p)
        except OSError:  # pragma: no cover - removed meanwhile
            pass
    return removed
