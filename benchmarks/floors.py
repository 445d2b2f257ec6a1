"""Every performance ratio of the README from one run, each next to its floor or peer.

    python benchmarks/floors.py [--peer-python /work/benchenv-perf/bin/python]
                                [--json benchmarks/floors.json] [--quick]
                                [--skip dask,peer,single]

In one process (the peer, pytorch-kinematics, in its own: ``benchmarks/pk_peer.py``, run with
``--peer-python``, an environment with torch on the CPU), each figure timed against its floor
or peer in the same run, interleaved (A B A B ..., the best of each kept):

* ``jacobian_batch`` (Panda, ``panda_hand``, N = 10,000 and 100,000, into ``out=``) against
  its floor (``floor_kernels.jacobian_floor``: the batch forward pass of that frame's chain
  plus writing the (N, 6, dof) output, same plan, threads and dtype) and against
  pytorch-kinematics's ``jacobian`` (float64, CPU; its answer checked against ours);
* ``fk_batch`` of every link (Panda, N = 100,000, into ``out=``) against the write bound of
  that output (``floor_kernels.write_bound``, same threads);
* ``fk_batch`` of every link (talos and Panda, N = 10,000, a fresh array) against
  pytorch-kinematics's ``forward_kinematics`` with every link's matrix read out;
* the dataset job (so100, 1M rows in 20 Parquet files, ``benchmarks/bench_dataset.py``'s
  pipeline): one Dask worker against the floor (Parquet read + write alone, plus ``fk_batch``
  on one thread on the same rows), and two workers against one;
* single queries without ``warm_up`` (``kinechain.bench.single``): ``transform`` against
  ``framesForwardKinematics`` + one ``.homogeneous``, ``fk_batch`` of one configuration
  against ``framesForwardKinematics``;
* the README's other numbers: ``warm_up()``'s cost in a fresh process (kernels cached) and
  the pickled Panda's size.

The load average is printed before and after (the machine may be shared). ``--json`` writes
everything; ``benchmarks/readme_tables.py`` rewrites the README's tables from that file.
``--quick`` shrinks the repeats and the dataset (for trying the script, not for numbers).
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.append(str(HERE.parent))  # after PYTHONPATH: another checkout's kinechain may be timed

import numba  # noqa: E402
import numpy as np  # noqa: E402

import kinechain as kc  # noqa: E402
from kinechain.batch.fk import fk_batch  # noqa: E402
from kinechain.batch.jacobian import jacobian_batch  # noqa: E402

TARGETS = {
    "jacobian / floor": ("<=", 1.5),
    "pytorch-kinematics jacobian / jacobian": (">=", 10.0),
    "fk_batch out= / write bound": ("<=", 1.3),
    "pytorch-kinematics fk / fk_batch": (">=", 10.0),
    "dask 1 worker / floor": ("<=", 1.25),
    "dask 2 workers speed-up": (">=", 1.7),
    "transform / framesForwardKinematics + one .homogeneous": ("<=", 1.5),
    "fk_batch(q[None]) / framesForwardKinematics": ("<=", 3.0),
}


def best_interleaved(fns: dict[str, Callable[[], float | None]], rounds: int, reps: int) -> dict:
    """Best seconds of each ``fn`` over ``rounds`` rounds of ``reps`` calls each, the
    functions taking turns every round; a function may return its own measured seconds
    (the peer's time, without the pipe) instead of its wall time."""
    best = {k: float("inf") for k in fns}
    for fn in fns.values():
        fn()  # warm: kernels loaded, pages of the outputs touched
    for _ in range(rounds):
        for k, fn in fns.items():
            for _ in range(reps):
                t = time.perf_counter()
                own = fn()
                wall = time.perf_counter() - t
                best[k] = min(best[k], own if isinstance(own, float) else wall)
    return best


class Peer:
    """pytorch-kinematics in its own process (``pk_peer.py``), one request at a time."""

    def __init__(self, python: str, workdir: Path) -> None:
        self.dir = workdir
        self.proc = subprocess.Popen(
            [python, str(HERE / "pk_peer.py")], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, text=True, cwd="/",  # its URDF parser's warnings
        )  # fmt: skip
        self.joints: dict[str, list[str]] = {}
        self.info: dict = {}

    def ask(self, **req) -> dict:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("the pytorch-kinematics peer process ended")
        return json.loads(line)

    def load(self, key: str, robot: kc.Robot, end: str | None) -> list[str]:
        path = self.dir / f"{key}.urdf"
        path.write_text(robot.source.urdf.text)
        answer = self.ask(op="load", key=key, urdf=str(path), end=end)
        self.joints[key] = answer["joints"]
        self.info["threads"] = answer["threads"]
        return answer["joints"]

    def columns(self, key: str, robot: kc.Robot, Q: np.ndarray) -> np.ndarray:
        """``Q`` (kinechain's joint order) in the peer chain's joint order."""
        names = list(robot.joint_names)
        th = np.zeros((len(Q), len(self.joints[key])))
        for k, j in enumerate(self.joints[key]):
            if j in names:
                th[:, k] = Q[:, names.index(j)]
        return th

    def timer(self, key: str, what: str, th: np.ndarray, tag: str, frame: str | None = None):
        path = str(self.dir / f"{key}-{what}-{tag}.npy")
        np.save(path, th)

        def run() -> float:
            answer = self.ask(op="time", key=key, what=what, q=path, reps=1, frame=frame)
            self.info.update(torch=answer["torch"], pk=answer["pk"])
            return float(answer["best_s"])

        return run, path + ".out.npy"

    def close(self) -> None:
        try:
            self.ask(op="quit")
        except (RuntimeError, BrokenPipeError, json.JSONDecodeError):
            pass
        self.proc.wait(timeout=30)


# ------------------------------------------------------------------------------ Jacobians
def jacobians(robot: kc.Robot, peer: Peer | None, sizes: list[int], rounds: int) -> list[dict]:
    from floor_kernels import jacobian_floor

    import kinechain.constants as constants
    from kinechain.batch.kernels import plan_args
    from kinechain.batch.plan import batch_plan

    frame = "panda_hand"
    plan = batch_plan(robot.layout, (frame,))
    rows = []
    if peer is not None:
        peer.load("panda_jac", robot, frame)
    for n in sizes:
        Q = robot.random_configuration(n, seed=np.random.default_rng(n))
        out = np.empty((n, 6, robot.dof))
        floor_out = np.empty((n, 6, robot.dof))
        pa = plan_args(plan, Q, None, constants.REPROJECT_THRESHOLD)
        fargs = (n, Q.reshape(-1), *pa[:11], pa[15], pa[16], int(plan.frame_slot[0]),
                 floor_out.reshape(-1), numba.get_num_threads())  # fmt: skip
        fns: dict = {
            "jacobian_batch": lambda Q=Q, out=out: jacobian_batch(robot, Q, frame, out=out),
            "floor": lambda fargs=fargs: jacobian_floor(*fargs),
        }
        if peer is not None:
            fns["pytorch-kinematics"], peer_out = peer.timer(
                "panda_jac", "jacobian", peer.columns("panda_jac", robot, Q), str(n)
            )
        best = best_interleaved(fns, rounds if n <= 10_000 else max(2, rounds - 2), 2)
        row = {"robot": robot.name, "frame": frame, "n": n, "dof": robot.dof}
        row.update({f"{k} us": 1e6 * v / n for k, v in best.items()})
        row["jacobian / floor"] = best["jacobian_batch"] / best["floor"]
        if peer is not None:
            row["pytorch-kinematics jacobian / jacobian"] = (
                best["pytorch-kinematics"] / best["jacobian_batch"]
            )
            J_pk = np.load(peer_out)
            cols = [list(robot.joint_names).index(j) for j in peer.joints["panda_jac"]]
            row["peer max |difference|"] = float(np.abs(J_pk - out[:, :, cols]).max())
        rows.append(row)
    return rows


# ------------------------------------------------------------------------------ batch FK
def fk_write_bound(robot: kc.Robot, n: int, rounds: int) -> dict:
    from floor_kernels import write_bound

    Q = robot.random_configuration(n, seed=np.random.default_rng(3))
    L = len(robot.link_names)
    out = np.empty((n, L, 4, 4))
    other = np.empty((n, L, 4, 4))
    flat = other.reshape(-1)
    best = best_interleaved(
        {
            "fk_batch out=": lambda: fk_batch(robot, Q, out=out),
            "write bound": lambda: write_bound(flat, L * 16),
        },
        rounds,
        3,
    )
    row = {"robot": robot.name, "n": n, "links": L, "output MB": out.nbytes / 1e6}
    row.update({f"{k} us": 1e6 * v / n for k, v in best.items()})
    row["fk_batch out= / write bound"] = best["fk_batch out="] / best["write bound"]
    return row


def fk_peer(robot: kc.Robot, peer: Peer, n: int, rounds: int) -> dict:
    Q = robot.random_configuration(n, seed=np.random.default_rng(4))
    key = f"{robot.name}_fk"
    peer.load(key, robot, None)
    end = "panda_hand" if "panda_hand" in robot.link_names else robot.link_names[-1]
    run_pk, peer_out = peer.timer(key, "fk", peer.columns(key, robot, Q), str(n), frame=end)
    holder: list = []

    def ours() -> None:
        holder[:] = [fk_batch(robot, Q)]

    best = best_interleaved({"fk_batch": ours, "pytorch-kinematics": run_pk}, rounds, 3)
    row = {"robot": robot.name, "n": n, "links": len(robot.link_names)}
    row.update({f"{k} us": 1e6 * v / n for k, v in best.items()})
    row["pytorch-kinematics fk / fk_batch"] = best["pytorch-kinematics"] / best["fk_batch"]
    if os.path.exists(peer_out):
        T_pk = np.load(peer_out).reshape(n, 4, 4)
        k = list(robot.link_names).index(end)  # (not a mimic finger: the peer has none)
        row["peer max |difference|"] = float(np.abs(T_pk - holder[0][:, k]).max())
        row["peer compared on"] = end
    return row


# ------------------------------------------------------------------------------ datasets
def read_write(paths: list[Path], out: Path, columns: list[dict]) -> None:
    """The job's Parquet I/O alone: read each file, append its pose columns (computed
    beforehand, the values the job writes), write it with the job's options."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    from kinechain.dataset.files import dictionary_columns

    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    for k, (f, cols) in enumerate(zip(paths, columns)):
        table = pq.read_table(f)
        for name, values in cols.items():
            table = table.append_column(name, pa.array(values))
        pq.write_table(table, out / f"{k}.parquet", use_dictionary=dictionary_columns(table))


def dataset(rows: int, files: int, reps: int) -> dict:
    """One and two Dask workers on the job, and its floor on the same files: Parquet read
    and write alone plus ``fk_batch`` on one thread, with pyarrow on one thread too, as in
    a Dask worker (which starts with ``OMP_NUM_THREADS=1``, and pyarrow sizes its pool by
    it); the floor with pyarrow's default threads is reported beside it."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq
    from bench_dataset import FRAMES, best_of, run_cluster, write_dataset

    from kinechain.dataset import (
        StateSpec,
        TableColumns,
        kernel_threads,
        pose_columns,
        state_matrix,
    )  # fmt: skip

    robot = kc.load("so100")
    spec = StateSpec.build(robot, TableColumns(state_column="observation.state"))
    tmp = Path(tempfile.mkdtemp(prefix="kc-floors-"))
    default_threads = pa.cpu_count()
    try:
        paths = write_dataset(tmp / "in", robot, rows, files)
        total = (rows // files) * files
        Q = np.concatenate([state_matrix(pq.read_table(f), spec) for f in paths])
        per = total // files
        cols = [pose_columns(robot.fk_batch(Q[k * per : (k + 1) * per], frames=FRAMES), FRAMES)
                for k in range(files)]  # fmt: skip

        def fk1() -> None:
            with kernel_threads(1):
                robot.fk_batch(Q, frames=FRAMES)

        def io(threads: int) -> float:
            pa.set_cpu_count(threads)
            try:
                return best_of(lambda: read_write(paths, tmp / "out-io", cols), reps)
            finally:
                pa.set_cpu_count(default_threads)

        t_fk1, t_io, t_io_n = best_of(fk1, reps + 1), io(1), io(default_threads)
        t_d1, _, s1 = run_cluster(1, robot, paths, tmp / "out-1", spec)
        t_d2, _, s2 = run_cluster(2, robot, paths, tmp / "out-2", spec)
        t_d1b, _, _ = run_cluster(1, robot, paths, tmp / "out-1", spec)
        t_d1 = min(t_d1, t_d1b)  # one worker before and after two: the same load
        t_fk1, t_io = min(t_fk1, best_of(fk1, reps)), min(t_io, io(1))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    floor = t_io + t_fk1
    us = 1e6 / total
    return {
        "robot": "so100",
        "rows": total,
        "files": files,
        "fk_batch 1 thread us/row": t_fk1 * us,
        "parquet read + write alone us/row": t_io * us,
        f"parquet read + write alone, pyarrow on {default_threads} threads us/row": t_io_n * us,
        "floor us/row": floor * us,
        "dask 1 worker us/row": t_d1 * us,
        "dask 2 workers us/row": t_d2 * us,
        "cluster start s": [s1, s2],
        "dask 1 worker / floor": t_d1 / floor,
        "dask 1 worker / floor with pyarrow's default threads": t_d1 / (t_io_n + t_fk1),
        "dask 2 workers speed-up": t_d1 / t_d2,
    }


# ------------------------------------------------------------------------------ single queries
def single(rounds: int) -> dict:
    from kinechain.bench.single import run

    robot = kc.load("panda")
    rows = run(robot=robot, compiled=False, rounds=rounds)  # no warm_up: the default path
    pick = {}
    for r in rows:
        if (
            r["call"].startswith("transform(")
            and r["call"].endswith(", array)")
            and ("panda_link0" in r["call"])
        ):
            pick["transform / framesForwardKinematics + one .homogeneous"] = r
        if r["call"] == "fk_batch(q[None])":
            pick["fk_batch(q[None]) / framesForwardKinematics"] = r
    return {k: {"kinechain us": r["kinechain_us"], "baseline us": r["baseline_us"],
                "ratio": r["ratio"], "call": r["call"], "engine": r["engine"]}
            for k, r in pick.items()}  # fmt: skip


def others() -> dict:
    """warm_up()'s cost in a fresh process (kernels cached) and the pickled Panda's size."""
    code = (
        "import time, kinechain as kc; r = kc.load('panda'); t = time.perf_counter(); "
        "r.warm_up(); print(time.perf_counter() - t)"
    )
    env = dict(os.environ, PYTHONPATH=str(HERE.parent))
    times = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True)  # fmt: skip
        times.append(float(out.stdout.strip().splitlines()[-1]))
    return {
        "warm_up s (fresh process, cached kernels), best of 3": min(times),
        "warm_up s, all": times,
        "pickled panda bytes": len(pickle.dumps(kc.load("panda"))),
    }


# ------------------------------------------------------------------------------ report
def verdict(name: str, value: float) -> str:
    op, goal = TARGETS[name]
    ok = value <= goal if op == "<=" else value >= goal
    return f"{value:6.2f}x  (target {op} {goal:g}x: {'ok' if ok else 'MISSED'})"


def report(res: dict) -> None:
    print(f"\nload average before {res['load before']}, after {res['load after']}")
    for r in res.get("jacobian", []):
        line = (f"jacobian_batch {r['robot']} {r['frame']} N={r['n']:>7,}: "
                f"{r['jacobian_batch us']:.4f} us/config, floor {r['floor us']:.4f}")  # fmt: skip
        print(line + f"  -> jacobian / floor {verdict('jacobian / floor', r['jacobian / floor'])}")
        if "pytorch-kinematics us" in r:
            print(f"    pytorch-kinematics jacobian {r['pytorch-kinematics us']:.3f} us/config"
                  f" -> pk / ours {verdict('pytorch-kinematics jacobian / jacobian', r['pytorch-kinematics jacobian / jacobian'])}"  # noqa: E501
                  f"  (answers agree to {r['peer max |difference|']:.1e})")  # fmt: skip
    if "fk_write" in res:
        r = res["fk_write"]
        print(f"fk_batch {r['robot']} every link ({r['links']}) N={r['n']:,} out=: "
              f"{r['fk_batch out= us']:.4f} us/config, write bound {r['write bound us']:.4f}"
              f" -> {verdict('fk_batch out= / write bound', r['fk_batch out= / write bound'])}")  # fmt: skip
    for r in res.get("fk_peer", []):
        print(f"fk_batch {r['robot']} every link ({r['links']}) N={r['n']:,}: "
              f"{r['fk_batch us']:.4f} us/config, pytorch-kinematics "
              f"{r['pytorch-kinematics us']:.3f} -> pk / ours "
              f"{verdict('pytorch-kinematics fk / fk_batch', r['pytorch-kinematics fk / fk_batch'])}"
              f"  (agree to {r.get('peer max |difference|', float('nan')):.1e})")  # fmt: skip
    if "dataset" in res:
        d = res["dataset"]
        print(f"dataset so100 {d['rows']:,} rows / {d['files']} files: floor {d['floor us/row']:.3f}"
              f" us/row (read+write {d['parquet read + write alone us/row']:.3f} + fk_batch 1 "
              f"thread {d['fk_batch 1 thread us/row']:.3f}); dask 1 worker "
              f"{d['dask 1 worker us/row']:.3f} -> {verdict('dask 1 worker / floor', d['dask 1 worker / floor'])};"  # noqa: E501
              f" 2 workers {d['dask 2 workers us/row']:.3f} -> speed-up "
              f"{verdict('dask 2 workers speed-up', d['dask 2 workers speed-up'])}")  # fmt: skip
    for k, r in res.get("single", {}).items():
        print(f"{r['call']} ({r['engine']}, no warm_up): {r['kinechain us']:.2f} us, baseline "
              f"{r['baseline us']:.2f} us -> {verdict(k, r['ratio'])}")  # fmt: skip
    if "others" in res:
        o = res["others"]
        print(f"warm_up() in a fresh process, kernels cached: "
              f"{o['warm_up s (fresh process, cached kernels), best of 3']:.2f} s "
              f"(all {[round(t, 2) for t in o['warm_up s, all']]}); pickled Panda "
              f"{o['pickled panda bytes']} bytes")  # fmt: skip
    print(f"total {res['elapsed s']:.0f} s")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peer-python", default="/work/benchenv-perf/bin/python")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument(
        "--skip", default="", help="comma-separated: jacobian,fk,peer,dask,single,others"
    )
    a = ap.parse_args(argv)
    skip = set(filter(None, a.skip.split(",")))
    rounds = 2 if a.quick else 5
    t0 = time.perf_counter()
    res: dict = {"load before": [round(x, 2) for x in os.getloadavg()], "cpus": os.cpu_count(),
                 "machine": platform.processor() or platform.machine(),
                 "python": platform.python_version(), "kinechain": kc.__file__}  # fmt: skip
    panda = kc.load("panda")
    panda.warm_up()  # the kernels loaded (or compiled) before any timing
    work = Path(tempfile.mkdtemp(prefix="kc-floors-peer-"))
    peer = None
    if "peer" not in skip and os.path.exists(a.peer_python):
        peer = Peer(a.peer_python, work)
    try:
        if "jacobian" not in skip:
            res["jacobian"] = jacobians(panda, peer, [10_000, 100_000], rounds)
        if "fk" not in skip:
            res["fk_write"] = fk_write_bound(panda, 100_000, rounds)
        if peer is not None:
            talos = kc.load("talos")
            res["fk_peer"] = [fk_peer(r, peer, 10_000, rounds) for r in (talos, panda)]
            res["peer"] = peer.info
    finally:
        if peer is not None:
            peer.close()
    if "single" not in skip:
        res["single"] = single(3 if a.quick else 7)
    if "dask" not in skip:
        rows, files = (100_000, 4) if a.quick else (1_000_000, 20)
        res["dataset"] = dataset(rows, files, 2 if a.quick else 3)
    if "others" not in skip:
        res["others"] = others()
    res["load after"] = [round(x, 2) for x in os.getloadavg()]
    res["elapsed s"] = time.perf_counter() - t0
    report(res)
    if a.json:
        a.json.write_text(json.dumps(res, indent=1) + "\n")
        print(f"wrote {a.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
