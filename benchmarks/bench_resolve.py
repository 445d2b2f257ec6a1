"""Resolving 1M detections vs a bare numpy ``p @ R.T + t``, measured in the same run.

    PYTHONPATH=. python benchmarks/bench_resolve.py [--points 1000000] [--repeats 15]

``kinechain.resolve(robot.at(joints), ...)`` does everything a caller gets: validation, the
state (forward kinematics, timed with it), the chain lookup, the forward pass, the round trip through the inverse
transform on every point (epsilon), and the read-only result. The bare baseline
is only the forward pass with the same ``R`` and ``t``. Both are timed
interleaved, ``--repeats`` times each; the best and the median are printed [ms].
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import kinechain
from kinechain.loading import load


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--robot", default="ur5_camera")
    ap.add_argument("--sensor", default="wrist_camera")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    robot = load(args.robot)
    rng = np.random.default_rng(args.seed)
    joints = robot.random_configuration(rng)
    p = rng.uniform(-2.0, 2.0, size=(args.points, 3))
    T = robot.transform(robot.base_frame, args.sensor, joints)
    R, t = np.array(T.rotation), np.array(T.translation)

    res = kinechain.resolve(robot.at(joints), p, sensor=args.sensor)
    bare = p @ R.T + t
    assert np.allclose(res.points, bare, rtol=0.0, atol=1e-12), "resolve disagrees with numpy"

    t_res, t_bare = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        p @ R.T + t
        t_bare.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        kinechain.resolve(robot.at(joints), p, sensor=args.sensor)
        t_res.append(time.perf_counter() - t0)
    b_min, r_min = 1e3 * min(t_bare), 1e3 * min(t_res)
    b_med, r_med = 1e3 * float(np.median(t_bare)), 1e3 * float(np.median(t_res))
    print(f"{args.points} points, {args.robot}/{args.sensor}, {args.repeats} interleaved repeats")
    print(f"bare numpy p @ R.T + t : best {b_min:8.2f} ms   median {b_med:8.2f} ms")
    print(f"kinechain.resolve      : best {r_min:8.2f} ms   median {r_med:8.2f} ms")
    print(f"ratio resolve / bare   : best {r_min / b_min:8.2f}      median {r_med / b_med:8.2f}")
    print(f"round_trip_error       : {res.round_trip_error:.3e} m (trusted={res.trusted})")


if __name__ == "__main__":
    main()
