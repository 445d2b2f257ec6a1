"""Hostile arguments of load, random_configuration and q: KinechainErrors naming the
input (raw TypeError/AttributeError/MemoryError before, a complex q silently)."""

from __future__ import annotations

import numpy as np
import pytest

import kinechain as kc
from kinechain.errors import ConfigurationError, RobotNotFoundError, URDFError
from kinechain.layout.sampling import MAX_RANDOM_ROWS


@pytest.mark.parametrize("what", [None, b"ur5", 5, ["ur5"]])
def test_load_takes_a_name_a_path_or_text(what):
    with pytest.raises(RobotNotFoundError, match="load takes a registry name, a URDF or xacro"):
        kc.load(what)


def test_an_srdf_that_is_not_a_path():
    with pytest.raises(URDFError, match="srdf must be a path to an SRDF file"):
        kc.load("panda", srdf=1)


def test_random_configuration_counts(ur5):
    rng = np.random.default_rng(0)
    assert ur5.random_configuration(0, seed=rng).shape == (0, ur5.dof)
    assert ur5.random_configuration(np.int64(3), seed=rng).shape == (3, ur5.dof)
    lo, hi = ur5.layout.sampling_bounds()
    Q = ur5.random_configuration(50, seed=1)
    assert ((Q >= lo) & (Q <= hi)).all()
    for n in (-1, 2.5, True, "3"):
        with pytest.raises(ConfigurationError, match="takes a count >= 0 or None"):
            ur5.random_configuration(n, seed=rng)
    for n in (MAX_RANDOM_ROWS + 1, 10**12):
        with pytest.raises(ConfigurationError, match=r"n must be a whole number .*MAX_RANDOM_ROWS"):
            ur5.random_configuration(n, seed=rng)


def test_q_refuses_values_that_are_not_real(ur5):
    with pytest.raises(ConfigurationError, match="must be real numbers|complex"):
        ur5.q(np.zeros(ur5.dof) + 1j, check_limits=False)  # a complex q before
    with pytest.raises(ConfigurationError, match="must be a real number|string"):
        ur5.q(["a"] * ur5.dof, check_limits=False)
    np.testing.assert_array_equal(ur5.q([0] * ur5.dof), ur5.q(np.zeros(ur5.dof)))
    state = ur5.at(np.full(ur5.dof, 0.1))
    np.testing.assert_array_equal(ur5.q(state), ur5.q(np.full(ur5.dof, 0.1)))


def test_a_masked_array_is_not_joint_values(ur5):
    """Its masked entries have no value (a raw TypeError from the limit check before)."""
    v = np.ma.masked_array(ur5.values(), mask=[0, 1, 0, 0, 0, 0])
    for call in (ur5.fk, ur5.values, lambda j: ur5.transform("tool0", "world", j)):
        with pytest.raises(ConfigurationError, match="joint values as a masked array; pass"):
            call(v)


def test_random_configuration_seeds(ur5):
    assert ur5.random_configuration(2, seed=7).shape == (2, ur5.dof)
    assert np.array_equal(ur5.random_configuration(2, seed=7), ur5.random_configuration(2, seed=7))
    for seed in (-1, 1.5, "x", True):  # raw ValueError/TypeError before; True was seed 1
        with pytest.raises(ConfigurationError, match="seed must be a whole number >= 0"):
            ur5.random_configuration(2, seed=seed)
    with pytest.raises(ConfigurationError, match=r"n must be a whole number .*MAX_RANDOM_ROWS"):
        ur5.random_configuration(10**12)


def test_a_float32_inf_in_a_dict_is_not_a_pose_of_nan():
    """Comparing np.float32(inf) with the 1e100 bound cast the bound to float32 inf."""
    r = kc.load("double_pendulum_continuous")
    joints = {"joint1": np.float32("inf"), "joint2": 0.0}
    for _ in range(2):  # the first call, then the kernels' memo of this layout
        with pytest.raises(ConfigurationError, match='joint "joint1" has value inf'):
            r.fk(joints)
        with pytest.raises(ConfigurationError, match='joint "joint1" has value inf'):
            r.fk(joints, check_limits=False)
        ok = r.fk({"joint1": np.float32(0.5), "joint2": 0.0})
        np.testing.assert_allclose(
            ok.matrices, r.fk({"joint1": 0.5, "joint2": 0.0}).matrices, atol=1e-7
        )


def test_twists_and_jacobians_hold_finite_real_numbers():
    from kinechain import ShapeError
    from kinechain.robot.jacobian import Jacobian, Twist

    for bad, match in ((["a"] * 3, "dtype <U1"), ([1j] * 3, "complex128"),
                       ([True] * 3, "dtype bool"), ([np.nan] * 3, "must be finite")):  # fmt: skip
        with pytest.raises(ShapeError, match=match):
            Twist(bad, [0, 0, 0], "a", "b")
    with pytest.raises(ShapeError, match="matrix must be real numbers"):
        Jacobian(np.full((6, 1), "x"), "a", "b", ("j",))
