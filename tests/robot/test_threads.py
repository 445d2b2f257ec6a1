"""One Robot shared by many threads: every result equals the serial one.

The expected values are computed serially, before any thread starts, by the same
calls; the threads then repeat those calls concurrently with a tiny switch
interval (``sys.setswitchinterval(1e-6)``), so the interpreter switches threads
inside every call. A shared mutable Pinocchio ``Data`` (or any shared scratch)
makes some results come out as another thread's configuration: those are
counted as wrong. Attaching a sensor while other threads compute must never
change an existing frame's pose nor raise.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

import kinechain
from kinechain.errors import SensorError
from kinechain.loading import load
from kinechain.robot.model import Robot
from kinechain.transform import Transform

#: Agreement required between a threaded result and its serial recomputation [m].
SERIAL_AGREEMENT_M = 1e-12

THREADS = 8
CALLS_PER_KIND = 1250  # x 8 kinds of call (4 robots x fk / transform / resolve) >= 10,000


def _base_pose(robot: Robot, rng: np.random.Generator) -> Transform:
    R = Rotation.random(random_state=rng).as_matrix()
    return Transform(
        R, rng.uniform(-2, 2, 3), to_frame=robot.base_frame, from_frame=robot.source.urdf.root
    )


def _tasks(seed: int) -> list[tuple[Callable[[], Any], np.ndarray]]:
    """(call, expected result as an array) pairs, expected computed serially now."""
    rng = np.random.default_rng(seed)
    panda, solo, ur5 = load("panda"), load("solo12"), load("ur5_camera")
    calls: list[Callable[[], Any]] = []
    for _ in range(CALLS_PER_KIND):
        qp = panda.random_configuration(1, seed=rng)[0]
        qd = panda.random_configuration(rng)
        qs = solo.random_configuration(rng)
        Bs = _base_pose(solo, rng)
        qu = ur5.random_configuration(1, seed=rng)[0]
        pts = rng.uniform(-1, 1, (5, 3)) + (0, 0, 2)
        calls += [
            lambda q=qp: panda.fk(q).matrices,
            lambda q=qd: panda.transform("panda_hand", "panda_link3", q).matrix,
            lambda q=qs, B=Bs: solo.fk(q, base_pose=B).matrices,
            lambda q=qs, B=Bs: solo.transform("FL_FOOT", "HR_FOOT", q, base_pose=B).matrix,
            lambda q=qs: solo.transform("world", "FR_FOOT", q).matrix,
            lambda q=qu, p=pts: kinechain.resolve(ur5.at(q), p, sensor="wrist_camera").points,
            lambda q=qu, p=pts: (
                kinechain.resolve(ur5.at(q), p, sensor="wrist_camera", target="wrist_1_link").points
            ),
            lambda q=qu: ur5.transform("base_link", "wrist_camera", q).matrix,
        ]
    order = rng.permutation(len(calls))
    return [(calls[i], np.array(calls[i]())) for i in order]


def _run_threads(worker: Callable[[int], None], n: int) -> None:
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=worker, args=(k,)) for k in range(n)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)


def test_shared_robots_give_serial_results_from_eight_threads():
    tasks = _tasks(seed=12)
    assert len(tasks) >= 10_000
    wrong: list[tuple[int, str]] = []
    done = [0] * THREADS

    def worker(k: int) -> None:
        for i in range(k, len(tasks), THREADS):
            call, expected = tasks[i]
            try:
                got = np.asarray(call())
            except Exception as exc:  # an error from a valid call is a wrong result too
                wrong.append((i, repr(exc)))
                continue
            if got.shape != expected.shape or not (
                np.abs(got - expected).max() <= SERIAL_AGREEMENT_M
            ):
                wrong.append((i, "value"))
                continue
            done[k] += 1

    _run_threads(worker, THREADS)
    assert sum(done) + len(wrong) == len(tasks)
    assert len(wrong) == 0, f"{len(wrong)} of {len(tasks)} threaded calls wrong: {wrong[:5]}"


def test_attach_sensor_while_other_threads_compute():
    robot = load("panda")
    rng = np.random.default_rng(3)
    configs = [robot.random_configuration(1, seed=rng)[0] for _ in range(64)]
    links = robot.link_names
    expected = [robot.fk(q).matrices[: len(links)].copy() for q in configs]
    expected_rel = [robot.transform("panda_hand", "panda_link2", q).matrix for q in configs]
    n_sensors = 40
    mounts = {
        f"cam{k}": Transform(
            Rotation.random(random_state=rng).as_matrix(),
            rng.uniform(-0.1, 0.1, 3),
            to_frame=links[k % len(links)],
            from_frame=f"cam{k}",
        )
        for k in range(n_sensors)
    }
    before = robot.frame_names
    attached = threading.Event()
    errors: list[str] = []
    calls = [0] * 4

    def reader(k: int) -> None:
        i = k
        while not attached.is_set() or calls[k] < 200:
            j = i % len(configs)
            try:
                poses = robot.fk(configs[j])
                rel = robot.transform("panda_hand", "panda_link2", configs[j])
            except Exception as exc:
                errors.append(repr(exc))
                return
            if not np.array_equal(poses.matrices[: len(links)], expected[j]):
                errors.append(f"fk of links wrong at config {j}")
            if not np.array_equal(rel.matrix, expected_rel[j]):
                errors.append(f"transform wrong at config {j}")
            # a sensor frame already present must sit on its parent
            for s in poses.frame_names[len(links) :]:
                m = mounts.get(s)
                if m is None:  # a sensor the registry declares
                    continue
                want = poses[m.to_frame].matrix @ m.matrix
                if np.abs(poses[s].matrix - want).max() > SERIAL_AGREEMENT_M:
                    errors.append(f"sensor {s} misplaced")
            calls[k] += 1
            i += 4

    def writer() -> None:
        try:
            for name, T in mounts.items():
                robot.attach_sensor(name, T.to_frame, T)
        except Exception as exc:
            errors.append("attach: " + repr(exc))
        finally:
            attached.set()

    def worker(k: int) -> None:
        if k == 4:
            writer()
        else:
            reader(k)

    _run_threads(worker, 5)
    assert errors[:5] == []
    assert min(calls) >= 200
    assert robot.frame_names == before + tuple(mounts)
    assert list(robot.sensors)[-n_sensors:] == list(mounts)


def test_racing_attachers_of_one_name_get_one_sensor_and_sensor_errors():
    robot = load("ur5")
    names = [f"cam{k}" for k in range(100)]
    wins = {n: 0 for n in names}
    other: list[str] = []
    start = threading.Barrier(THREADS)

    def worker(k: int) -> None:
        start.wait()  # all at once, so that attachers of one name overlap
        for n in names:
            T = Transform(np.eye(3), (0.0, 0.0, 0.01 * k), to_frame="tool0", from_frame=n)
            try:
                robot.attach_sensor(n, "tool0", T)
                wins[n] += 1
            except SensorError as exc:
                if "collides with an existing sensor" not in str(exc):
                    other.append(str(exc))
            except Exception as exc:
                other.append(repr(exc))

    _run_threads(worker, THREADS)
    assert other == []
    assert all(w == 1 for w in wins.values()), wins
    assert robot.frame_names[-len(names) :] == tuple(names)
    assert len(set(robot.frame_names)) == len(robot.frame_names)
    pin_names = [f.name for f in robot.layout.model.frames]
    assert all(pin_names.count(n) == 1 for n in names)
