"""Inverse kinematics for one target or N: the search around the compiled solve.

:func:`solve_target` runs the Levenberg-Marquardt attempt from the start, then random
restarts two at a time while the time budget, the iteration budget and the restarts allow
(the clock is read between calls, never inside the compiled loop), and hands every answer
to the oracle (:mod:`kinechain.ik.confirm`): a solution is converged only when the solver's
error and the oracle's are both within the tolerances. :func:`solve_targets` runs N targets
in one compiled call (in parallel over targets when numba's parallel region is free), each
with its own restarts; the oracle confirms a sample of the converged rows
(:data:`ORACLE_SAMPLE`).

See :mod:`kinechain.ik.lm` for the algorithm.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

import kinechain.ik.lm as lm
from kinechain.errors import NoSolutionError
from kinechain.ik.confirm import oracle_error
from kinechain.ik.options import IKOptions
from kinechain.ik.problem import Problem, chain_of, prepare, root_from_reference, target_rows
from kinechain.ik.results import IKBatch, IKSolution, read_only
from kinechain.layout.robot_layout import RobotLayout
from kinechain.transform import Transform

__all__ = [
    "ATTEMPT_ITERATIONS",
    "BATCH_RESTARTS",
    "ORACLE_SAMPLE",
    "RESTARTS_PER_CALL",
    "Request",
    "SINGLE_RESTARTS",
    "SOLVER",
    "SOLVERS",
    "no_solution",
    "solve_target",
    "solve_targets",
    "warm_up_ik",
]

#: Iterations one attempt may take before it restarts.
ATTEMPT_ITERATIONS = 60
#: Restarts one target may take when ``IKOptions.restarts`` is None: ``ik`` (within its
#: time budget) and each target of ``ik_batch``.
SINGLE_RESTARTS = 1000
BATCH_RESTARTS = 200
#: Restarts per compiled call of ``ik`` between two readings of the clock.
RESTARTS_PER_CALL = 2
#: Converged rows of a batch the oracle confirms (evenly spread).
ORACLE_SAMPLE = 16
#: Batches at least this large run in parallel over targets.
PARALLEL_TARGETS = 64
#: The solvers by name: each a module with ``solve_rows`` and ``solve_rows_parallel`` on
#: the packed chain (:mod:`kinechain.ik.lm`'s signature) and ``COMPILED``.
SOLVERS = {"lm": lm}
#: The solver every call uses.
SOLVER = "lm"
#: Solver modules whose kernel this process has compiled or loaded (reading a numba
#: dispatcher's signatures costs microseconds a call).
_READY: set[Any] = set()


@dataclass(frozen=True, eq=False)
class Request:
    """What the robot hands to the solver for a frame.

    Attributes:
        layout: the robot's layout (read once by the caller).
        text: the robot's URDF text (for the oracle).
        frame: the frame to place.
        start: (dof,) start values [rad or m] (held joints keep them).
        mask: (dof,) bool, the free joints.
        base: a floating base's ``T_base_root`` (4, 4), else None.
    """

    layout: RobotLayout
    text: str
    frame: str
    start: np.ndarray
    mask: np.ndarray
    base: np.ndarray | None


def _settings(options: IKOptions, restarts: int) -> np.ndarray:
    cfg = np.zeros(lm.CFG_SIZE)
    cfg[0], cfg[1] = options.position_tolerance, options.rotation_tolerance
    cfg[2] = 0.0 if options.mode == "position" else options.orientation_weight
    cfg[3] = 1.0 if options.mode == "pose" else 0.0
    cfg[4] = min(ATTEMPT_ITERATIONS, options.max_iterations or ATTEMPT_ITERATIONS)
    cfg[5] = restarts
    cfg[7] = float(options.max_iterations or 2**62)
    cfg[8], cfg[9], cfg[10] = lm.W_N, lm.MU_UP, lm.MU_DOWN
    cfg[11], cfg[12], cfg[13] = lm.PROGRESS, lm.PROGRESS_WINDOW, lm.MU_START
    return cfg


def _seeds(options: IKOptions, n: int) -> np.ndarray:
    """Park-Miller states in [1, 2^31 - 2], one per target."""
    k = np.arange(n, dtype=np.int64)
    return (1 + (options.seed * 7919 + k * 104729 + 12345) % 2147483646).astype(np.float64)


def _root_target(req: Request, problem: Problem, target: Transform) -> np.ndarray:
    """``T_root_frame`` (4, 4) [m] of a labelled target ``T_ref_frame``."""
    M = np.asarray(target.matrix)
    if target.to_frame == req.layout.base_frame and not req.layout.floating_base:
        return np.array(M)
    return root_from_reference(req.layout, problem, target.to_frame, req.start) @ M


def _search(problem: Problem, tgt: np.ndarray, v: np.ndarray, options: IKOptions) -> np.ndarray:
    """The start's attempt, then restarts until converged or out of budget; v (1, dof) is
    left at the best value. Returns the stats row (:data:`lm.STATS`)."""
    chain = problem.chain
    limit = SINGLE_RESTARTS if options.restarts is None else options.restarts
    cfg = _settings(options, 0)
    stats = np.zeros((1, lm.STATS))
    stats[:, 6] = _seeds(options, 1)
    kernel = SOLVERS[SOLVER]
    if kernel.COMPILED and kernel not in _READY and not kernel.solve_rows.signatures:
        # compile first: a compile is not on the budget
        cfg[4] = 0.0
        kernel.solve_rows(chain.prog, problem.idx, problem.bounds, cfg, tgt, v.copy(), stats.copy())
        cfg[4] = min(ATTEMPT_ITERATIONS, options.max_iterations or ATTEMPT_ITERATIONS)
    _READY.add(kernel)
    deadline = None if options.time_budget is None else time.perf_counter() + options.time_budget
    kernel.solve_rows(chain.prog, problem.idx, problem.bounds, cfg, tgt, v, stats)
    cfg[6] = 1.0
    budget = float(options.max_iterations or 2**62)
    while stats[0, 4] == 0.0 and stats[0, 3] < limit and stats[0, 2] < budget:
        if deadline is not None and time.perf_counter() >= deadline:
            break
        cfg[5] = min(RESTARTS_PER_CALL, limit - stats[0, 3])
        cfg[7] = budget - stats[0, 2]
        kernel.solve_rows(chain.prog, problem.idx, problem.bounds, cfg, tgt, v, stats)
    return stats[0]


def solve_target(
    req: Request, target: Transform, options: IKOptions, at: Callable[[np.ndarray], Any]
) -> IKSolution:
    """The best answer for ``target`` (``T_ref_frame``, metres, checked by the caller), with
    its oracle check; ``at(values)`` builds the state. ``converged`` only when the solver's
    and the oracle's errors are within the tolerances."""
    problem = prepare(req.layout, req.frame, req.mask, req.base)
    T = _root_target(req, problem, target)
    v = np.array(req.start, np.float64).reshape(1, -1)
    t0 = time.perf_counter()
    st = _search(problem, target_rows(T[None]), v, options)
    seconds = time.perf_counter() - t0
    values = v[0]
    oracle = oracle_error(req.text, req.layout, values, req.base, np.asarray(target.matrix),
                          (target.to_frame, req.frame))  # fmt: skip
    converged = st[4] == 1.0
    confirmed = _within(options, *oracle)
    return IKSolution(
        dict(zip(req.layout.joint_names, values.tolist())), at(values), float(st[0]),
        float(st[1]), int(st[2]), int(st[3]), bool(converged and confirmed), oracle,
        bool(confirmed), req.frame, target.to_frame, seconds,
    )  # fmt: skip


def _within(options: IKOptions, position: float, rotation: float) -> bool:
    """Whether an (oracle) error is within the tolerances of the mode."""
    ok = position <= options.position_tolerance
    return ok and (options.mode != "pose" or rotation <= options.rotation_tolerance)


def no_solution(best: IKSolution, options: IKOptions) -> NoSolutionError:
    """The error for a target the search did not reach, carrying ``best``."""
    spent = f"{best.iterations} iterations, {best.restarts} restarts"
    if options.time_budget is not None:
        spent += f" within time_budget={options.time_budget:g} s"
    doubt = "" if best.confirmed or not best.converged else "; the oracle does not confirm it"
    err = NoSolutionError(
        f'no solution for frame "{best.frame}" (target in "{best.target_frame}") within '
        f"{options.position_tolerance:g} m / {options.rotation_tolerance:g} rad after {spent}: "
        f"the best found is {best.position_error:.3g} m and {best.rotation_error:.3g} rad "
        f"away{doubt}. Try options=IKOptions(time_budget=...) larger, allow_approximate=True "
        "for the best (converged=False), or a target nearer the workspace"
    )
    err.best = best
    return err


def solve_targets(req: Request, targets: list[Transform] | np.ndarray, options: IKOptions,
                  starts: np.ndarray) -> IKBatch:  # fmt: skip
    """N targets at once: ``targets`` an (N, 4, 4) array of ``T_base_frame`` [m] or labelled
    transforms ``T_ref_frame``; ``starts`` (N, dof). Restarts per target (:data:`BATCH_RESTARTS`
    by default), iterations bounded by ``options.max_iterations`` per target."""
    problem = prepare(req.layout, req.frame, req.mask, req.base)
    if isinstance(targets, np.ndarray):
        given = targets
        T = targets if req.base is None else np.linalg.inv(req.base) @ targets
        refs = [req.layout.base_frame] * len(targets)
    else:
        given = np.array([np.asarray(t.matrix) for t in targets]).reshape(-1, 4, 4)
        T = np.array([_root_target(req, problem, t) for t in targets]).reshape(-1, 4, 4)
        refs = [t.to_frame for t in targets]
    V = np.array(starts, np.float64)
    restarts = BATCH_RESTARTS if options.restarts is None else options.restarts
    stats = np.zeros((len(V), lm.STATS))
    stats[:, 6] = _seeds(options, len(V))
    args = (problem.chain.prog, problem.idx, problem.bounds, _settings(options, restarts),
            target_rows(T), V, stats)  # fmt: skip
    _run(args, len(V))
    converged = stats[:, 4] == 1.0
    rows = np.flatnonzero(converged)
    rows = rows[np.linspace(0, len(rows) - 1, min(ORACLE_SAMPLE, len(rows))).astype(int)]
    errors = [
        oracle_error(req.text, req.layout, V[i], req.base, given[i], (refs[i], req.frame))
        for i in rows
    ]
    worst = (max((e[0] for e in errors), default=0.0), max((e[1] for e in errors), default=0.0))
    return IKBatch(
        read_only(V), read_only(converged, bool), read_only(stats[:, 0]), read_only(stats[:, 1]),
        read_only(stats[:, 2], np.int64), read_only(stats[:, 3], np.int64),
        req.layout.joint_names, req.frame, read_only(rows, np.int64), worst,
        all(_within(options, *e) for e in errors),
    )  # fmt: skip


def _run(args: tuple, n: int) -> None:
    """The compiled batch, in parallel when it is large and the parallel region is free."""
    kernel = SOLVERS[SOLVER]
    if kernel.COMPILED and n >= PARALLEL_TARGETS:
        from kinechain.batch.threads import parallel_region

        with parallel_region() as parallel:
            if parallel:
                kernel.solve_rows_parallel(*args)
                return
    kernel.solve_rows(*args)


def warm_up_ik(layout: RobotLayout) -> float:
    """Compile (or load from numba's cache) the solver's kernels, serial and parallel, on
    a chain of ``layout``; the seconds it took [s] (0.0 uncompiled or with nothing to move)."""
    kernel = SOLVERS[SOLVER]
    moving = [f for f in layout.link_names if len(chain_of(layout, f).columns)]
    if not kernel.COMPILED or not moving:
        return 0.0
    t0 = time.perf_counter()
    problem = prepare(layout, moving[-1], np.ones(layout.dof, bool), None)
    cfg = _settings(IKOptions(), 0)
    cfg[4] = 0.0  # no iteration: the compile (or the cache's load) only
    for run in (kernel.solve_rows, kernel.solve_rows_parallel):
        tgt = np.zeros((1, 12))
        tgt[0, [0, 5, 10]] = 1.0
        run(problem.chain.prog, problem.idx, problem.bounds, cfg, tgt,
            layout.neutral.reshape(1, -1).copy(), np.zeros((1, lm.STATS)))  # fmt: skip
    return time.perf_counter() - t0
