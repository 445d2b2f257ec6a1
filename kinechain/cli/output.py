"""What the CLI writes: guarded standard output, one-line stderr messages, JSON.

A failed write to standard output becomes a :class:`StdoutError` (told apart from a
failed output file); :func:`silence` points a closed stdout at ``os.devnull`` so the
interpreter's final flush does not fail again.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any

import numpy as np

from kinechain.cli.text import printable

__all__ = [
    "GuardedStdout",
    "StdoutError",
    "pose_json",
    "print_json",
    "say",
    "silence",
]


class StdoutError(Exception):
    """Writing to standard output failed; ``error`` is the ``OSError``."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


class GuardedStdout:
    """``sys.stdout`` while a command runs: a failed write or flush becomes a
    :class:`StdoutError`, and text the stream cannot encode is written with ``\\xNN``
    escapes instead of failing."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            try:
                return self._stream.write(text)
            except UnicodeEncodeError:
                encoding = getattr(self._stream, "encoding", None) or "utf-8"
                safe = printable(text).encode(encoding, "backslashreplace").decode(encoding)
                return self._stream.write(safe)
        except OSError as exc:
            raise StdoutError(exc) from exc

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            raise StdoutError(exc) from exc

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def silence(stream: Any) -> None:
    """Point ``stream``'s file descriptor at ``os.devnull``: what is still buffered for
    it (flushed at interpreter exit) then goes nowhere instead of failing again."""
    try:
        fd = stream.fileno()
        devnull = os.open(os.devnull, os.O_WRONLY)
    except (AttributeError, OSError, ValueError):
        return  # not a real file (an in-process capture): nothing is flushed at exit
    os.dup2(devnull, fd)
    os.close(devnull)


def say(line: str) -> None:
    """One line on stderr; a stderr that cannot be written is not an error of its own."""
    if sys.stderr is None:
        return
    try:
        print(printable(line), file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def print_json(obj: Any) -> None:
    """``obj`` as indented JSON on stdout (no NaN: they are ``null`` by the caller)."""
    print(json.dumps(obj, indent=2, allow_nan=False))


def pose_json(T: Any) -> dict[str, Any]:
    """A Transform as JSON: matrix (4x4), translation [m] and quaternion (x, y, z, w)."""
    return {
        "matrix": np.asarray(T.matrix).tolist(),
        "translation": np.asarray(T.translation).tolist(),
        "quaternion_xyzw": T.quaternion_xyzw().tolist(),
    }
