"""One stderr line when the batch kernels are actually being compiled.

The numba kernels are compiled on first use and cached on disk (``cache=True``, in the
package's ``__pycache__`` or ``NUMBA_CACHE_DIR``). A fresh install compiles each kernel
once, on the first call that needs it, and later processes load it from the cache; the
measured times are in docs/threads.md ("First use: compiling the kernels").
Numba's event API announces a ``"numba:compile"`` event only on a cache miss (a kernel
loaded from the cache triggers none), so :func:`install` registers a listener that prints
:data:`MESSAGE` once per process, at the start of the first compile of a kernel defined in
``kinechain.batch``, before the wait, and never when every kernel comes from the cache.
"""

from __future__ import annotations

import sys
import threading
from typing import Any

from numba.core import event

__all__ = ["MESSAGE", "install", "notice_printed"]

#: The line printed (on stderr) before the first compile of the batch kernels.
MESSAGE = (
    "kinechain: compiling batch kernels on first use (3-15 s per kernel); they are cached on "
    "disk for later runs"
)
#: Modules whose numba kernels the notice is about.
_PREFIX = "kinechain.batch."

_STATE = {"printed": False, "installed": False}
_LOCK = threading.Lock()


class _CompileNotice(event.Listener):
    """Prints :data:`MESSAGE` at the start of the first kinechain.batch compile."""

    def on_start(self, ev: Any) -> None:
        data = ev.data or {}
        func = getattr(data.get("dispatcher"), "py_func", None)
        if not str(getattr(func, "__module__", "")).startswith(_PREFIX):
            return
        with _LOCK:
            if _STATE["printed"]:
                return
            _STATE["printed"] = True
        print(MESSAGE, file=sys.stderr, flush=True)

    def on_end(self, ev: Any) -> None:
        """Nothing to do when a compile ends."""


def install() -> None:
    """Register the listener (once per process)."""
    with _LOCK:
        if _STATE["installed"]:
            return
        _STATE["installed"] = True
    event.register("numba:compile", _CompileNotice())


def notice_printed() -> bool:
    """Whether this process printed :data:`MESSAGE`."""
    return _STATE["printed"]
