"""The numerical-drift lab: how fast does a transform leave SE(3) when it is
multiplied by itself and by its inverse over and over?

The lab builds one rigid 4x4 transform (a rotation of ``angle_deg`` about a
seeded random axis plus a seeded random translation) and iterates::

    T = T @ T @ np.linalg.inv(T)

which is the identity map in exact arithmetic. After each iteration it logs the
orthogonality error ``||R^T R - I_3||_F`` of the rotation block and the
round-trip error ``||T T^-1 - I_4||_F``. Every product, inverse and
re-projection runs in the chosen dtype (``float32`` or ``float64``); only the
two error *measurements* are made in float64 on the exactly up-cast values, so
that the logged error is the error of the float32 state and not the rounding of
the measurement itself.

Re-projection (``reproject_every=k``) replaces the rotation block, after every
``k``-th iteration, by the nearest proper rotation (SVD, :func:`reproject`),
cast back to the loop dtype; the errors of that iteration are logged after the
re-projection. ``reproject_every=None`` never re-projects.

Measured results and how they compare with the source document's claims are in
``docs/drift.md``.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass, field
from os import PathLike

import numpy as np
from scipy.spatial.transform import Rotation

from kinechain.arrays import readonly
from kinechain.checks import bounded_float, output_file, real_floats
from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import ConfigurationError, OutputPathError, ShapeError, optional_import
from kinechain.rotation import reproject_rotation
from kinechain.verify.drift_inputs import (
    DTYPES,
    MAX_DRIFT_ANGLE_DEG,
    MAX_DRIFT_TRANSLATION_M,
    check_cadence,
    check_choices,
    check_dtype,
    check_positive_int,
    check_transform,
)
from kinechain.verify.inputs import MAX_DRIFT_LAB_ITERATIONS, seed_value

__all__ = [
    "DriftRun",
    "DriftReport",
    "initial_transform",
    "run_drift",
    "run_lab",
    "plot",
    "reproject",
]


def _readonly(values: np.ndarray) -> np.ndarray:
    """A read-only float64 copy of ``values``."""
    return readonly(np.array(values, dtype=np.float64))


def _cadence_label(reproject_every: int | None) -> str:
    return "never" if reproject_every is None else f"every {reproject_every}"


@dataclass(frozen=True, eq=False)
class DriftRun:
    """One run of the lab: one dtype, one re-projection cadence, one length.

    ``orthogonality_error[i]`` and ``identity_error[i]`` are the errors after
    iteration ``i + 1`` (read-only float64 arrays of shape ``(iterations,)``).
    ``crossed_at`` is the first iteration (1-based) whose orthogonality error
    exceeds :data:`~kinechain.constants.ORTHOGONALITY_TOLERANCE`, or ``None``.
    """

    dtype: str
    reproject_every: int | None
    iterations: int
    orthogonality_error: np.ndarray = field(repr=False)
    identity_error: np.ndarray = field(repr=False)
    crossed_at: int | None
    final_orthogonality_error: float
    final_identity_error: float

    @classmethod
    def _from_errors(
        cls,
        dtype: str,
        reproject_every: int | None,
        orthogonality_error: np.ndarray,
        identity_error: np.ndarray,
    ) -> DriftRun:
        ortho = _readonly(orthogonality_error)
        ident = _readonly(identity_error)
        above = np.flatnonzero(ortho > ORTHOGONALITY_TOLERANCE)
        return cls(
            dtype=dtype,
            reproject_every=reproject_every,
            iterations=int(ortho.shape[0]),
            orthogonality_error=ortho,
            identity_error=ident,
            crossed_at=int(above[0]) + 1 if above.size else None,
            final_orthogonality_error=float(ortho[-1]),
            final_identity_error=float(ident[-1]),
        )

    def __setstate__(self, state: dict) -> None:
        """Unpickle (and deep-copy) with the error arrays read-only again, as they were."""
        for key, value in state.items():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, key, value)

    def _prefix(self, iterations: int) -> DriftRun:
        """The run this run would have been with ``iterations`` iterations (its arrays are
        read-only views of this run's: no copy, so many lengths cost no memory)."""
        crossed = self.crossed_at
        return DriftRun(
            dtype=self.dtype,
            reproject_every=self.reproject_every,
            iterations=iterations,
            orthogonality_error=self.orthogonality_error[:iterations],
            identity_error=self.identity_error[:iterations],
            crossed_at=crossed if crossed is not None and crossed <= iterations else None,
            final_orthogonality_error=float(self.orthogonality_error[iterations - 1]),
            final_identity_error=float(self.identity_error[iterations - 1]),
        )

    def to_dict(self) -> dict:
        return {
            "dtype": self.dtype,
            "reproject_every": self.reproject_every,
            "iterations": self.iterations,
            "crossed_at": self.crossed_at,
            "final_orthogonality_error": self.final_orthogonality_error,
            "final_identity_error": self.final_identity_error,
        }


@dataclass(frozen=True)
class DriftReport:
    """Every run of :func:`run_lab`, with the seed and angle that made them."""

    seed: int
    angle_deg: float
    runs: tuple[DriftRun, ...]

    def to_dict(self) -> dict:
        return {
            "runs": [run.to_dict() for run in self.runs],
            "seed": self.seed,
            "angle_deg": self.angle_deg,
        }

    def table(self) -> str:
        """An aligned text table, one row per run."""
        header = (
            "dtype",
            "cadence",
            "iterations",
            f"crossed {ORTHOGONALITY_TOLERANCE:.0e} at",
            "final ||R^T R - I||",
            "final ||T T^-1 - I||",
        )
        rows = [
            (
                run.dtype,
                _cadence_label(run.reproject_every),
                str(run.iterations),
                "-" if run.crossed_at is None else str(run.crossed_at),
                f"{run.final_orthogonality_error:.2e}",
                f"{run.final_identity_error:.2e}",
            )
            for run in self.runs
        ]
        widths = [max(len(row[i]) for row in (header, *rows)) for i in range(len(header))]
        left = (True, True, False, False, False, False)

        def fmt(row: tuple[str, ...]) -> str:
            cells = [
                cell.ljust(width) if is_left else cell.rjust(width)
                for cell, width, is_left in zip(row, widths, left, strict=True)
            ]
            return "  ".join(cells).rstrip()

        rule = "  ".join("-" * width for width in widths)
        return "\n".join([fmt(header), rule, *(fmt(row) for row in rows)])


# --------------------------------------------------------------------------- #
# the lab


def reproject(R) -> np.ndarray:
    """The proper rotation nearest to ``R`` in the Frobenius norm, by SVD.

    ``R = U S V^T`` gives ``U diag(1, 1, det(U V^T)) V^T``. The result has
    ``R``'s dtype (float32 or float64; integer input gives float64).
    """
    if isinstance(R, np.ndarray) and R.dtype.kind in "fiu":
        M = R
    else:  # strings, complex numbers, booleans (also in a list), ragged lists: ShapeError
        M = real_floats(R, "R")
    if M.shape != (3, 3):
        raise ShapeError(f"R must have shape (3, 3), got {M.shape}")
    if np.issubdtype(M.dtype, np.integer):
        M = M.astype(np.float64)
    if M.dtype not in DTYPES.values():
        raise ShapeError(f"R must be float32 or float64, got dtype {M.dtype}")
    if not np.all(np.isfinite(M)):
        raise ShapeError("R holds NaN or inf")
    return reproject_rotation(M)  # the library's one re-projection, in R's dtype


def initial_transform(
    seed: int = 0, angle_deg: float = 30.0, translation_scale_m: float = 1.0
) -> np.ndarray:
    """A rigid 4x4 float64 transform: a rotation of ``angle_deg`` about a seeded
    random unit axis, and a translation drawn uniformly from
    ``[-translation_scale_m, translation_scale_m]^3`` [m]."""
    seed = seed_value(seed)
    angle_deg = bounded_float(angle_deg, "angle_deg", MAX_DRIFT_ANGLE_DEG, " deg")
    scale = bounded_float(translation_scale_m, "translation_scale_m", MAX_DRIFT_TRANSLATION_M, " m")
    if scale < 0:
        raise ConfigurationError(f"translation_scale_m must be >= 0, got {scale}")
    return _transform(seed, angle_deg, scale)


def _transform(seed: int, angle_deg: float, scale: float) -> np.ndarray:
    """:func:`initial_transform` of checked arguments."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.deg2rad(angle_deg) * axis).as_matrix()
    T[:3, 3] = rng.uniform(-scale, scale, size=3)
    return T


def run_drift(T0, *, iterations: int, dtype, reproject_every: int | None) -> DriftRun:
    """Iterate ``T = T @ T @ inv(T)`` ``iterations`` times in ``dtype``.

    ``reproject_every=k`` re-projects the rotation block onto SO(3) after every
    ``k``-th iteration (``None``: never). Returns the errors after every
    iteration; see the module docstring for what is measured and how.
    ``iterations`` (and ``k``) are whole numbers from 1 to ``MAX_DRIFT_ITERATIONS``.
    """
    T_start = check_transform(T0)
    iterations = check_positive_int(iterations, "iterations")
    dtype_name, dt = check_dtype(dtype)
    return _drift(T_start, iterations, dtype_name, check_cadence(reproject_every))


def _drift(T_start: np.ndarray, iterations: int, dtype_name: str, cadence: int | None) -> DriftRun:
    """:func:`run_drift` of checked arguments: ``T_start`` rigid (4, 4) float64."""
    dt = DTYPES[dtype_name]
    T = T_start.astype(dt)
    eye3 = np.eye(3)
    eye4 = np.eye(4)
    ortho = np.empty(iterations)
    ident = np.empty(iterations)
    for i in range(1, iterations + 1):
        T = T @ T @ np.linalg.inv(T)
        if cadence is not None and i % cadence == 0:
            T[:3, :3] = reproject_rotation(T[:3, :3])
        R = T[:3, :3].astype(np.float64)
        ortho[i - 1] = np.linalg.norm(R.T @ R - eye3)
        ident[i - 1] = np.linalg.norm((T @ np.linalg.inv(T)).astype(np.float64) - eye4)
    if T.dtype != dt:  # pragma: no cover - a guard on numpy's dtype rules
        raise AssertionError(f"the loop left {dt.name}: {T.dtype}")
    return DriftRun._from_errors(dtype_name, cadence, ortho, ident)


def run_lab(
    *,
    iterations=(10, 100, 1000),
    dtypes=("float64", "float32"),
    cadences=(1, 10, None),
    seed: int = 0,
    angle_deg: float = 30.0,
) -> DriftReport:
    """Every combination of ``dtypes`` x ``cadences`` x ``iterations``, from
    :func:`initial_transform` ``(seed, angle_deg)``.

    The loop is deterministic and does not depend on its length, so each
    (dtype, cadence) runs once for the longest length and the shorter runs are
    its prefixes: exactly what separate runs would give.

    Bounds (:mod:`kinechain.verify.inputs`): each length 1 to ``MAX_DRIFT_ITERATIONS``,
    at most ``MAX_DRIFT_CHOICES`` items in each sequence, at most
    ``MAX_DRIFT_LAB_ITERATIONS`` iterations in all; ``seed`` 0 to ``MAX_SEED``;
    ``|angle_deg| <= MAX_DRIFT_ANGLE_DEG`` (a real number, never a string).
    """
    seed = seed_value(seed)
    angle_deg = bounded_float(angle_deg, "angle_deg", MAX_DRIFT_ANGLE_DEG, " deg")
    lengths = check_choices(iterations, "iterations", lambda n: check_positive_int(n, "iterations"))
    dtype_names = check_choices(dtypes, "dtypes", lambda d: check_dtype(d)[0])
    cadence_values = check_choices(cadences, "cadences", check_cadence)
    total = len(dtype_names) * len(cadence_values) * max(lengths)
    if total > MAX_DRIFT_LAB_ITERATIONS:
        raise ConfigurationError(
            f"run_lab would run {total} iterations ({len(dtype_names)} dtypes x "
            f"{len(cadence_values)} cadences x {max(lengths)}), more than "
            f"MAX_DRIFT_LAB_ITERATIONS = {MAX_DRIFT_LAB_ITERATIONS}; give fewer cadences, "
            "dtypes or iterations"
        )

    T0 = _transform(seed, angle_deg, 1.0)
    longest = max(lengths)
    runs = []
    for dtype_name in dtype_names:
        for cadence in cadence_values:
            full = _drift(T0, longest, dtype_name, cadence)
            runs.extend(full if n == longest else full._prefix(n) for n in lengths)
    return DriftReport(seed=seed, angle_deg=angle_deg, runs=tuple(runs))


def plot(report: DriftReport, path: str | PathLike) -> pathlib.Path:
    """Write a PNG of orthogonality error vs iteration (log scale), one curve per
    (dtype, cadence) at the longest iteration count, with the tolerance line."""
    FigureCanvasAgg = optional_import(
        "matplotlib.backends.backend_agg", "drift.plot"
    ).FigureCanvasAgg
    Figure = optional_import("matplotlib.figure", "drift.plot").Figure
    if not isinstance(report, DriftReport) or not report.runs:
        raise ConfigurationError("plot needs a DriftReport with at least one run")
    if not all(isinstance(run, DriftRun) and run.iterations >= 1 for run in report.runs):
        raise ConfigurationError("plot needs a DriftReport whose runs are DriftRuns (run_lab)")
    out = output_file(path, "plot", "drift.png")

    longest: dict[tuple[str, int | None], DriftRun] = {}
    for run in report.runs:
        key = (run.dtype, run.reproject_every)
        if key not in longest or run.iterations > longest[key].iterations:
            longest[key] = run

    fig = Figure(figsize=(8, 5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for (dtype_name, cadence), run in longest.items():
        steps = np.arange(1, run.iterations + 1)
        errors = np.where(run.orthogonality_error > 0, run.orthogonality_error, np.nan)
        ax.plot(steps, errors, label=f"{dtype_name}, {_cadence_label(cadence)}", linewidth=1)
    ax.axhline(
        ORTHOGONALITY_TOLERANCE,
        color="black",
        linestyle="--",
        linewidth=1,
        label=f"tolerance {ORTHOGONALITY_TOLERANCE:.0e}",
    )
    ax.set_yscale("log")
    ax.set_xlabel("iteration of T = T @ T @ inv(T)")
    ax.set_ylabel("orthogonality error ||R^T R - I||_F")
    ax.set_title(f"Drift lab (seed {report.seed}, {report.angle_deg:g} deg rotation)")
    ax.legend(fontsize="small")
    fig.tight_layout()

    try:
        fig.savefig(out, format="png")
    except OSError as exc:
        raise OutputPathError(f'plot: cannot write "{out}": {exc.strerror or exc}') from None
    return out
