"""Aggregate throughput of one shared Robot's ``transform`` from 1, 2 and 4 threads.

Every thread calls ``robot.transform("panda_hand", "panda_link0", q)`` on the same
Panda with its own configurations (float64 arrays, the fast path). The work is
Python and Pinocchio calls that hold the GIL, so threads cannot add throughput
on CPython; what this measures is that they do not lose it either (no global
lock, no per-call contention beyond the GIL itself). Best of several rounds.

Run: python benchmarks/bench_threads.py [--calls N] [--rounds R]
"""

from __future__ import annotations

import argparse
import threading
import time

import numpy as np

from kinechain import load


def _round(robot, configs: list[list[np.ndarray]]) -> float:
    """Seconds for every thread to run through its configurations once."""
    barrier = threading.Barrier(len(configs) + 1)

    def work(qs: list[np.ndarray]) -> None:
        barrier.wait()
        for q in qs:
            robot.transform("panda_hand", "panda_link0", q)

    threads = [threading.Thread(target=work, args=(qs,)) for qs in configs]
    for t in threads:
        t.start()
    barrier.wait()
    start = time.perf_counter()
    for t in threads:
        t.join()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20_000, help="calls per round, all threads")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    robot = load("panda")
    rng = np.random.default_rng(0)
    Q = robot.random_configuration(args.calls, seed=rng)
    robot.transform("panda_hand", "panda_link0", Q[0])  # this thread's data, imports
    for n in (1, 2, 4):
        configs = [list(Q[k::n]) for k in range(n)]
        best = min(_round(robot, configs) for _ in range(args.rounds))
        print(
            f"transform, {n} thread(s): {args.calls / best:10,.0f} calls/s aggregate "
            f"({best / args.calls * 1e6:.2f} us per call)"
        )


if __name__ == "__main__":
    main()
