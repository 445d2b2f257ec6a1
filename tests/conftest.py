"""Fixtures shared by every test folder.

Each fixture loads a fresh robot for every test (function scope): tests attach sensors to
them, so no test sees another's. Loading from the registry takes a few milliseconds.
"""

from __future__ import annotations

import os

import pytest

# The suite tests the compiled kernels themselves: on a machine with an empty numba cache
# they compile in the test process (announced), as KINECHAIN_COMPILE=inline does; the
# background policy is tested in fresh processes (tests/batch/test_cold_start.py).
os.environ.setdefault("KINECHAIN_COMPILE", "inline")
# MuJoCo picks its OpenGL platform when it is first imported, by whichever test file: headless
# EGL (tests/examples/test_pick_in_mujoco.py renders; .ci/run installs Mesa's EGL).
os.environ.setdefault("MUJOCO_GL", "egl")

from kinechain import Robot, load


@pytest.fixture
def arm() -> Robot:
    """The source document's worked example: base -> wrist -> camera, identity rotations."""
    return load("worked_example_arm")


@pytest.fixture
def ur5() -> Robot:
    """The default robot: a UR5 with a wrist camera (``wrist_camera``, optical frame z forward)."""
    return load("ur5_camera")


@pytest.fixture
def panda() -> Robot:
    """Franka Panda with its gripper (a mimic finger joint), from example-robot-data."""
    return load("panda")
