"""Warnings on the command line: about what the user chose, in full; about what they did not
choose, in one summary line.

A robot's warnings are about the files it was read from. Those the user chose (the robot
file named on the command line, the SRDF state asked for with ``--config``) are printed in
full, one ``warning: ...`` line each. Those the user did not choose (every registry file a
listing reads, the SRDF states other than the one asked for, an SRDF found beside the robot
file and not used) are counted and summarised in one line at the end of the command:
``warning: 30 warnings about the registry's files; --verbose shows them``. The global
``--verbose`` prints them in full instead, and ``--quiet`` leaves them out (warnings about
the user's own input still print).
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterable, Iterator
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

from kinechain.cli.output import say

__all__ = [
    "NORMAL",
    "QUIET",
    "VERBOSE",
    "WarningReport",
    "command_report",
    "current_report",
    "report_robot_warnings",
    "unasked_about",
]

#: Verbosity levels: ``--quiet``, the default, ``--verbose``.
QUIET, NORMAL, VERBOSE = -1, 0, 1

#: What the summary line calls the warnings of a registry listing.
REGISTRY_FILES = "the registry's files"

#: A warning about an SRDF file: ``FILE.srdf[:LINE]: [state "NAME"...]``.
_SRDF_WARNING = re.compile(r'^(?P<file>.+?\.srdf)(?::\d+)?: (?:state "(?P<state>[^"]*)")?')

#: States a summary line names before it only counts them.
_MAX_NAMED_STATES = 5


@dataclass
class WarningReport:
    """The warnings of one CLI command: printed, held for the summary, or dropped.

    ``verbosity`` is :data:`QUIET`, ``NORMAL`` or :data:`VERBOSE`. ``held`` maps what the
    warnings are about (``"the registry's files"``) to how many there were, in order;
    ``states`` the SRDF states they named. One command owns one report.
    """

    verbosity: int = NORMAL
    held: dict[str, int] = field(default_factory=dict)
    states: dict[str, list[str]] = field(default_factory=dict)

    def chosen(self, message: str) -> None:
        """A warning about what the user chose: always printed in full."""
        say(f"warning: {message}")

    def unasked(self, message: str, about: str, state: str | None = None) -> None:
        """A warning about something the user did not choose (``about`` names it)."""
        if self.verbosity == VERBOSE:
            say(f"warning: {message}")
        elif self.verbosity == NORMAL:
            self.held[about] = self.held.get(about, 0) + 1
            names = self.states.setdefault(about, [])
            if state is not None and state not in names:
                names.append(state)

    def flush(self) -> None:
        """Print one summary line per kind of held warning, then forget them."""
        for about, n in self.held.items():
            states = self.states.get(about, [])
            named = ", ".join(states[:_MAX_NAMED_STATES])
            if len(states) > _MAX_NAMED_STATES:
                named += f", ... ({len(states) - _MAX_NAMED_STATES} more)"
            tail = f" ({named})" if named else ""
            counted = "1 warning" if n == 1 else f"{n} warnings"
            them = "it" if n == 1 else "them"
            say(f"warning: {counted} about {about}{tail}; --verbose shows {them}")
        self.held.clear()
        self.states.clear()


#: The report of the command running in this context (``main`` sets it for one command).
_CURRENT: ContextVar[WarningReport | None] = ContextVar("kinechain_cli_report", default=None)


@contextlib.contextmanager
def command_report(verbosity: int) -> Iterator[WarningReport]:
    """The report of one command: current while it runs (for :func:`current_report`); the
    caller flushes it when the command succeeds (an error stays one line)."""
    report = WarningReport(verbosity)
    token = _CURRENT.set(report)
    try:
        yield report
    finally:
        _CURRENT.reset(token)


def current_report() -> WarningReport:
    """The running command's report; outside a command (a direct call), one that prints
    every warning at once, as nothing would flush a summary."""
    report = _CURRENT.get()
    return report if report is not None else WarningReport(VERBOSE)


def unasked_about(warning: str, config: str | None, srdf_chosen: bool) -> tuple[str, str] | None:
    """``(about, state)`` when ``warning`` is about an SRDF state other than ``config`` (the
    ``--config`` asked for), or about an SRDF the user did not give (``srdf_chosen``) and no
    state was asked for; ``None`` for a warning about what the user chose."""
    m = _SRDF_WARNING.match(warning)
    if m is None:
        return None
    state = m["state"]
    if state is not None:
        return None if state == config else ("SRDF states not asked for", state)
    if config is not None or srdf_chosen:
        return None
    return "an SRDF found beside the robot file", ""


def report_robot_warnings(
    warnings: Iterable[str], args: Any, *, chosen: bool, words: Any = str
) -> None:
    """Sort a robot's warnings (``words`` puts each in the CLI's words) into ``args``'s
    report: all unasked for a robot the user did not name (a listing), else by
    :func:`unasked_about`."""
    report = current_report()
    config = getattr(args, "config", None)
    srdf_chosen = getattr(args, "srdf", None) is not None
    for warning in warnings:
        text = words(str(warning))
        if not chosen:
            report.unasked(text, REGISTRY_FILES)
            continue
        about = unasked_about(str(warning), config, srdf_chosen)
        if about is None:
            report.chosen(text)
        else:
            report.unasked(text, about[0], about[1] or None)
