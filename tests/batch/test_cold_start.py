"""A fresh machine: the first calls with an empty numba cache never wait for the compiler.

Each case runs scripts in fresh interpreters with their own empty ``NUMBA_CACHE_DIR``.
With the default policy (``KINECHAIN_COMPILE`` unset: background) the first ``fk_batch``
is served by the numpy path, says so on stderr, and starts one background build; a command
line query made while it runs is served the same way; once the build has ended (the first
script waits on its child process, with a timeout), that process and a new one load the
compiled kernels from the cache: numba reports cache hits and no compile, and the new one
prints nothing.
The answers are Pinocchio's throughout.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import kinechain.compiling as compiling
from kinechain.batch.backend import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba is not installed")

#: Seconds the background build may take with an empty cache on a loaded 2-core machine.
BUILD_TIMEOUT_S = 900
#: Seconds a script that compiles nothing may take (imports, loading, numpy FK).
QUICK_TIMEOUT_S = 180
#: Agreement of fk_batch with Pinocchio's framesForwardKinematics [m].
POSE_TOLERANCE_M = 1e-12

FIRST = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from kinechain import load
    import kinechain.compiling as compiling
    from kinechain.batch import kernels

    robot = load("panda")
    Q = robot.random_configuration(5000, seed=7)
    P = robot.fk_batch(Q)
    q = [robot.q(Q[i]) for i in (0, 4999)]
    ref = [robot.layout.reference_poses(qi)[[robot.layout.frame_names.index(f)
           for f in robot.link_names]] for qi in q]
    err = max(float(np.abs(P[i] - r).max()) for i, r in zip((0, 4999), ref))
    compiled = sum(len(k.overloads) for k in (kernels._serial, kernels._parallel, kernels.first_bad_value))
    child = compiling.build_process()
    print(json.dumps({"err": err, "compiled": compiled, "pid": child.pid if child else None,
                      "poses": P[[0, 4999]].tolist()}), flush=True)
    sys.stdin.readline()  # the test runs the command line now, then lets this script go on
    code = child.wait(float(sys.argv[1]))
    again = robot.fk_batch(Q)  # the same process, once the kernels are cached
    misses = sum(sum(k.stats.cache_misses.values()) for k in (kernels._serial, kernels._parallel))
    hits = sum(sum(k.stats.cache_hits.values()) for k in (kernels._serial, kernels._parallel))
    err = float(np.abs(again - P).max())
    print(json.dumps({"exit": code, "hits": hits, "misses": misses, "err": err}), flush=True)
    """
)

LATER = textwrap.dedent(
    """
    import json
    import numpy as np
    from kinechain import load
    from kinechain.batch import kernels

    robot = load("panda")
    Q = robot.random_configuration(5000, seed=7)
    P = robot.fk_batch(Q)
    groups = ((kernels._serial, kernels._parallel), (kernels.first_bad_value,))  # chunk, scan
    print(json.dumps({"hits": [sum(sum(k.stats.cache_hits.values()) for k in g) for g in groups],
                      "misses": [sum(sum(k.stats.cache_misses.values()) for k in g) for g in groups],
                      "poses": P[[0, 4999]].tolist()}))
    """
)


def _env(cache: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != compiling.ENVIRONMENT_VARIABLE}
    return {**env, "NUMBA_CACHE_DIR": str(cache), **extra}


def _cli_fk(env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "kinechain", "fk", "panda", "--joint", "panda_joint2=0.4",
         "--frames", "panda_hand", "--json"],
        capture_output=True, text=True, timeout=QUICK_TIMEOUT_S, env=env,
    )  # fmt: skip


def _hand(run: subprocess.CompletedProcess) -> np.ndarray:
    assert run.returncode == 0, run.stderr
    return np.array(json.loads(run.stdout)["frames"]["panda_hand"]["matrix"])


def test_an_empty_cache_serves_numpy_while_the_kernels_build_then_loads_them(tmp_path: Path):
    cache = tmp_path / "numba_cache"
    env = _env(cache)
    first = subprocess.Popen(
        [sys.executable, "-c", FIRST, str(BUILD_TIMEOUT_S)], stdin=subprocess.PIPE,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    try:
        line = first.stdout.readline()  # blocks until the first fk_batch returned
        assert line, first.stderr.read()
        got = json.loads(line)
        during = _cli_fk(env)  # the build is running: served by the numpy path too
        first.stdin.write("\n")
        first.stdin.flush()
        out, err = first.communicate(timeout=BUILD_TIMEOUT_S)
    finally:
        first.kill()
    # the first fk_batch: the numpy path (nothing compiled in the process), right answers
    assert got["compiled"] == 0 and got["err"] < POSE_TOLERANCE_M, got
    assert got["pid"] is not None
    log = cache / compiling.LOG_NAME
    notice = compiling.BACKGROUND_MESSAGE.format(
        label="fk_batch", estimate=compiling.BUILD_ESTIMATE_S, log=log
    )
    assert err.splitlines()[0] == notice, err
    assert "compiling the" not in err, err
    switched = json.loads(out)
    assert switched["exit"] == 0, (out, log.read_text())
    # the same process runs the compiled kernels once they are cached: loaded, not compiled
    assert switched["hits"] >= 1 and switched["misses"] == 0, switched
    assert switched["err"] < POSE_TOLERANCE_M, switched
    assert not (cache / compiling.LOCK_NAME).exists()  # the build removed its lock
    assert "every kernel cached" in log.read_text()
    assert during.stderr.startswith("kinechain: the numpy path serves single queries")
    assert len(during.stderr.splitlines()) == 1, during.stderr  # once per process
    # a later process: the compiled kernels, loaded from the cache, silently
    later = subprocess.run(
        [sys.executable, "-c", LATER], capture_output=True, text=True,
        timeout=QUICK_TIMEOUT_S, env=env,
    )  # fmt: skip
    assert later.returncode == 0, later.stderr
    stats = json.loads(later.stdout)
    assert min(stats["hits"]) >= 1 and stats["misses"] == [0, 0], stats
    assert later.stderr == "", later.stderr
    np.testing.assert_allclose(stats["poses"], got["poses"], rtol=0, atol=POSE_TOLERANCE_M)
    after = _cli_fk(env)
    assert after.stderr == "", after.stderr
    np.testing.assert_allclose(_hand(after), _hand(during), rtol=0, atol=POSE_TOLERANCE_M)


NEVER = textwrap.dedent(
    """
    import json
    import numpy as np
    from kinechain import load
    from kinechain.batch import kernels
    import kinechain.compiling as compiling

    robot = load("panda")
    Q = robot.random_configuration(3000, seed=3)
    P = robot.fk_batch(Q)
    J = robot.jacobian_batch(Q[:20], "panda_hand")
    T = robot.transform("panda_link0", "panda_hand", Q[1])
    ref = robot.layout.reference_poses(robot.q(Q[1]))[robot.layout.frame_names.index("panda_hand")]
    Jref = robot.layout.reference_jacobian(robot.q(Q[2]), "panda_hand", robot.base_frame)
    print(json.dumps({
        "compiled": sum(len(k.overloads) for k in (kernels._serial, kernels.first_bad_value)),
        "err": max(float(np.abs(np.asarray(T) - ref).max()),
                   float(np.abs(P[1, robot.link_names.index("panda_hand")] - ref).max())),
        "jerr": float(np.abs(J[2] - Jref).max()),
        "child": compiling.build_process() is not None}))
    """
)


def test_never_compiles_nothing_and_serves_numpy(tmp_path: Path):
    """``KINECHAIN_COMPILE=never``: numpy answers (Pinocchio's), one line for the process
    (naming the first call), no build started, nothing written to the cache."""
    cache = tmp_path / "numba_cache"
    run = subprocess.run(
        [sys.executable, "-c", NEVER], capture_output=True, text=True,
        timeout=QUICK_TIMEOUT_S, env=_env(cache, KINECHAIN_COMPILE="never"),
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    got = json.loads(run.stdout)
    assert got == {**got, "compiled": 0, "child": False}, got
    assert got["err"] < POSE_TOLERANCE_M and got["jerr"] < POSE_TOLERANCE_M, got
    assert run.stderr.splitlines() == [
        compiling.NEVER_MESSAGE.format(label="fk_batch", reason="KINECHAIN_COMPILE=never")
    ]
    assert not cache.exists() or not any(cache.rglob("*.nbi"))
