"""Tests of the drift lab (kinechain.verify.drift).

The assertions state what the lab *measures*, seed by seed, on five seeds. Where
the source document's claims hold they are asserted; where they do not, the
measured behaviour is asserted instead (see docs/drift.md).
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import (
    ConfigurationError,
    KinechainError,
    MissingDependencyError,
    NotRigidError,
    ShapeError,
)
from kinechain.verify.drift import (
    DriftReport,
    DriftRun,
    initial_transform,
    plot,
    reproject,
    run_drift,
    run_lab,
)

SEEDS = (0, 1, 2, 3, 4)
N = 1000


@pytest.fixture(scope="module")
def labs() -> dict[int, DriftReport]:
    """One full lab (2 dtypes x 3 cadences x 10/100/1000 iterations) per seed."""
    return {seed: run_lab(seed=seed) for seed in SEEDS}


def _run(report: DriftReport, dtype: str, cadence: int | None, iterations: int = N) -> DriftRun:
    (run,) = [
        r
        for r in report.runs
        if r.dtype == dtype and r.reproject_every == cadence and r.iterations == iterations
    ]
    return run


# --------------------------------------------------------------------------- #
# initial transform


def test_initial_transform_is_a_seeded_rigid_transform():
    T = initial_transform(seed=3, angle_deg=30.0, translation_scale_m=2.0)
    assert T.shape == (4, 4) and T.dtype == np.float64
    R = T[:3, :3]
    assert np.linalg.norm(R.T @ R - np.eye(3)) < 1e-14
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    assert np.degrees(Rotation.from_matrix(R).magnitude()) == pytest.approx(30.0, abs=1e-9)
    assert np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0])
    assert np.all(np.abs(T[:3, 3]) <= 2.0) and np.any(T[:3, 3] != 0.0)
    assert np.array_equal(T, initial_transform(seed=3, angle_deg=30.0, translation_scale_m=2.0))
    assert not np.array_equal(T, initial_transform(seed=4, angle_deg=30.0, translation_scale_m=2.0))
    assert np.array_equal(initial_transform(seed=3, translation_scale_m=0.0)[:3, 3], np.zeros(3))


# --------------------------------------------------------------------------- #
# reproject


@pytest.mark.parametrize(("dtype", "tol"), [(np.float32, 1e-6), (np.float64, 1e-14)])
def test_reproject_gives_a_proper_rotation_in_the_same_dtype(dtype, tol):
    rng = np.random.default_rng(7)
    for _ in range(50):
        R = Rotation.random(random_state=rng).as_matrix()
        M = (R + rng.normal(scale=1e-3, size=(3, 3))).astype(dtype)
        Q = reproject(M)
        assert Q.dtype == dtype and Q.shape == (3, 3)
        Q64 = Q.astype(np.float64)
        assert np.linalg.norm(Q64.T @ Q64 - np.eye(3)) < tol
        assert np.linalg.det(Q64) == pytest.approx(1.0, abs=10 * tol)


def test_reproject_turns_a_reflection_into_a_proper_rotation():
    R = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    Q = reproject(R @ np.diag([1.0, 1.0, -1.0]))
    assert np.linalg.det(Q) == pytest.approx(1.0, abs=1e-14)
    assert np.linalg.norm(Q.T @ Q - np.eye(3)) < 1e-14


@pytest.mark.parametrize(("dtype", "tol"), [(np.float32, 1e-6), (np.float64, 1e-14)])
def test_reproject_is_the_identity_on_an_exact_rotation(dtype, tol):
    for seed in SEEDS:
        R = Rotation.random(random_state=seed).as_matrix().astype(dtype)
        assert np.max(np.abs(reproject(R).astype(np.float64) - R)) < tol
    assert np.max(np.abs(reproject(np.eye(3, dtype=dtype)) - np.eye(3))) < tol


def test_reproject_agrees_with_scipy_nearest_rotation():
    # The lab text re-projects with Rotation.from_matrix; on a near-rotation it
    # returns the same Frobenius-nearest rotation as the SVD.
    rng = np.random.default_rng(11)
    for _ in range(20):
        M = Rotation.random(random_state=rng).as_matrix() + rng.normal(scale=1e-6, size=(3, 3))
        assert np.max(np.abs(reproject(M) - Rotation.from_matrix(M).as_matrix())) < 1e-12


def test_reproject_rejects_bad_input():
    with pytest.raises(ShapeError):
        reproject(np.eye(4))
    with pytest.raises(ShapeError):
        reproject(np.full((3, 3), np.nan))
    with pytest.raises(ShapeError):
        reproject(np.eye(3, dtype=np.complex128))
    assert reproject(np.eye(3, dtype=int)).dtype == np.float64


# --------------------------------------------------------------------------- #
# the document's claims, measured on five seeds


def test_float32_without_reprojection_reaches_the_1e6_order_then_stops_growing(labs):
    # Document: "with float32 it crosses 1e-6 within a few dozen iterations".
    # Measured: the error climbs to the 1e-6 *order* (between 5e-7 and 5e-6)
    # within ~100 iterations, and then stops growing, because the map
    # T -> T @ T @ inv(T) in float32 falls into a fixed point or a short cycle.
    # Whether it actually crosses 1e-6 depends on the seed.
    crossings = {}
    for seed, report in labs.items():
        run = _run(report, "float32", None)
        err = run.orthogonality_error
        assert 5e-7 < err.max() < 5e-6
        assert err[:100].max() > 0.3 * err.max()  # most of the climb is in the first 100
        assert err[200:].max() <= err[:200].max()  # no growth after that
        crossings[seed] = run.crossed_at
    crossed = [c for c in crossings.values() if c is not None]
    assert all(c <= 100 for c in crossed), crossings
    # The claim as stated does not hold in general: some seeds never cross at all.
    assert any(c is None for c in crossings.values()), crossings


def test_float64_without_reprojection_stays_orders_of_magnitude_lower(labs):
    # Document: float64 stays near 1e-15 for a long time, then climbs. Measured:
    # it starts near 1e-16..1e-15, climbs by about a decade to ~1e-14, and
    # plateaus there; it never comes near 1e-6.
    for report in labs.values():
        f64 = _run(report, "float64", None)
        f32 = _run(report, "float32", None)
        assert f64.crossed_at is None
        assert f64.orthogonality_error[:10].max() < 1e-14
        assert f64.orthogonality_error.max() < 1e-13
        assert f64.final_orthogonality_error > f64.orthogonality_error[0]  # it does climb
        assert f64.final_orthogonality_error * 1e6 < f32.final_orthogonality_error


def test_reprojection_every_iteration_keeps_both_dtypes_below_tolerance(labs):
    for report in labs.values():
        f64 = _run(report, "float64", 1)
        f32 = _run(report, "float32", 1)
        assert f64.crossed_at is None and f64.orthogonality_error.max() < 1e-14
        assert f32.crossed_at is None and f32.orthogonality_error.max() < 5e-7


def test_reprojection_every_10(labs):
    # float64: stays at the 1e-15 level. float32: the error is reset at every
    # 10th iteration, but nine iterations of float32 drift in between are enough
    # to brush past 1e-6: on all five seeds here (peaks 1.03e-6 .. 1.47e-6, at
    # iterations 39..588). The peaks sit just above 1e-6, so a different BLAS
    # kernel may move a seed across; the test asks for a majority.
    crossed = 0
    for report in labs.values():
        f64 = _run(report, "float64", 10)
        assert f64.crossed_at is None and f64.orthogonality_error.max() < 1e-14

        f32 = _run(report, "float32", 10)
        err = f32.orthogonality_error
        assert err[9::10].max() < 5e-7  # right after each re-projection: reset
        assert 5e-7 < err.max() < 3e-6  # back to the 1e-6 order, never runs away
        if f32.crossed_at is not None:
            crossed += 1
            assert f32.crossed_at % 10 != 0  # only between re-projections
    assert crossed >= 3


def test_round_trip_check_passes_with_and_without_reprojection(labs):
    # Document: with re-projection the round-trip check keeps passing. True, but
    # it passes *without* re-projection too: T @ inv(T) is the identity whether
    # or not R is orthogonal, so this check cannot see the drift.
    for report in labs.values():
        for run in report.runs:
            limit = 1e-14 if run.dtype == "float64" else 5e-7
            assert run.identity_error.max() < limit, run.to_dict()


# --------------------------------------------------------------------------- #
# dtype, determinism, prefixes


def test_dtype_is_honoured(labs):
    # If the loop silently ran in float64 the float32 floor would be ~1e-16.
    for report in labs.values():
        f32 = _run(report, "float32", 1)
        assert np.median(f32.orthogonality_error) > 1e-8
        assert np.median(f32.identity_error) > 1e-8
        f64 = _run(report, "float64", 1)
        assert np.median(f64.orthogonality_error) < 1e-14


def test_float32_input_is_accepted_and_float64_loop_differs():
    T0 = initial_transform(0)
    a = run_drift(T0.astype(np.float32), iterations=20, dtype=np.float64, reproject_every=None)
    b = run_drift(T0, iterations=20, dtype=np.float64, reproject_every=None)
    assert a.dtype == "float64" and b.dtype == "float64"
    assert not np.array_equal(a.orthogonality_error, b.orthogonality_error)
    c = run_drift(T0, iterations=20, dtype=np.dtype("float32"), reproject_every=None)
    assert c.dtype == "float32"


def test_same_seed_same_results_different_seed_different(labs):
    again = run_lab(seed=0)
    for run, ref in zip(again.runs, labs[0].runs, strict=True):
        assert np.array_equal(run.orthogonality_error, ref.orthogonality_error)
        assert np.array_equal(run.identity_error, ref.identity_error)
    assert again.table() == labs[0].table()
    assert again.to_dict() == labs[0].to_dict()
    for a, b in zip(labs[0].runs, labs[1].runs, strict=True):
        assert not np.array_equal(a.orthogonality_error, b.orthogonality_error)


@pytest.mark.parametrize("cadence", [1, 10, None])
@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_shorter_runs_equal_separate_runs(labs, dtype, cadence):
    T0 = initial_transform(0)
    for n in (10, 100):
        alone = run_drift(T0, iterations=n, dtype=dtype, reproject_every=cadence)
        prefix = _run(labs[0], dtype, cadence, n)
        assert alone.iterations == prefix.iterations == n
        assert np.array_equal(alone.orthogonality_error, prefix.orthogonality_error)
        assert np.array_equal(alone.identity_error, prefix.identity_error)
        assert alone.to_dict() == prefix.to_dict()


# --------------------------------------------------------------------------- #
# the result objects


def test_run_fields_and_read_only_arrays(labs):
    run = _run(labs[0], "float32", 10)
    assert run.orthogonality_error.shape == run.identity_error.shape == (N,)
    with pytest.raises(ValueError):
        run.orthogonality_error[0] = 0.0
    with pytest.raises(ValueError):
        run.identity_error[0] = 0.0
    assert run.final_orthogonality_error == run.orthogonality_error[-1]
    assert run.final_identity_error == run.identity_error[-1]
    above = np.flatnonzero(run.orthogonality_error > ORTHOGONALITY_TOLERANCE)
    assert run.crossed_at == above[0] + 1
    assert np.all(run.orthogonality_error[: run.crossed_at - 1] <= ORTHOGONALITY_TOLERANCE)


def test_report_to_dict_and_table(labs):
    report = labs[0]
    assert len(report.runs) == 2 * 3 * 3
    d = report.to_dict()
    assert set(d) == {"runs", "seed", "angle_deg"}
    assert d["seed"] == 0 and d["angle_deg"] == 30.0
    assert set(d["runs"][0]) == {
        "dtype",
        "reproject_every",
        "iterations",
        "crossed_at",
        "final_orthogonality_error",
        "final_identity_error",
    }
    json.dumps(d)  # plain Python types only
    assert [r["dtype"] for r in d["runs"]][:9] == ["float64"] * 9

    lines = report.table().splitlines()
    assert len(lines) == 2 + len(report.runs)
    assert "crossed 1e-06 at" in lines[0]
    for cadence in ("every 1", "every 10", "never"):
        assert any(cadence in line for line in lines[2:])
    run = _run(report, "float32", None)
    assert any(f"{run.final_orthogonality_error:.2e}" in line for line in lines)
    # aligned: every row is as long as the header
    assert len({len(line) for line in lines}) == 1


def test_run_lab_subsets():
    report = run_lab(iterations=(5,), dtypes=("float32",), cadences=(None,), seed=2)
    assert len(report.runs) == 1
    run = report.runs[0]
    assert (run.dtype, run.reproject_every, run.iterations) == ("float32", None, 5)


# --------------------------------------------------------------------------- #
# bad arguments


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"iterations": 0, "dtype": "float64", "reproject_every": None}, ConfigurationError),
        ({"iterations": True, "dtype": "float64", "reproject_every": None}, ConfigurationError),
        ({"iterations": 2.5, "dtype": "float64", "reproject_every": None}, ConfigurationError),
        ({"iterations": 5, "dtype": "float16", "reproject_every": None}, ShapeError),
        ({"iterations": 5, "dtype": "int64", "reproject_every": None}, ShapeError),
        ({"iterations": 5, "dtype": "nonsense", "reproject_every": None}, ShapeError),
        ({"iterations": 5, "dtype": None, "reproject_every": None}, ShapeError),
        ({"iterations": 5, "dtype": "float64", "reproject_every": 0}, ConfigurationError),
        ({"iterations": 5, "dtype": "float64", "reproject_every": "10"}, ConfigurationError),
    ],
)
def test_run_drift_rejects_bad_arguments(kwargs, error):
    with pytest.raises(error) as info:
        run_drift(initial_transform(0), **kwargs)
    assert isinstance(info.value, KinechainError) and isinstance(info.value, ValueError)


def test_run_drift_rejects_bad_transforms():
    with pytest.raises(ShapeError):
        run_drift(np.eye(3), iterations=5, dtype="float64", reproject_every=None)
    bad = np.eye(4)
    bad[0, 3] = np.inf
    with pytest.raises(ShapeError):
        run_drift(bad, iterations=5, dtype="float64", reproject_every=None)
    sheared = np.eye(4)
    sheared[0, 1] = 0.1
    with pytest.raises(NotRigidError):
        run_drift(sheared, iterations=5, dtype="float64", reproject_every=None)
    mirrored = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(NotRigidError):
        run_drift(mirrored, iterations=5, dtype="float64", reproject_every=None)
    projective = np.eye(4)
    projective[3, 0] = 0.5
    with pytest.raises(NotRigidError):
        run_drift(projective, iterations=5, dtype="float64", reproject_every=None)


def test_run_lab_rejects_bad_arguments():
    with pytest.raises(ConfigurationError):
        run_lab(iterations=())
    with pytest.raises(ConfigurationError):
        run_lab(iterations=(10, -1))
    with pytest.raises(ShapeError):
        run_lab(dtypes=("float64", "float128x"))
    with pytest.raises(ConfigurationError):
        run_lab(dtypes="float64")
    with pytest.raises(ConfigurationError):
        run_lab(cadences=(1, 0))
    with pytest.raises(ConfigurationError):
        run_lab(angle_deg=float("nan"))
    with pytest.raises(ConfigurationError):
        initial_transform(translation_scale_m=-1.0)


# --------------------------------------------------------------------------- #
# plot


def test_plot_writes_a_png(labs, tmp_path):
    pytest.importorskip("matplotlib")
    out = plot(labs[0], tmp_path / "drift.png")
    assert out == tmp_path / "drift.png"
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 1000
    # a str path works too
    assert plot(labs[0], str(tmp_path / "again.png")).stat().st_size > 0


def test_plot_without_matplotlib_says_how_to_install(labs, tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(MissingDependencyError) as info:
        plot(labs[0], tmp_path / "drift.png")
    assert str(info.value) == (
        "drift.plot needs matplotlib, which is not installed; "
        'pip install "kinechain[plot]" (from a clone: pip install ".[plot]")'
    )
    assert isinstance(info.value, ImportError)
    assert not (tmp_path / "drift.png").exists()
