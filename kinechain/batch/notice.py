"""One stderr line before the batch kernels are actually compiled.

The numba kernels are compiled on first use and cached on disk (``cache=True``, in the
package's ``__pycache__`` or ``NUMBA_CACHE_DIR``); by default a call whose kernel is not
cached is served by the numpy path while a background process fills the cache
(:mod:`kinechain.compiling`, which holds the notices). Numba's event API announces a
``"numba:compile"`` event only on a cache miss (a kernel loaded from the cache triggers
none), so :func:`install` registers a listener that prints :data:`MESSAGE`, filled in for
the kernel family (``fk_batch``, ``jacobian_batch``, the one-call kernels, the camera
undistortion), once per process and family, at the start of its first compile, before the
wait, and never when every kernel comes from the cache. The measured times are in
docs/threads.md ("First use: compiling the kernels").
"""

from __future__ import annotations

import kinechain.compiling as compiling

__all__ = ["MESSAGE", "install", "notice_printed"]

#: The line printed (on stderr) before the first compile of a family's kernels, with the
#: family's ``label`` and ``estimate`` [s] filled in.
MESSAGE = compiling.COMPILE_MESSAGE

#: The kernel families (the batch layer's, and the solvers' above it, named as data): (module, or module.function, label, the measured cost of
#: a first compile [s] with an empty cache on this project's 2-core machine, docs/threads.md).
#: Kept here, not beside the kernels: editing a kernel module discards numba's cache of it.
FAMILIES = (
    ("kinechain.batch.kernels", "fk_batch", "10-40"),
    ("kinechain.batch.kernels.first_bad_value", "the joint-value scan of fk_batch and jacobian_batch", "1-3"),
    ("kinechain.batch.jacobian_kernels", "jacobian_batch", "30-70"),
    ("kinechain.batch.kernels_small", "single queries (fk, transform, at, jacobian, fk_batch of up to 8 rows)", "4-10"),
    ("kinechain.batch.pose_rows", "pose rows (pose_rows, dataset poses)", "1-3"),
    ("kinechain.ik.lm", "inverse kinematics (ik, ik_batch)", "15-40"),
    ("kinechain.ik.lm.solve_rows_parallel", "ik_batch's parallel loop (64 targets or more)", "5-15"),
)  # fmt: skip
for _module, _label, _estimate in FAMILIES:
    compiling.register(_module, _label, _estimate)


def install() -> None:
    """Register the listener (once per process)."""
    compiling.install()


def notice_printed() -> bool:
    """Whether this process printed a compile or numpy-path notice."""
    return bool(compiling.notices_printed())
