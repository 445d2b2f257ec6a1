"""robot.transform and robot.fk next to bare Pinocchio calls, measured side by side.

Run: python benchmarks/bench_fk.py [ROBOT]
"""

from __future__ import annotations

import sys
import timeit

import numpy as np
import pinocchio as pin

from kinechain import load


def best(fn, number: int = 5000, repeat: int = 7) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def main(name: str = "panda") -> None:
    robot = load(name)
    model, data = robot.layout.model, robot.layout.model.createData()
    values = np.array(list(robot.random_configuration(seed=0).values()))
    q = robot.q(values)
    hand = "panda_hand" if name == "panda" else robot.link_names[-1]
    fid = model.getFrameId(hand)

    def pin_one():
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[fid].homogeneous

    def pin_all():
        pin.framesForwardKinematics(model, data, q)
        return np.asarray(data.oMf)

    rows = [
        ("pinocchio framesForwardKinematics + 1 frame .homogeneous", best(pin_one)),
        (
            f"kinechain robot.transform(base, {hand}, values)",
            best(lambda: robot.transform(robot.base_frame, hand, values)),
        ),
        (
            f"pinocchio framesForwardKinematics + np.asarray(oMf) ({model.nframes} frames)",
            best(pin_all, 2000),
        ),
        (
            f"kinechain robot.fk(values) (all {len(robot.frame_names)} frames)",
            best(lambda: robot.fk(values), 2000),
        ),
        (
            "kinechain robot.fk(values)[link] for every link",
            best(
                lambda: [p for p in (robot.fk(values),) for _ in (p[n] for n in robot.link_names)],
                2000,
            ),
        ),
    ]
    w = max(len(r[0]) for r in rows)
    print(f"{name}: microseconds per query (best of 7)")
    for label, us in rows:
        print(f"  {label:<{w}}  {us:7.2f}")
    print(f"  ratio transform / pinocchio one-frame: {rows[1][1] / rows[0][1]:.2f} (target <= 1.5)")


if __name__ == "__main__":
    main(*sys.argv[1:])
