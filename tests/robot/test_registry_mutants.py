"""Robot-layer tests written for mutants of the mutation campaign (issue 21) that no test
killed: ``benchmarks/mutation_campaign.py`` names each mutant these tests kill."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinechain.loading import load
from kinechain.robot.registry import get_entry, kinechain_robots_dir


def _declared() -> dict:
    return json.loads((kinechain_robots_dir() / "sensors.json").read_text())["robots"]


@pytest.mark.parametrize("name", ["worked_example_arm", "ur5_camera", "panda"])
def test_registry_entries_carry_the_sensors_of_sensors_json(name):
    """Mutant R10 (the registry forgets robots/sensors.json): each entry lists the sensors
    the file declares for it, and a loaded robot has them as sensor frames."""
    want = [s["name"] for s in _declared()[name]]
    assert want, f"sensors.json declares no sensor for {name}"
    assert [s["name"] for s in get_entry(name).sensors] == want
    robot = load(name)
    for sensor in want:
        assert sensor in robot.sensors and sensor in robot.frame_names


def test_a_declared_sensor_sits_where_sensors_json_puts_it():
    """The panda's hand_camera: xyz (0.05, 0, 0.04) and rpy (0, 0, -pi/2) on panda_hand,
    so by hand R_hand_camera = Rz(-pi/2) = [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]."""
    panda = load("panda")
    T = panda.transform("panda_hand", "hand_camera", panda.random_configuration(seed=3))
    np.testing.assert_allclose(T.translation, [0.05, 0.0, 0.04], atol=1e-12)
    np.testing.assert_allclose(
        T.rotation, [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], atol=1e-12
    )
