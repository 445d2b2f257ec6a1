"""The compiled kernels' vector stores (kinechain.batch.kernel_math.store4x4, put4) and the
frames' output stage of the chunk kernel that uses them: four configurations at a time, the
last ``n % 4`` one by one, identity and non-identity frame placements, float64 and float32.

Expected values: the index formula written out in numpy for the stores; the numpy backend
(independent of the compiled kernels, itself held to Pinocchio and the oracle in
test_batch.py) for the poses; float32 output is the float64 result rounded once.
"""

from __future__ import annotations

import numpy as np
import pytest

from kinechain.batch import backend as batch_backend
from kinechain.batch.fk import fk_batch
from kinechain.loading import load

pytestmark = pytest.mark.skipif(not batch_backend.numba_available(), reason="needs numba")

ATOL = 1e-12  # [m] and [rad]: the two backends agree to float64 rounding


@pytest.fixture(scope="module")
def stores():
    from numba import njit

    from kinechain.batch.kernel_math import put4, store4x4

    @njit
    def transpose(src, so, ss, out, oo, os):  # fmt: skip
        store4x4(src, so, ss, out, oo, os)

    @njit
    def four(out, o, a, b, c, d):  # fmt: skip
        put4(out, o, a, b, c, d)

    return transpose, four


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_store4x4_transposes_four_by_four(stores, dtype) -> None:
    transpose, _ = stores
    rng = np.random.default_rng(7)
    src = rng.normal(size=64)
    out = np.full(90, -1.0, dtype)
    so, ss, oo, os = 5, 13, 3, 21  # offsets and strides that overlap nothing
    transpose(src, so, ss, out, oo, os)
    expected = np.full(90, -1.0, dtype)
    for k in range(4):
        for m in range(4):
            expected[oo + m * os + k] = dtype(src[so + k * ss + m])
    np.testing.assert_array_equal(out, expected)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_put4_writes_four_values_and_nothing_else(stores, dtype) -> None:
    _, four = stores
    out = np.zeros(9, dtype)
    four(out, 3, 1.0 / 3.0, -2.5, 0.0, 7.0)
    expected = np.zeros(9, dtype)
    expected[3:7] = np.array([1.0 / 3.0, -2.5, 0.0, 7.0]).astype(dtype)
    np.testing.assert_array_equal(out, expected)


@pytest.fixture(scope="module")
def panda():
    return load("panda")


@pytest.mark.parametrize("n", [9, 10, 11, 12, 13, 131, 2051])
def test_every_frame_at_every_remainder_of_four(panda, n: int) -> None:
    """Every frame (links with and without a placement, the sensor) for batch sizes that
    leave 0 to 3 configurations after the blocks of four (2051: the parallel kernel)."""
    Q = panda.random_configuration(n, seed=np.random.default_rng(n))
    frames = list(panda.frame_names)
    got = fk_batch(panda, Q, frames=frames, backend="numba")
    want = fk_batch(panda, Q, frames=frames, backend="numpy")
    np.testing.assert_allclose(got, want, rtol=0, atol=ATOL)
    np.testing.assert_array_equal(
        got[:, :, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (n, len(frames), 4))
    )
    got32 = fk_batch(panda, Q, frames=frames, dtype=np.float32, backend="numba")
    np.testing.assert_array_equal(got32, got.astype(np.float32))


def test_floating_base_into_out_with_a_remainder() -> None:
    robot = load("talos")
    n = 4 * 33 + 3
    rng = np.random.default_rng(3)
    Q = robot.random_configuration(n, seed=rng)
    quat = rng.normal(size=(n, 4))
    base = np.concatenate(
        [rng.uniform(-1, 1, (n, 3)), quat / np.linalg.norm(quat, axis=1)[:, None]], 1
    )
    out = np.full((n, len(robot.link_names), 4, 4), np.nan)
    fk_batch(robot, Q, out=out, base_poses=base, backend="numba")
    want = fk_batch(robot, Q, base_poses=base, backend="numpy")
    np.testing.assert_allclose(out, want, rtol=0, atol=ATOL)


@pytest.mark.parametrize("name", ["panda", "finger_edu"])
@pytest.mark.parametrize("n", [9, 131, 2051])
def test_jacobian_blocks_and_remainders(name: str, n: int) -> None:
    """The Jacobian's 4x4 blocks of stores, the configurations left after them and the
    entries of a 6 x dof block past a multiple of four (finger_edu: 6 x 3 = 18, two left)."""
    from kinechain.batch.jacobian import jacobian_batch

    robot = load(name)
    Q = robot.random_configuration(n, seed=np.random.default_rng(n + 1))
    frame = robot.link_names[-1]
    got = jacobian_batch(robot, Q, frame, backend="numba")
    want = jacobian_batch(robot, Q, frame, backend="numpy")
    np.testing.assert_allclose(got, want, rtol=0, atol=ATOL)
