"""Hostile arguments of load, random_values and q_from_values: KinechainErrors naming the
input (raw TypeError/AttributeError/MemoryError before, a complex q silently)."""

from __future__ import annotations

import numpy as np
import pytest

import kinechain as kc
from kinechain.errors import ConfigurationError, RobotNotFoundError, URDFError
from kinechain.robot.core import MAX_RANDOM_ROWS


@pytest.mark.parametrize("what", [None, b"ur5", 5, ["ur5"]])
def test_load_takes_a_name_a_path_or_text(what):
    with pytest.raises(RobotNotFoundError, match="load takes a registry name, a URDF or xacro"):
        kc.load(what)


def test_an_srdf_that_is_not_a_path():
    with pytest.raises(URDFError, match="srdf must be a path to an SRDF file"):
        kc.load("panda", srdf=1)


def test_random_values_arguments(ur5):
    rng = np.random.default_rng(0)
    assert ur5.random_values(rng, 0).shape == (0, ur5.dof)
    assert ur5.random_values(rng, np.int64(3)).shape == (3, ur5.dof)
    with pytest.raises(ConfigurationError, match="takes a numpy.random.Generator"):
        ur5.random_values(None)
    for n in (-1, 2.5, True, "3", MAX_RANDOM_ROWS + 1, 10**12):
        with pytest.raises(ConfigurationError, match=r"n must be a whole number .*MAX_RANDOM_ROWS"):
            ur5.random_values(rng, n)


def test_q_from_values_refuses_values_that_are_not_real(ur5):
    with pytest.raises(ConfigurationError, match="q_from_values values must be real numbers"):
        ur5.q_from_values(np.zeros(ur5.dof) + 1j)  # a complex q before
    with pytest.raises(ConfigurationError, match="must be real numbers"):
        ur5.q_from_values(["a"] * ur5.dof)
    np.testing.assert_array_equal(ur5.q_from_values([0] * ur5.dof), ur5.q(np.zeros(ur5.dof)))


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
    for _ in range(2):  # Pinocchio serving, then the compiled engine
        with pytest.raises(ConfigurationError, match='joint "joint1" has value inf'):
            r.fk(joints)
        with pytest.raises(ConfigurationError, match='joint "joint1" has value inf'):
            r.fk(joints, check_limits=False)
        ok = r.fk({"joint1": np.float32(0.5), "joint2": 0.0})
        np.testing.assert_allclose(
            ok.matrices, r.fk({"joint1": 0.5, "joint2": 0.0}).matrices, atol=1e-7
        )
        r.warm_up()


def test_twists_and_jacobians_hold_finite_real_numbers():
    from kinechain import ShapeError
    from kinechain.robot.jacobian import Jacobian, Twist

    for bad, match in ((["a"] * 3, "dtype <U1"), ([1j] * 3, "complex128"),
                       ([True] * 3, "dtype bool"), ([np.nan] * 3, "must be finite")):  # fmt: skip
        with pytest.raises(ShapeError, match=match):
            Twist(bad, [0, 0, 0], "a", "b")
    with pytest.raises(ShapeError, match="matrix must be real numbers"):
        Jacobian(np.full((6, 1), "x"), "a", "b", ("j",))
