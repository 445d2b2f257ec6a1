"""The peers' rows of the inverse-kinematics table, run in their own environment.

Reads the problem set ``benchmarks/ik.py --write-problems FILE.npz`` wrote (each robot's
chain as URDF text, the frame, the targets ``T_base_frame`` and the starts, in the chain's
joint order) and runs each installed peer on it, every solver starting from the same start:

* roboticstoolbox-python ``ik_LM`` (C++), its own restarts (``slimit=100``, ``ilimit=30``);
* ikpy ``inverse_kinematics_frame`` (scipy), random restarts to 50 ms.

It writes each peer's answers (joint values by row) and seconds per target to OUT.npz;
``benchmarks/ik.py --peers OUT.npz`` checks them with the oracle and the limits, so every
row of the table is judged the same way. A peer that does not import is skipped and said.

pin-pink (differential IK) and pytorch-kinematics are not run here: pink is a task-space
velocity solver (it needs a loop of our own around it), and pytorch-kinematics needs torch.

Run: /work/benchenv-ik/bin/python benchmarks/ik_peers.py PROBLEMS.npz OUT.npz [--n N]
[--ikpy-n 200]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

BUDGET_S = 0.05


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems")
    ap.add_argument("out")
    ap.add_argument("--n", type=int, default=None, help="first N targets of each robot")
    ap.add_argument("--ikpy-n", type=int, default=200, help="first N targets for ikpy (slow)")
    args = ap.parse_args()
    data = np.load(args.problems, allow_pickle=False)
    meta = json.loads(str(data["meta"]))
    out: dict[str, np.ndarray] = {}
    notes = {}
    for k, row in enumerate(meta):
        targets, starts = data[f"targets_{k}"][: args.n], data[f"starts_{k}"][: args.n]
        lo, hi = data[f"lower_{k}"], data[f"upper_{k}"]
        for peer in ("rtb", "ikpy"):
            try:
                if peer == "rtb":
                    q, s = _rtb(row["urdf"], row["frame"], targets, starts)
                else:
                    m = args.ikpy_n
                    q, s = _ikpy(row["urdf"], row["frame"], targets[:m], starts[:m], lo, hi)
            except ImportError as exc:
                notes[peer] = f"not installed: {exc}"
                continue
            out[f"{peer}_q_{k}"], out[f"{peer}_s_{k}"] = q, s
            print(f"{row['name']}: {peer} done, median {1e3 * np.median(s):.3f} ms", flush=True)
    np.savez(args.out, notes=json.dumps(notes), **out)


if __name__ == "__main__":
    main()
