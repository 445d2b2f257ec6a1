"""First-call times with an empty numba cache and with a warm one, each in a fresh process.

    python benchmarks/cold_start.py [--calls fk_batch,jacobian_batch,camera,transform]
                                    [--no-inline] [--json FILE] [--table FILE]

The calls, on Panda: ``fk_batch`` of N = 100,000 configurations (every link),
``jacobian_batch`` of the same (``panda_hand``), a distorted camera's back-projection
(examples/wrist_camera.yaml, plumb_bob, 1,000 pixels) and ``robot.transform`` of one
configuration. Each is timed around the call alone (after ``import kinechain`` and
``load``), in processes with their own ``NUMBA_CACHE_DIR``:

1. ``inline``: ``KINECHAIN_COMPILE=inline`` (the behaviour before the background build),
   an empty cache per call: what compiling that call's kernels costs;
2. ``cold``: the default policy, one process, an empty cache, the four calls in order: the
   numpy path serves while the background build runs; then the build's own time (the first
   process waits for it);
3. ``warm``: a new process on the cache the build filled: the first call loads the kernels;
   ``steady`` is the same call again in that process.

Ratios are against ``warm`` of the same run. Timings depend on the machine's load: the
script prints the load average before and after. ``--json FILE`` also writes the run's
numbers to FILE; ``--table FILE`` prints the table of a run written so, without running.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CALLS = ("fk_batch", "jacobian_batch", "camera", "transform")
#: Seconds the background build may take.
BUILD_TIMEOUT_S = 1200

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import kinechain as kc
from kinechain.camera.cameras import CameraIntrinsics
import kinechain.compiling as compiling

robot = kc.load("panda")
Q = robot.random_configuration(100_000, seed=0)
q = Q[1].copy()
camera = CameraIntrinsics.from_camera_info(sys.argv[2])
rng = np.random.default_rng(0)
uv = rng.uniform((0, 0), (camera.width - 1, camera.height - 1), (1000, 2))
depth = np.full(1000, 0.5)
calls = {
    "fk_batch": lambda: robot.fk_batch(Q),
    "jacobian_batch": lambda: robot.jacobian_batch(Q, "panda_hand"),
    "camera": lambda: camera.back_project(uv, depth),
    "transform": lambda: robot.transform("panda_hand", "panda_link0", q),
}
out = {"setup_s": time.perf_counter() - t0}
for name in sys.argv[1].split(","):
    for key in ("first", "steady"):
        t = time.perf_counter()
        calls[name]()
        out[f"{name}.{key}"] = time.perf_counter() - t
child = compiling.build_process()
if child is not None and sys.argv[3] == "wait":
    t = time.perf_counter()
    out["build_exit"] = child.wait(float(sys.argv[4]))
    out["build_waited_s"] = time.perf_counter() - t
print(json.dumps(out))
"""


def _run(calls: str, cache: str, mode: str | None, wait: bool) -> tuple[dict, str]:
    env = {k: v for k, v in os.environ.items() if k != "KINECHAIN_COMPILE"}
    env["NUMBA_CACHE_DIR"] = cache
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    if mode:
        env["KINECHAIN_COMPILE"] = mode
    yaml = str(ROOT / "examples" / "wrist_camera.yaml")
    args = [calls, yaml, "wait" if wait else "no", str(BUILD_TIMEOUT_S)]
    t = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-c", CHILD, *args], capture_output=True, text=True, env=env,
        timeout=BUILD_TIMEOUT_S + 300, check=False,
    )  # fmt: skip
    if run.returncode != 0:
        raise SystemExit(f"child failed ({run.returncode}):\n{run.stderr}")
    got = json.loads(run.stdout)
    got["process_s"] = time.perf_counter() - t
    return got, run.stderr


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--calls", default=",".join(CALLS))
    parser.add_argument("--no-inline", action="store_true", help="skip the inline compiles")
    parser.add_argument("--json", metavar="FILE", help="also write the numbers to FILE")
    parser.add_argument("--table", metavar="FILE", help="print the table of a saved run")
    args = parser.parse_args()
    if args.table:
        _print(json.loads(Path(args.table).read_text()))
        return
    calls = args.calls.split(",")
    result: dict = {"calls": calls, "load_before": os.getloadavg(), "inline": {}, "notices": {}}
    with tempfile.TemporaryDirectory(prefix="kc-cold-") as tmp:
        if not args.no_inline:
            for name in calls:
                got, err = _run(name, f"{tmp}/inline-{name}", "inline", False)
                result["inline"][name] = got[f"{name}.first"]
                result["notices"][f"inline {name}"] = err.splitlines()
        cold, err = _run(",".join(calls), f"{tmp}/shared", None, True)
        result["notices"]["cold"] = err.splitlines()
        warm, err = _run(",".join(calls), f"{tmp}/shared", None, False)
        result["notices"]["warm"] = err.splitlines()
    result["cold"], result["warm"] = cold, warm
    result["load_after"] = os.getloadavg()
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    _print(result)


def _print(result: dict) -> None:
    """The table of one run."""
    cold, warm = result["cold"], result["warm"]
    print(
        f"load average before {result['load_before'][0]:.1f}, after {result['load_after'][0]:.1f}"
    )
    print(
        "first call [s]   | inline compile | cold: numpy serves | warm: cache load | warm steady | cold / warm"
    )
    for name in result["calls"]:
        inline = result["inline"].get(name)
        c, w, s = cold[f"{name}.first"], warm[f"{name}.first"], warm[f"{name}.steady"]
        shown = f"{inline:14.3f}" if inline is not None else f"{'-':>14}"
        print(f"{name:16} | {shown} | {c:18.3f} | {w:16.3f} | {s:11.4f} | {c / w:8.2f}x")
    print(
        f"background build: {cold.get('build_waited_s', 0.0):.1f} s after the cold calls "
        f"(exit {cold.get('build_exit')}); setup (import + load + data): cold "
        f"{cold['setup_s']:.2f} s, warm {warm['setup_s']:.2f} s"
    )
    for key, lines in result["notices"].items():
        for line in lines:
            print(f"[{key}] {line}")


if __name__ == "__main__":
    main()
