"""Bad input to kinechain.verify: every refusal is a KinechainError naming the argument and
the fix, at once (no hang, no unbounded work), and no bad input gives a silently wrong number.

Calls that used to hang run under :func:`no_hang`, so that before the fix they fail instead.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import signal
from collections.abc import Iterator

import numpy as np
import pytest

import kinechain as kc
from kinechain.errors import (
    ConfigurationError,
    FrameNotFoundError,
    OutputPathError,
    ShapeError,
    URDFError,
)
from kinechain.loading import load
from kinechain.verify import inputs
from kinechain.verify.check import check, configurations, robot_chain, rotation_angle
from kinechain.verify.drift import initial_transform, plot, reproject, run_drift, run_lab
from kinechain.verify.oracle import motion_matrix, parse, rotation_rpy

BAD_SEEDS = [-1, 1.5, None, "x", True, 2**64, 10**400, np.bool_(False)]
SEED_MESSAGE = "seed must be a whole number from 0 to 2**64 - 1"


@contextlib.contextmanager
def no_hang(seconds: int = 10) -> Iterator[None]:
    """Fail (TimeoutError) instead of hanging when the body runs longer than ``seconds``."""

    def expire(*_: object) -> None:
        raise TimeoutError(f"still running after {seconds} s: unbounded work")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module")
def panda():
    return load("panda")


@pytest.fixture(scope="module")
def lab():
    return run_lab(iterations=(3, 5), cadences=(1, None))


def test_the_bounds_are_those_of_the_command_line():
    from kinechain.cli import bounds

    assert inputs.MAX_SAMPLES == bounds.MAX_SAMPLES
    assert inputs.MAX_SEED == bounds.MAX_SEED
    assert inputs.MAX_DRIFT_ITERATIONS == bounds.MAX_DRIFT_ITERATIONS


# --------------------------------------------------------------------------- check


def test_check_refuses_unbounded_and_bad_sample_counts(panda):
    with no_hang(), pytest.raises(ConfigurationError, match="MAX_SAMPLES") as info:
        kc.check(panda, samples=10**9)
    assert "samples = 1000000000 is out of range: give a whole number from 0 to 100000" in str(
        info.value
    )
    for bad in (-1, 1.5, None, "3", True, 10**400):
        with pytest.raises(ConfigurationError, match="samples"):
            check(panda, samples=bad)
    with pytest.raises(ConfigurationError, match=r"samples = -1 is out of range"):
        configurations(panda, -1, np.random.default_rng(0))


@pytest.mark.parametrize("seed", BAD_SEEDS, ids=repr)
def test_check_refuses_bad_seeds(panda, seed):
    with pytest.raises(ConfigurationError, match=r"seed (must be|= .* is out of range)") as info:
        check(panda, samples=0, seed=seed)
    assert "a whole number from 0 to 2**64 - 1 (MAX_SEED)" in str(info.value)


def test_check_takes_the_largest_seed_and_a_generator(panda):
    assert check(panda, samples=1, seed=2**64 - 1).passed
    assert check(panda, samples=1, seed=np.random.default_rng(3)).passed


@pytest.mark.parametrize("robot", [None, "panda", 3])
def test_check_of_something_that_is_no_robot(robot):
    with pytest.raises(ConfigurationError, match="robot must be a loaded robot") as info:
        kc.check(robot)
    assert 'robot must be a loaded robot, such as kinechain.load("panda")' in str(info.value)


def test_check_refuses_merely_truthy_flags_and_uncallable_functions(panda):
    with pytest.raises(ConfigurationError, match="jacobians must be True or False, got 'no'"):
        check(panda, samples=0, jacobians="no")
    with pytest.raises(ConfigurationError, match="chain must be a function"):
        check(panda, samples=0, chain=3)
    with pytest.raises(ConfigurationError, match="jacobian must be a function"):
        check(panda, samples=0, jacobian="robot.jacobian")


def test_a_chain_returning_nan_fails_the_check(panda):
    honest = robot_chain(panda)

    def nan_translation(joints, base):
        poses = {k: v.copy() for k, v in honest(joints, base).items()}
        poses["panda_hand"][:3, 3] = np.nan
        return poses

    report = check(panda, samples=0, chain=nan_translation)
    assert not report.passed  # max() dropped the NaN: the check passed
    assert report.max_translation_error == math.inf and report.worst_link == "panda_hand"


def test_a_chain_returning_no_pose_or_a_wrong_shape_is_refused(panda):
    honest = robot_chain(panda)

    def missing(joints, base):
        return {k: v for k, v in honest(joints, base).items() if k != "panda_hand"}

    with pytest.raises(ConfigurationError, match='returned no pose for link "panda_hand"'):
        check(panda, samples=0, chain=missing)
    with pytest.raises(ConfigurationError, match=r"shape \(3, 3\)"):
        check(panda, samples=0, chain=lambda j, b: {k: np.eye(3) for k in panda.link_names})


def test_rotation_angle_of_nan_is_nan_and_shapes_are_checked():
    R = np.eye(3)
    assert math.isnan(rotation_angle(R, np.full((3, 3), np.nan)))  # was pi
    with pytest.raises(ShapeError, match=r"R_b must have shape \(3, 3\)"):
        rotation_angle(R, np.eye(4))
    with pytest.raises(ShapeError, match="R_a"):
        rotation_angle("eye", R)


# --------------------------------------------------------------------------- drift


def test_run_drift_refuses_unbounded_iterations():
    T0 = initial_transform()
    with no_hang(), pytest.raises(ConfigurationError, match="MAX_DRIFT_ITERATIONS") as info:
        run_drift(T0, iterations=10**9, dtype="float64", reproject_every=None)
    assert "iterations = 1000000000 is out of range" in str(info.value)
    for bad in (0, 2.0, "10", None, True):
        with pytest.raises(ConfigurationError, match="iterations"):
            run_drift(T0, iterations=bad, dtype="float64", reproject_every=None)


def test_run_lab_refuses_unbounded_work():
    with no_hang(), pytest.raises(ConfigurationError, match="MAX_DRIFT_ITERATIONS") as info:
        run_lab(iterations=(10**9,))
    assert (
        "iterations = 1000000000 is out of range: give a whole number from 1 to 1000000 "
        "(MAX_DRIFT_ITERATIONS)" in str(info.value)
    )
    with no_hang(), pytest.raises(ConfigurationError, match="MAX_DRIFT_CHOICES = 1000") as info:
        run_lab(iterations=(10,), cadences=itertools.count(1))  # endless: never drained
    assert "cadences has more than MAX_DRIFT_CHOICES = 1000 items" in str(info.value)
    with no_hang(), pytest.raises(ConfigurationError, match="MAX_DRIFT_CHOICES"):
        run_lab(iterations=range(1, 10**9))
    with no_hang(), pytest.raises(ConfigurationError, match="MAX_DRIFT_LAB_ITERATIONS") as info:
        run_lab(iterations=(10**6,), cadences=(1, 2, 3, None))
    assert "run_lab would run 8000000 iterations (2 dtypes x 4 cadences x 1000000)" in str(
        info.value
    )


@pytest.mark.parametrize("seed", BAD_SEEDS, ids=repr)
def test_run_lab_and_initial_transform_refuse_bad_seeds(seed):
    with pytest.raises(ConfigurationError, match=r"seed (must be|= .* is out of range)") as info:
        run_lab(iterations=(2,), seed=seed)
    assert "a whole number from 0 to 2**64 - 1 (MAX_SEED)" in str(info.value)
    with pytest.raises(ConfigurationError, match="seed"):
        initial_transform(seed=seed)


@pytest.mark.parametrize(
    ("angle", "message"),
    [
        ("30", r"angle_deg must be a number \(an int or a float\), got '30'"),
        (True, "angle_deg must be a number"),
        (None, "angle_deg must be a number"),
        (1j, "angle_deg must be a number"),
        (10**400, r"angle_deg = 1000.* is out of range: give \|angle_deg\| <= 360 deg"),
        (1e300, r"angle_deg = 1e\+300 is out of range"),
        (float("inf"), "angle_deg must be a finite number"),
    ],
    ids=repr,
)
def test_run_lab_angles_are_real_numbers_within_a_turn(angle, message):
    with pytest.raises(ConfigurationError, match=message):
        run_lab(iterations=(2,), angle_deg=angle)


def test_run_lab_takes_a_whole_turn_and_numpy_numbers():
    assert run_lab(iterations=(2,), angle_deg=-360).angle_deg == -360.0
    assert run_lab(iterations=(np.int64(2),), angle_deg=np.float32(30.0)).angle_deg == 30.0


def test_initial_transform_translation_scale_is_bounded_and_never_parsed():
    with pytest.raises(ConfigurationError, match=r"\|translation_scale_m\| <= 1e\+30 m"):
        initial_transform(translation_scale_m=1e308)  # was a raw OverflowError
    with pytest.raises(ConfigurationError, match="translation_scale_m must be a number"):
        initial_transform(translation_scale_m="2")


def test_run_drift_start_transform_is_real_and_within_float32():
    kw = {"iterations": 3, "dtype": "float32", "reproject_every": None}
    with pytest.raises(ShapeError, match="T0 must be real numbers"):
        run_drift([[1, 0, 0, 0], [0, 1], [0, 0, 1, 0], [0, 0, 0, 1]], **kw)  # ragged
    with pytest.raises(ShapeError, match="T0 must be real numbers, not True/False"):
        run_drift([[True, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], **kw)
    far = np.eye(4)
    far[0, 3] = 1e39  # beyond float32: the run was NaN throughout
    with pytest.raises(ShapeError, match="beyond MAX_DRIFT_TRANSLATION_M = 1e\\+30 m"):
        run_drift(far, **kw)


def test_reproject_refuses_booleans_and_ragged_lists():
    with pytest.raises(ShapeError, match="R must be real numbers, not True/False"):
        reproject([[True, 0, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ShapeError, match="R must be real numbers"):
        reproject([[1, 0, 0], [0, 1], [0, 0, 1]])
    with pytest.raises(ShapeError, match="R must be real numbers"):
        reproject(np.eye(3, dtype=bool))


def test_prefix_runs_share_the_longest_runs_errors(lab):
    full, short = lab.runs[1], lab.runs[0]
    assert (short.iterations, full.iterations) == (3, 5)
    assert np.shares_memory(short.orthogonality_error, full.orthogonality_error)
    with pytest.raises(ValueError):
        short.orthogonality_error.setflags(write=True)
    assert short.final_orthogonality_error == full.orthogonality_error[2]


# --------------------------------------------------------------------------- plot


def test_plot_refuses_directories_missing_parents_and_non_paths(lab, tmp_path):
    pytest.importorskip("matplotlib")
    with pytest.raises(OutputPathError, match="is a directory; give a file path such as"):
        plot(lab, tmp_path)  # was IsADirectoryError
    with pytest.raises(OutputPathError, match="does not exist; create it"):
        plot(lab, tmp_path / "missing" / "drift.png")  # was FileNotFoundError
    for bad in (None, 3, b"drift.png"):
        with pytest.raises(OutputPathError, match="path must be a file path"):
            plot(lab, bad)


def test_plot_refuses_a_fifo_at_once(lab, tmp_path):
    pytest.importorskip("matplotlib")
    fifo = tmp_path / "drift.png"
    os.mkfifo(fifo)
    with no_hang(), pytest.raises(OutputPathError, match="is not a regular file"):
        plot(lab, fifo)  # opening a FIFO blocked until a reader came


# --------------------------------------------------------------------------- the oracle

ARM = (
    '<robot name="arm"><link name="a"/><link name="b"/><link name="c"/>'
    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
    '<axis xyz="{axis}"/><origin xyz="{xyz}"/></joint>'
    '<joint name="k" type="{follower}"><parent link="b"/><child link="c"/>'
    '<mimic joint="j" multiplier="{multiplier}"/></joint></robot>'
)


def arm(axis="0 0 1", xyz="0 0 0", follower="revolute", multiplier="1"):
    return ARM.format(axis=axis, xyz=xyz, follower=follower, multiplier=multiplier)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (None, "value None is not a number"),  # was "is NaN or inf"
        ("0.5", "value '0.5' is not a number"),
        (np.bool_(True), "is not a number"),
        ([True], "is not a number"),
        (np.complex128(1.0), r"is not a number \(dtype complex128\)"),
        (10**400, "is beyond MAX_MAGNITUDE = 1e\\+100"),
        (1e300, "is beyond MAX_MAGNITUDE = 1e\\+100; forward kinematics would overflow"),
    ],
    ids=repr,
)
def test_oracle_joint_values_are_real_numbers_within_the_magnitude_bound(value, message):
    tree = parse(arm())
    with pytest.raises(ConfigurationError, match=message):
        tree.forward_kinematics({"j": value})
    with pytest.raises(ConfigurationError, match=message):
        tree.jacobian("c", {"j": value})


def test_oracle_root_pose_is_real_and_bounded():
    tree = parse(arm())
    far = np.eye(4)
    far[0, 3] = 1e308
    for pose, message in (
        (np.eye(4, dtype=bool), "not a 4x4 homogeneous matrix of real numbers"),
        (np.eye(4) + 0j, r"real numbers \(dtype complex128\)"),
        (far, "beyond MAX_MAGNITUDE"),
    ):
        with pytest.raises(ConfigurationError, match=message):
            tree.forward_kinematics(root_pose=pose)


def test_oracle_urdf_numbers_that_would_overflow():
    with pytest.raises(URDFError, match="origin xyz .* is beyond MAX_MAGNITUDE = 1e\\+100 m"):
        parse(arm(xyz="1e308 0 0"))
    with pytest.raises(URDFError, match="is too long to normalise"):
        parse(arm(axis="1.7e308 1.7e308 1.7e308"))
    # squares that overflow are still a direction (the axis was silently (0, 0, 0))
    tip = parse(arm(axis="1e308 0 0")).forward_kinematics({"j": math.pi / 2})["b"]
    np.testing.assert_allclose(tip[:3, 1], [0.0, 0.0, 1.0], atol=1e-15)  # about x: y -> z


@pytest.mark.parametrize("follower", ["revolute", "prismatic"])
def test_oracle_mimic_values_that_overflow_are_refused(follower):
    tree = parse(arm(follower=follower, multiplier="1e308"))
    with pytest.raises(ConfigurationError, match='"k" mimics "j" .*derived value inf is beyond'):
        tree.forward_kinematics({"j": 10.0})


def test_oracle_jacobian_arguments():
    tree = parse(arm())
    with pytest.raises(FrameNotFoundError, match='jacobian frame: Link "None"'):
        tree.jacobian(None)  # was a raw KeyError
    with pytest.raises(ConfigurationError, match="include_base must be True or False"):
        tree.jacobian("c", include_base="no")
    with pytest.raises(ConfigurationError, match="body must be True or False"):
        tree.jacobians(body="yes")
    with pytest.raises(ConfigurationError, match="jacobians frames must be a list of link names"):
        tree.jacobians(frames="c")  # was read letter by letter
    with pytest.raises(ConfigurationError, match="got int"):
        tree.jacobians(frames=3)  # was a raw TypeError
    assert set(tree.jacobians(frames=iter(["b", "c"]))) == {"b", "c"}


def test_oracle_geometry_helpers_do_not_parse_strings():
    with pytest.raises(ShapeError, match="rpy must be three real numbers"):
        rotation_rpy("123")  # was roll 1, pitch 2, yaw 3
    with pytest.raises(ShapeError, match="rpy"):
        rotation_rpy(("0", "0", "1"))
    with pytest.raises(ConfigurationError, match='unknown joint type "spherical"'):
        motion_matrix("spherical", (1.0, 0.0, 0.0))


def test_text_the_loader_takes_the_oracle_takes_too():
    """A BOM, a default XML namespace or a declared encoding the str no longer has: the
    loader read each of them and the oracle refused, so check() failed on them."""
    import kinechain as kc
    from kinechain.verify.check import check

    base = (
        '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
        '<parent link="a"/><child link="b"/><origin xyz="0 0 1"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    for text in (
        "\ufeff" + base,
        base.replace('<robot name="r">', '<robot xmlns="http://example.org/urdf" name="r">'),
        '<?xml version="1.0" encoding="UTF-16"?>' + base,
    ):
        assert check(kc.load(text), samples=3).passed
