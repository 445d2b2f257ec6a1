"""The ``kinechain`` command line: argparse subcommands, one function each.

``main(argv=None) -> int`` is the entry point of the ``kinechain`` console script
and of ``python -m kinechain``. The package: :mod:`~kinechain.cli.args` (argument
types), :mod:`~kinechain.cli.output` (stdout guarding, JSON), :mod:`~kinechain.cli.errors`
(library messages in the CLI's words), :mod:`~kinechain.cli.joints` (robots and joint
values), :mod:`~kinechain.cli.report` (warnings in full or summarised),
:mod:`~kinechain.cli.sensors` (the sensor of a call), :mod:`~kinechain.cli.robot_info`
(``kinechain robots ROBOT``), ``commands_*`` (one function per subcommand, with its
parser), and :mod:`~kinechain.cli.parser`.

Its promise: every user error prints exactly one line on stderr,
``kinechain COMMAND: error: MESSAGE``, and exits 2 (:data:`EXIT_USAGE`). User errors
are a :class:`KinechainError` raised by the library, a bad argument (every numeric
argument is validated by argparse: whole numbers within named bounds, finite floats,
comma lists), and any ``OSError`` (a directory or an unwritable path given as an output,
a full disk, standard output that cannot be written). Messages name CLI flags
(``--no-check-limits``, ``--unit mm``), never the Python keywords the library's
messages name. ``--debug`` (before or after the subcommand) shows the traceback
instead.

Warnings go to stderr as ``warning: ...`` lines, each once (the library's Python warnings of
category :class:`~kinechain.errors.KinechainWarning` are ignored while a command runs: the
CLI prints the same text from the results). Warnings about files the user did not choose
(a listing's registry files, SRDF states other than ``--config``'s) are summarised in one
line; ``--verbose`` prints them in full, ``--quiet`` leaves them out
(:mod:`~kinechain.cli.report`).

A closed pipe on standard output (``kinechain fk tiago_dual --json | head``) is not an
error: the command stops quietly, prints nothing on stderr and exits
:data:`EXIT_BROKEN_PIPE` (141 = 128 + SIGPIPE, the status a shell reports for a Unix
tool that SIGPIPE ended, so ``set -o pipefail`` scripts see the same as with ``cat``).
Standard output is then redirected to ``os.devnull``, as Python's documentation on
SIGPIPE recommends, so the interpreter's final flush does not fail again.

A failed ``kinechain check`` or an untrusted ``resolve --allow-untrusted`` exits 1.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Sequence
from typing import Any

import kinechain.compiling as compiling
from kinechain.cli.args import UsageError
from kinechain.cli.bounds import EXIT_BROKEN_PIPE, EXIT_USAGE
from kinechain.cli.errors import kinechain_message, os_message
from kinechain.cli.output import GuardedStdout, StdoutError, say, silence
from kinechain.cli.parser import build_parser
from kinechain.cli.report import NORMAL, QUIET, VERBOSE, command_report
from kinechain.cli.sensors import user_names
from kinechain.cli.text import printable
from kinechain.errors import KinechainError, KinechainWarning

__all__ = ["main"]


#: The global flags taken anywhere before a ``--``, before or after the subcommand.
GLOBAL_FLAGS = ("--debug", "--verbose", "--quiet")


def split_flags(argv: Sequence[str]) -> tuple[list[str], set[str]]:
    """``argv`` without the :data:`GLOBAL_FLAGS`, and which of them were there: each is
    taken anywhere before a ``--``, before or after the subcommand (the subcommands list
    them in ``--help``)."""
    argv = list(argv)
    end = argv.index("--") if "--" in argv else len(argv)
    kept = [a for a in argv[:end] if a not in GLOBAL_FLAGS] + argv[end:]
    return kept, {a for a in argv[:end] if a in GLOBAL_FLAGS}


def split_debug(argv: Sequence[str]) -> tuple[list[str], bool]:
    """``argv`` without its global flags, and whether ``--debug`` was among them."""
    kept, flags = split_flags(argv)
    return kept, "--debug" in flags


def _verbosity(flags: set[str]) -> int:
    if {"--verbose", "--quiet"} <= flags:
        raise UsageError("kinechain: error: give --verbose or --quiet, not both")
    return VERBOSE if "--verbose" in flags else QUIET if "--quiet" in flags else NORMAL


def _run(argv: list[str], state: dict[str, Any]) -> int:
    """Parse and run; ``state`` receives the parsed namespace for error messages. The
    summary of the warnings the user did not choose is printed when the command succeeds
    (a failed command's error stays one line)."""
    verbosity = _verbosity(state["flags"])
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
    except SystemExit as exc:  # --help or --version printed its text
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    if extra:
        shown = " ".join(printable(a) for a in extra)
        raise UsageError(f"kinechain {args.command}: error: unrecognized arguments: {shown}")
    state["args"] = args
    with command_report(verbosity) as report:
        code = int(args.func(args))
        report.flush()
    return code


def _prefix(state: dict[str, Any]) -> str:
    command = getattr(state["args"], "command", None)
    return f"kinechain {command}" if command else "kinechain"


def _failed(exc: Exception, state: dict[str, Any], real_stdout: Any) -> int:
    """The exit code of a failed command, after its one line on stderr."""
    if isinstance(exc, UsageError):
        say(str(exc))
        return EXIT_USAGE
    if state["debug"]:
        raise exc.error if isinstance(exc, StdoutError) else exc
    if isinstance(exc, StdoutError):
        silence(real_stdout)
        if isinstance(exc.error, BrokenPipeError):
            return EXIT_BROKEN_PIPE
        reason = exc.error.strerror or str(exc.error)
        say(f"{_prefix(state)}: error: cannot write to standard output: {reason}")
    elif isinstance(exc, KinechainError):
        message = user_names(kinechain_message(exc, state["args"]), state["args"])
        say(f"{_prefix(state)}: error: {message}")
    else:
        say(f"{_prefix(state)}: error: {os_message(exc, state['args'])}")  # type: ignore[arg-type]
    return EXIT_USAGE


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 a check failed, 2 a user error,
    141 standard output closed by its reader). See the module docstring."""
    argv, flags = split_flags(sys.argv[1:] if argv is None else argv)
    state: dict[str, Any] = {"args": None, "debug": "--debug" in flags, "flags": flags}
    real_stdout = sys.stdout
    if real_stdout is not None:
        sys.stdout = GuardedStdout(real_stdout)  # type: ignore[assignment]
    try:
        with warnings.catch_warnings():
            # the CLI prints the library's warnings from the results' .warnings, once each
            warnings.simplefilter("ignore", KinechainWarning)
            with compiling.never_wait():  # a command never waits for numba's compiler
                code = _run(argv, state)
        if sys.stdout is not None:
            sys.stdout.flush()
        return code
    except (UsageError, StdoutError, KinechainError, OSError) as exc:
        return _failed(exc, state, real_stdout)
    finally:
        if real_stdout is not None:
            sys.stdout = real_stdout
