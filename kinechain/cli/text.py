"""Text for messages: argv's undecodable bytes shown as ``\\xNN``, long values shortened."""

from __future__ import annotations

__all__ = ["printable", "quote", "short"]


def printable(text: str) -> str:
    """``text`` with bytes that are not UTF-8 (argv's surrogates) shown as ``\\xNN``."""
    try:
        raw = text.encode("utf-8", "surrogateescape")
    except UnicodeEncodeError:
        return text.encode("utf-8", "backslashreplace").decode("utf-8")
    return raw.decode("utf-8", "backslashreplace")


def short(text: str, n: int = 40) -> str:
    """``text``, or its first ``n`` characters and its length when longer."""
    return text if len(text) <= n else f"{text[:n]}... ({len(text)} characters)"


def quote(text: str) -> str:
    """``text`` in quotes for a message, bytes that are not UTF-8 shown as ``\\xNN``."""
    text = short(text)
    return repr(text) if text == printable(text) else f"'{printable(text)}'"
