"""Undistorting 1M distorted pixels: kinechain's Newton vs ``cv2.undistortPoints``, same run.

    PYTHONPATH=. python benchmarks/bench_cameras.py [--pixels 1000000] [--repeats 5]

Per lens model (a 640x480 camera with fx != fy and an off-centre principal point),
uniform random pixels over the whole image are undistorted to normalised coordinates:

- ``kinechain``: ``CameraIntrinsics.undistort`` (validation, damped Newton per pixel until
  the pixel round trip is within UNDISTORT_TOLERANCE_PX, the round-trip residual and the
  convergence mask, read-only results), ``back_project`` (the same, then points), and
  ``kinechain.resolve`` of ``Pixels`` end to end (a camera with that lens on Panda's hand: validation,
  undistortion, back-projection at 1 m depth, the chain, the epsilon gate over every point
  and the pixel gate, points in the base frame);
- ``cv2``: ``cv2.undistortPoints`` / ``cv2.fisheye.undistortPoints`` with a termination
  criterion matching that tolerance (OpenCV's EPS for the pinhole models is the same pixel
  round trip; for the fisheye it is the last theta correction [rad], so the tolerance is
  divided by max(fx, fy)), at most ``--cv2-iterations`` fixed-point iterations;
- ``cv2 default``: OpenCV's default criterion (5 fixed-point iterations for the pinhole
  models, 10 for the fisheye), for scale.

Printed per model: the best and median wall time [ms] over ``--repeats`` interleaved runs,
the agreement max |xy_kinechain - xy_cv2| [normalised, and px at max(fx, fy)], each
method's worst pixel round trip |project(xy) - uv| [px] through kinechain's (OpenCV-
verified) projection, and kinechain's Newton step counts.
"""

from __future__ import annotations

import argparse
import statistics
import time

import cv2
import numpy as np

import kinechain
from kinechain import load
from kinechain.camera.cameras import UNDISTORT_TOLERANCE_PX, CameraIntrinsics
from kinechain.transform import Transform

CAMERAS = {
    "plumb_bob": CameraIntrinsics(
        600.0, 630.0, 331.7, 252.3, 640, 480, "plumb_bob", (-0.28, 0.07, 8e-4, -5e-4, -0.005)
    ),
    "rational_polynomial": CameraIntrinsics(
        600.0,
        630.0,
        331.7,
        252.3,
        640,
        480,
        "rational_polynomial",
        (0.5, -0.1, 1e-3, -8e-4, 0.02, 0.8, -0.05, 0.01),
    ),
    "equidistant": CameraIntrinsics(
        290.0, 305.0, 327.4, 246.1, 640, 480, "equidistant", (0.05, -0.01, 0.003, -0.0005)
    ),
    # folds 365 px from the principal point: the image corners lie beyond its field
    "plumb_bob_beyond_fold": CameraIntrinsics(
        600.0, 600.0, 320.0, 240.0, 640, 480, "plumb_bob", (-0.4, 0.0, 0.0, 0.0, 0.0)
    ),
}


def _cv2_undistort(cam: CameraIntrinsics, uv: np.ndarray, criteria) -> np.ndarray:
    K, D = cam.to_opencv()
    src = uv.reshape(-1, 1, 2)
    if cam.distortion_model == "equidistant":
        if criteria is None:
            return cv2.fisheye.undistortPoints(src, K, D).reshape(-1, 2)
        return cv2.fisheye.undistortPoints(src, K, D, criteria=criteria).reshape(-1, 2)
    if criteria is None:
        return cv2.undistortPoints(src, K, D).reshape(-1, 2)
    return cv2.undistortPoints(src, K, D, criteria=criteria).reshape(-1, 2)


def _round_trip(cam: CameraIntrinsics, xy: np.ndarray, uv: np.ndarray) -> np.ndarray:
    back = cam.project(np.column_stack([xy, np.ones(len(xy))]))
    return np.linalg.norm(back - uv, axis=1)


def _round_trip_px(cam: CameraIntrinsics, xy: np.ndarray, uv: np.ndarray) -> float:
    return float(np.nanmax(_round_trip(cam, xy, uv)))


def _cv2_count(cam: CameraIntrinsics, uv: np.ndarray) -> str:
    """The fewest COUNT-only fixed-point iterations after which every pixel of ``uv``
    round-trips within the tolerance (OpenCV reports no per-pixel count)."""
    for count in (5, 10, 20, 50, 100, 200, 500, 1000):
        xy = _cv2_undistort(cam, uv, (cv2.TERM_CRITERIA_COUNT, count, 0.0))
        if _round_trip_px(cam, xy, uv) <= UNDISTORT_TOLERANCE_PX:
            return f"{count} (first of 5, 10, 20, 50, ... that suffices)"
    return "more than 1000"


def _panda_with(cam: CameraIntrinsics):
    """Panda with ``cam`` on its hand (the mount of robots/sensors.json's hand camera)."""
    robot = load("panda")
    T = Transform.from_xyz_rpy(
        (0.05, 0.0, 0.04), (0.0, 0.0, -np.pi / 2), to_frame="panda_hand", from_frame="cam"
    )
    robot.attach_sensor("cam", "panda_hand", T, intrinsics=cam, convention="optical")
    return robot


def _time(fn, repeats: int) -> tuple[float, float]:
    t = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return 1e3 * min(t), 1e3 * statistics.median(t)


def bench(name: str, cam: CameraIntrinsics, n: int, repeats: int, cv2_iterations: int) -> None:
    rng = np.random.default_rng(0)
    uv = np.column_stack(
        [rng.uniform(-0.5, cam.width - 0.5, n), rng.uniform(-0.5, cam.height - 0.5, n)]
    )
    f = max(cam.fx, cam.fy)
    eps = UNDISTORT_TOLERANCE_PX if name != "equidistant" else UNDISTORT_TOLERANCE_PX / f
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, cv2_iterations, eps)

    cam.undistort(uv[:10])  # load the compiled kernel outside the timing
    und = cam.undistort(uv)
    ref = _cv2_undistort(cam, uv, crit)
    dflt = _cv2_undistort(cam, uv, None)
    robot = _panda_with(cam)

    def resolve() -> None:
        kinechain.resolve(robot.at(), kinechain.Pixels(uv, 1.0), sensor="cam", allow_untrusted=True)

    runs = {
        "kinechain undistort": lambda: cam.undistort(uv),
        "kinechain back_project": lambda: cam.back_project_report(uv, 1.0),
        "kinechain resolve(Pixels) (base frame)": resolve,
        f"cv2 (eps {eps:.1e}, <= {cv2_iterations} it)": lambda: _cv2_undistort(cam, uv, crit),
        "cv2 default criterion": lambda: _cv2_undistort(cam, uv, None),
    }
    times = {k: [] for k in runs}
    for _ in range(repeats):  # interleaved
        for k, fn in runs.items():
            times[k].append(_time(fn, 1)[0])
    print(f"\n{name}: {n:,} pixels, D = {cam.distortion}")
    for k, t in times.items():
        print(f"  {k:<38} best {min(t):8.1f} ms   median {statistics.median(t):8.1f} ms")
    ok = und.converged
    d = np.abs(und.xy - ref)[ok].max()
    print(f"  agreement with cv2 (criterion):  max |dxy| = {d:.2e} ({d * f:.2e} px)")
    d = np.abs(und.xy - dflt)[ok].max()
    print(f"  agreement with cv2 (default):    max |dxy| = {d:.2e} ({d * f:.2e} px)")
    print(
        f"  worst pixel round trip [px]: kinechain {und.residual_px[ok].max():.2e}, "
        f"cv2 criterion {_round_trip_px(cam, ref[ok], uv[ok]):.2e}, "
        f"cv2 default {_round_trip_px(cam, dflt[ok], uv[ok]):.2e} (converged pixels)"
    )
    if not ok.all():
        # OpenCV's own projection of its answers for the flagged pixels
        xy = ref[~ok]
        K, D = cam.to_opencv()
        P = np.column_stack([xy, np.ones(len(xy))])
        back = cv2.projectPoints(P, np.zeros(3), np.zeros(3), K, D)[0].reshape(-1, 2)
        bad = np.linalg.norm(back - uv[~ok], axis=1)
        beyond = np.hypot(xy[:, 0], xy[:, 1]) >= cam.field_radius
        print(
            f"  not converged (beyond the fold): {(~ok).sum():,} pixels, flagged by kinechain; "
            f"cv2 (criterion) returns them unflagged, {beyond.sum():,} beyond the fold, with "
            f"round trips {bad.min():.2g} .. {bad.max():.2g} px through cv2.projectPoints"
        )
    count = _cv2_count(cam, uv[ok][:100_000])
    print(f"  cv2 fixed-point iterations to reach {UNDISTORT_TOLERANCE_PX:g} px: {count}")
    its = np.bincount(und.iterations)
    hist = ", ".join(f"{k}: {c}" for k, c in enumerate(its) if c)
    print(
        f"  kinechain converged {und.converged.mean():.4%}; Newton steps mean "
        f"{und.iterations.mean():.2f}, max {und.iterations.max()} ({hist})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pixels", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cv2-iterations", type=int, default=1000)
    ap.add_argument("--model", choices=list(CAMERAS), action="append")
    args = ap.parse_args()
    print(f"OpenCV {cv2.__version__}, numpy {np.__version__}, threads cv2 {cv2.getNumThreads()}")
    for name in args.model or list(CAMERAS):
        bench(name, CAMERAS[name], args.pixels, args.repeats, args.cv2_iterations)


if __name__ == "__main__":
    main()
