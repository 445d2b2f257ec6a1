"""Subcommand parsers with one help format: every option explains itself, defaults shown."""

from __future__ import annotations

import argparse
from typing import Any

from kinechain.cli.args import Parser

__all__ = ["HelpFormatter", "add_command", "add_json"]


class HelpFormatter(argparse.HelpFormatter):
    """Appends ``(default: X)`` to an option's help unless it already names its default."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text or not action.option_strings:
            return text
        if action.default in (None, False, argparse.SUPPRESS):
            return text
        return text + " (default: %(default)s)"


def add_command(sub: Any, name: str, help_text: str, common: argparse.ArgumentParser) -> Parser:
    """A subcommand parser taking the common options, in :class:`HelpFormatter`'s format."""
    return sub.add_parser(
        name,
        parents=[common],
        help=help_text,
        description=help_text,
        formatter_class=HelpFormatter,
    )


def add_json(p: argparse.ArgumentParser, what: str = "the result") -> None:
    """``--json``: print ``what`` as JSON on stdout instead of the text table."""
    p.add_argument("--json", action="store_true", help=f"print {what} as JSON instead of text")
