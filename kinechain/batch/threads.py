"""Which numba threading layer the batch kernels run on, one parallel region at a time,
and what a forked child may do (see ``docs/threads.md``).

Unless the user chose a numba threading layer (``NUMBA_THREADING_LAYER`` or
``NUMBA_THREADING_LAYER_PRIORITY`` in the environment, or ``numba.config.THREADING_LAYER``
set before importing kinechain), :func:`select_layer` selects :data:`THREADING_LAYER`
(``workqueue``: built into numba, fork-safe, needs no library) before any parallel
compilation. No layer is entered by two threads at once: the parallel kernel runs under
:func:`parallel_region`, a non-blocking lock; a thread that finds it busy runs the serial
kernel on its own thread instead of waiting. In a child forked from a process whose
parallel layer was started and is not fork-safe (``omp``: GNU OpenMP; ``tbb`` when forked
off another thread), every batch runs the serial kernel: same results, no hang.

Numba's public :func:`numba.threading_layer` raises ``ValueError`` until a parallel region
has started; :func:`threading_layer` turns that into ``None`` (no private numba state is
read).

Importing this module raises ``ImportError`` when numba is missing.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import numba

__all__ = [
    "FORK_SAFE_LAYERS",
    "THREADING_LAYER",
    "parallel_allowed",
    "parallel_region",
    "select_layer",
    "threading_layer",
]

#: The numba threading layer kinechain selects when the user has chosen none: built
#: into every numba, fork-safe (it re-creates its pool in a forked child), not
#: thread-safe (the lock below keeps it to one thread at a time).
THREADING_LAYER = "workqueue"
#: Layers whose pool survives ``fork``: a forked child may run the parallel kernel.
FORK_SAFE_LAYERS = frozenset({"workqueue"})
#: Environment variables by which the user chooses numba's threading layer.
_LAYER_ENV = ("NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY")

#: Held by the one thread inside the parallel kernel; taken without blocking.
_PARALLEL_LOCK = threading.Lock()
#: False in a child forked after a fork-unsafe layer started (serial kernel only).
_FORK_STATE = {"parallel": True}


def threading_layer() -> str | None:
    """The numba threading layer in use, or ``None`` before any parallel region started."""
    try:
        return str(numba.threading_layer())
    except ValueError:  # numba: "Threading layer is not initialized."
        return None


def _user_chose_layer() -> bool:
    if any(name in os.environ for name in _LAYER_ENV):
        return True
    return str(numba.config.THREADING_LAYER).lower() != "default"


def select_layer() -> None:
    """Select :data:`THREADING_LAYER` unless the user chose a layer or one already runs.

    Called on import and again before each parallel call (numba re-reads its
    configuration from the environment when a ``NUMBA_*`` variable changes).
    """
    if threading_layer() is not None or _user_chose_layer():
        return
    numba.config.THREADING_LAYER = THREADING_LAYER


def parallel_allowed() -> bool:
    """Whether this process may run the parallel kernel (``False`` in a child forked
    after a fork-unsafe threading layer started, see :data:`FORK_SAFE_LAYERS`)."""
    return _FORK_STATE["parallel"]


@contextmanager
def parallel_region() -> Iterator[bool]:
    """Yield whether the caller may run the parallel kernel now: this process allows it,
    no other thread is inside it (the lock is taken without blocking and held for the
    block), and numba has more than one thread. On ``False`` run the serial kernel."""
    if not _FORK_STATE["parallel"]:
        yield False
        return
    lock = _PARALLEL_LOCK
    if not lock.acquire(blocking=False):  # busy: this thread runs the serial kernel
        yield False
        return
    try:
        select_layer()
        yield numba.get_num_threads() > 1
    finally:
        lock.release()


def _after_fork_in_child() -> None:
    """In a forked child: a fresh lock (a thread of the parent may have held it) and,
    when the parent had started a fork-unsafe layer, the serial kernel from now on."""
    global _PARALLEL_LOCK
    _PARALLEL_LOCK = threading.Lock()
    layer = threading_layer()
    if layer is not None and layer not in FORK_SAFE_LAYERS:
        _FORK_STATE["parallel"] = False


select_layer()
if hasattr(os, "register_at_fork"):  # pragma: no branch - POSIX
    os.register_at_fork(after_in_child=_after_fork_in_child)
