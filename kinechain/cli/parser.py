"""The ``kinechain`` argument parser, built from each command module's registration."""

from __future__ import annotations

import argparse

import kinechain.version as version
from kinechain.cli.args import Parser
from kinechain.cli.commands_calibration import add_calibration_commands
from kinechain.cli.commands_data import add_data_commands
from kinechain.cli.commands_ik import add_ik_command
from kinechain.cli.commands_robot import add_robot_commands
from kinechain.cli.commands_sensing import add_sensing_commands
from kinechain.cli.commands_snapshot import add_snapshot_command
from kinechain.cli.commands_verify import add_verify_commands
from kinechain.cli.help import HelpFormatter

__all__ = ["build_parser", "common_options"]


def common_options() -> argparse.ArgumentParser:
    """Options every subcommand takes after its name too (``kinechain fk ur5 --debug``)."""
    common = argparse.ArgumentParser(add_help=False)
    for flag, text in GLOBAL_HELP.items():
        # main takes these flags out of argv before parsing: listed here for --help
        common.add_argument(flag, action="store_true", default=argparse.SUPPRESS, help=text)
    return common


#: The global flags (``main`` reads them anywhere before a ``--``) and their help.
GLOBAL_HELP = {
    "--debug": "show the traceback of an error",
    "--verbose": "print in full the warnings about files you did not choose (the registry's "
    "files of a listing, SRDF states other than --config's), not their one-line summary",
    "--quiet": "leave out the warnings about files you did not choose (warnings about your "
    "own input still print)",
}


def _version() -> str:
    return f"kinechain {version.__version__}"


def build_parser() -> Parser:
    """The whole parser: top-level options and every subcommand."""
    parser = Parser(
        prog="kinechain",
        description="Frame-labelled SE(3) chains and forward kinematics on Pinocchio.",
        formatter_class=HelpFormatter,
    )
    for flag, text in GLOBAL_HELP.items():
        parser.add_argument(flag, action="store_true", help=text)
    parser.add_argument(
        "--version", action="version", version=_version(), help="print the version and exit"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    common = common_options()
    add_verify_commands(sub, common)
    add_robot_commands(sub, common)
    add_ik_command(sub, common)
    add_snapshot_command(sub, common)
    add_sensing_commands(sub, common)
    add_data_commands(sub, common)
    add_calibration_commands(sub, common)
    return parser
