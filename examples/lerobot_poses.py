"""Add end-effector poses to a LeRobot-style dataset with ``kinechain dataset poses``.

Builds a small dataset for the SO-100 arm in ``examples/data/so100_demo`` (or ``--out``),
laid out as LeRobot v2 stores one (``meta/info.json``,
``data/chunk-000/episode_000000.parquet``, ... with ``observation.state`` and ``action``
list columns of six float32 joint angles in degrees, ``timestamp``, ``frame_index``,
``episode_index``, ``index``), then runs::

    kinechain dataset poses examples/data/so100_demo/data --robot so100 \\
        --state-column observation.state --frames gripper --degrees \\
        -o examples/data/so100_demo/data_with_poses

prints the gripper pose of each episode's first frame, and keeps both, so the command
can be tried again by hand. Run: ``python examples/lerobot_poses.py [--out DIR]
[--episodes 3] [--frames-per-episode 300] [--workers N]``. Needs the ``dataset`` extra.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import kinechain as kc
from kinechain.cli import main as data_cli

FPS = 30
OUT = Path(__file__).resolve().parent / "data" / "so100_demo"


def build_dataset(root: Path, episodes: int, per_episode: int, seed: int = 0) -> None:
    """A LeRobot v2-style dataset of smooth random so100 motions (angles in degrees)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    robot = kc.load("so100")
    lo, hi = robot.layout.sampling_bounds()
    rng = np.random.default_rng(seed)
    index = 0
    for e in range(episodes):
        a, b = (
            robot.random_configuration(1, seed=rng)[0],
            robot.random_configuration(1, seed=rng)[0],
        )
        s = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, per_episode))[:, None]
        Q = np.clip((1 - s) * a + s * b, lo, hi)  # a smooth move from a to b [rad]
        state = np.degrees(Q).astype(np.float32)
        table = pa.table(
            {
                "observation.state": pa.FixedSizeListArray.from_arrays(state.reshape(-1), 6),
                "action": pa.FixedSizeListArray.from_arrays(state.reshape(-1), 6),
                "timestamp": (np.arange(per_episode) / FPS).astype(np.float32),
                "frame_index": np.arange(per_episode, dtype=np.int64),
                "episode_index": np.full(per_episode, e, np.int64),
                "index": np.arange(index, index + per_episode, dtype=np.int64),
                "task_index": np.zeros(per_episode, np.int64),
            }
        )
        index += per_episode
        path = root / "data" / "chunk-000" / f"episode_{e:06d}.parquet"
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(table, path)
    info = {
        "codebase_version": "v2.0",
        "robot_type": "so100",
        "fps": FPS,
        "total_episodes": episodes,
        "total_frames": index,
        "data_path": "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
        "features": {
            "observation.state": {
                "dtype": "float32",
                "shape": [6],
                "names": list(robot.joint_names),
            },
            "action": {"dtype": "float32", "shape": [6], "names": list(robot.joint_names)},
        },
    }
    (root / "meta").mkdir(parents=True, exist_ok=True)
    (root / "meta" / "info.json").write_text(json.dumps(info, indent=2))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--frames-per-episode", type=int, default=300)
    ap.add_argument("--workers", type=int, help="a local cluster of N worker processes")
    ap.add_argument("--out", type=Path, default=OUT, help=f"the dataset (default: {OUT})")
    a = ap.parse_args()
    import pyarrow.parquet as pq

    root = a.out
    build_dataset(root, a.episodes, a.frames_per_episode)
    out = root / "data_with_poses"
    argv = ["dataset", "poses", str(root / "data"), "--robot", "so100", "--state-column",
            "observation.state", "--frames", "gripper", "--degrees", "-o", str(out)]  # fmt: skip
    if a.workers:
        argv += ["--workers", str(a.workers)]
    print("$ kinechain " + " ".join(argv))
    rc = data_cli(argv)
    if rc:
        return rc
    for path in sorted(out.rglob("*.parquet")):
        t = pq.read_table(path).slice(0, 1).to_pylist()[0]
        xyz = [t[f"gripper.{c}"] for c in "xyz"]
        quat = [t[f"gripper.{c}"] for c in ("qx", "qy", "qz", "qw")]
        print(
            f"{path.relative_to(out)}: frame 0 gripper at "
            f"({xyz[0]:+.4f}, {xyz[1]:+.4f}, {xyz[2]:+.4f}) m in base, "
            f"quat_xyzw ({', '.join(f'{v:+.4f}' for v in quat)})"
        )
    print(f"kept {root}: try the command above again, or read {out} with pyarrow")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
