"""Timings of batched forward kinematics next to Pinocchio's loop (``kinechain bench``).

:func:`bench` takes a loaded robot (callers load it: ``bench(kinechain.load("panda"))``)
and returns a JSON-able dict of µs per configuration for each path. The comparison script
``benchmarks/bench_batch.py`` prints tables of it, with Jacobians and the N = 1 case.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from kinechain.batch.backend import numba_available
from kinechain.batch.checks import base_from_xyzquat
from kinechain.batch.fk import fk_batch
from kinechain.batch.plan import batch_plan
from kinechain.errors import ConfigurationError

__all__ = ["BENCH_BUDGET_S", "BENCH_LOOP_MAX", "base_matrix", "bench", "best_time", "random_base"]

#: Pinocchio's per-configuration loop is timed on at most this many configurations
#: (its cost per configuration does not depend on N).
BENCH_LOOP_MAX = 2000
#: Seconds of repeats per timing in :func:`bench` (each timing is the best of them).
BENCH_BUDGET_S = 0.25


def best_time(fn: Callable[[], Any], budget_s: float = 0.25, max_reps: int = 50) -> float:
    """Best wall time of ``fn()`` [s] over repeats fitting in about ``budget_s`` (>= 3)."""
    fn()  # warm: compile, plan, caches, page faults of reused buffers
    t = time.perf_counter()
    fn()
    first = time.perf_counter() - t
    reps = int(min(max_reps, max(3, budget_s / max(first, 1e-9))))
    best = first
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def random_base(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 7) base poses: xyz in [-1, 1] m and a uniformly random unit quaternion xyzw."""
    base = np.zeros((n, 7))
    base[:, :3] = rng.uniform(-1, 1, (n, 3))
    quat = rng.normal(size=(n, 4))
    base[:, 3:] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    return base


def base_matrix(xyzquat: np.ndarray) -> np.ndarray:
    """One (7,) ``(x, y, z, qx, qy, qz, qw)`` as a 4x4 pose [m]."""
    T = np.eye(4)
    T[:3, :] = base_from_xyzquat(np.asarray(xyzquat, float)[None], "base").reshape(3, 4)
    return T


def bench(robot: Any, n: int = 10_000, *, budget_s: float | None = None) -> dict[str, Any]:
    """Time forward kinematics of every link of ``robot`` for ``n`` random configurations.

    Side by side, in µs per configuration (best of repeats):

    * ``fk_batch`` with each backend (``numba`` when installed, ``numpy`` always): into a
      fresh array, into ``out=``, and the end effector (last link) alone;
    * Pinocchio's loop over configurations: ``framesForwardKinematics`` alone
      ("compute"), and with every link frame extracted by ``np.asarray(data.oMf[k])``
      (timed on at most :data:`BENCH_LOOP_MAX` configurations);
    * pytorch-kinematics on the CPU in float64, when it is installed (else ``None``);
    * ``robot.fk`` per call, for the N = 1 comparison.

    Returns a JSON-able dict: robot, n, sizes, ``us_per_config`` and ``ratios``
    (Pinocchio-with-extraction, pytorch-kinematics and robot.fk over the fastest
    kinechain path).
    """
    if n < 1:
        raise ConfigurationError(f"bench needs n >= 1 configurations, got {n}")
    budget = BENCH_BUDGET_S if budget_s is None else budget_s
    rng = np.random.default_rng(0)
    Q = robot.random_configuration(n, seed=rng)
    base = random_base(rng, n) if robot.layout.floating_base else None
    have_numba = numba_available()
    result: dict[str, Any] = {
        "robot": robot.name,
        "n": n,
        "links": len(robot.link_names),
        "dof": robot.dof,
        "joints": batch_plan(robot).num_joints,
        "output_bytes_per_config": len(robot.link_names) * 16 * 8,
        "numba": have_numba,
        "threads": _numba_threads() if have_numba else 1,
    }
    warm_up = getattr(robot, "warm_up", None)
    if have_numba and warm_up is not None:
        warm_up()  # no timing includes a compile, nor the numpy path serving meanwhile
    us = _time_kinechain(robot, Q, base, budget, have_numba)
    us.update(_time_pinocchio(robot, Q, base, budget))
    us["pytorch-kinematics"] = _bench_pytorch_kinematics(robot, Q, budget)
    v, bp = Q[0], None if base is None else base_matrix(base[0])
    us["robot.fk (per call)"] = 1e6 * best_time(lambda: robot.fk(v, base_pose=bp), 0.05, 50)
    result["us_per_config"] = us
    result["ratios"] = _ratios(us, have_numba)
    return result


def _time_kinechain(robot: Any, Q: np.ndarray, base: Any, budget: float, numba: bool) -> dict:
    n, ee = len(Q), robot.link_names[-1]
    per = 1e6 / n
    out = np.empty((n, len(robot.link_names), 4, 4))
    us: dict[str, float | None] = {}
    for b in ["numba", "numpy"] if numba else ["numpy"]:
        us[f"kinechain[{b}]"] = per * best_time(
            lambda b=b: fk_batch(robot, Q, base_poses=base, backend=b), budget
        )
        us[f"kinechain[{b}] out="] = per * best_time(
            lambda b=b: fk_batch(robot, Q, out=out, base_poses=base, backend=b), budget
        )
        us[f"kinechain[{b}] ee only"] = per * best_time(
            lambda b=b: fk_batch(robot, Q, frames=[ee], base_poses=base, backend=b), budget
        )
    return us


def _time_pinocchio(robot: Any, Q: np.ndarray, base: Any, budget: float) -> dict:
    import pinocchio as pin

    model, data = robot.layout.model, robot.layout.model.createData()
    m = min(len(Q), BENCH_LOOP_MAX)
    qs = [
        robot.q(Q[i], base_pose=None if base is None else base_matrix(base[i]), check_limits=False)
        for i in range(m)
    ]
    fids = [model.getFrameId(link, pin.BODY) for link in robot.link_names]

    def pin_compute() -> None:
        for q in qs:
            pin.framesForwardKinematics(model, data, q)

    def pin_extract() -> None:
        for q in qs:
            pin.framesForwardKinematics(model, data, q)
            [np.asarray(data.oMf[k]) for k in fids]

    return {
        "pinocchio loop compute": 1e6 / m * best_time(pin_compute, budget, 10),
        "pinocchio loop + extract": 1e6 / m * best_time(pin_extract, budget, 10),
    }


def _ratios(us: dict[str, float | None], have_numba: bool) -> dict[str, float]:
    fastest = min(v for k, v in us.items() if k.startswith("kinechain") and "ee" not in k)
    ratios = {}
    for k in ("pinocchio loop + extract", "pytorch-kinematics", "robot.fk (per call)"):
        value = us.get(k)
        if value is not None:
            ratios[f"{k} / kinechain"] = value / fastest
    if have_numba:
        ratios["numpy / numba"] = us["kinechain[numpy]"] / us["kinechain[numba]"]  # type: ignore[operator]
    return ratios


def _numba_threads() -> int:
    import numba

    return int(numba.get_num_threads())


def _bench_pytorch_kinematics(robot: Any, Q: np.ndarray, budget_s: float) -> float | None:
    """µs per configuration of pytorch-kinematics (CPU, float64, every link), or None when
    it is not installed or cannot build this robot."""
    try:
        import pytorch_kinematics as pk  # type: ignore[import-not-found]
        import torch  # type: ignore[import-not-found]
    except ImportError:
        return None
    try:
        chain = pk.build_chain_from_urdf(robot.source.urdf.text).to(dtype=torch.float64)
        names = chain.get_joint_parameter_names()
        cols = [robot.joint_names.index(j) if j in robot.joint_names else -1 for j in names]
        th = np.zeros((len(Q), len(names)))
        for k, c in enumerate(cols):
            if c >= 0:
                th[:, k] = Q[:, c]
        theta = torch.from_numpy(th)

        def run() -> None:
            ret = chain.forward_kinematics(theta)
            [t.get_matrix() for t in ret.values()]

        return 1e6 / len(Q) * best_time(run, budget_s, 20)
    except Exception:  # noqa: BLE001 - an optional comparison must not break the bench
        return None
