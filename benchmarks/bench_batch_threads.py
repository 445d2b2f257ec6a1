"""Aggregate fk_batch throughput with 1, 2 and 4 threads (configurations/s).

Panda, every link, N = 10,000 configurations per call. Each thread calls
``fk_batch`` on its own configurations for a fixed wall time; the aggregate rate is
all configurations computed divided by the wall time; the process CPU time per
configuration is printed beside it (on a shared machine the rate depends on the cores
other jobs leave free, the CPU time much less). With the numba backend one
thread at a time runs the parallel kernel (all numba threads) and any other thread
that calls meanwhile runs the serial kernel on its own thread (see docs/threads.md).

Run: ``.venv/bin/python benchmarks/bench_batch_threads.py [--seconds 2] [--backend numba]``
"""

from __future__ import annotations

import argparse
import json
import os
import threading
import time

import numpy as np

from kinechain.batch.backend import numba_available
from kinechain.batch.fk import fk_batch
from kinechain.loading import load

N = 10_000


def aggregate_rate(robot, threads: int, seconds: float, backend: str) -> dict[str, float]:
    """Configurations/s over all threads, and calls made, for ``seconds`` of wall time."""
    rng = np.random.default_rng(threads)
    Qs = [robot.random_configuration(N, seed=rng) for _ in range(threads)]
    outs = [np.empty((N, len(robot.link_names), 4, 4)) for _ in range(threads)]
    for Q, out in zip(Qs, outs):
        fk_batch(robot, Q, out=out, backend=backend)  # warm: compile, plan, pages
    calls = [0] * threads
    barrier = threading.Barrier(threads + 1)
    stop = [0.0]

    def work(k: int) -> None:
        barrier.wait()
        while time.perf_counter() < stop[0]:
            fk_batch(robot, Qs[k], out=outs[k], backend=backend)
            calls[k] += 1

    pool = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
    for t in pool:
        t.start()
    t0, c0 = time.perf_counter(), time.process_time()
    stop[0] = t0 + seconds
    barrier.wait()
    for t in pool:
        t.join()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    n = sum(calls) * N
    return {
        "threads": threads,
        "calls": sum(calls),
        "configs_per_s": n / wall,
        # CPU seconds of the whole process per configuration: the work, independent of
        # how many cores other jobs leave free (spinning pool threads count here too)
        "cpu_us_per_config": 1e6 * cpu / n,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="wall time per thread count")
    ap.add_argument("--backend", default="auto", choices=["auto", "numba", "numpy"])
    args = ap.parse_args()
    robot = load("panda")
    info: dict[str, object] = {"robot": "panda", "n_per_call": N, "cpus": os.cpu_count()}
    if numba_available() and args.backend != "numpy":
        import numba

        fk_batch(robot, robot.random_configuration(N, seed=np.random.default_rng(0)))
        info["numba_threads"] = numba.get_num_threads()
        info["threading_layer"] = numba.threading_layer()
    info["backend"] = args.backend
    rows = [aggregate_rate(robot, k, args.seconds, args.backend) for k in (1, 2, 4)]
    for r in rows:
        print(
            f"{r['threads']} thread(s): {r['configs_per_s']:,.0f} configurations/s "
            f"({r['calls']} calls, {r['cpu_us_per_config']:.3f} CPU µs per configuration)"
        )
    print(json.dumps({**info, "results": rows}))


if __name__ == "__main__":
    main()
