"""Argument types of the CLI: every value is validated by argparse, with one-line messages.

Each type is a callable ``str -> value`` that raises :class:`argparse.ArgumentTypeError`
naming the value and what to give instead: whole numbers within named bounds, finite
decimal numbers, comma lists, ``NAME=VALUE`` items, units, and paths (output files,
directories, input files).
"""

from __future__ import annotations

import argparse
import math
import os
import re
import stat
from collections.abc import Callable
from pathlib import Path
from typing import Any

from kinechain.cli.bounds import MAX_SIGMA
from kinechain.cli.text import printable, quote, short
from kinechain.constants import MAX_MAGNITUDE, UNIT_SCALE_M

__all__ = [
    "Parser",
    "UsageError",
    "directory",
    "finite",
    "input_file",
    "int_in",
    "int_list",
    "joint_item",
    "key_value",
    "names",
    "number",
    "numbers",
    "out_directory",
    "output_file",
    "output_html",
    "sigma",
    "unit",
    "utf8",
    "vector",
    "whole",
]


class UsageError(Exception):
    """A bad command line (argparse's error), printed as one line."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage block) and do not exit."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        if message.startswith("argument") and "expected one argument" in message:
            flag = message.split(":", 1)[0].split()[-1].split("/")[-1]
            message += f" (a value that starts with '-' goes after '=', e.g. {flag}=-0.1,0,0.5)"
        raise UsageError(f"{self.prog}: error: {message}")


_INT_RE = re.compile(r"[+-]?\d+", re.ASCII)  # (\d alone: any script's digits)
_FLOAT_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)


def whole(text: str) -> int:
    """A whole number written in decimal digits (no ``1e3``, no ``1_000``)."""
    s = text.strip()
    if _INT_RE.fullmatch(s):
        if len(s) > 100:  # beyond every bound (and int()'s digit limit)
            raise argparse.ArgumentTypeError(f"{short(s)} is out of range")
        return int(s)
    hint = ""
    if _FLOAT_RE.fullmatch(s) and len(s) <= 40:
        v = float(s)
        if math.isfinite(v) and v == int(v):
            hint = f" (write {int(v)})"
    raise argparse.ArgumentTypeError(f"{quote(text)} is not a whole number{hint}")


def int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: a whole number from ``lo`` to ``hi``."""

    def parse(text: str) -> int:
        n = whole(text)
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(
                f"{n} is out of range: give a whole number from {lo} to {hi}"
            )
        return n

    parse.__name__ = "whole number"
    return parse


def int_list(lo: int, hi: int) -> Callable[[str], tuple[int, ...]]:
    """An argparse type: comma-separated whole numbers, each from ``lo`` to ``hi``."""
    one = int_in(lo, hi)

    def parse(text: str) -> tuple[int, ...]:
        items = [p.strip() for p in text.split(",")]
        if not any(items):
            raise argparse.ArgumentTypeError(
                f"expected comma-separated whole numbers from {lo} to {hi}, got {quote(text)}"
            )
        if "" in items:
            raise argparse.ArgumentTypeError(
                f"an empty item in {quote(text)}; give e.g. 10,100,1000"
            )
        return tuple(one(p) for p in items)

    parse.__name__ = "list of whole numbers"
    return parse


def number(text: str, bound: float = MAX_MAGNITUDE) -> float:
    """A finite decimal number with ``|value| <= bound`` (no ``nan``, ``inf``, ``0x..``, ``1_0``)."""
    s = text.strip()
    if not _FLOAT_RE.fullmatch(s):
        if s.lower().lstrip("+-") in {"nan", "inf", "infinity"}:
            raise argparse.ArgumentTypeError(f"{quote(text)} is not a finite number")
        raise argparse.ArgumentTypeError(f"{quote(text)} is not a number")
    v = float(s)
    if not abs(v) <= bound:
        raise argparse.ArgumentTypeError(f"{short(s)} is out of range (|value| <= {bound:g})")
    return v


def finite(text: str) -> float:
    """An argparse type: one finite number."""
    return number(text)


finite.__name__ = "number"


def sigma(text: str, bound: float = MAX_SIGMA) -> float:
    """An argparse type: a one-sigma noise from 0 to ``bound`` (default :data:`MAX_SIGMA`)."""
    v = number(text, bound=math.inf)
    if not 0.0 <= v <= bound:
        raise argparse.ArgumentTypeError(
            f"{text} is out of range: give one sigma from 0 to {bound:g}"
        )
    return v


def vector(n: int, labels: str) -> Callable[[str], tuple[float, ...]]:
    """An argparse type: ``n`` finite comma-separated numbers (``labels``: ``X,Y,Z``)."""

    def parse(text: str) -> tuple[float, ...]:
        parts = [p.strip() for p in text.split(",")]
        try:
            values = tuple(number(p) for p in parts)
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(
                f"expected {n} finite comma-separated numbers {labels}, got {quote(text)} ({exc})"
            ) from None
        if len(values) != n:
            raise argparse.ArgumentTypeError(
                f"expected {n} finite comma-separated numbers {labels}, got {quote(text)}"
            )
        return values

    parse.__name__ = labels
    return parse


def numbers(text: str) -> tuple[float, ...]:
    """An argparse type: one or more finite comma-separated numbers (``--joints``)."""
    parts = [p.strip() for p in text.split(",")]
    if not any(parts):
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {quote(text)}")
    values = []
    for k, part in enumerate(parts):
        try:
            values.append(number(part))
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(f"value {k + 1} of {len(parts)}: {exc}") from None
    return tuple(values)


numbers.__name__ = "numbers"


def joint_item(text: str) -> tuple[str, float]:
    """An argparse type: ``NAME=VALUE`` with a finite VALUE."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {quote(text)}")
    try:
        return name.strip(), number(value)
    except argparse.ArgumentTypeError as exc:
        hint = (
            "; --joint takes one number (a planar joint P's three: --joint P:x=X --joint P:y=Y "
            "--joint P:yaw=YAW; every joint: --joints V1,V2,...)"
            if "," in value
            else ""
        )
        raise argparse.ArgumentTypeError(f"{name.strip()}: {exc}{hint}") from None


def key_value(text: str) -> tuple[str, str]:
    """An argparse type: ``NAME=VALUE`` with any VALUE (xacro arguments, package dirs)."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {quote(text)}")
    return name.strip(), value


def names(text: str) -> tuple[str, ...]:
    """An argparse type: comma-separated names, none empty; whitespace around each is dropped."""
    items = [p.strip() for p in text.split(",")]
    if not any(items):
        raise argparse.ArgumentTypeError(f"expected comma-separated names, got {quote(text)}")
    if "" in items:
        raise argparse.ArgumentTypeError(f"an empty name in {quote(text)}")
    return tuple(items)


def utf8(text: str) -> str:
    """An argparse type: text that is valid UTF-8 (the shell passes bytes; a page is UTF-8)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise argparse.ArgumentTypeError(f"{quote(text)} is not valid UTF-8 text") from None
    return text


def unit(text: str) -> str:
    """An argparse type: a length unit kinechain knows."""
    if text not in UNIT_SCALE_M:
        raise argparse.ArgumentTypeError(
            f"{quote(text)} is not a length unit; valid units: {', '.join(sorted(UNIT_SCALE_M))}"
        )
    return text


_FILE_KINDS = (
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISSOCK, "a socket"),
)


def _path_text(text: str) -> str:
    if not text:
        raise argparse.ArgumentTypeError("an empty path")
    if "\0" in text:
        raise argparse.ArgumentTypeError(f"{quote(text)} contains a NUL byte")
    return text


def _stat(path: Path, shown: str) -> os.stat_result | None:
    try:
        return path.stat()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{shown}: {exc.strerror}") from None


def output_file(text: str) -> str:
    """An argparse type: a new path or an existing regular file, in a writable directory."""
    path = Path(_path_text(text))
    shown = printable(text)
    st = _stat(path, shown)
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise argparse.ArgumentTypeError(
            f"{shown} is a directory; give a file path (e.g. {printable(str(path / 'out'))}...)"
        )
    for test, kind in _FILE_KINDS:
        if st is not None and test(st.st_mode):
            raise argparse.ArgumentTypeError(
                f"{shown} is {kind}, not a regular file; give a new path or a regular file"
            )
    parent = path.absolute().parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f'directory "{printable(str(parent))}" does not exist')
    if not os.access(parent, os.W_OK):
        raise argparse.ArgumentTypeError(f'directory "{printable(str(parent))}" is not writable')
    return text


def output_html(text: str) -> str:
    """An argparse type: :func:`output_file` whose name ends in ``.html`` (or ``.htm``)."""
    out = output_file(text)
    suffix = Path(text).suffix
    if suffix.lower() not in (".html", ".htm"):
        stem = Path(text).with_suffix(".html").name if suffix else Path(text).name + ".html"
        raise argparse.ArgumentTypeError(
            f"{printable(text)}: a snapshot is an HTML page; give a name ending in .html "
            f"(e.g. {printable(stem)})"
        )
    return out


def directory(text: str) -> str:
    """An argparse type: an existing directory."""
    path = Path(_path_text(text))
    if not path.is_dir():
        what = "is not a directory" if path.exists() else "does not exist"
        raise argparse.ArgumentTypeError(f'directory "{printable(text)}" {what}')
    return text


def out_directory(text: str) -> str:
    """An argparse type: an existing directory, or a new one whose nearest existing
    ancestor is a writable directory (the command creates it)."""
    path = Path(_path_text(text)).absolute()
    if path.is_dir():
        return text
    if path.exists():
        raise argparse.ArgumentTypeError(f'"{printable(text)}" exists and is not a directory')
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise argparse.ArgumentTypeError(
            f'"{printable(text)}" cannot be created: "{printable(str(ancestor))}" is not a '
            "directory"
        )
    if not os.access(ancestor, os.W_OK):
        raise argparse.ArgumentTypeError(f'directory "{printable(str(ancestor))}" is not writable')
    return text


def input_file(text: str) -> str:
    """An argparse type: an existing regular file to read."""
    path = Path(_path_text(text))
    shown = printable(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f'"{shown}" is a directory; give a file')
    if not path.is_file():
        if path.is_fifo() or path.is_socket() or path.is_char_device() or path.is_block_device():
            what = "a FIFO (named pipe)" if path.is_fifo() else "a socket or device"
            raise argparse.ArgumentTypeError(f'"{shown}" is {what}, not a file; give a file')
        raise argparse.ArgumentTypeError(f'file "{shown}" does not exist')
    return text
