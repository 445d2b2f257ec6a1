"""The compile policy's parts that need no compile: the policy's table, its environment
variable, and the background build's lock file (a live pid holds it, a dead one's is
removed)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import kinechain.compiling as compiling
from kinechain.errors import ConfigurationError


def test_the_policy_table():
    """Loaded or cached kernels, an unreadable cache and ``inline`` run compiled; a cache
    miss builds in the background where a cache directory is writable, else compiles inline
    (a library call) or serves numpy (the command line); ``never`` always serves numpy."""
    decide = compiling.decide
    for mode in compiling.MODES:
        assert decide(mode, True, False, True) == "compiled"
        assert decide(mode, None, True, True) == "compiled"
    assert decide("inline", False, True, True) == "compiled"
    assert decide("background", False, True, False) == "build"
    assert decide("background", False, True, True) == "build"
    assert decide("background", False, False, False) == "compiled"
    assert decide("background", False, False, True) == "numpy"
    assert decide("never", False, True, False) == "numpy"


def test_an_unknown_policy_names_the_variable_and_its_values(monkeypatch):
    monkeypatch.setenv("KINECHAIN_COMPILE", "sometimes")
    with pytest.raises(ConfigurationError, match="KINECHAIN_COMPILE='sometimes' is not a compile policy; set it to one of background, inline, never"):  # fmt: skip
        compiling.compile_mode()
    for value, mode in (("", "background"), (" Never ", "never"), ("inline", "inline")):
        monkeypatch.setenv("KINECHAIN_COMPILE", value)
        assert compiling.compile_mode() == mode
    monkeypatch.delenv("KINECHAIN_COMPILE")
    assert compiling.compile_mode() == "background"


def test_the_lock_is_held_by_a_live_pid_and_freed_from_a_dead_one(tmp_path: Path):
    lock = str(tmp_path / compiling.LOCK_NAME)
    assert compiling.lock_holder(lock) is None
    assert compiling.acquire_lock(lock, os.getpid())
    assert compiling.lock_holder(lock) == os.getpid()
    assert not compiling.acquire_lock(lock, os.getpid())  # held by a live process
    compiling.release_lock(lock, os.getpid() + 1)  # not its holder: kept
    assert compiling.lock_holder(lock) == os.getpid()
    compiling.release_lock(lock, os.getpid())
    assert not os.path.exists(lock)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    Path(lock).write_text(dead.stdout.strip())
    assert compiling.lock_holder(lock) is None and not os.path.exists(lock)  # stale: removed
    Path(lock).write_text(dead.stdout.strip())
    assert compiling.acquire_lock(lock, os.getpid())  # a stale lock does not block
    assert Path(lock).read_text() == str(os.getpid())
    Path(lock).write_text("not a pid")
    assert compiling.lock_holder(lock) is None and not os.path.exists(lock)
