"""Subcommand parsers with one help format: every option explains itself, defaults shown."""

from __future__ import annotations

import argparse
from typing import Any

from kinechain.cli.args import Parser

__all__ = ["HelpFormatter", "add_command", "add_flag", "add_json", "add_robot_command"]

ROBOT_METAVAR = "ROBOT|URDF_PATH"
ROBOT_HELP = "a registry robot or a URDF file"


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


def add_robot_command(
    sub: Any,
    name: str,
    help_text: str,
    common: argparse.ArgumentParser,
    robot_help: str = ROBOT_HELP,
) -> Parser:
    """:func:`add_command` whose first positional is ``robot``: a registry name or a URDF
    file (``ROBOT|URDF_PATH``), explained by ``robot_help``."""
    p = add_command(sub, name, help_text, common)
    p.add_argument("robot", metavar=ROBOT_METAVAR, help=robot_help)
    return p


def add_flag(p: argparse.ArgumentParser, flag: str, help_text: str) -> None:
    """An option without a value (``--json``, ``--degrees``): False unless given."""
    p.add_argument(flag, action="store_true", help=help_text)


def add_json(p: argparse.ArgumentParser, what: str = "the result") -> None:
    """``--json``: print ``what`` as JSON on stdout instead of the text table."""
    add_flag(p, "--json", f"print {what} as JSON instead of text")
