"""Fixtures shared by every test folder.

Each fixture loads one robot per test module (module scope): a test module that attaches a
sensor sees it in its later tests, no other module does.
"""

from __future__ import annotations

import pytest

from kinechain import Robot, load


@pytest.fixture(scope="module")
def arm() -> Robot:
    """The source document's worked example: base -> wrist -> camera, identity rotations."""
    return load("worked_example_arm")


@pytest.fixture(scope="module")
def ur5() -> Robot:
    """The default robot: a UR5 with a wrist camera (``wrist_camera``, optical frame z forward)."""
    return load("ur5_camera")


@pytest.fixture(scope="module")
def panda() -> Robot:
    """Franka Panda with its gripper (a mimic finger joint), from example-robot-data."""
    return load("panda")
