"""fk_batch from many threads at once, compared bit for bit with serial results.

Every thread gets its own configurations (large batches that take the parallel kernel,
small ones that take the serial kernel); the expected poses are computed beforehand
on the main thread, one call at a time. A fresh interpreter repeats the stress with
the numba threading layer forced through ``NUMBA_THREADING_LAYER`` (``workqueue``,
which is not thread-safe: today's code aborts the interpreter there).
"""

from __future__ import annotations

import gc
import os
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

from kinechain.batch.backend import numba_available
from kinechain.batch.fk import fk_batch
from kinechain.batch.plan import PLANS, batch_plan
from kinechain.loading import load

HAVE_NUMBA = numba_available()
BACKENDS = ["numpy"] + (["numba"] if HAVE_NUMBA else [])
#: Threads calling fk_batch at once.
THREADS = 8
#: Calls per thread.
CALLS = 6
#: Seconds the subprocess stress may take; a hang or abort fails.
TIMEOUT_S = 240


def _parallel_min() -> int:
    if not HAVE_NUMBA:
        return 2048
    from kinechain.batch.kernels import PARALLEL_MIN

    return PARALLEL_MIN


def _stress(robot, backend: str) -> int:
    """Run THREADS x CALLS concurrent fk_batch calls; the number of wrong results."""
    rng = np.random.default_rng(11)
    big = _parallel_min()
    sizes = [big if k % 2 == 0 else 100 for k in range(THREADS)]
    Qs = [robot.random_configuration(n, seed=rng) for n in sizes]
    frames = [None, ["panda_hand"], ["panda_link3", "panda_link7"]]
    jobs = [(Qs[k], frames[k % 3]) for k in range(THREADS)]
    expected = [fk_batch(robot, Q, frames=f, backend=backend) for Q, f in jobs]
    wrong: list[int] = []
    errors: list[BaseException] = []
    barrier = threading.Barrier(THREADS)

    def work(k: int) -> None:
        Q, f = jobs[k]
        try:
            barrier.wait()
            for _ in range(CALLS):
                if not np.array_equal(fk_batch(robot, Q, frames=f, backend=backend), expected[k]):
                    wrong.append(k)
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in range(THREADS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    assert not errors, errors
    return len(wrong)


@pytest.mark.parametrize("backend", BACKENDS)
def test_threads_match_serial(backend: str) -> None:
    robot = load("panda")
    assert _stress(robot, backend) == 0


SCRIPT = textwrap.dedent(
    """
    import sys
    import numba
    from kinechain.loading import load
    sys.path.insert(0, sys.argv[1])
    from test_batch_threads import _stress

    wrong = _stress(load("panda"), "numba")
    print("layer", numba.threading_layer(), "wrong", wrong)
    sys.exit(0 if wrong == 0 else 1)
    """
)


def _omp_loads() -> bool:
    try:
        from numba.np.ufunc import omppool  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
@pytest.mark.parametrize(
    "layer",
    [
        None,
        "workqueue",
        pytest.param("omp", marks=pytest.mark.skipif(not _omp_loads(), reason="no OpenMP")),
    ],
)
def test_threads_under_each_threading_layer(layer: str | None) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING_LAYER")}
    if layer is not None:
        env["NUMBA_THREADING_LAYER"] = layer
    here = os.path.dirname(os.path.abspath(__file__))
    r = subprocess.run(
        [sys.executable, "-c", SCRIPT, here],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        env=env,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"layer {layer or 'workqueue'} wrong 0" in r.stdout


def test_plan_cache_is_shared_and_not_on_the_robot() -> None:
    """Threads asking at once for the same frame selections get the same plan objects,
    and the cache is kept off the robot (no attribute added to it)."""
    robot = load("panda")
    keys = [None, ("panda_hand",), ("panda_link2", "panda_link5")]
    got: list[list[object]] = [[] for _ in keys]
    barrier = threading.Barrier(THREADS)

    def work() -> None:
        barrier.wait()
        for _ in range(20):
            for k, key in enumerate(keys):
                got[k].append(batch_plan(robot, key))

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=work) for _ in range(THREADS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    for plans in got:
        assert len(plans) == 20 * THREADS
        assert all(p is plans[0] for p in plans)
    assert got[1][0].frames == ("panda_hand",)
    assert not hasattr(robot, "_batch_plan") and not hasattr(robot, "_batch_limits")


def test_plan_cache_drops_a_dead_robot() -> None:
    robot = load("ur5")
    fk_batch(robot, np.zeros((2, robot.dof)))
    assert PLANS.get(robot.layout) is not None
    before = len(PLANS)
    del robot
    gc.collect()
    assert len(PLANS) == before - 1
