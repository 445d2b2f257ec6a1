"""Batched forward kinematics, side by side: kinechain's backends, Pinocchio, pytorch-kinematics.

For each robot and batch size N it times (µs per configuration, best of repeats, every
link's 4x4 pose unless "ee only"):

* kinechain ``fk_batch`` with the compiled backend (numba, when installed) and the
  pure-numpy fallback: into a fresh array, into ``out=``, end effector only;
* Pinocchio's per-configuration loop: ``framesForwardKinematics`` alone, and with every
  link frame extracted by ``np.asarray(data.oMf[k])`` (on at most 2,000 configurations);
* pytorch-kinematics on the CPU in float64, when installed (this script never installs it);
* ``robot.fk`` per call (the N = 1 reference).

Then, on the first robot (issue 19 and 16 targets, each next to its baseline in this run):

* ``fk_batch`` at N = 1 against ``framesForwardKinematics`` alone (target: <= 3x), and the
  crossover N from which one ``fk_batch`` call beats a loop of ``robot.fk``;
* ``jacobian_batch`` of the last link against a loop of Pinocchio's ``computeFrameJacobian``
  (LOCAL_WORLD_ALIGNED), µs per configuration (target: >= 20x faster);
* the wall time of ``bench(load("ur5"), n=64)`` (target: < 60 s; it was a test assertion).

Usage::

    python benchmarks/bench_batch.py [--robots panda ur5 talos] [--n 1 100 10000 100000]
                                     [--budget 0.25] [--json PATH]

Runs in well under two minutes on two cores with the defaults.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from kinechain.batch.backend import numba_available  # noqa: E402
from kinechain.batch.fk import fk_batch  # noqa: E402
from kinechain.bench import batch as batch_bench  # noqa: E402
from kinechain.loading import load  # noqa: E402

COLUMNS = [
    ("kinechain[numba]", "numba"),
    ("kinechain[numba] out=", "numba out="),
    ("kinechain[numba] ee only", "numba ee"),
    ("kinechain[numpy]", "numpy"),
    ("kinechain[numpy] out=", "numpy out="),
    ("kinechain[numpy] ee only", "numpy ee"),
    ("pinocchio loop compute", "pin comp"),
    ("pinocchio loop + extract", "pin+extr"),
    ("pytorch-kinematics", "pytorch-k"),
]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["panda", "ur5", "talos"])
    parser.add_argument("--n", nargs="+", type=int, default=[1, 100, 10_000, 100_000])
    parser.add_argument("--budget", type=float, default=0.25, help="seconds per timing")
    parser.add_argument("--json", type=Path, help="write the results here")
    args = parser.parse_args(argv)

    try:
        import pytorch_kinematics  # noqa: F401

        have_pk = True
    except ImportError:
        have_pk = False
    t0 = time.perf_counter()
    if numba_available():  # compile (or load the cache) outside any timing
        r = load(args.robots[0])
        fk_batch(r, r.random_configuration(4096, seed=np.random.default_rng(0)))
    print(
        f"kinechain batch FK, µs per configuration (best of repeats); "
        f"numba: {'yes' if numba_available() else 'NOT INSTALLED'}; "
        f"pytorch-kinematics: {'yes' if have_pk else 'not installed (column n/a)'}; "
        f"{os.cpu_count()} CPUs, {platform.processor() or platform.machine()}"
    )
    header = f"{'robot':8s} {'N':>7s} " + " ".join(f"{c[1]:>10s}" for c in COLUMNS)
    header += f" {'fk/call':>8s} {'extr/best':>9s} {'pk/best':>8s}"
    print(header)
    print("-" * len(header))
    results = []
    for name in args.robots:
        for n in args.n:
            res = batch_bench.bench(load(name), n, budget_s=args.budget)
            results.append(res)
            us = res["us_per_config"]
            row = f"{name:8s} {n:7d} "
            row += " ".join(_cell(us.get(key)) for key, _ in COLUMNS)
            ratios = res["ratios"]
            row += f" {us['robot.fk (per call)']:8.2f}"
            row += f" {ratios.get('pinocchio loop + extract / kinechain', float('nan')):8.1f}x"
            pk = ratios.get("pytorch-kinematics / kinechain")
            row += f" {pk:7.1f}x" if pk is not None else f" {'n/a':>8s}"
            print(row, flush=True)
    extra = single_and_jacobian(args.robots[0], args.budget)
    elapsed = time.perf_counter() - t0
    print(
        f"\n'best' = the fastest kinechain path for all links (fresh or out=). "
        f"pin+extr and pin comp are timed on min(N, {batch_bench.BENCH_LOOP_MAX}) configurations. "
        f"Total {elapsed:.0f} s."
    )
    if args.json:
        payload = {
            "cpus": os.cpu_count(),
            "machine": platform.machine(),
            "python": platform.python_version(),
            "numba": numba_available(),
            "pytorch_kinematics": have_pk,
            "elapsed_s": elapsed,
            "results": results,
            "single_and_jacobian": extra,
        }
        args.json.write_text(json.dumps(payload, indent=2))
        print(f"wrote {args.json}")
    return 0


def _us(fn, budget: float, n: int = 1) -> float:
    """Best µs per configuration of ``fn()`` computing ``n`` configurations."""
    return 1e6 * batch_bench.best_time(fn, budget, 2000) / n


def single_and_jacobian(name: str, budget: float) -> dict:
    """Print and return the N = 1, crossover, Jacobian and bench-smoke figures."""
    import pinocchio as pin

    from kinechain.batch.compiled_single import compile_kernels
    from kinechain.batch.jacobian import jacobian_batch

    robot = load(name)
    rng = np.random.default_rng(1)
    model, data = robot.layout.model, robot.layout.model.createData()
    res: dict = {"robot": name}
    Q1 = robot.random_configuration(1, seed=rng)
    q = robot.q(Q1[0], check_limits=False)
    res["framesForwardKinematics us"] = _us(
        lambda: pin.framesForwardKinematics(model, data, q), budget
    )
    compile_kernels(robot.layout)  # no timing below includes a compile
    res["fk_batch N=1 us"] = _us(lambda: robot.fk_batch(Q1), budget)
    res["fk_batch N=1 / framesForwardKinematics"] = (
        res["fk_batch N=1 us"] / res["framesForwardKinematics us"]
    )
    fk_us = _us(lambda: robot.fk(Q1[0]), budget)
    res["robot.fk us"] = fk_us
    crossover = None
    for n in (1, 2, 4, 8, 16, 32, 64):
        Qn = robot.random_configuration(n, seed=rng)
        batch_us = _us(lambda Qn=Qn: robot.fk_batch(Qn), budget) * n
        if batch_us < fk_us * n and crossover is None:
            crossover = n
    res["crossover N (fk_batch beats a loop of robot.fk)"] = crossover
    frame = robot.link_names[-1]
    fid = robot.layout.pin_frame_ids[robot.layout.index(frame)]
    N = 100_000
    QN = robot.random_configuration(N, seed=rng)
    out = np.empty((N, 6, robot.dof))
    qs = [robot.q(x, check_limits=False) for x in QN[:2000]]
    ref = pin.LOCAL_WORLD_ALIGNED

    def pin_loop() -> None:
        for qq in qs:
            pin.computeFrameJacobian(model, data, qq, fid, ref)

    res["computeFrameJacobian loop us"] = _us(pin_loop, budget, len(qs))
    res["jacobian_batch us"] = _us(lambda: jacobian_batch(robot, QN, frame, out=out), budget, N)
    res["jacobian_batch LOCAL us"] = _us(
        lambda: jacobian_batch(robot, QN, frame, expressed_in=frame, out=out), budget, N
    )
    res["computeFrameJacobian loop / jacobian_batch"] = (
        res["computeFrameJacobian loop us"] / res["jacobian_batch us"]
    )
    t = time.perf_counter()
    batch_bench.bench(load("ur5"), n=64, budget_s=0.01)
    res["bench(ur5, n=64) s"] = time.perf_counter() - t
    print(f"\n{name}: single queries and Jacobians (µs per configuration, this run)")
    for key, value in res.items():
        if key != "robot":
            print(f"  {key:52s} {value if not isinstance(value, float) else round(value, 4)}")
    print(
        "  (the robot's kernels compiled first) targets: fk_batch N=1 <= 3x "
        "framesForwardKinematics; jacobian_batch >= 20x the computeFrameJacobian loop; "
        "bench(ur5, n=64) < 60 s"
    )
    return res


def _cell(v: float | None) -> str:
    return f"{v:10.3f}" if v is not None else f"{'n/a':>10s}"


if __name__ == "__main__":
    raise SystemExit(main())
