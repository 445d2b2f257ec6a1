"""Output files written atomically, and the temporaries of killed writers removed.

:func:`write_atomically` writes an output to a temporary beside it and renames it into
place, so a reader never sees a half-written file; on any error (or ``KeyboardInterrupt``)
the temporary is removed before the error propagates. A process killed outright
(SIGKILL, a lost machine) cannot remove its temporary, so the name says whose it is:
``{name}.kinechain-tmp-{host}-{pid}-{n}``, ``host`` a token of the machine's host name,
``pid`` the writer's process id. :func:`remove_stale` removes the temporaries of given
outputs whose writer ran on this machine and is no longer alive; a temporary of a live
process, or of another machine (a shared file system), is left alone.
"""

from __future__ import annotations

import hashlib
import itertools
import os
import re
import socket
from collections.abc import Callable, Iterable
from pathlib import Path

__all__ = ["TEMP_MARK", "remove_stale", "temporary_path", "write_atomically"]

#: What sets a kinechain temporary's name apart from its output's.
TEMP_MARK = ".kinechain-tmp-"

#: The longest file name most file systems accept [bytes] (ext4, XFS, APFS, NTFS).
NAME_MAX_BYTES = 255

_TEMP = re.compile(re.escape(TEMP_MARK) + r"([0-9a-f]{8})-(\d+)-(\d+)$")
_COUNTER = itertools.count()


def _host() -> str:
    """An 8-hex-digit token of this machine's host name (host names can be long)."""
    return hashlib.sha1(socket.gethostname().encode("utf-8", "replace")).hexdigest()[:8]


def temporary_path(dst: str | os.PathLike[str]) -> Path:
    """A fresh temporary path beside ``dst``, named for it, this machine and this process
    (the output's name is shortened so the whole name fits ``NAME_MAX_BYTES``)."""
    dst = Path(dst)
    tail = f"{TEMP_MARK}{_host()}-{os.getpid()}-{next(_COUNTER)}"
    name = os.fsencode(dst.name)[: NAME_MAX_BYTES - len(tail)]
    return dst.with_name(name.decode("utf-8", "ignore") + tail)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this machine (a zombie still counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except OSError:  # a pid beyond the system's range: not a process
        return False
    return True


def _stem_fits(temp: str, stem: str, name: str) -> bool:
    """Whether temporary ``temp`` (name part ``stem``) is one of output ``name``'s: the same
    name, or its start when the temporary's name was shortened to fit (a UTF-8 character
    cut at the end may shorten it by up to 3 bytes more)."""
    if stem == name:
        return True
    return len(os.fsencode(temp)) >= NAME_MAX_BYTES - 3 and name.startswith(stem)


def remove_stale(outputs: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """Remove the temporaries of ``outputs`` left by killed writers; the paths removed.

    A temporary is removed when it is a regular file, its name is one of the outputs' with
    :data:`TEMP_MARK`, its host token is this machine's and its process is gone; one that
    cannot be removed (another user's) is left, never an error. Each output directory is
    listed once; a directory that does not exist holds nothing to remove.
    """
    by_dir: dict[Path, set[str]] = {}
    for out in outputs:
        p = Path(out)
        by_dir.setdefault(p.parent, set()).add(p.name)
    host, removed = _host(), []
    for folder, names in by_dir.items():
        try:
            entries = list(os.scandir(folder))
        except OSError:
            continue
        for entry in entries:
            m = _TEMP.search(entry.name)
            if m is None or m.group(1) != host or _alive(int(m.group(2))):
                continue
            stem = entry.name[: m.start()]
            if any(_stem_fits(entry.name, stem, n) for n in names):
                try:
                    if not entry.is_file(follow_symlinks=False):
                        continue  # a directory or link so named is nothing kinechain wrote
                    os.unlink(entry.path)
                except OSError:  # removed first by another run, or not ours to remove
                    continue
                removed.append(Path(entry.path))
    return removed


def write_atomically(dst: str | os.PathLike[str], write: Callable[[str], None]) -> None:
    """``write(temporary)``, then rename the temporary to ``dst``; on any error the
    temporary is removed and the error raised again."""
    tmp = temporary_path(dst)
    try:
        write(str(tmp))
        os.replace(tmp, dst)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:  # never created, or already gone
            pass
        raise
