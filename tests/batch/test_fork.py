"""Processes after fk_batch: fork, spawn and forkserver children compute fk_batch again.

Each case runs a small script in a fresh interpreter (``subprocess.run`` with a
timeout, so a hang fails the test instead of blocking the suite). The script runs a
parallel ``fk_batch`` (N >= PARALLEL_MIN) in the parent, then starts a child that
runs it again and compares bit for bit with the parent's result; the child's exit
status is the verdict. Cases run under kinechain's default threading layer and with
the layer forced through ``NUMBA_THREADING_LAYER`` (``workqueue``; ``omp``, GNU OpenMP,
which is not fork-safe, where it loads).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from kinechain.batch.backend import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba is not installed")

#: Seconds a case may take (imports, a cached kernel load, one child); a hang fails.
TIMEOUT_S = 180

SCRIPT = textwrap.dedent(
    """
    import multiprocessing as mp
    import os
    import sys

    import numba
    import numpy as np

    from kinechain import load
    from kinechain.batch.kernels import PARALLEL_MIN
    from kinechain.batch.fk import fk_batch

    N = 2 * PARALLEL_MIN


    def child(Q, ref):
        robot = load("panda")
        sys.exit(0 if np.array_equal(fk_batch(robot, Q), ref) else 3)


    def main(how):
        robot = load("panda")
        Q = robot.random_configuration(N, seed=np.random.default_rng(5))
        ref = fk_batch(robot, Q)  # parallel: N >= PARALLEL_MIN
        layer = numba.threading_layer()
        if how == "os.fork":
            pid = os.fork()
            if pid == 0:
                ok = np.array_equal(fk_batch(robot, Q), ref)
                os._exit(0 if ok else 3)
            code = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
        else:
            p = mp.get_context(how).Process(target=child, args=(Q, ref))
            p.start()
            p.join()
            code = p.exitcode
        again = np.array_equal(fk_batch(robot, Q), ref)  # the parent still works
        print("layer", layer, "child", code, "parent", again)
        sys.exit(0 if code == 0 and again else 1)


    if __name__ == "__main__":
        main(sys.argv[1])
    """
)


def _omp_loads() -> bool:
    try:
        from numba.np.ufunc import omppool  # noqa: F401
    except ImportError:
        return False
    return True


def _run(tmp_path: Path, how: str, layer: str | None) -> subprocess.CompletedProcess[str]:
    script = tmp_path / "fork_case.py"
    script.write_text(SCRIPT)
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING_LAYER")}
    if layer is not None:
        env["NUMBA_THREADING_LAYER"] = layer
    return subprocess.run(
        [sys.executable, str(script), how],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        env=env,
        cwd=tmp_path,
    )


LAYERS = [
    None,
    "workqueue",
    pytest.param("omp", marks=pytest.mark.skipif(not _omp_loads(), reason="no OpenMP layer")),
]


@pytest.mark.parametrize("layer", LAYERS)
def test_os_fork_after_parallel_fk_batch(tmp_path: Path, layer: str | None) -> None:
    r = _run(tmp_path, "os.fork", layer)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "child 0 parent True" in r.stdout
    if layer is not None:
        assert f"layer {layer} " in r.stdout
    else:
        assert "layer workqueue " in r.stdout  # kinechain's choice when the user made none


@pytest.mark.parametrize("how", ["fork", "spawn", "forkserver"])
def test_multiprocessing_after_parallel_fk_batch(tmp_path: Path, how: str) -> None:
    r = _run(tmp_path, how, None)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "child 0 parent True" in r.stdout


@pytest.mark.skipif(not _omp_loads(), reason="no OpenMP layer")
@pytest.mark.parametrize("how", ["fork", "forkserver"])
def test_multiprocessing_with_forced_omp(tmp_path: Path, how: str) -> None:
    r = _run(tmp_path, how, "omp")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "layer omp child 0 parent True" in r.stdout
