"""Snapshot page generation time: cold (geometry built and encoded) and warm (cached).

For each robot and mesh mode it times ``kinechain.snapshot`` writing a page into a
temporary directory (after one untimed page has imported meshcat, and the camera
model's first use, printed on its own: the undistortion kernels load once per process):
the first call after the geometry cache is cleared (cold: every
mesh file located, checked, read and encoded), then the best of ``--repeats`` calls at
other configurations (warm: the cached objects placed anew). The target is the one the
snapshot tests asserted before issue 21 moved timings out of the tests: a visual Panda
page in under 1.5 s, cold and warm.

Usage::

    python benchmarks/bench_snapshots.py [--robots panda ur5_camera] [--modes visual collision shapes]
                                         [--repeats 3] [--json PATH]

Exits 1 when a target is missed (so CI can run it as a check), 0 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from kinechain.camera.cameras import CameraIntrinsics  # noqa: E402
from kinechain.loading import load  # noqa: E402
from kinechain.snapshots.geometry import clear_cache  # noqa: E402
from kinechain.snapshots.page import snapshot  # noqa: E402

#: Generation time targets [s], cold and warm, by (robot, mode).
TARGETS_S = {("panda", "visual"): 1.5}


def _camera_first_use_s() -> float:
    """Time [s] of the first frustum border of a distorted camera in this process (the
    undistortion kernels load once); the page timings below come after it."""
    intr = CameraIntrinsics(
        fx=500.0, fy=500.0, cx=320.0, cy=240.0, width=640, height=480,
        distortion=(-0.28, 0.07, 8e-4, -5e-4, 0.0),
    )  # fmt: skip
    t0 = time.perf_counter()
    intr.border(1.0, 16)
    return time.perf_counter() - t0


def _time(robot, joints, path: Path, mode: str) -> tuple[float, int]:
    t0 = time.perf_counter()
    snap = snapshot(robot.at(joints), path, frames=[robot.link_names[-1]], meshes=mode)
    return time.perf_counter() - t0, snap.size_bytes


def run(robot_name: str, mode: str, repeats: int, out_dir: Path) -> dict:
    """Cold and best-warm generation time [s] of one robot and mode, and the page size."""
    robot = load(robot_name)
    rng = np.random.default_rng(0)
    clear_cache()
    cold_s, size = _time(robot, None, out_dir / f"{robot_name}_{mode}_cold.html", mode)
    warm = []
    for k in range(repeats):
        joints = robot.random_configuration(1, seed=rng)[0]
        warm.append(_time(robot, joints, out_dir / f"{robot_name}_{mode}_{k}.html", mode)[0])
    target = TARGETS_S.get((robot_name, mode))
    row = {"robot": robot_name, "mode": mode, "cold_s": cold_s, "warm_s": min(warm)}
    row |= {"size_bytes": size, "target_s": target}
    row["ok"] = target is None or (cold_s < target and min(warm) < target)
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=["panda", "ur5_camera"])
    ap.add_argument("--modes", nargs="+", default=["visual", "collision", "shapes"])
    ap.add_argument("--repeats", type=int, default=3, help="warm calls (default: 3)")
    ap.add_argument("--json", type=Path, help="also write the rows as JSON here")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="kinechain-bench-snapshots-") as d:
        # imports (meshcat, Pinocchio's visualizer) and the viewer text, once, untimed
        snapshot(load("worked_example_arm"), Path(d) / "warmup.html", meshes="shapes")
        print(f"camera model, first use in this process: {_camera_first_use_s():.3f} s")
        for name in args.robots:
            for mode in args.modes:
                rows.append(run(name, mode, max(1, args.repeats), Path(d)))
    print(f"{'robot':12} {'mode':10} {'cold s':>8} {'warm s':>8} {'MB':>7} {'target s':>9}")
    for r in rows:
        target = "-" if r["target_s"] is None else f"{r['target_s']:.1f}"
        mark = "" if r["ok"] else "  MISSED"
        print(
            f"{r['robot']:12} {r['mode']:10} {r['cold_s']:8.3f} {r['warm_s']:8.3f} "
            f"{r['size_bytes'] / 1e6:7.2f} {target:>9}{mark}"
        )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
