"""The peers' rows of the inverse-kinematics table, run in their own environment.

Reads the problem set ``benchmarks/ik.py --write-problems FILE.npz`` wrote (each robot's
chain as URDF text, the frame, the targets ``T_base_frame`` and the starts, in the chain's
joint order) and runs each installed peer on it, every solver starting from the same start:

* roboticstoolbox-python ``ik_LM`` (C++), its own restarts (``slimit=100``, ``ilimit=30``);
* TRAC-IK (pytracik's binding of the C++ solver, its KDL and SQP threads concurrently),
  ``Speed`` mode, a 5 ms budget, ``epsilon`` TOL / sqrt(3) on each twist component;
* OptIK (optik-py, Rust), ``speed`` mode on one thread, a 5 ms budget, ``tol_f`` TOL**2 on
  its objective (the squared norm of the pose error's log6);
* ikpy ``inverse_kinematics_frame`` (scipy), random restarts to 50 ms;
* pytorch-kinematics ``PseudoInverseIK`` (torch, on the CPU, float64, one thread), every
  target of a robot in one batch with 20 retries each (the start and 19 random in-limit
  configurations), its README's early stopping, ``lr=1`` and its own joint-limit
  enforcement; the time per target is the batch's wall time over its targets;
* pin-pink ``solve_ik`` (differential IK on Pinocchio, QP solver ``daqp``) in a loop of our
  own: a ``FrameTask`` (costs 1, ``lm_damping=1`` as pink's examples), the step integrated
  with pink's ``Configuration`` under its configuration limits (no velocity limit: a pose,
  not a trajectory, is asked), up to 50 steps a start, a random restart when a start
  stalls (the error down by less than 10 % in 5 steps), restarts to 50 ms.

It writes each peer's answers (joint values by row) and seconds per target to OUT.npz;
``benchmarks/ik.py --peers OUT.npz`` checks them with the oracle and the limits, so every
row of the table is judged the same way (a target a peer gave no answer for is NaN). A peer
that does not import is skipped and said.

The environment: ``python3 -m venv /work/benchenv-ik`` and ``pip install
roboticstoolbox-python pytracik optik-py ikpy pin-pink daqp torch==2.13.0
pytorch-kinematics`` (torch's CPU build; a CUDA build is neither needed nor used).

Run: /work/benchenv-ik/bin/python benchmarks/ik_peers.py PROBLEMS.npz OUT.npz [--n N]
[--ikpy-n 200] [--pink-n 200] [--peers rtb,trac_ik,optik,pk,pink,ikpy]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

BUDGET_S = 0.05
#: The budget of the peers the issue measured at 5 ms (TRAC-IK, OptIK) [s].
SINGLE_BUDGET_S = 0.005
#: The distribution whose version each peer's note names.
VERSIONS = {"rtb": "roboticstoolbox-python", "trac_ik": "pytracik", "optik": "optik-py",
            "pk": "pytorch-kinematics", "pink": "pin-pink", "ikpy": "ikpy"}  # fmt: skip
#: The success tolerance of every row [m] and [rad]: a peer stops when it is met.
TOL = 1e-6
#: pytorch-kinematics: starts per target (the given one and random in-limit ones).
PK_RETRIES = 20
#: pink: steps from one start before a random restart, and a restart as soon as the error
#: fell by less than 10 % over the last PINK_STALL steps.
PINK_STEPS = 50
PINK_STALL = 5


def _rtb(text: str, frame: str, targets: np.ndarray, starts: np.ndarray) -> tuple:
    import roboticstoolbox as rtb

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "chain.urdf"
        path.write_text(text)
        robot = rtb.Robot.URDF(str(path))
    answers, seconds = np.full_like(starts, np.nan), []
    for i, (T, q0) in enumerate(zip(targets, starts)):
        t = time.perf_counter()
        sol = robot.ik_LM(T, end=frame, q0=q0, tol=1e-14, joint_limits=True)
        seconds.append(time.perf_counter() - t)
        answers[i] = sol[0]
    return answers, np.array(seconds)


def _ikpy(text: str, frame: str, targets: np.ndarray, starts: np.ndarray, lo, hi) -> tuple:
    import ikpy.chain

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "chain.urdf"
        path.write_text(text)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            root = ET.fromstring(text).find("link").get("name")
            chain = ikpy.chain.Chain.from_urdf_file(str(path), base_elements=[root])
    active = [k for k, link in enumerate(chain.links) if link.joint_type != "fixed"]
    rng = np.random.default_rng(0)
    answers, seconds = np.full_like(starts, np.nan), []
    for i, (T, q0) in enumerate(zip(targets, starts)):
        t = time.perf_counter()
        guess = q0
        while True:
            full = np.zeros(len(chain.links))
            full[active] = guess
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                q = chain.inverse_kinematics_frame(T, initial_position=full, orientation_mode="all")
            M = chain.forward_kinematics(q)
            if (np.abs(M[:3, 3] - T[:3, 3]).max() < 1e-6 and np.abs(M[:3, :3] - T[:3, :3]).max()
                    < 1e-6) or time.perf_counter() - t > BUDGET_S:  # fmt: skip
                break
            guess = rng.uniform(lo, hi)
        seconds.append(time.perf_counter() - t)
        answers[i] = q[active]
    return answers, np.array(seconds)


def _pk(text: str, frame: str, targets: np.ndarray, starts: np.ndarray, joints, lo, hi) -> tuple:
    import pytorch_kinematics as pk
    import torch

    torch.set_num_threads(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = pk.build_serial_chain_from_urdf(text.encode(), frame).to(dtype=torch.float64)
    if chain.get_joint_parameter_names() != list(joints):
        raise ValueError(f"pytorch-kinematics reads the joints {chain.get_joint_parameter_names()}")
    n, dof = starts.shape
    rng = np.random.default_rng(0)
    retry = rng.uniform(lo, hi, (n, PK_RETRIES, dof))
    retry[:, 0] = starts
    limits = torch.tensor(chain.get_joint_limits(), dtype=torch.float64).T
    ik = pk.PseudoInverseIK(
        chain, retry_configs=torch.tensor(retry[0]), joint_limits=limits, pos_tolerance=TOL,
        rot_tolerance=TOL, max_iterations=50, early_stopping_any_converged=True,
        early_stopping_no_improvement="all",
    )  # fmt: skip
    ik.initial_config = torch.tensor(retry)  # (targets, retries, dof): a start per target
    goals = pk.Transform3d(matrix=torch.tensor(targets), dtype=torch.float64)
    t = time.perf_counter()
    sol = ik.solve(goals)
    seconds = time.perf_counter() - t
    converged = sol.converged.numpy()
    residual = (sol.err_pos + sol.err_rot).numpy()
    pick = np.where(converged.any(1), converged.argmax(1), residual.argmin(1))
    answers = sol.solutions.numpy()[np.arange(n), pick]
    return answers, np.full(n, seconds / n)


def _pink(text: str, frame: str, targets: np.ndarray, starts: np.ndarray, lo, hi) -> tuple:
    import pink
    import pinocchio as pin
    from pink.exceptions import PinkError

    model = pin.buildModelFromXML(text)
    data = model.createData()
    task = pink.FrameTask(frame, position_cost=1.0, orientation_cost=1.0, lm_damping=1.0)
    limits = [pink.limits.ConfigurationLimit(model)]
    fid = model.getFrameId(frame)
    dt = 1.0 / 200.0  # pink's examples; without a velocity limit the step does not depend on it
    rng = np.random.default_rng(0)
    answers, seconds = np.full_like(starts, np.nan), []
    for i, (T, q0) in enumerate(zip(targets, starts)):
        goal = pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
        task.set_target(goal)
        t = time.perf_counter()
        q, done = np.array(q0, float), False
        best = (np.inf, q.copy())
        while not done and time.perf_counter() - t < BUDGET_S:
            configuration, errors = pink.Configuration(model, data, q), []
            for _ in range(PINK_STEPS):
                M = configuration.data.oMf[fid]
                dp = np.linalg.norm(M.translation - T[:3, 3])
                dr = np.linalg.norm(pin.log3(M.rotation.T @ T[:3, :3]))
                errors.append(dp + dr)
                if dp + dr < best[0]:
                    best = (dp + dr, configuration.q.copy())
                if (done := dp <= TOL and dr <= TOL) or time.perf_counter() - t > BUDGET_S:
                    break
                if len(errors) > PINK_STALL and errors[-1] > 0.9 * errors[-1 - PINK_STALL]:
                    break  # a local minimum (or a limit in the way): restart
                try:
                    v = pink.solve_ik(configuration, [task], dt, solver="daqp", limits=limits)
                except PinkError:
                    break
                configuration.integrate_inplace(v, dt)
            q = rng.uniform(lo, hi)
        seconds.append(time.perf_counter() - t)
        answers[i] = best[1]
    return answers, np.array(seconds)


def _trac_ik(text: str, frame: str, targets: np.ndarray, starts: np.ndarray, joints) -> tuple:
    from trac_ik import TracIK  # pytracik's wrapper

    root = ET.fromstring(text).find("link").get("name")
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "chain.urdf"
        path.write_text(text)
        # Its tolerance bounds each of the six twist components: TOL / sqrt(3) bounds the norms.
        solver = TracIK(root, frame, str(path), timeout=SINGLE_BUDGET_S, epsilon=TOL / np.sqrt(3))
    if solver.dof != len(joints):
        raise ValueError(f"TRAC-IK reads {solver.dof} joints, not {len(joints)}")
    answers, seconds = np.full_like(starts, np.nan), []
    for i, (T, q0) in enumerate(zip(targets, starts)):
        t = time.perf_counter()
        q = solver.ik(T[:3, 3], T[:3, :3], seed_jnt_values=q0)
        seconds.append(time.perf_counter() - t)
        if q is not None:
            answers[i] = q
    return answers, np.array(seconds)


def _optik(text: str, frame: str, targets: np.ndarray, starts: np.ndarray, joints) -> tuple:
    import optik

    root = ET.fromstring(text).find("link").get("name")
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "chain.urdf"
        path.write_text(text)
        robot = optik.Robot.from_urdf_file(str(path), root, frame)
    if robot.num_positions() != len(joints):
        raise ValueError(f"OptIK reads {robot.num_positions()} joints, not {len(joints)}")
    robot.set_parallelism(1)  # one core, as kinechain's single targets
    # Its objective is the squared norm of the pose error's log6 (position and rotation).
    config = optik.SolverConfig(solution_mode="speed", max_time=SINGLE_BUDGET_S, tol_f=TOL**2)
    answers, seconds = np.full_like(starts, np.nan), []
    for i, (T, q0) in enumerate(zip(targets, starts)):
        t = time.perf_counter()
        sol = robot.ik(config, T.tolist(), q0.tolist())
        seconds.append(time.perf_counter() - t)
        if sol is not None:
            answers[i] = sol[0]
    return answers, np.array(seconds)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems")
    ap.add_argument("out")
    ap.add_argument("--n", type=int, default=None, help="first N targets of each robot")
    ap.add_argument("--ikpy-n", type=int, default=200, help="first N targets for ikpy (slow)")
    ap.add_argument("--pink-n", type=int, default=200, help="first N targets for pink (slow)")
    ap.add_argument(
        "--peers", default="rtb,trac_ik,optik,pk,pink,ikpy", help="which peers, comma-separated"
    )
    args = ap.parse_args()
    data = np.load(args.problems, allow_pickle=False)
    meta = json.loads(str(data["meta"]))
    out: dict[str, np.ndarray] = {}
    notes = {}
    for k, row in enumerate(meta):
        targets, starts = data[f"targets_{k}"][: args.n], data[f"starts_{k}"][: args.n]
        lo, hi = data[f"lower_{k}"], data[f"upper_{k}"]
        for peer in args.peers.split(","):
            try:
                if peer == "rtb":
                    q, s = _rtb(row["urdf"], row["frame"], targets, starts)
                elif peer == "ikpy":
                    m = args.ikpy_n
                    q, s = _ikpy(row["urdf"], row["frame"], targets[:m], starts[:m], lo, hi)
                elif peer == "trac_ik":
                    q, s = _trac_ik(row["urdf"], row["frame"], targets, starts, row["joints"])
                elif peer == "optik":
                    q, s = _optik(row["urdf"], row["frame"], targets, starts, row["joints"])
                elif peer == "pk":
                    q, s = _pk(row["urdf"], row["frame"], targets, starts, row["joints"], lo, hi)
                else:
                    m = args.pink_n
                    q, s = _pink(row["urdf"], row["frame"], targets[:m], starts[:m], lo, hi)
            except ImportError as exc:
                notes[peer] = f"not installed: {exc}"
                continue
            out[f"{peer}_q_{k}"], out[f"{peer}_s_{k}"] = q, s
            print(f"{row['name']}: {peer} done, median {1e3 * np.median(s):.3f} ms", flush=True)
    for peer, dist in VERSIONS.items():
        if f"{peer}_q_0" in out:
            notes[peer] = f"{dist} {importlib.metadata.version(dist)}"
    np.savez(args.out, notes=json.dumps(notes), **out)


if __name__ == "__main__":
    main()
