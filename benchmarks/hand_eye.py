"""Hand-eye calibration against OpenCV's ``calibrateHandEye`` (its five methods) and
``calibrateRobotWorldHandEye`` (its two) on the same simulated eye-in-hand data.

Each trial draws a random true mount ``T_tool0_camera`` (a uniformly random rotation, a
translation of 5 cm per axis), places a 6 x 8 board 0.5 m along the camera's axis at a
reference configuration of the registry UR5, and draws N configurations about it. The
measured joints carry Gaussian noise (the gripper poses both sides get come from forward
kinematics at the measured joints); the observations are either ``T_camera_target`` with
rotation and translation noise (pose cells) or the board's corners projected through a
distorted camera with pixel noise (pixel cells: OpenCV gets ``cv2.solvePnP`` of the pixels,
as its users do; kinechain the pixels). Outlier cells replace 10 % of the samples by a gross
error (10 degrees and 10 cm, or 30 px). Reported per cell and method: the median and 95th
percentile of the rotation error [deg] and translation error [mm]; for kinechain also the
coverage of its 95 % region (``delta^T C^-1 delta < chi2_6(0.95)``). Then the degenerate
set (every rotation about the last wrist joint's axis): what each OpenCV method returns,
how far off, and what kinechain does.

Usage::

    python benchmarks/hand_eye.py [--trials 200] [--poses 5 10 20 50] [--seed 0]
        [--workers 2] [--chunk 25] [--cells NAME ...] [--json PATH]

Trials run in chunks of ``--chunk`` per cell (each chunk its own seed, drawn from ``--seed``,
the cell and the chunk, so the numbers do not depend on ``--workers``), all cells' first
chunks before any cell's second; ``--json`` is rewritten after every chunk with the trials
done so far. Each process uses one BLAS thread.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one BLAS thread per process: small matrices

import argparse  # noqa: E402
import json  # noqa: E402
import multiprocessing  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402
from scipy.stats import chi2  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2  # noqa: E402

import kinechain as kc  # noqa: E402

ROBOT = kc.load("ur5")
LINK = "tool0"
Q0 = np.array([0.0, -1.2, 1.5, -1.8, -1.57, 0.0])
METHODS = {
    "Tsai": cv2.CALIB_HAND_EYE_TSAI,
    "Park": cv2.CALIB_HAND_EYE_PARK,
    "Horaud": cv2.CALIB_HAND_EYE_HORAUD,
    "Andreff": cv2.CALIB_HAND_EYE_ANDREFF,
    "Daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
}
#: ``calibrateRobotWorldHandEye``'s methods (the mount and the board's pose together).
RWHE_METHODS = {
    "RWHE-Shah": cv2.CALIB_ROBOT_WORLD_HAND_EYE_SHAH,
    "RWHE-Li": cv2.CALIB_ROBOT_WORLD_HAND_EYE_LI,
}
CAMERA = kc.CameraIntrinsics(
    fx=600.0, fy=605.0, cx=322.0, cy=238.0, width=640, height=480,
    distortion=(-0.12, 0.05, 0.001, -0.0008, 0.0),
)  # fmt: skip
_u, _v = np.meshgrid(np.arange(8) * 0.03, np.arange(6) * 0.03)
BOARD = np.stack([_u.ravel() - 0.105, _v.ravel() - 0.075, np.zeros(48)], axis=1)
#: The cells: (name, kind, joint sigma [rad], rotation sigma [rad] or pixel sigma [px],
#: translation sigma [m], outlier fraction).
CELLS = (
    ("pose 0.1deg/1mm", "pose", 2e-4, np.radians(0.1), 1e-3, 0.0),
    ("pose 0.5deg/5mm", "pose", 1e-3, np.radians(0.5), 5e-3, 0.0),
    ("pose 0.1deg/1mm +10% outliers", "pose", 2e-4, np.radians(0.1), 1e-3, 0.1),
    ("pixels 0.3px", "pixels", 2e-4, 0.3, 0.0, 0.0),
    ("pixels 1px", "pixels", 1e-3, 1.0, 0.0, 0.0),
    ("pixels 0.3px +10% outliers", "pixels", 2e-4, 0.3, 0.0, 0.1),
    ("pixels 1px +10% outliers", "pixels", 1e-3, 1.0, 0.0, 0.1),
)
REGION = chi2.ppf(0.95, 6)


def pose(R, t):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def errors(T_est, X):
    """(rotation [deg], translation [mm], delta (6,) in the estimate's right perturbation)."""
    R = T_est[:3, :3]
    omega = Rotation.from_matrix(R.T @ X[:3, :3]).as_rotvec()
    d = np.concatenate([omega, R.T @ (X[:3, 3] - T_est[:3, 3])])
    return np.degrees(np.linalg.norm(omega)), 1e3 * np.linalg.norm(X[:3, 3] - T_est[:3, 3]), d


def draw(rng, n, cell, spread):
    """One trial: true mount, true and measured configurations, the observations."""
    _, kind, jsig, osig, tsig, frac = cell
    X = pose(Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3) * 0.05)
    tilt = Rotation.from_rotvec(rng.normal(size=3) * 0.2).as_matrix()
    Z = ROBOT.fk_batch(Q0[None], frames=[LINK])[0, 0] @ X @ pose(tilt, [0.0, 0.0, 0.5])
    for _ in range(50):
        Q = Q0 + rng.normal(size=(4 * n, 6)) * spread
        G = ROBOT.fk_batch(Q, frames=[LINK], check_limits=False)[:, 0]
        M = np.linalg.inv(X) @ np.linalg.inv(G) @ Z
        if kind == "pixels":
            uv = project(M)
            keep = np.flatnonzero(np.isfinite(uv).all(axis=2).sum(axis=1) >= 24)[:n]
        else:
            keep = np.arange(n)
        if len(keep) == n:
            break
    Q, M = Q[keep], M[keep]
    Qm = Q + rng.normal(size=Q.shape) * jsig
    bad = rng.random(n) < frac
    if kind == "pose":
        obs = np.array([m @ pose(Rotation.from_rotvec(rng.normal(size=3) * osig).as_matrix(),
                                 rng.normal(size=3) * tsig) for m in M])  # fmt: skip
        for i in np.flatnonzero(bad):
            obs[i] = obs[i] @ pose(
                Rotation.from_rotvec([0.0, np.radians(10), 0.0]).as_matrix(), [0.1, 0.0, 0.0]
            )
        return X, Qm, obs
    uv = project(M) + rng.normal(size=(n, len(BOARD), 2)) * osig
    uv[bad] += [30.0, 0.0]
    inside = (uv > -0.5).all(axis=2) & (uv[..., 0] < 639.5) & (uv[..., 1] < 479.5)
    uv[~inside] = np.nan
    return X, Qm, uv


def project(M):
    K, D = CAMERA.to_opencv()
    out = []
    for m in M:
        uv, _ = cv2.projectPoints(
            BOARD, Rotation.from_matrix(m[:3, :3]).as_rotvec(), m[:3, 3], K, D
        )
        out.append(uv.reshape(-1, 2))
    uv = np.array(out)
    inside = (uv > -0.5).all(axis=2) & (uv[..., 0] < 639.5) & (uv[..., 1] < 479.5)
    uv[~inside] = np.nan
    return uv


def opencv_poses(uv):
    K, D = CAMERA.to_opencv()
    out = []
    for rows in uv:
        seen = np.isfinite(rows).all(axis=1)
        ok, rvec, tvec = cv2.solvePnP(BOARD[seen], rows[seen], K, D)
        out.append(pose(Rotation.from_rotvec(rvec.ravel()).as_matrix(), tvec.ravel()))
    return np.array(out)


def opencv(G, M):
    """Each method's T_tool0_camera (4, 4), NaN where it failed. ``calibrateHandEye`` takes
    T_base_gripper and T_camera_target; ``calibrateRobotWorldHandEye`` takes T_camera_world
    (the board is its world) and T_gripper_base, and returns T_camera_gripper."""
    out = {}
    for name, flag in METHODS.items():
        try:
            R, t = cv2.calibrateHandEye(
                G[:, :3, :3], G[:, :3, 3], M[:, :3, :3], M[:, :3, 3], method=flag
            )
            out[name] = pose(R, t.ravel())
        except cv2.error:
            out[name] = np.full((4, 4), np.nan)
    Gi = np.linalg.inv(G)
    for name, flag in RWHE_METHODS.items():
        try:
            _, _, R, t = cv2.calibrateRobotWorldHandEye(
                list(M[:, :3, :3]),
                list(M[:, :3, 3:]),
                list(Gi[:, :3, :3]),
                list(Gi[:, :3, 3:]),
                method=flag,
            )
            out[name] = np.linalg.inv(pose(R, t.ravel()))
        except cv2.error:
            out[name] = np.full((4, 4), np.nan)
    return out


def ours(Qm, obs, kind):
    if kind == "pose":
        poses = [kc.Transform.from_matrix(m, to_frame="camera", from_frame="board") for m in obs]
        samples = kc.HandEyeSamples.from_poses(Qm, poses)
    else:
        samples = kc.HandEyeSamples.from_pixels(Qm, obs, BOARD, CAMERA)
    opts = kc.CalibrationOptions(check_limits=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kc.KinechainWarning)
        return kc.calibrate_hand_eye(ROBOT, samples, link=LINK, options=opts)


def run_trials(cell, n, trials, rng):
    """Raw rows: per method (rotation deg, translation mm) per trial, NaN where it failed;
    kinechain's 95 % region's verdict per trial (False where it failed)."""
    kind = cell[1]
    rows = {m: [] for m in ["kinechain", *METHODS, *RWHE_METHODS]}
    covered = []
    for _ in range(trials):
        X, Qm, obs = draw(rng, n, cell, 0.3 if kind == "pose" else 0.12)
        G = ROBOT.fk_batch(Qm, frames=[LINK], check_limits=False)[:, 0]
        M = obs if kind == "pose" else opencv_poses(obs)
        for name, T in opencv(G, M).items():
            ok = np.isfinite(T).all() and np.linalg.det(T[:3, :3]) > 0
            rows[name].append(errors(T, X)[:2] if ok else (np.nan, np.nan))
        try:
            res = ours(Qm, obs, kind)
        except kc.KinechainError:
            rows["kinechain"].append((np.nan, np.nan))
            covered.append(False)
            continue
        r, t, d = errors(np.asarray(res.transform), X)
        rows["kinechain"].append((float(r), float(t)))
        covered.append(bool(d @ np.linalg.solve(res.covariance, d) < REGION))
    return {"rows": {k: [list(map(float, v)) for v in vs] for k, vs in rows.items()},
            "covered": covered}  # fmt: skip


def summarise(raw):
    """Per method: median and 95th percentile of both errors, failures; kinechain's coverage."""
    summary = {}
    for name, v in raw["rows"].items():
        a = np.array(v, float).reshape(-1, 2)
        summary[name] = {
            "rot_median_deg": float(np.nanmedian(a[:, 0])), "rot_p95_deg": float(np.nanpercentile(a[:, 0], 95)),
            "trans_median_mm": float(np.nanmedian(a[:, 1])), "trans_p95_mm": float(np.nanpercentile(a[:, 1], 95)),
            "failed": int(np.isnan(a[:, 0]).sum()),
        }  # fmt: skip
    summary["kinechain"]["coverage_95"] = float(np.mean(raw["covered"]))
    summary["kinechain"]["trials"] = len(raw["covered"])
    return summary


def run_cell(cell, n, trials, rng):
    """One cell's summary (:func:`summarise` of :func:`run_trials`)."""
    return summarise(run_trials(cell, n, trials, rng))


def _chunk(task):
    """A worker's chunk: (cell index, poses, chunk index, trials, seed) -> raw rows."""
    ci, n, k, trials, seed = task
    rng = np.random.default_rng([seed, ci, n, k])
    return ci, n, run_trials(CELLS[ci], n, trials, rng)


def _merge(into, raw):
    for name, v in raw["rows"].items():
        into["rows"].setdefault(name, []).extend(v)
    into["covered"].extend(raw["covered"])


def _line(cell, n, s):
    others = {m: v for m, v in s.items() if m != "kinechain"}
    best_r = min(others.values(), key=lambda v: v["rot_median_deg"])["rot_median_deg"]
    best_t = min(others.values(), key=lambda v: v["trans_median_mm"])["trans_median_mm"]
    k = s["kinechain"]
    return (
        f"{cell:32s} N={n:2d} ({k['trials']} trials): kinechain rot {k['rot_median_deg']:.3f} "
        f"(p95 {k['rot_p95_deg']:.3f}) deg [{k['rot_median_deg'] / best_r:.2f}x best OpenCV], "
        f"trans {k['trans_median_mm']:.2f} (p95 {k['trans_p95_mm']:.2f}) mm "
        f"[{k['trans_median_mm'] / best_t:.2f}x], coverage {k['coverage_95']:.3f}; "
        + ", ".join(f"{m} {v['rot_median_deg']:.3f}/{v['trans_median_mm']:.1f}" for m, v in others.items())
    )  # fmt: skip


def degenerate(trials, rng):
    """Every rotation about the last wrist joint (N = 10, pose noise 0.1 deg / 1 mm)."""
    rows = {m: [] for m in [*METHODS, *RWHE_METHODS]}
    refused, messages = 0, set()
    for _ in range(trials):
        X = pose(Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3) * 0.05)
        Q = np.tile(Q0, (10, 1))
        Q[:, 5] += np.linspace(-1.2, 1.2, 10)
        G = ROBOT.fk_batch(Q, frames=[LINK])[:, 0]
        Z = G[0] @ X @ pose(np.eye(3), [0.0, 0.0, 0.5])
        M = np.linalg.inv(X) @ np.linalg.inv(G) @ Z
        M = np.array([m @ pose(Rotation.from_rotvec(rng.normal(size=3) * np.radians(0.1)).as_matrix(),
                               rng.normal(size=3) * 1e-3) for m in M])  # fmt: skip
        for name, T in opencv(G, M).items():
            ok = np.isfinite(T).all() and np.linalg.det(T[:3, :3]) > 0
            rows[name].append(errors(T, X)[:2] if ok else (np.nan, np.nan))
        try:
            ours(Q, M, "pose")
        except kc.DegenerateMotionError as exc:
            refused += 1
            messages.add(str(exc).split(" (axis ratio")[0])
    out = {}
    for name, v in rows.items():
        a = np.array(v, float)
        out[name] = {
            "rot_median_deg": float(np.nanmedian(a[:, 0])), "trans_median_mm": float(np.nanmedian(a[:, 1])),
            "nan_or_reflection": int(np.isnan(a[:, 0]).sum()),
        }  # fmt: skip
    out["kinechain"] = {"refused": refused, "of": trials, "message": sorted(messages)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--poses", type=int, nargs="+", default=[5, 10, 20, 50])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=25)
    ap.add_argument("--cells", nargs="+", help="only these cells (names as in CELLS)")
    ap.add_argument("--no-degenerate", action="store_true")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args()
    chosen = [i for i, c in enumerate(CELLS) if not args.cells or c[0] in args.cells]
    chunks = -(-args.trials // args.chunk)
    tasks = [
        (ci, n, k, min(args.chunk, args.trials - k * args.chunk), args.seed)
        for k in range(chunks) for ci in chosen for n in args.poses
    ]  # fmt: skip
    raw = {(ci, n): {"rows": {}, "covered": []} for ci in chosen for n in args.poses}
    t0 = time.time()

    def write():
        cells = [
            {"cell": CELLS[ci][0], "poses": n, "methods": summarise(r)}
            for (ci, n), r in raw.items() if r["covered"]
        ]  # fmt: skip
        results = {"trials": args.trials, "seed": args.seed, "cells": cells,
                   "degenerate": degenerate_set, "seconds": time.time() - t0}  # fmt: skip
        if args.json:
            Path(args.json).write_text(json.dumps(results, indent=1))
        return results

    degenerate_set = {}
    if not args.no_degenerate:  # first: it is quick, and a run stopped early keeps it
        degenerate_set = degenerate(max(args.trials, 10), np.random.default_rng(args.seed))
        print("degenerate (all rotations about one axis):", json.dumps(degenerate_set, indent=1))
    with multiprocessing.get_context("fork").Pool(args.workers) as pool:
        for ci, n, r in pool.imap_unordered(_chunk, tasks):
            _merge(raw[(ci, n)], r)
            print(_line(CELLS[ci][0], n, summarise(raw[(ci, n)])), flush=True)
            write()
    write()
    print(f"{time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
