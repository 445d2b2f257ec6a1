"""Inverse kinematics on real robots and its contracts: mimic joints, a humanoid arm with the
rest held, a sensor frame, batches, label and input errors, pickling, threads, and the
interpreted fallback without numba. Every expected pose comes from the oracle or from the
robot's own FK of the configuration the target was made from."""

from __future__ import annotations

import copy
import pickle
import subprocess
import sys
import threading

import numpy as np
import pytest

import kinechain as kc
from kinechain.verify.oracle import forward_kinematics

TOL = 1e-6


def oracle_pose(robot: kc.Robot, joints: dict, frame: str, base=None) -> np.ndarray:
    return forward_kinematics(robot.source.urdf.text, joints, root_pose=base)[frame]


def close(A: np.ndarray, B: np.ndarray, tol: float = 2 * TOL) -> bool:
    return float(np.abs(np.asarray(A) - np.asarray(B)).max()) <= tol


def test_mimic_joints_follow_their_leaders():
    robot = kc.load("parallel_gripper")
    rng = np.random.default_rng(0)
    for q in robot.random_configuration(10, seed=1):
        T = robot.at(q)["slider"]  # moved by mimic joints of finger_left_joint
        sol = robot.ik(T, "slider", robot.random_configuration(seed=rng))
        assert sol.converged and sol.confirmed
        assert set(sol.joints) == set(robot.joint_names)  # no mimic joint among them
        assert close(oracle_pose(robot, dict(sol.joints), "slider"), T.matrix)


def test_a_humanoid_arm_with_the_rest_held():
    robot = kc.load("talos")
    arm = [f"arm_left_{k}_joint" for k in range(1, 8)]
    rng = np.random.default_rng(5)
    base = kc.Transform.from_xyz_rpy([0.3, -0.2, 1.0], [0.1, 0.0, 0.7], to_frame="world",
                                     from_frame=robot.source.urdf.root)  # fmt: skip
    q = robot.values(None).copy()
    lo, hi = robot.layout.sampling_bounds()
    cols = [robot.joint_names.index(n) for n in arm]
    q[cols] = rng.uniform(lo[cols], hi[cols])
    T = robot.at(q, base_pose=base)["gripper_left_base_link"]
    start = robot.at(robot.values("half_sitting") if "half_sitting" in robot.named_configurations
                     else None, base_pose=base)  # fmt: skip
    sol = robot.ik(T, "gripper_left_base_link", start, free=arm)
    assert sol.converged and sol.confirmed
    held = [k for k in range(robot.dof) if k not in cols]
    assert np.array_equal(sol.values[held], start.values[held])  # not one held joint moved
    expected = oracle_pose(robot, dict(sol.joints), "gripper_left_base_link", base.matrix)
    assert close(expected, T.matrix)
    assert sol.state.base_pose is start.base_pose


def test_a_sensor_frame_and_an_srdf_start(panda):
    q = panda.random_configuration(seed=2)
    T = panda.at(q)["hand_camera"]
    sol = panda.ik(T, "hand_camera", "default")  # the SRDF state seeds it
    assert sol.converged and sol.confirmed
    assert close(sol.state["hand_camera"].matrix, T.matrix)


def test_a_batch_every_converged_row_confirmed_by_the_oracle(panda):
    Q = panda.random_configuration(40, seed=7)
    S = panda.random_configuration(40, seed=8)
    T = panda.fk_batch(Q, ["panda_hand"])[:, 0]
    out = panda.ik_batch(T, "panda_hand", S)
    assert out.values.shape == (40, panda.dof) and not out.values.flags.writeable
    assert out.converged.all() and out.confirmed
    assert np.all(out.values >= panda.layout.lower) and np.all(out.values <= panda.layout.upper)
    for v, M in zip(out.values, T):
        joints = dict(zip(panda.joint_names, v.tolist()))
        assert close(oracle_pose(panda, joints, "panda_hand"), M)
    labelled = [panda.at(q)["panda_hand"] for q in Q[:5]]
    again = panda.ik_batch(labelled, "panda_hand")
    assert again.converged.all()


def test_unreachable_targets_give_typed_errors_never_an_answer(panda):
    rng = np.random.default_rng(9)
    options = kc.IKOptions(time_budget=0.002)
    for _ in range(10):
        d = rng.normal(size=3)
        T = kc.Transform(np.eye(3), 3.0 * d / np.linalg.norm(d), to_frame="panda_link0",
                         from_frame="panda_hand")  # fmt: skip
        with pytest.raises(kc.NoSolutionError) as info:
            panda.ik(T, "panda_hand", options=options)
        assert info.value.best.position_error > 1.0
    far = np.tile(np.eye(4), (6, 1, 1))
    far[:, 0, 3] = 3.0
    out = panda.ik_batch(far, "panda_hand", options=kc.IKOptions(restarts=3))
    assert not out.converged.any() and (out.position_error > 1.0).all()


def test_labels_that_do_not_fit_are_frame_mismatch_errors(panda):
    T = panda.at()["panda_hand"]
    with pytest.raises(kc.FrameMismatchError, match='frame to solve is "panda_link7"'):
        panda.ik(T, "panda_link7")
    stray = kc.Transform(np.eye(3), [0.3, 0, 0.5], to_frame="odom", from_frame="panda_hand")
    with pytest.raises(kc.FrameMismatchError, match='"odom", which is not a frame'):
        panda.ik(stray, "panda_hand")
    with pytest.raises(kc.FrameMismatchError, match="labelled Transform"):
        panda.ik(np.asarray(T), "panda_hand")
    with pytest.raises(kc.FrameNotFoundError):
        panda.ik(T, "panda_hnd")


def test_bad_inputs_name_the_argument(panda):
    T = panda.at()["panda_hand"]
    with pytest.raises(kc.JointNotFoundError, match="panda_joint1"):
        panda.ik(T, "panda_hand", free=["panda_joint_1"])
    with pytest.raises(kc.ConfigurationError, match="mimic joint"):
        panda.ik(T, "panda_hand", free=["panda_finger_joint2"])
    with pytest.raises(kc.ConfigurationError, match="no free joint moves"):
        panda.ik(T, "panda_hand", free=["panda_finger_joint1"])
    with pytest.raises(kc.ConfigurationError, match="options must be a kinechain.IKOptions"):
        panda.ik(T, "panda_hand", options={"time_budget": 1})
    with pytest.raises(kc.JointLimitError):
        panda.ik(T, "panda_hand", [5.0] * panda.dof)
    with pytest.raises(kc.ConfigurationError, match="pass free=\\['panda_joint1'\\]"):
        panda.ik(T, "panda_hand", free="panda_joint1")
    with pytest.raises(kc.ShapeError, match=r"\(N, 4, 4\)"):
        panda.ik_batch(np.eye(4), "panda_hand")
    with pytest.raises(kc.ShapeError, match=r"pass \[target\] for one"):
        panda.ik_batch(T, "panda_hand")
    with pytest.raises(kc.ShapeError, match=r"shape \(N, dof\) = \(2, 8\), got \(3, 8\)"):
        panda.ik_batch(np.tile(np.eye(4), (2, 1, 1)), "panda_hand", np.zeros((3, 8)))
    bent = np.tile(np.eye(4), (2, 1, 1))
    bent[1, 0, 0] = 2.0
    with pytest.raises(kc.NotRigidError, match=r"targets \(T_panda_link0_panda_hand\)\[1\]"):
        panda.ik_batch(bent, "panda_hand")


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"position_tolerance": 0.0}, "position_tolerance=...) must be > 0"),
        ({"rotation_tolerance": "1e-6"}, "must be a number"),
        ({"time_budget": -1.0}, "time_budget=...) must be > 0 s"),
        ({"mode": "orientation"}, "mode=...) must be one of"),
        ({"restarts": 2.0}, "restarts=...) must be a whole number"),
        ({"time_budget": None}, "needs a bound"),
        ({"orientation_weight": 0.0}, 'mode="position" leaves the orientation out'),
    ],
)
def test_options_are_checked_when_made(kwargs, fragment):
    with pytest.raises(
        kc.ConfigurationError, match=fragment.replace("(", r"\(").replace(")", r"\)")
    ):
        kc.IKOptions(**kwargs)


def test_results_pickle_and_copy(panda):
    sol = panda.ik(panda.at(panda.random_configuration(seed=3))["panda_hand"], "panda_hand")
    for copied in (pickle.loads(pickle.dumps(sol)), copy.deepcopy(sol)):
        assert dict(copied.joints) == dict(sol.joints) and copied.converged
        assert np.array_equal(copied.state["panda_hand"].matrix, sol.state["panda_hand"].matrix)
    out = panda.ik_batch(panda.fk_batch(panda.random_configuration(3, seed=1), ["panda_hand"])[:, 0],
                         "panda_hand")  # fmt: skip
    back = pickle.loads(pickle.dumps(out))
    assert np.array_equal(back.values, out.values) and not back.values.flags.writeable
    assert pickle.loads(pickle.dumps(kc.IKOptions(mode="position"))) == kc.IKOptions(
        mode="position"
    )
    with pytest.raises(AttributeError):
        sol.converged = False  # type: ignore[misc]


def test_threads_share_one_robot(panda):
    Q = panda.random_configuration(24, seed=11)
    targets = [panda.at(q)["panda_hand"] for q in Q]
    results: dict[int, kc.IKSolution] = {}

    def work(k: int) -> None:
        for i in range(k, len(targets), 4):
            results[i] = panda.ik(targets[i], "panda_hand")

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(results) == list(range(len(targets)))
    for i, sol in results.items():
        assert sol.converged and close(sol.state["panda_hand"].matrix, targets[i].matrix)


def test_the_interpreted_solver_without_numba_gives_the_answer():
    """The same algorithm runs uncompiled when numba does not import."""
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "import kinechain as kc, kinechain.ik.lm as lm\n"
        "assert not lm.COMPILED\n"
        "r = kc.load('three_link_arm')\n"
        "T = r.at([0.4, -0.7])['gripper']\n"
        "s = r.ik(T, 'gripper', [1.5, 1.0])\n"
        "print(s.converged, s.confirmed, *s.values)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, check=True).stdout.split()  # fmt: skip
    assert out[:2] == ["True", "True"]
    assert [float(x) for x in out[2:]] == pytest.approx([0.4, -0.7], abs=1e-6)


def test_warm_up_prepares_the_solver_too():
    from kinechain.ik.solver import warm_up_ik

    assert warm_up_ik(kc.load("hector").layout) == 0.0  # no joint: nothing to compile
    robot = kc.load("three_link_arm")
    assert robot.warm_up() >= 0.0
    sol = robot.ik(robot.at([0.3, 0.2])["gripper"], "gripper", [1.0, -1.0])
    assert sol.converged and sol.values == pytest.approx([0.3, 0.2], abs=1e-6)
