"""The inverse-kinematics table: kinechain's rows on the issue's protocol.

Per robot: ``--n`` reachable targets, each the FK of a random in-limit configuration of the
free joints (held joints at neutral); the solver starts from another random in-limit
configuration. Success: converged, every value inside its limits, and the independent
oracle's error (FK from the URDF text) within 1e-6 m / 1e-6 rad of the target. Rows:

* ``5 ms`` / ``50 ms``: ``robot.ik`` with ``IKOptions(time_budget=...)``;
* ``median``: the 5 ms run's median per target, the solve (``IKSolution.solve_seconds``)
  and the whole call (input checks, the solve, the state and the oracle's check);
* ``batch``: ``robot.ik_batch`` of ``--batch`` targets (restarts per target), solves per
  second on one numba thread (one core) and on all of them, and its success rate;
* ``oracle worst``: the oracle's worst error over every returned single solution;
* ``baseline``: the issue's hand-written damped least squares on Pinocchio, restarts to
  50 ms, on the first ``--baseline`` targets, in the same run (robots whose ``q`` is their
  joint values, every joint free): the ratio of the medians is the comparison.

Then ``--n`` targets 3 m beyond the Panda's reach (random orientations): each must be a
``NoSolutionError``, none a converged answer.

The peers run in their own environment on the same problem set:
``python benchmarks/ik.py --write-problems P.npz``, then
``/work/benchenv-ik/bin/python benchmarks/ik_peers.py P.npz A.npz``, then
``python benchmarks/ik.py --peers P.npz A.npz`` judges their answers as kinechain's
(limits, the oracle's error within 1e-6 m / 1e-6 rad).

Run: python benchmarks/ik.py [--n 1000] [--batch 10000] [--json]
"""

from __future__ import annotations

import argparse
import json
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

import kinechain as kc

HERE = Path(__file__).resolve().parent
#: (row name, robot, frame, free joints or None for every joint)
ROBOTS = (
    ("panda", "panda", "panda_hand", None),
    ("ur5", "ur5", "tool0", None),
    ("iiwa14", str(HERE / "robots" / "iiwa14.urdf"), "iiwa_link_ee", None),
    ("mimic (parallel_gripper)", "parallel_gripper", "slider", None),
    ("talos left arm, rest held", "talos", "gripper_left_base_link",
     [f"arm_left_{k}_joint" for k in range(1, 8)]),
    ("tiago torso + arm", "tiago_no_hand", "arm_tool_link",
     ["torso_lift_joint"] + [f"arm_{k}_joint" for k in range(1, 8)]),
)  # fmt: skip
TOL = 1e-6


def problems(robot: kc.Robot, free: list[str] | None, n: int, seed: int) -> tuple:
    """(target configurations, starts), each (n, dof): free columns random, held neutral."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.layout.sampling_bounds()
    mask = np.ones(robot.dof, bool) if free is None else np.isin(robot.joint_names, free)
    neutral = robot.values(None)
    Q = np.where(mask, rng.uniform(lo, hi, (n, robot.dof)), neutral)
    S = np.where(mask, rng.uniform(lo, hi, (n, robot.dof)), neutral)
    return Q, S


def within_limits(robot: kc.Robot, v: np.ndarray) -> bool:
    lo, hi = robot.layout.lower, robot.layout.upper
    return bool(np.all(v >= lo) and np.all(v <= hi))


def single_run(robot, frame, free, Q, S, budget):  # noqa: ANN001, ANN201
    options = kc.IKOptions(time_budget=budget)
    ok, solve, call, worst, violations = 0, [], [], [0.0, 0.0], 0
    for q, s in zip(Q, S):
        target = robot.at(q)[frame]
        t = time.perf_counter()
        sol = robot.ik(target, frame, s, free=free, options=options, allow_approximate=True)
        call.append(time.perf_counter() - t)
        solve.append(sol.solve_seconds)
        inside = within_limits(robot, sol.values)
        violations += not inside
        if sol.converged:
            worst = [max(worst[0], sol.oracle_error[0]), max(worst[1], sol.oracle_error[1])]
        good = sol.oracle_error[0] <= TOL and sol.oracle_error[1] <= TOL
        ok += bool(sol.converged and inside and good)
    return ok / len(Q), float(np.median(solve)), float(np.median(call)), worst, violations


def pinocchio_dls(robot, frame, target, start, budget, rng):  # noqa: ANN001, ANN201
    """The issue's baseline: damped least squares on Pinocchio (log6 error in the frame,
    the LOCAL Jacobian, clamp to the limits), random restarts until ``budget`` [s].
    Returns (converged, seconds); only for robots whose q is their joint values."""
    import pinocchio as pin

    model = robot.layout.model
    data = model.createData()
    fid = robot.layout.frame_ids[frame]
    goal = pin.SE3(np.asarray(target.matrix))
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    t0 = time.perf_counter()
    q = np.array(start, float)
    while time.perf_counter() - t0 < budget:
        for _ in range(100):
            pin.framesForwardKinematics(model, data, q)
            err = pin.log6(data.oMf[fid].actInv(goal)).vector
            if np.linalg.norm(err[:3]) <= TOL and np.linalg.norm(err[3:]) <= TOL:
                return True, time.perf_counter() - t0
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), err)
            q = np.clip(pin.integrate(model, q, dq), lo, hi)
        q = rng.uniform(*robot.layout.sampling_bounds())
    return False, time.perf_counter() - t0


def baseline_run(robot, frame, Q, S, budget):  # noqa: ANN001, ANN201
    rng = np.random.default_rng(0)
    ok, times = 0, []
    for q, s in zip(Q, S):
        good, seconds = pinocchio_dls(robot, frame, robot.at(q)[frame], s, budget, rng)
        ok += good
        times.append(seconds)
    return ok / len(Q), float(np.median(times))


def batch_run(robot, frame, free, n, seed):  # noqa: ANN001, ANN201
    Q, S = problems(robot, free, n, seed)
    T = robot.fk_batch(Q, [frame])[:, 0]
    robot.ik_batch(T[:64], frame, S[:64], free=free)  # compiled (serial, parallel) first
    robot.ik_batch(T[:4], frame, S[:4], free=free)
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    t = time.perf_counter()
    robot.ik_batch(T, frame, S, free=free)
    one = time.perf_counter() - t
    numba.set_num_threads(threads)
    t = time.perf_counter()
    out = robot.ik_batch(T, frame, S, free=free)
    seconds = time.perf_counter() - t
    inside = np.all((out.values >= robot.layout.lower) & (out.values <= robot.layout.upper), 1)
    return n / seconds, float((out.converged & inside).mean()), out.oracle_error, n / one


def unreachable(n: int, seed: int) -> tuple[int, int]:
    """(typed errors, converged answers) for n Panda targets 3 m beyond its base."""
    robot = kc.load("panda")
    rng = np.random.default_rng(seed)
    errors = converged = 0
    options = kc.IKOptions(time_budget=0.005)
    for _ in range(n):
        d = rng.normal(size=3)
        q = rng.normal(size=4)
        R = kc.Transform.from_xyz_quat(
            [0, 0, 0], q / np.linalg.norm(q), to_frame="a", from_frame="b"
        ).rotation
        T = kc.Transform(R, 3.0 * d / np.linalg.norm(d), to_frame="panda_link0",
                         from_frame="panda_hand")  # fmt: skip
        try:
            sol = robot.ik(T, "panda_hand", options=options)
            converged += sol.converged
        except kc.NoSolutionError:
            errors += 1
    return errors, converged


#: The robots of the issue's table, the peers' rows.
PEER_ROWS = ("panda", "ur5", "iiwa14")
#: The peers ``benchmarks/ik_peers.py`` runs, by the key of their answers: their rows' names
#: and the budget column [ms] their success goes in.
PEERS = {
    "rtb": ("roboticstoolbox `ik_LM` (C++), its own restarts", 50),
    "trac_ik": ("TRAC-IK (C++, pytracik), 5 ms budget", 5),
    "optik": ("OptIK (Rust, optik-py), 5 ms budget, 1 thread", 5),
    "pk": (
        "pytorch-kinematics `PseudoInverseIK`, one batch on the CPU (float64, 1 thread), "
        "20 retries: amortised",
        50,
    ),
    "pink": ("pink (differential IK on Pinocchio, daqp), restarts to 50 ms", 50),
    "ikpy": ("ikpy, restarts to 50 ms", 50),
}


def chain_urdf(robot: kc.Robot, frame: str) -> tuple[str, list[str]]:
    """The URDF of the joints between the root and ``frame`` only (no geometry), and its
    moving joints in order: what every peer loads."""
    root = ET.fromstring(robot.source.urdf.text)
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    path, link = [], frame
    while link in by_child:
        path.append(by_child[link])
        link = by_child[link].find("parent").get("link")
    out = ET.Element("robot", name=robot.name)
    links = [link] + [j.find("child").get("link") for j in reversed(path)]
    for name in links:
        ET.SubElement(out, "link", name=name)
    for joint in reversed(path):
        for tag in ("calibration", "dynamics", "safety_controller"):
            for e in joint.findall(tag):
                joint.remove(e)
        out.append(joint)
    moving = [j.get("name") for j in reversed(path) if j.get("type") != "fixed"]
    return ET.tostring(out, encoding="unicode"), moving


def write_problems(path: str, n: int, seed: int) -> None:
    """The problem set of the peers' rows (``benchmarks/ik_peers.py`` reads it)."""
    meta, arrays = [], {}
    for k, (name, source, frame, free) in enumerate(r for r in ROBOTS if r[0] in PEER_ROWS):
        robot = kc.load(source)
        Q, S = problems(robot, free, n, seed)
        text, moving = chain_urdf(robot, frame)
        cols = [robot.joint_names.index(j) for j in moving]
        arrays[f"targets_{k}"] = robot.fk_batch(Q, [frame])[:, 0]
        arrays[f"starts_{k}"] = S[:, cols]
        arrays[f"lower_{k}"], arrays[f"upper_{k}"] = (
            b[cols] for b in robot.layout.sampling_bounds()
        )
        meta.append({"name": name, "source": source, "frame": frame, "urdf": text,
                     "joints": moving})  # fmt: skip
    np.savez(path, meta=json.dumps(meta), **arrays)


def peer_rows(problems_path: str, answers_path: str) -> list[str]:
    """The peers' answers judged as kinechain's: limits, and the oracle's pose error. A row
    of NaN is a target the peer gave no answer for (a failure, not a limit violation)."""
    from kinechain.verify.oracle import forward_kinematics

    data = np.load(problems_path)
    meta = json.loads(str(data["meta"]))
    answers = np.load(answers_path)
    lines = [f"peers: {json.loads(str(answers['notes']))}"]
    for k, row in enumerate(meta):
        robot = kc.load(row["source"])
        cols = [robot.joint_names.index(j) for j in row["joints"]]
        lo, hi = robot.layout.lower[cols], robot.layout.upper[cols]
        for peer, (label, budget) in PEERS.items():
            if f"{peer}_q_{k}" not in answers:
                continue
            Q, seconds = answers[f"{peer}_q_{k}"], answers[f"{peer}_s_{k}"]
            T = data[f"targets_{k}"][: len(Q)]
            given = np.isfinite(Q).all(1)
            past = np.maximum(Q[given] - hi, lo - Q[given]).max(1, initial=0.0)
            ok = 0
            for q, M in zip(Q[given][past <= 0], T[given][past <= 0]):
                P = forward_kinematics(robot.source.urdf.text, dict(zip(row["joints"], q.tolist())))
                dp, dr = pose_error(P[row["frame"]], M)
                ok += dp <= TOL and dr <= TOL
            first = "" if len(Q) == len(data[f"targets_{k}"]) else f" (first {len(Q)} targets)"
            cell = f"{ok / len(Q):.1%}" + (
                f" ({(~given).sum()} no answer)" if not given.all() else ""
            )
            violations = int((past > 0).sum())
            lines.append(
                f"| {label}{first} | {row['name']} | {cell if budget == 5 else ''} | "
                f"{cell if budget == 50 else ''} | {1e3 * np.median(seconds):.3g} | | | {violations}"
                f"{f' (at most {past.max():.1e} past)' if violations else ''} |"
            )
    return lines


def pose_error(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    dp = float(np.linalg.norm(A[:3, 3] - B[:3, 3]))
    c = np.clip((np.trace(A[:3, :3].T @ B[:3, :3]) - 1) / 2, -1, 1)
    return dp, float(np.arccos(c))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--batch", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--baseline", type=int, default=200, help="targets of the DLS baseline")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--write-problems", metavar="FILE.npz", help="write the peers' problem set")
    ap.add_argument(
        "--peers",
        nargs=2,
        metavar=("PROBLEMS.npz", "ANSWERS.npz"),
        help="judge the peers' answers (benchmarks/ik_peers.py) and print their rows",
    )
    args = ap.parse_args()
    if args.write_problems:
        write_problems(args.write_problems, args.n, args.seed)
        return
    if args.peers:
        print("\n".join(peer_rows(*args.peers)))
        return
    import numba

    threads = numba.get_num_threads()
    rows = []
    for name, source, frame, free in ROBOTS:
        robot = kc.load(source)
        Q, S = problems(robot, free, args.n, args.seed)
        robot.ik(robot.at(Q[0])[frame], frame, S[0], free=free, allow_approximate=True)
        r5 = single_run(robot, frame, free, Q, S, 0.005)
        r50 = single_run(robot, frame, free, Q, S, 0.05)
        rate, batch_ok, batch_oracle, one = batch_run(robot, frame, free, args.batch, args.seed + 1)
        base = (
            baseline_run(robot, frame, Q[: args.baseline], S[: args.baseline], 0.05)
            if (free is None and robot.layout.model.nq == robot.dof and args.baseline)
            else (None, None)
        )
        rows.append({
            "robot": name, "dof": robot.dof, "frame": frame,
            "success_5ms": r5[0], "success_50ms": r50[0],
            "median_solve_ms": 1e3 * r5[1], "median_call_ms": 1e3 * r5[2],
            "limit_violations": r5[4] + r50[4],
            "oracle_worst_m": max(r5[3][0], r50[3][0]),
            "oracle_worst_rad": max(r5[3][1], r50[3][1]),
            "batch_solves_per_s": rate, "batch_solves_per_s_per_core": rate / threads,
            "batch_solves_per_s_one_thread": one,
            "batch_success": batch_ok, "batch_oracle_sample": batch_oracle,
            "baseline_dls_success_50ms": base[0], "baseline_dls_median_ms":
            None if base[1] is None else 1e3 * base[1],
        })  # fmt: skip
        if not args.json:
            r = rows[-1]
            print(
                f"| {name} | {r['success_5ms']:.1%} | {r['success_50ms']:.1%} | "
                f"{r['median_solve_ms']:.3f} | {r['median_call_ms']:.3f} | "
                f"{r['batch_solves_per_s_one_thread']:,.0f} on 1 thread, "
                f"{r['batch_solves_per_s']:,.0f} on {threads} ({r['batch_success']:.2%}) | "
                f"{r['oracle_worst_m']:.1e} m, {r['oracle_worst_rad']:.1e} rad | "
                f"{r['limit_violations']} |",
                flush=True,
            )
            if base[0] is not None:
                print(
                    f"|   baseline: damped least squares on Pinocchio, restarts to 50 ms | "
                    f"| {base[0]:.1%} | | {1e3 * base[1]:.3f} | | | |",
                    flush=True,
                )
    errors, converged = unreachable(args.n, args.seed + 2)
    summary = {"rows": rows, "threads": threads, "unreachable": args.n,
               "unreachable_errors": errors, "unreachable_converged": converged}  # fmt: skip
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"unreachable: {errors}/{args.n} NoSolutionError, {converged} converged "
              f"(numba threads: {threads})")  # fmt: skip


if __name__ == "__main__":
    main()
