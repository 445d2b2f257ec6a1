"""Single-configuration calls next to their raw Pinocchio baselines, timed in one process.

:func:`run` times each kinechain call and the Pinocchio code a user would write instead,
interleaved (kinechain, baseline, kinechain, ...) so that both see the same machine load,
and keeps the best of several rounds of each (the least-disturbed estimate of a call's
cost). Each row gives the ratio kinechain / baseline and the largest ratio wanted. Used by
``benchmarks/bench_single.py`` and ``kinechain bench --single``.

Baselines (Pinocchio 3 Python API, one ``Data`` made beforehand, ``q`` prepared):

* ``framesForwardKinematics(model, data, q)`` then one ``data.oMf[id].homogeneous``;
* ``framesForwardKinematics`` then ``.homogeneous`` of every frame of the robot
  (``data.oMf.tolist()``, the fastest way out of Pinocchio);
* ``framesForwardKinematics`` alone;
* ``computeFrameJacobian(model, data, q, id, LOCAL_WORLD_ALIGNED)``.
"""

from __future__ import annotations

import timeit
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from typing import Any

import numpy as np
import pinocchio as pin

__all__ = ["run", "format_rows", "crossover"]

#: Rounds per measurement; the best round is kept.
ROUNDS = 7
#: Wall time each round aims at [s].
ROUND_S = 0.02


def _per_call_us(fn: Callable[[], Any], number: int) -> float:
    return timeit.timeit(fn, number=number) / number * 1e6


def _pair(ours: Callable[[], Any], base: Callable[[], Any], rounds: int) -> tuple[float, float]:
    """Best per-call time [us] of ``ours`` and of ``base``, measured alternately."""
    ours(), base()  # warm both (first-call compilation, caches)
    number = max(1, int(ROUND_S / max(_per_call_us(ours, 10) * 1e-6, 1e-8)))
    best_o = best_b = float("inf")
    for _ in range(rounds):
        best_o = min(best_o, _per_call_us(ours, number))
        best_b = min(best_b, _per_call_us(base, number))
    return best_o, best_b


def _robot(robot_name: str) -> Any:
    """A registry robot built by the robot layer (its declared sensors are not attached:
    pass ``robot=kinechain.load(name)`` to :func:`run` to time those frames too)."""
    from kinechain.robot.model import Robot
    from kinechain.robot.registry import get_entry
    from kinechain.urdf.reader import read_urdf

    entry = get_entry(robot_name)
    return Robot(
        read_urdf(entry.urdf),
        name=entry.name,
        floating_base=entry.floating_base,
        entry=entry,
        package_dirs=entry.package_dirs,
    )


def _cases(robot: Any, target: str, source: str, seed: int) -> list[tuple[Any, ...]]:
    """``(call, target ratio or None, kinechain callable, baseline name, baseline callable)``."""
    joints = robot.random_configuration(None, seed=seed)
    v = np.array([joints[n] for n in robot.joint_names], np.float64)
    model = robot.layout.model
    data = model.createData()
    q = robot.q(v)
    ft = model.getFrameId(target)
    ids = [model.getFrameId(n) for n in robot.frame_names if n != "world"]
    one = "framesForwardKinematics + one .homogeneous"

    def fk_one() -> Any:
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[ft].homogeneous

    def fk_all() -> Any:
        pin.framesForwardKinematics(model, data, q)
        oMf = data.oMf.tolist()
        return np.array([oMf[i].homogeneous for i in ids])

    cases: list[tuple[Any, ...]] = [
        (f"transform({target!r}, {source!r}, dict)", 2.0,
         lambda: robot.transform(target, source, joints), one, fk_one),
        (f"transform({target!r}, {source!r}, array)", 1.5,
         lambda: robot.transform(target, source, v), one, fk_one),
        (f"transform({target!r}, {robot.link_names[len(robot.link_names) // 2]!r}, array)",
         1.5, lambda: robot.transform(target, robot.link_names[len(robot.link_names) // 2], v),
         one, fk_one),
        (f"fk(array), {len(robot.frame_names)} frames", 0.5, lambda: robot.fk(v),
         "framesForwardKinematics + every frame's .homogeneous", fk_all),
        ("fk_batch(q[None])", 3.0, lambda: robot.fk_batch(v[None]),
         "framesForwardKinematics", lambda: pin.framesForwardKinematics(model, data, q)),
    ]  # fmt: skip
    if hasattr(robot, "at"):
        state, fresh = robot.at(v), robot.at(v)  # fresh: no product kept (see below)
        mid = robot.link_names[len(robot.link_names) // 2]  # neither frame the base
        cases += [
            (f"state.transform({target!r}, {source!r})", 0.7,
             lambda: state.transform(target, source), one, fk_one),
            (f"state.transform({target!r}, {mid!r})", 0.7,
             lambda: state.transform(target, mid), one, fk_one),
            (f"state.transform({target!r}, {mid!r}) 1st of pair", None,
             lambda: fresh.transform(target, mid), one, fk_one, _no_kept_products),
            ("at(array)", None, lambda: robot.at(v),
             "framesForwardKinematics + every frame's .homogeneous", fk_all),
        ]  # fmt: skip
    if hasattr(robot, "jacobian"):
        lwa = pin.LOCAL_WORLD_ALIGNED
        cases.append(
            (f"jacobian({target!r}, array)", None, lambda: robot.jacobian(target, v),
             "computeFrameJacobian LOCAL_WORLD_ALIGNED",
             lambda: pin.computeFrameJacobian(model, data, q, ft, lwa))
        )  # fmt: skip
    return cases


@contextmanager
def _no_kept_products() -> Iterator[None]:
    """Every ``state.transform`` between moving frames computes its product (none kept):
    what the first lookup of a pair costs."""
    from kinechain.robot import state as state_module

    kept = state_module.PRODUCTS_KEPT
    state_module.PRODUCTS_KEPT = 0
    try:
        yield
    finally:
        state_module.PRODUCTS_KEPT = kept


def run(
    robot_name: str = "panda",
    *,
    robot: Any = None,
    target: str | None = None,
    source: str | None = None,
    rounds: int = ROUNDS,
    seed: int = 0,
    compiled: bool = True,
) -> list[dict[str, Any]]:
    """Time each single-configuration call next to its Pinocchio baseline.

    Args:
        robot_name: a registry robot (ignored when ``robot`` is given).
        robot: a loaded Robot to time instead (e.g. ``kinechain.load(name)``).
        target, source: the frames of the ``transform`` rows (default: the last link
            and the base frame; for panda, ``panda_hand`` and ``panda_link0``).
        rounds: measurement rounds; the best of each is kept.
        seed: seeds the configuration.
        compiled: compile the robot's kernels before timing (no row includes a compile:
            :func:`kinechain.batch.compiled_single.compile_kernels`). An older checkout
            timed by ``benchmarks/bench_single.py --before`` has ``Robot.warm_up`` and a
            Pinocchio path instead: ``True`` times it after ``warm_up()``, ``False`` with
            Pinocchio serving.

    Returns:
        One dict per call: ``call``, ``kinechain_us``, ``baseline``, ``baseline_us``,
        ``ratio`` (kinechain / baseline), ``target`` (largest ratio wanted, or None),
        ``ok`` (ratio within target, or None), ``engine`` (``"compiled"``, ``"numpy"`` or,
        for an older checkout, ``"pinocchio"``).
    """
    robot = _robot(robot_name) if robot is None else robot
    if not hasattr(robot, "source"):  # an older checkout: a process-wide engine or Pinocchio
        return _run_older(robot, target, source, rounds, seed, compiled)
    import kinechain.batch.backend as backend

    if not backend.numba_available():
        return _run(robot, target, source, rounds, seed, "numpy")
    if compiled:
        robot.warm_up()
    return _run(robot, target, source, rounds, seed, "compiled")


def _run_older(
    robot: Any, target: str | None, source: str | None, rounds: int, seed: int, compiled: bool
) -> list[dict[str, Any]]:
    """:func:`run` on a checkout whose single queries Pinocchio served until ``warm_up``."""
    if compiled:
        robot.warm_up()
        return _run(robot, target, source, rounds, seed, "compiled")
    import importlib

    engines = importlib.import_module("kinechain.robot.engines")  # that checkout's slot
    with engines.using(None):
        return _run(robot, target, source, rounds, seed, "pinocchio")


def _run(
    robot: Any, target: str | None, source: str | None, rounds: int, seed: int, engine: str
) -> list[dict[str, Any]]:
    links = robot.link_names
    target = target or ("panda_hand" if "panda_hand" in links else links[-1])
    source = source or robot.base_frame
    rows = []
    for call, goal, ours, base_name, base, *context in _cases(robot, target, source, seed):
        with (context[0] if context else nullcontext)():
            t_ours, t_base = _pair(ours, base, rounds)
        ratio = t_ours / t_base
        rows.append(
            {
                "robot": robot.name,
                "call": call,
                "kinechain_us": t_ours,
                "baseline": base_name,
                "baseline_us": t_base,
                "ratio": ratio,
                "target": goal,
                "ok": None if goal is None else ratio <= goal,
                "engine": engine,
            }
        )
    return rows


def crossover(
    robot: Any, sizes: tuple[int, ...] = (1, 2, 4, 8, 16, 32, 64), seed: int = 0
) -> int | None:
    """The smallest N of ``sizes`` at which one ``fk_batch`` of N configurations beats N
    ``fk`` calls (None when none does)."""
    for n in sizes:
        Q = robot.random_configuration(n, seed=seed + n)
        t_batch, t_loop = _pair(
            lambda Q=Q: robot.fk_batch(Q), lambda Q=Q: [robot.fk(x) for x in Q], 3
        )
        if t_batch < t_loop:
            return n
    return None


def format_rows(rows: list[dict[str, Any]]) -> str:
    """The rows as a text table (one line per call)."""
    head = (
        f"{'call':52} {'kinechain us':>12} {'baseline us':>11} {'ratio':>6} {'target':>7}  baseline"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        goal = "-" if r["target"] is None else f"<={r['target']:g}"
        mark = "" if r["ok"] is None else (" ok" if r["ok"] else " MISSED")
        lines.append(
            f"{r['call']:52} {r['kinechain_us']:12.2f} {r['baseline_us']:11.2f} "
            f"{r['ratio']:6.2f} {goal:>7}{mark:7} {r['baseline']}"
        )
    return "\n".join(lines)
