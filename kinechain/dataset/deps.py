"""Optional dependencies of the records layer, and the compiled kernel's thread count."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np

from kinechain.errors import ConfigurationError, optional_import

__all__ = [
    "INSTALL",
    "LOCAL_CLUSTER_CONFIG",
    "check_threads",
    "kernel_threads",
    "local_cluster",
    "need",
]

#: The pip command of each optional extra.
INSTALL = {"dataset": 'pip install "kinechain[dataset]"', "logs": 'pip install "kinechain[logs]"'}


#: Dask settings of the local clusters kinechain starts (``kinechain dataset poses
#: --workers``): no statistical profiler in the workers (a thread that samples every
#: thread's stack, holding the GIL, for the dashboard's profile page, which nobody reads
#: on a cluster started for one command).
LOCAL_CLUSTER_CONFIG = {"distributed.worker.profile.enabled": False}


def local_cluster(n_workers: int, processes: bool, silence_logs: int) -> Any:
    """A ``distributed.LocalCluster`` of ``n_workers`` worker processes of one thread each
    (``processes``), or one in-process worker with a thread per core, started under
    :data:`LOCAL_CLUSTER_CONFIG` (the workers take the settings when they start)."""
    import os

    distributed = need("distributed")
    with need("dask").config.set(LOCAL_CLUSTER_CONFIG):
        return distributed.LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1 if processes else os.cpu_count() or 1,
            processes=processes,
            dashboard_address=":0",
            silence_logs=silence_logs,
        )


def need(module: str, extra: str = "dataset") -> Any:
    """Import ``module`` or raise :class:`MissingDependencyError`, one line naming the extra
    to install (:func:`kinechain.errors.optional_import`); ``extra`` names the package that
    needs it (``kinechain.dataset``, ``kinechain.logs``)."""
    return optional_import(module, f"kinechain.{extra}", extra)


def check_threads(n: Any) -> None:
    """Refuse a ``kernel_threads`` that is neither ``None`` nor a whole number >= 1."""
    if n is None:
        return
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigurationError(
            f"kernel_threads must be a whole number >= 1 (or None: numba's own setting), got {n!r}"
        )


@contextlib.contextmanager
def kernel_threads(n: int | None) -> Iterator[None]:
    """Run the compiled FK kernel on ``n`` threads in this (calling) thread.

    ``None`` leaves numba's setting; without numba (the numpy backend) nothing changes.
    Anything but ``None`` or a whole number >= 1 is a ConfigurationError.
    """
    check_threads(n)
    if n is None:
        yield
        return
    try:
        import numba
    except ImportError:  # pragma: no cover - the numpy backend has no threads
        yield
        return
    old = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(old)
