"""fk_batch for a few configurations (issue 19's one-call kernel), every frame (issue 20),
mimic offsets against the oracle (issue 21), and the one-line compile notice (issue 20)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from kinechain.batch.backend import numba_available
from kinechain.batch.fk import SMALL_N, fk_batch
from kinechain.batch.plan import batch_plan
from kinechain.errors import ConfigurationError, JointLimitError
from kinechain.loading import load
from kinechain.verify.oracle import parse

ATOL = 1e-12  # [m] and [rad]
BACKENDS = ["numpy"] + (["numba"] if numba_available() else [])
needs_numba = pytest.mark.skipif(not numba_available(), reason="numba is not installed")


@needs_numba
@pytest.mark.parametrize("name", ["panda", "ur5_camera", "talos", "parallel_gripper"])
def test_small_batches_are_bit_identical_to_the_chunk_kernel(name: str) -> None:
    """N <= SMALL_N (the one-call kernel, first call and cached fast path) gives the
    very bits the chunked kernel gives for the same rows of a larger batch."""
    robot = load(name)
    Q = robot.random_configuration(SMALL_N + 5, seed=np.random.default_rng(20))
    frames = robot.frame_names
    big = fk_batch(robot, Q, frames=frames)  # N > SMALL_N: the chunked kernel
    for n in (1, 2, SMALL_N):
        for _ in range(2):  # the second call takes the cached fast path
            np.testing.assert_array_equal(fk_batch(robot, Q[:n], frames=frames), big[:n])
            np.testing.assert_array_equal(robot.fk_batch(Q[:n], frames=frames), big[:n])
    P = robot.fk(Q[0])
    np.testing.assert_allclose(big[0], P.matrices, rtol=0, atol=ATOL)


@needs_numba
def test_fast_path_keeps_every_check() -> None:
    """Once a plan is cached, a bad row still raises the same errors (limits, NaN, huge)
    and check_limits=False still accepts an out-of-limit value."""
    robot = load("panda")
    Q = robot.random_configuration(1, seed=np.random.default_rng(21))
    fk_batch(robot, Q)
    fk_batch(robot, Q)  # cached and packed: the next calls take the fast path
    bad = Q.copy()
    bad[0, 1] = 10.0
    with pytest.raises(JointLimitError, match=r'row 0: joint "panda_joint2" = 10 is outside'):
        fk_batch(robot, bad)
    Y = fk_batch(robot, bad, check_limits=False)
    np.testing.assert_allclose(Y[0], robot.fk(bad[0], check_limits=False).matrices[:13], atol=ATOL)
    bad[0, 1] = np.nan
    with pytest.raises(ConfigurationError, match="finite"):
        fk_batch(robot, bad, check_limits=False)
    bad[0, 1] = 1e300
    with pytest.raises(ConfigurationError, match="MAX_MAGNITUDE"):
        fk_batch(robot, bad, check_limits=False)


@pytest.mark.parametrize("backend", BACKENDS)
def test_frames_frame_names_includes_sensors(backend: str) -> None:
    """frames=robot.frame_names gives every frame fk() gives, sensors included, in that
    order; the default is link_names."""
    robot = load("ur5_camera")
    assert "wrist_camera" in robot.frame_names and "wrist_camera" not in robot.link_names
    Q = robot.random_configuration(4, seed=np.random.default_rng(22))
    Y = fk_batch(robot, Q, frames=robot.frame_names, backend=backend)
    assert Y.shape == (4, len(robot.frame_names), 4, 4)
    for i in range(4):
        P = robot.fk(Q[i])
        for k, f in enumerate(robot.frame_names):
            np.testing.assert_allclose(Y[i, k], P[f].matrix, rtol=0, atol=ATOL)
    default = fk_batch(robot, Q, backend=backend)
    assert default.shape[1] == len(robot.link_names)
    rows = [robot.frame_names.index(link) for link in robot.link_names]
    np.testing.assert_array_equal(default, Y[:, rows])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n", [1, 40])
def test_mimic_offsets_against_the_oracle(backend: str, n: int) -> None:
    """robots/parallel_gripper.urdf: mimic joints with multipliers and nonzero offsets
    (prismatic, unaligned revolute, continuous, unaligned prismatic). fk_batch matches the
    oracle; the oracle with the offsets dropped does not (the test sees an offset bug)."""
    robot = load("parallel_gripper")
    text = robot.source.urdf.text
    tree = parse(text)
    no_offsets = parse(text.replace('offset="', 'offset="0" dropped="'))
    Q = robot.random_configuration(n, seed=np.random.default_rng(23))
    Y = fk_batch(robot, Q, backend=backend)
    Y = fk_batch(robot, Q, backend=backend)  # again: the fast path when small
    followers = ["finger_right", "thumb", "turret_follower", "slider"]
    for i in range(min(n, 5)):
        joints = dict(zip(robot.joint_names, Q[i]))
        want = tree.forward_kinematics(joints)
        wrong = no_offsets.forward_kinematics(joints)
        for k, link in enumerate(robot.link_names):
            np.testing.assert_allclose(Y[i, k], want[link], rtol=0, atol=ATOL)
        for link in followers:
            k = robot.link_names.index(link)
            assert np.abs(Y[i, k] - wrong[link]).max() > 1e-3, link


def test_plan_reads_mimic_offsets_from_the_layout() -> None:
    robot = load("parallel_gripper")
    plan = batch_plan(robot)
    got = dict(zip(plan.joint_names, zip(plan.column, plan.multiplier, plan.offset)))
    col = robot.joint_names.index
    assert got["finger_right_joint"] == (col("finger_left_joint"), -1.0, -0.005)
    assert got["thumb_joint"] == (col("knuckle_joint"), 2.0, 0.1)


NOTICE_SCRIPT = textwrap.dedent(
    """
    import numpy as np
    from kinechain.loading import load
    from kinechain.batch.fk import fk_batch

    robot = load("double_pendulum_continuous")
    Y = fk_batch(robot, np.array([[0.3, -0.4]]))
    Y = fk_batch(robot, np.array([[0.3, -0.4]]))
    print("ok", float(Y[0, -1, 0, 3]))
    """
)


@needs_numba
def test_compile_notice_once_and_only_when_compiling(tmp_path: Path) -> None:
    """A fresh numba cache, compiling inline: one stderr line per kernel family before it
    compiles (the joint-value scan's, then the one-call kernel's); the same cache again: none
    (the kernels load from the cache), and the same poses."""
    from kinechain.batch.notice import MESSAGE
    from kinechain.compiling import families

    cache = str(tmp_path / "numba_cache")
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "KINECHAIN_COMPILE": "inline"}
    named = [
        families()[m]
        for m in ("kinechain.batch.kernels.first_bad_value", "kinechain.batch.kernels_small")
    ]
    runs = [
        subprocess.run(
            [sys.executable, "-c", NOTICE_SCRIPT],
            capture_output=True,
            text=True,
            timeout=300,
            env=env,
        )
        for _ in range(2)
    ]
    for r in runs:
        assert r.returncode == 0, r.stderr
    lines = [MESSAGE.format(label=f.label, estimate=f.estimate) for f in named]
    assert runs[0].stderr.splitlines() == lines, runs[0].stderr
    assert runs[1].stderr == "", runs[1].stderr
    assert runs[0].stdout == runs[1].stdout and runs[0].stdout.startswith("ok ")
