"""Run one xacro expansion in a child process, within kinechain's bounds.

Expanding xacro runs the file's code, so it never runs in the caller's process: the child
(:mod:`kinechain.urdf.xacro_child`, started as ``python -I -S``) gets a JSON request on
stdin and answers on stdout. What is bounded, and how:

* wall time: :data:`~kinechain.constants.XACRO_TIMEOUT_S` [s]; past it the child's whole
  process group is killed;
* memory: :data:`~kinechain.constants.XACRO_MAX_MEMORY_BYTES` [bytes] of address space
  (``RLIMIT_AS`` in the child; not enforced where the platform lacks it, e.g. macOS);
* output: the expanded text at most ``max_output_bytes`` (``MAX_URDF_BYTES``), and every
  file the child writes, its stdout included, at most that plus
  :data:`~kinechain.constants.XACRO_MAX_REPORT_BYTES` (``RLIMIT_FSIZE``);
* environment: the child starts with only ``LD_LIBRARY_PATH`` / ``DYLD_LIBRARY_PATH``
  (what the interpreter may need to start) and empties ``os.environ`` before xacro runs.

Not bounded: what the file's code may read or do inside those limits if it escapes
xacro's namespace (it runs with the user's rights); this is containment, not a sandbox.
On Windows (no ``resource``, no process groups) only the wall-time and output bounds hold.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from kinechain.errors import XacroError, missing_dependency

__all__ = ["XacroBounds", "CHILD_SCRIPT", "run_child"]

#: The child script, run by path (so the child never imports kinechain).
CHILD_SCRIPT = Path(__file__).with_name("xacro_child.py")
#: Environment variables the child interpreter may need to start; nothing else is passed.
_START_ENV = ("LD_LIBRARY_PATH", "DYLD_LIBRARY_PATH", "SYSTEMROOT")


@dataclass(frozen=True)
class XacroBounds:
    """The bounds of one expansion: ``timeout_s`` [s], ``max_memory_bytes`` [bytes] of
    address space, ``max_output_bytes`` [bytes] of expanded text, ``max_report_bytes``
    [bytes] of report (warnings, includes) beside it."""

    timeout_s: float
    max_memory_bytes: int
    max_output_bytes: int
    max_report_bytes: int


def _request(request: dict[str, Any], bounds: XacroBounds) -> bytes:
    path = [p for p in sys.path if isinstance(p, str) and os.path.isabs(p)]
    return json.dumps(
        {
            **request,
            "sys_path": path,
            "max_memory_bytes": bounds.max_memory_bytes,
            "max_output_bytes": bounds.max_output_bytes,
            "max_file_bytes": bounds.max_output_bytes + bounds.max_report_bytes,
            "max_cpu_s": math.ceil(bounds.timeout_s) + 1,
        }
    ).encode("utf-8")


def _kill(proc: subprocess.Popen[bytes]) -> None:
    """Kill the child and whatever it started (its own process group), then reap it."""
    killpg = getattr(os, "killpg", None)  # POSIX; elsewhere the child alone
    try:
        if killpg is None:
            raise ProcessLookupError
        killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()
    proc.wait()


def _read(stream: IO[bytes], limit: int) -> bytes:
    stream.seek(0)
    return stream.read(limit)


def _crash(source: str, proc: subprocess.Popen[bytes], err: bytes, bounds: XacroBounds) -> str:
    """The message of a child that ended without a report."""
    code = proc.returncode
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        why = {
            "SIGXCPU": "it used more CPU time than the wall-time bound XACRO_TIMEOUT_S",
        }.get(name, f"it was killed by {name}")
    else:
        why = f"it exited with status {code}"
    tail = " ".join(err.decode("utf-8", "replace").split())[-300:]
    if "File too large" in tail:  # EFBIG: Python ignores SIGXFSZ, so RLIMIT_FSIZE fails writes
        why += (
            f": it wrote more than {bounds.max_output_bytes + bounds.max_report_bytes} bytes "
            "(the output bound, MAX_URDF_BYTES + XACRO_MAX_REPORT_BYTES)"
        )
    return f"{source}: xacro: the expansion process ended without a result: {why}" + (
        f" ({tail})" if tail else ""
    )


def run_child(request: dict[str, Any], bounds: XacroBounds, source: str) -> tuple[dict, str]:
    """Expand in a child process: ``(report, expanded text)``.

    ``request`` holds ``source`` (a path or ``None``), ``text`` (xacro text or ``None``),
    ``args``, ``mapping``, ``roots`` and ``allowed`` (directories). A timeout, or a child
    that dies without a report, is a :class:`~kinechain.errors.XacroError` naming ``source``.
    """
    env = {k: os.environ[k] for k in _START_ENV if k in os.environ}
    argv = [sys.executable, "-I", "-S", "-X", "utf8", str(CHILD_SCRIPT)]
    limit = bounds.max_output_bytes + bounds.max_report_bytes
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        try:
            proc = subprocess.Popen(
                argv, stdin=subprocess.PIPE, stdout=out, stderr=err, env=env,
                start_new_session=True, close_fds=True,
            )  # fmt: skip
        except OSError as exc:  # no interpreter at sys.executable, no process left to start
            raise XacroError(
                f"{source}: xacro: cannot start the expansion process ({argv[0] or '<empty>'}, "
                f"sys.executable): {exc.strerror or exc}; expanding xacro needs a Python "
                "interpreter to run it in"
            ) from None
        try:
            proc.communicate(_request(request, bounds), timeout=bounds.timeout_s)
        except subprocess.TimeoutExpired:
            _kill(proc)
            raise XacroError(
                f"{source}: xacro: the expansion did not finish within XACRO_TIMEOUT_S = "
                f"{bounds.timeout_s:g} s (the wall-time bound); its macros or includes may "
                "multiply without end"
            ) from None
        except BaseException:
            _kill(proc)
            raise
        data, errors = _read(out, limit + 1), _read(err, 4096)
    header, newline, text = data.partition(b"\n")
    try:
        report = json.loads(header) if newline else None
    except ValueError:
        report = None
    if not isinstance(report, dict) or proc.returncode != 0:  # a report, then a failed write
        raise XacroError(_crash(source, proc, errors, bounds))
    if report.get("kind") == "no_xacro":
        reason = f" in the child process ({report.get('message')})"
        raise missing_dependency("xacro", f"{source}: expanding xacro", reason=reason)
    return report, text.decode("utf-8", "replace")
