"""Exit codes and the named bounds of the CLI's numeric arguments.

``check --samples``, ``--seed`` and ``drift --iterations`` take the library's own bounds
(:data:`~kinechain.verify.inputs.MAX_SAMPLES`, ``MAX_SEED``, ``MAX_DRIFT_ITERATIONS``), so a
call the command line accepts is accepted by ``check`` and ``run_lab`` too."""

from __future__ import annotations

from kinechain.verify.inputs import MAX_DRIFT_ITERATIONS, MAX_SAMPLES, MAX_SEED

__all__ = [
    "EXIT_BROKEN_PIPE",
    "EXIT_FAILED",
    "EXIT_OK",
    "EXIT_USAGE",
    "MAX_BENCH_N",
    "MAX_DRIFT_ITERATIONS",
    "MAX_SAMPLES",
    "MAX_SEED",
    "MAX_SIGMA",
    "MAX_WORKERS",
]

#: Exit codes: success, a check that failed, a user error.
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

#: Exit code when standard output is a pipe its reader closed (128 + SIGPIPE).
EXIT_BROKEN_PIPE = 141

#: ``bench --n``: most configurations (output memory is N x links x 128 bytes, twice:
#: 330 MB for Panda at this bound; N = 10^4 already amortises every per-call cost).
MAX_BENCH_N = 100_000

#: ``--joint-sigma`` [rad or m], ``--depth-sigma`` [--unit], ``--pixel-sigma`` [px]: the
#: largest one-sigma noise accepted. Far beyond any sensor; it keeps sigma^2 J J^T
#: far from float64 overflow.
MAX_SIGMA = 1e6

#: ``dataset poses --workers``: most local worker processes (each holds a robot and
#: numba's compiled kernels, about 150 MB).
MAX_WORKERS = 1024
