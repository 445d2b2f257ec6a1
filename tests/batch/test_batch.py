"""Tests of batched forward kinematics (kinechain.batch.fk.fk_batch).

Every registry robot is checked against Pinocchio per configuration (robot.fk) and
against the independent oracle on small random batches, with both backends.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from kinechain import constants
from kinechain.batch import backend as batch_backend
from kinechain.batch import fk as batch
from kinechain.batch import numpy_backend
from kinechain.batch import plan as batch_plan_module
from kinechain.batch.fk import fk_batch, sensor_poses_batch
from kinechain.batch.plan import batch_plan
from kinechain.errors import (
    ConfigurationError,
    FrameNotFoundError,
    JointLimitError,
    KinechainError,
    MissingDependencyError,
    NotRigidError,
    ShapeError,
)
from kinechain.loading import load
from kinechain.robot.registry import registry
from kinechain.transform import Transform
from kinechain.verify.oracle import parse

N = 8
ATOL = 1e-12  # [m] and [rad]
HAVE_NUMBA = batch_backend.numba_available()
BACKENDS = ["numpy"] + (["numba"] if HAVE_NUMBA else [])
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")

_ROBOTS: dict[str, object] = {}


def robot_or_skip(name: str, floating_base: bool | None = None):
    key = (name, floating_base)
    if key not in _ROBOTS:
        try:
            _ROBOTS[key] = load(name, floating_base=floating_base)
        except KinechainError as exc:  # the registry has a few URDFs kinechain rejects
            _ROBOTS[key] = exc
    robot = _ROBOTS[key]
    if isinstance(robot, Exception):
        pytest.skip(f"{name} does not load: {type(robot).__name__}")
    return robot


def seed_of(name: str) -> int:
    """A seed from a robot name, the same in every process (``hash`` is salted per process)."""
    return zlib.crc32(name.encode())


def random_base(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 7) xyz + unit quaternion xyzw."""
    b = np.zeros((n, 7))
    b[:, :3] = rng.uniform(-2, 2, (n, 3))
    q = rng.normal(size=(n, 4))
    b[:, 3:] = q / np.linalg.norm(q, axis=1, keepdims=True)
    return b


def as_matrix(xyzquat: np.ndarray) -> np.ndarray:
    T = Transform.from_xyz_quat(xyzquat[:3], xyzquat[3:], to_frame="a", from_frame="b")
    return np.array(T.matrix)


def pose_errors(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """Largest translation error [m] and rotation angle between A and B [rad]."""
    dt = np.linalg.norm(A[..., :3, 3] - B[..., :3, 3], axis=-1)
    # ||R1 - R2||_F = 2 sqrt(2) sin(theta / 2) for the angle theta of R1^T R2
    dr = np.linalg.norm(A[..., :3, :3] - B[..., :3, :3], axis=(-2, -1))
    theta = 2 * np.arcsin(np.minimum(dr / (2 * math.sqrt(2)), 1.0))
    return float(dt.max(initial=0.0)), float(theta.max(initial=0.0))


def drift(Y: np.ndarray) -> float:
    R = Y[..., :3, :3]
    return float(np.linalg.norm(np.swapaxes(R, -1, -2) @ R - np.eye(3), axis=(-2, -1)).max())


# ------------------------------------------------------------ every registry robot


@pytest.mark.parametrize("name", sorted(registry()))
def test_every_robot_matches_fk_and_oracle(name: str) -> None:
    robot = robot_or_skip(name)
    rng = np.random.default_rng(seed_of(name))
    Q = robot.random_configuration(N, seed=rng)
    base = random_base(rng, N) if robot.layout.floating_base else None
    frames = list(robot.frame_names)
    results = {b: fk_batch(robot, Q, frames=frames, base_poses=base, backend=b) for b in BACKENDS}
    tree = parse(robot.source.urdf.text)
    for i in range(N):
        T_base = None if base is None else as_matrix(base[i])
        expected = robot.fk(Q[i], base_pose=T_base).matrices
        oracle = tree.forward_kinematics(dict(zip(robot.joint_names, Q[i])), root_pose=T_base)
        link_rows = [frames.index(link) for link in robot.link_names]
        want = np.array([oracle[link] for link in robot.link_names])
        for b, Y in results.items():
            assert Y.shape == (N, len(frames), 4, 4)
            dt, dr = pose_errors(Y[i], expected)
            assert dt <= ATOL and dr <= ATOL, (b, "fk", i, dt, dr)
            dt, dr = pose_errors(Y[i, link_rows], want)
            assert dt <= ATOL and dr <= ATOL, (b, "oracle", i, dt, dr)
            np.testing.assert_array_equal(
                Y[i, :, 3], np.tile([0.0, 0.0, 0.0, 1.0], (len(frames), 1))
            )


def test_registry_robots_all_supported() -> None:
    """No registry robot has a joint fk_batch cannot drive (floating/planar URDF joints)."""
    for name in registry():
        try:
            robot = robot_or_skip(name)
        except pytest.skip.Exception:
            continue
        assert batch_plan(robot, robot.frame_names).unsupported == (), name


def test_default_frames_are_links() -> None:
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(3, seed=np.random.default_rng(0))
    Y = fk_batch(robot, Q)
    assert Y.shape == (3, len(robot.link_names), 4, 4)
    for i in range(3):
        P = robot.fk(Q[i])
        for k, link in enumerate(robot.link_names):
            np.testing.assert_allclose(Y[i, k], P[link].matrix, atol=ATOL)
    np.testing.assert_array_equal(robot.fk_batch(Q), Y)  # the Robot method delegates


@pytest.mark.parametrize("backend", BACKENDS)
def test_frames_order_subset_and_repeats(backend: str) -> None:
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(5, seed=np.random.default_rng(1))
    frames = ["panda_hand", "panda_link0", "panda_link3", "panda_hand"]
    Y = fk_batch(robot, Q, frames=frames, backend=backend)
    full = fk_batch(robot, Q, frames=robot.frame_names, backend=backend)
    for k, f in enumerate(frames):
        np.testing.assert_array_equal(Y[:, k], full[:, robot.layout.index(f)])
    assert fk_batch(robot, Q, frames=[], backend=backend).shape == (5, 0, 4, 4)


@pytest.mark.parametrize("backend", BACKENDS)
def test_sensor_frame(backend: str) -> None:
    robot = robot_or_skip("ur5_camera")
    assert "wrist_camera" in robot.sensors
    rng = np.random.default_rng(2)
    Q = robot.random_configuration(6, seed=rng)
    Y = sensor_poses_batch(robot, Q, "wrist_camera", backend=backend)
    assert Y.shape == (6, 4, 4)
    for i in range(6):
        np.testing.assert_allclose(Y[i], robot.fk(Q[i])["wrist_camera"].matrix, atol=ATOL)
    out = np.empty((6, 4, 4))
    assert sensor_poses_batch(robot, Q, "wrist_camera", out=out, backend=backend).base is out
    np.testing.assert_array_equal(out, Y)
    with pytest.raises(ShapeError):
        sensor_poses_batch(robot, Q, "wrist_camera", out=np.empty((6, 1, 4, 4)))
    with pytest.raises(FrameNotFoundError):
        sensor_poses_batch(robot, Q, "wrist_camra")


def test_sensor_attached_later_invalidates_the_plan() -> None:
    robot = load("ur5")
    Q = robot.random_configuration(4, seed=np.random.default_rng(3))
    fk_batch(robot, Q)
    T = Transform.from_xyz_rpy((0.0, 0.1, 0.2), (0.3, 0.0, 0.1), to_frame="tool0", from_frame="cam")
    robot.attach_sensor("cam", "tool0", T)
    Y = fk_batch(robot, Q, frames=["cam", "tool0"])
    for i in range(4):
        np.testing.assert_allclose(Y[i, 0], robot.fk(Q[i])["cam"].matrix, atol=ATOL)


# ------------------------------------------------------------- floating base


@pytest.mark.parametrize("backend", BACKENDS)
def test_floating_base_matrix_and_xyzquat(backend: str) -> None:
    robot = robot_or_skip("talos")
    assert robot.layout.floating_base
    rng = np.random.default_rng(4)
    Q = robot.random_configuration(5, seed=rng)
    b7 = random_base(rng, 5)
    b44 = np.array([as_matrix(b) for b in b7])
    frames = [robot.base_frame, robot.source.urdf.root, robot.link_names[-1]]
    Y7 = fk_batch(robot, Q, frames=frames, base_poses=b7, backend=backend)
    Y44 = fk_batch(robot, Q, frames=frames, base_poses=b44, backend=backend)
    assert pose_errors(Y7, Y44)[0] <= ATOL and pose_errors(Y7, Y44)[1] <= ATOL
    np.testing.assert_array_equal(Y7[:, 0], np.broadcast_to(np.eye(4), (5, 4, 4)))
    np.testing.assert_allclose(Y7[:, 1], b44, atol=ATOL)
    # an unnormalised quaternion is normalised (as Transform.from_xyz_quat does)
    b7s = b7.copy()
    b7s[:, 3:] *= 3.0
    np.testing.assert_allclose(fk_batch(robot, Q, frames=frames, base_poses=b7s), Y7, atol=ATOL)
    # no base pose: identity
    np.testing.assert_allclose(
        fk_batch(robot, Q, frames=[robot.source.urdf.root], backend=backend)[:, 0],
        np.broadcast_to(np.eye(4), (5, 4, 4)),
        atol=0,
    )


def test_base_pose_errors() -> None:
    robot = robot_or_skip("talos")
    Q = robot.random_configuration(3, seed=np.random.default_rng(5))
    good = np.broadcast_to(np.eye(4), (3, 4, 4)).copy()
    with pytest.raises(ConfigurationError, match=r"\(3, 4, 4\)"):
        fk_batch(robot, Q, base_poses=np.eye(4))
    bad = good.copy()
    bad[2, 0, 0] = np.nan
    with pytest.raises(NotRigidError, match="row 2"):
        fk_batch(robot, Q, base_poses=bad)
    bad = good.copy()
    bad[1, :3, :3] *= 1.01
    with pytest.raises(NotRigidError, match="row 1"):
        fk_batch(robot, Q, base_poses=bad)
    bad = good.copy()
    bad[0, 3, 0] = 0.5
    with pytest.raises(NotRigidError, match="row 0"):
        fk_batch(robot, Q, base_poses=bad)
    b7 = np.zeros((3, 7))
    b7[:, 6] = 1.0
    b7[1, 3:] = 0.0
    with pytest.raises(NotRigidError, match="row 1"):
        fk_batch(robot, Q, base_poses=b7)
    qw_true = [[0, 0, 0, 0, 0, 0, True]] * 3  # numpy read True as qw = 1.0: the identity
    with pytest.raises(ConfigurationError, match="base_poses must be real numbers, not True"):
        fk_batch(robot, Q, base_poses=qw_true)
    fixed = robot_or_skip("panda")
    with pytest.raises(ConfigurationError, match="fixed base"):
        fk_batch(
            fixed, fixed.random_configuration(3, seed=np.random.default_rng(0)), base_poses=good
        )


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize("backend", BACKENDS)
def test_nan_row_named(backend: str) -> None:
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(10, seed=np.random.default_rng(6))
    Q[7, 2] = np.nan
    Q[9, 0] = np.inf
    with pytest.raises(ConfigurationError, match=r'row 7: joint "panda_joint3".*rows with bad'):
        fk_batch(robot, Q, backend=backend)
    with pytest.raises(ConfigurationError, match="row 7"):
        fk_batch(robot, Q, check_limits=False, backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_limit_row_named(backend: str) -> None:
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(10, seed=np.random.default_rng(7))
    Q[4, 1] = 10.0
    with pytest.raises(JointLimitError, match=r'row 4: joint "panda_joint2" = 10 is outside'):
        fk_batch(robot, Q, backend=backend)
    Y = fk_batch(robot, Q, check_limits=False, backend=backend)
    P = robot.fk(Q[4], check_limits=False)
    np.testing.assert_allclose(Y[4], [P[link].matrix for link in robot.link_names], atol=ATOL)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("check_limits", [False, True])
def test_magnitude_bound_without_limits(backend: str, check_limits: bool) -> None:
    """A value beyond MAX_MAGNITUDE is refused as Robot.fk refuses it (no inf poses),
    with limits checked or not, on a revolute arm and on continuous joints (no limits)."""
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(3, seed=np.random.default_rng(7))
    Q[1, 2] = 1e308
    with pytest.raises(
        ConfigurationError, match=r'row 1: joint "panda_joint3" = 1e\+308 is beyond'
    ):
        fk_batch(robot, Q, check_limits=False, backend=backend)
    with pytest.raises(ConfigurationError):  # Robot.fk refuses the same row
        robot.fk(Q[1], check_limits=False)
    pend = robot_or_skip("double_pendulum_continuous")
    Qc = np.array([[0.5, 1.0], [0.2, -2e200]])
    with pytest.raises(ConfigurationError, match=r"row 1: joint .* = -2e\+200 is beyond MAX_MAG"):
        fk_batch(pend, Qc, check_limits=check_limits, backend=backend)
    big = constants.MAX_MAGNITUDE
    Y = fk_batch(pend, [[big, -big]], check_limits=check_limits, backend=backend)
    assert np.isfinite(Y).all()  # the bound itself is accepted and finite


@pytest.mark.parametrize("backend", BACKENDS)
def test_non_real_q_refused(backend: str) -> None:
    """Complex, boolean, string and object Q are refused, never converted."""
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(2, seed=np.random.default_rng(8))
    cases = [
        (Q.astype(complex), "complex numbers"),
        (Q + 1e-3j, "values.real"),
        (np.zeros((2, 8), bool), "booleans"),
        (Q.astype(str), "strings"),
        (Q.astype(object), "object values"),
    ]
    for bad, fragment in cases:
        with pytest.raises(ConfigurationError, match=fragment):
            fk_batch(robot, bad, backend=backend)
    rows = Q.tolist()
    rows[1][3] = True
    with pytest.raises(ConfigurationError, match=r'row 1: joint "panda_joint4" is the boolean'):
        fk_batch(robot, rows, backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_q_aliasing_out(backend: str) -> None:
    """Q a view into out: the poses are those of Q as passed (Q is copied first)."""
    robot = robot_or_skip("panda")
    n, F = 300, len(robot.link_names)
    Q = robot.random_configuration(n, seed=np.random.default_rng(9))
    expected = [robot.fk(Q[i]) for i in (0, 150, 299)]
    out = np.zeros((n, F, 4, 4))
    view = out.reshape(-1)[: n * robot.dof].reshape(n, robot.dof)  # Q inside out's first rows
    view[...] = Q
    assert np.shares_memory(view, out)
    assert fk_batch(robot, view, out=out, backend=backend) is out
    for i, P in zip((0, 150, 299), expected):
        np.testing.assert_allclose(out[i], [P[link].matrix for link in robot.link_names], atol=ATOL)
    np.testing.assert_array_equal(fk_batch(robot, Q, backend=backend), out)


def test_shape_and_type_errors() -> None:
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(4, seed=np.random.default_rng(8))
    with pytest.raises(ConfigurationError, match=r"Q\[None, :\]"):
        fk_batch(robot, Q[0])
    with pytest.raises(ConfigurationError, match=r"shape \(N, 8\)"):
        fk_batch(robot, Q[:, :5])
    with pytest.raises(ConfigurationError):
        fk_batch(robot, Q[None])
    with pytest.raises(ConfigurationError, match="numbers"):
        fk_batch(robot, [["a"] * 8])
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"'):
        fk_batch(robot, Q, frames=["panda_hnd"])
    with pytest.raises(FrameNotFoundError):
        fk_batch(robot, Q, frames=[["panda_hand"]])
    with pytest.raises(ConfigurationError, match="sequence of frame names"):
        fk_batch(robot, Q, frames="panda_hand")
    with pytest.raises(ShapeError, match="float64 or float32"):
        fk_batch(robot, Q, dtype=np.int32)
    with pytest.raises(ConfigurationError, match="backend"):
        fk_batch(robot, Q, backend="torch")
    assert fk_batch(robot, np.zeros((0, 8))).shape == (0, len(robot.link_names), 4, 4)
    assert fk_batch(robot, Q.tolist()).shape == (4, len(robot.link_names), 4, 4)


def test_out_errors() -> None:
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(4, seed=np.random.default_rng(9))
    F = len(robot.link_names)
    with pytest.raises(ShapeError, match=r"shape \(4, 13, 4, 4\)"):
        fk_batch(robot, Q, out=np.empty((4, F, 4)))
    with pytest.raises(ShapeError, match="dtype float32"):
        fk_batch(robot, Q, out=np.empty((4, F, 4, 4), np.float32))
    with pytest.raises(ShapeError, match="C-contiguous"):
        fk_batch(robot, Q, out=np.empty((F, 4, 4, 4)).transpose(1, 0, 2, 3))
    ro = np.empty((4, F, 4, 4))
    ro.flags.writeable = False
    with pytest.raises(ShapeError, match="read-only"):
        fk_batch(robot, Q, out=ro)
    with pytest.raises(ShapeError):
        fk_batch(robot, Q, out=[[0.0]])


# ---------------------------------------------------------------- backends, out=, dtype


@pytest.mark.parametrize("backend", BACKENDS)
def test_out_path(backend: str) -> None:
    robot = robot_or_skip("ur5")
    Q = robot.random_configuration(300, seed=np.random.default_rng(10))
    out = np.full((300, len(robot.link_names), 4, 4), np.nan)
    assert fk_batch(robot, Q, out=out, backend=backend) is out
    np.testing.assert_array_equal(out, fk_batch(robot, Q, backend=backend))


@pytest.mark.parametrize("name", ["panda", "pr2", "romeo", "baxter"])
def test_backends_agree(name: str) -> None:
    """The numpy fallback and the compiled path agree (and the fallback runs in chunks)."""
    robot = robot_or_skip(name)
    rng = np.random.default_rng(11)
    n = numpy_backend.NUMPY_CHUNK + 37  # more than one numpy chunk, several numba chunks
    Q = robot.random_configuration(n, seed=rng)
    base = random_base(rng, n) if robot.layout.floating_base else None
    Y = fk_batch(robot, Q, frames=robot.frame_names, base_poses=base, backend="numpy")
    for i in (0, n // 2, n - 1):
        T = None if base is None else as_matrix(base[i])
        assert max(pose_errors(Y[i], robot.fk(Q[i], base_pose=T).matrices)) <= ATOL
    if HAVE_NUMBA:
        Z = fk_batch(robot, Q, frames=robot.frame_names, base_poses=base, backend="numba")
        assert max(pose_errors(Y, Z)) <= ATOL


def test_auto_falls_back_to_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    robot = robot_or_skip("panda")
    Q = robot.random_configuration(3, seed=np.random.default_rng(12))
    called = []
    real = batch.fk_numpy
    monkeypatch.setattr(batch_backend, "numba_available", lambda: False)
    monkeypatch.setattr(batch, "fk_numpy", lambda *a: called.append(1) or real(*a))
    Y = fk_batch(robot, Q)
    assert called
    P = robot.fk(Q[1])
    np.testing.assert_allclose(Y[1], [P[link].matrix for link in robot.link_names], atol=ATOL)
    with pytest.raises(MissingDependencyError, match="pip install numba"):
        fk_batch(robot, Q, backend="numba")


@pytest.mark.parametrize("backend", BACKENDS)
def test_float32_error_bound(backend: str) -> None:
    """float32 output is the float64 result rounded once: |error| <= 2^-24 |x|."""
    robot = robot_or_skip("talos")
    rng = np.random.default_rng(13)
    Q = robot.random_configuration(200, seed=rng)
    base = random_base(rng, 200)
    Y64 = fk_batch(robot, Q, base_poses=base, backend=backend)
    out = np.empty(Y64.shape, np.float32)
    Y32 = fk_batch(robot, Q, base_poses=base, dtype=np.float32, out=out, backend=backend)
    assert Y32 is out and Y32.dtype == np.float32
    err = np.abs(Y32.astype(np.float64) - Y64)
    assert (err <= 2.0**-24 * np.abs(Y64) + 1e-15).all()
    assert err.max() <= 2.0**-24 * max(1.0, float(np.abs(Y64).max()))


# ----------------------------------------------------------------------- drift


def long_chain_urdf(n: int, seed: int = 0) -> str:
    """A serial chain of n moving joints with random origins and mixed axes and types."""
    rng = np.random.default_rng(seed)
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = []
    axes = ["1 0 0", "0 1 0", "0 0 1", "0 0 -1", "0.48 0.6 0.64", "0.6 0 0.8"]
    for i in range(n):
        xyz = " ".join(f"{v:.6f}" for v in rng.uniform(-0.1, 0.1, 3))
        rpy = " ".join(f"{v:.6f}" for v in rng.uniform(-np.pi, np.pi, 3))
        kind = ["revolute", "continuous", "prismatic"][i % 3]
        limit = (
            '<limit lower="-3" upper="3" effort="1" velocity="1"/>' if kind != "continuous" else ""
        )
        joints.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{i + 1}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axes[i % len(axes)]}"/>{limit}</joint>'
        )
    return f'<robot name="chain{n}">{links}{"".join(joints)}</robot>'


@pytest.mark.parametrize("backend", BACKENDS)
def test_long_chain_stays_orthogonal(backend: str) -> None:
    robot = load(long_chain_urdf(120))
    plan = batch_plan(robot)
    assert plan.max_depth == 120 and plan.check.sum() == 120 // batch_plan_module.DRIFT_CHECK_DEPTH
    assert plan.frame_check.sum() == 121 - batch_plan_module.DRIFT_CHECK_DEPTH
    rng = np.random.default_rng(14)
    Q = robot.random_configuration(16, seed=rng)
    Y = fk_batch(robot, Q, backend=backend)
    assert drift(Y) <= constants.REPROJECT_THRESHOLD
    tree = parse(robot.source.urdf.text)
    for i in (0, 15):
        assert max(pose_errors(Y[i], robot.fk(Q[i]).matrices)) <= ATOL
        oracle = tree.forward_kinematics(dict(zip(robot.joint_names, Q[i])))
        assert max(pose_errors(Y[i], np.array([oracle[k] for k in robot.link_names]))) <= ATOL


@pytest.mark.parametrize("backend", BACKENDS)
def test_reprojection_runs(backend: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """With a zero threshold and a check at every joint, every pose is re-projected:
    the result is still the same poses, and orthogonal to rounding."""
    monkeypatch.setattr(constants, "REPROJECT_THRESHOLD", 0.0)
    monkeypatch.setattr(batch_plan_module, "DRIFT_CHECK_DEPTH", 1)
    robot = load(long_chain_urdf(40, seed=1))
    plan = batch_plan(robot)
    assert plan.check.all() and plan.frame_check[1:].all()
    Q = robot.random_configuration(9, seed=np.random.default_rng(15))
    Y = fk_batch(robot, Q, backend=backend)
    assert drift(Y) <= 1e-14
    for i in range(0, 9, 4):
        assert max(pose_errors(Y[i], robot.fk(Q[i]).matrices)) <= ATOL


@needs_numba
def test_compiled_sincos_accuracy() -> None:
    from kinechain.batch.kernel_math import SINCOS_FAST_LIMIT, sincos

    x = np.concatenate(
        [np.linspace(-10, 10, 20001), np.random.default_rng(16).uniform(-1, 1, 20000) * 1e5]
    )
    x = x[np.abs(x) < SINCOS_FAST_LIMIT]
    s, c = sincos(x)
    assert np.abs(s - np.sin(x)).max() <= 3e-16
    assert np.abs(c - np.cos(x)).max() <= 3e-16


@needs_numba
def test_huge_angles_use_libm() -> None:
    robot = robot_or_skip("double_pendulum_continuous")
    Q = np.array([[1e7, -3e6], [0.5, 1.0]])
    Y = fk_batch(robot, Q, backend="numba")
    np.testing.assert_allclose(Y, fk_batch(robot, Q, backend="numpy"), atol=ATOL)


def test_dtype_frames_and_base_poses_that_were_taken_silently(panda) -> None:
    Q = panda.random_configuration(3, seed=np.random.default_rng(40))
    for dtype in (None, "foo", np.dtype(">f8"), np.int64):  # None and "foo" gave float64
        with pytest.raises(ShapeError, match="dtype must be float64 or float32"):
            panda.fk_batch(Q, dtype=dtype)
    frames = ["panda_hand", "panda_link3"]
    expected = panda.fk_batch(Q, frames=frames)
    for given in ((f for f in frames), iter(frames), np.array(frames)):  # read once
        assert np.array_equal(panda.fk_batch(Q, frames=given), expected)
    with pytest.raises(ConfigurationError, match="got a set \\(no order\\)"):
        panda.fk_batch(Q, frames=set(frames))
    solo = load("solo12", floating_base=True)
    B = np.tile(np.eye(4), (2, 1, 1))
    B[1, 0, 3] = 1e200
    with pytest.raises(
        ConfigurationError, match=r"base_poses row 1: translation .* beyond MAX_MAGNITUDE"
    ):
        solo.fk_batch(solo.random_configuration(2, seed=np.random.default_rng(1)), base_poses=B)
    with pytest.raises(ConfigurationError, match=r"row 0: translation .* beyond MAX_MAGNITUDE"):
        solo.fk_batch(solo.values()[None], base_poses=[[1e308, 0, 0, 0, 0, 0, 1]])
    J = panda.jacobian("panda_hand", panda.values())
    with pytest.raises(ShapeError, match=r"J @ qdot: rate 0 = 1e\+308 must be finite"):
        J @ np.full(panda.dof, 1e308)


def test_a_masked_array_of_configurations_is_refused(panda) -> None:
    Q = panda.random_configuration(3, seed=np.random.default_rng(41))
    M = np.ma.masked_array(Q, mask=np.eye(3, panda.dof, dtype=bool))
    for call in (lambda: panda.fk_batch(M), lambda: panda.jacobian_batch(M, "panda_hand")):
        with pytest.raises(ConfigurationError, match="Q is a masked array"):
            call()  # np.asarray used the hidden values before
