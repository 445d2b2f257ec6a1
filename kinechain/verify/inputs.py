"""The named bounds of the cross-check and the drift lab, and their seed.

The bounds are those of the command line (``kinechain check --samples``, ``--seed``,
``kinechain drift --iterations``): a call the command line accepts is accepted here too.
The arguments are checked by the converters of :mod:`kinechain.checks`.
"""

from __future__ import annotations

from typing import Any

from kinechain.checks import whole_number

__all__ = [
    "MAX_DRIFT_CHOICES",
    "MAX_DRIFT_ITERATIONS",
    "MAX_DRIFT_LAB_ITERATIONS",
    "MAX_SAMPLES",
    "MAX_SEED",
    "seed_value",
]

#: ``check(samples=...)``: most random configurations per robot (the oracle is pure
#: Python: about a second per 1000 configurations of a 7-dof arm); ``check --samples``.
MAX_SAMPLES = 100_000
#: Seeds are whole numbers from 0 to this (numpy's 64-bit seed range); ``--seed``.
MAX_SEED = 2**64 - 1
#: ``run_drift(iterations=...)``, each of ``run_lab(iterations=...)``: most iterations of
#: one run (a Python loop of 4x4 products); ``drift --iterations``.
MAX_DRIFT_ITERATIONS = 1_000_000
#: ``run_lab``: most iterations in all, ``len(dtypes) * len(cadences) * max(iterations)``
#: (what ``kinechain drift`` runs at most: 2 dtypes x 3 cadences x MAX_DRIFT_ITERATIONS).
MAX_DRIFT_LAB_ITERATIONS = 6 * MAX_DRIFT_ITERATIONS
#: ``run_lab``: most items in each of ``iterations``, ``dtypes`` and ``cadences``.
MAX_DRIFT_CHOICES = 1000


def seed_value(value: Any, name: str = "seed") -> int:
    """A seed: a whole number from 0 to :data:`MAX_SEED` (None, a bool or a float is refused:
    a run is reproducible from its seed)."""
    return whole_number(value, name, 0, MAX_SEED, "MAX_SEED")
