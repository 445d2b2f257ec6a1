"""The public layout (robot.layout): joint slots, frame slots, the velocity map, new
layouts on attach, per-thread Pinocchio data; and the one joint-type table."""

from __future__ import annotations

import dataclasses
import pickle
import threading

import numpy as np
import pinocchio as pin
import pytest

from kinechain.camera.sensor import Sensor
from kinechain.errors import FrameNotFoundError, SensorError, URDFError
from kinechain.layout.joint_types import (
    AXIS_OF_KIND,
    FREE,
    JOINT_TYPES,
    PLANAR,
    PU,
    PX,
    PY,
    PZ,
    RU,
    RX,
    RY,
    RZ,
    SHORTNAME_KIND,
    SUPPORTED_JOINT_TYPES,
)
from kinechain.layout.robot_layout import FrameSlot, JointSlot, RobotLayout
from kinechain.loading import load
from kinechain.robot.registry import registry
from kinechain.transform import Transform

#: Finite-difference step for the velocity map check [rad or m] and its tolerance.
FD_STEP = 1e-7
FD_TOL = 1e-6


def Record(name: str, parent: str, T: Transform, note: float | None = None) -> Sensor:
    """A sensor record (``note``: its max_range [m], a field the robot keeps as given)."""
    T = Transform.from_matrix(T.matrix, to_frame=parent, from_frame=name)
    return Sensor(name, parent, T, max_range=note)


def test_panda_joint_slots_match_pinocchio_and_the_urdf_mimic():
    robot = load("panda")
    layout = robot.layout
    assert isinstance(layout, RobotLayout) and layout is robot.layout
    assert layout.joint_names == robot.joint_names and layout.dof == 8
    assert layout.mimic_joint_names == ("panda_finger_joint2",)
    model = robot.layout.model
    for name, slot in layout.joints.items():
        assert isinstance(slot, JointSlot)
        jid = model.getJointId(name)
        assert (slot.pin_id, slot.idx_q, slot.idx_v) == (
            jid,
            model.joints[jid].idx_q,
            model.joints[jid].idx_v,
        )
    finger = layout.joints["panda_finger_joint2"]
    # panda.urdf: <mimic joint="panda_finger_joint1"/> (multiplier 1, offset 0 by default)
    assert finger.mimic and finger.column == robot.joint_names.index("panda_finger_joint1")
    assert (finger.multiplier, finger.offset) == (1.0, 0.0)
    assert (finger.lower, finger.upper) == (0.0, 0.04)
    j4 = layout.joints["panda_joint4"]
    assert (j4.lower, j4.upper) == (-3.0718, -0.0698) and not j4.mimic
    np.testing.assert_array_equal(layout.neutral, list(dict(robot.at().joints).values()))
    assert layout.neutral[3] == pytest.approx((-3.0718 - 0.0698) / 2, abs=1e-15)


def test_frame_slots_are_pinocchio_frames_and_read_only(panda):
    layout = panda.layout
    assert layout.frame_names == panda.frame_names and len(layout.frames) == len(layout.frame_names)
    model = panda.layout.model
    for k, slot in enumerate(layout.frames):
        assert isinstance(slot, FrameSlot) and layout.index(slot.name) == k
        frame = model.frames[slot.pin_frame_id]
        assert frame.name == slot.name and slot.parent_joint == frame.parentJoint
        np.testing.assert_array_equal(slot.placement, frame.placement.homogeneous)
        np.testing.assert_array_equal(layout.frame_placement[k], slot.placement)
        assert layout.frame_parent[k] == slot.parent_joint
        assert layout.pin_frame_ids[k] == slot.pin_frame_id
    assert [s.kind for s in layout.frames][-1] == "sensor"  # hand_camera
    for a in (layout.frame_parent, layout.frame_placement, layout.lower, layout.velocity_map):
        with pytest.raises(ValueError, match="read-only"):
            a.flat[0] = 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        layout.robot = "other"  # type: ignore[misc]
    with pytest.raises(TypeError):
        layout.joints["panda_joint1"] = layout.joints["panda_joint2"]  # type: ignore[index]


def test_unknown_frame_suggests_the_nearest_names(panda):
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"') as info:
        panda.layout.index("panda_hnd")
    assert info.value.name == "panda_hnd" and "panda_hand" in info.value.choices
    with pytest.raises(FrameNotFoundError, match="panda_hnd"):
        panda.layout.slot("panda_hnd")
    assert not panda.layout.has_frame(["unhashable"])


@pytest.mark.parametrize("name", ["panda", "talos", "double_pendulum_continuous", "solo12"])
def test_velocity_map_is_pinocchios_difference_per_unit_joint_rate(name):
    # independent of how the map is built: pin.difference of q at v and v + h e_k
    robot = load(name)
    M = robot.layout.velocity_map
    assert M.shape == (robot.layout.model.nv, robot.dof)
    v0 = robot.random_configuration(1, seed=np.random.default_rng(0))[0]
    for k in range(robot.dof):
        dv = np.zeros(robot.dof)
        dv[k] = FD_STEP
        q0 = robot.q(v0, check_limits=False)
        q1 = robot.q(v0 + dv, check_limits=False)
        col = pin.difference(robot.layout.model, q0, q1) / FD_STEP
        np.testing.assert_allclose(col, M[:, k], atol=FD_TOL)


def test_attaching_builds_a_new_layout_and_leaves_the_old_one_unchanged(arm):
    old = arm.layout
    T = Transform.from_xyz_rpy([0.1, 0, 0.2], [0, 0.3, 0], to_frame="wrist", from_frame="cam2")
    arm.attach_sensor(Record("cam2", "wrist", T, note=3.5))
    new = arm.layout
    assert (
        new is not old and "cam2" not in old.frame_names and old.model.nframes < new.model.nframes
    )
    assert new.frame_names == old.frame_names + ("cam2",)
    assert all(new.index(f) == old.index(f) for f in old.frame_names)  # append only
    assert new.sensors["cam2"].max_range == 3.5 and arm.sensors["cam2"] is new.sensors["cam2"]
    slot = new.slot("cam2")
    assert slot.kind == "sensor"
    # its placement: T_joint_wrist @ T_wrist_cam2, and Pinocchio agrees at a configuration
    np.testing.assert_allclose(slot.placement, old.slot("wrist").placement @ T.matrix, atol=1e-15)
    q = arm.q(arm.random_configuration(seed=1))
    data = new.model.createData()
    pin.framesForwardKinematics(new.model, data, q)
    want = arm.fk(arm.random_configuration(seed=1))["wrist"].matrix @ T.matrix
    np.testing.assert_allclose(data.oMf[slot.pin_frame_id].homogeneous, want, atol=1e-12)
    with pytest.raises(SensorError, match='"cam2" collides with an existing sensor'):
        arm.attach_sensor(Record("cam2", "wrist", T))
    with pytest.raises(SensorError, match='"wrist" collides with an existing frame'):
        arm.attach_sensor(Record("wrist", "camera", T))
    with pytest.raises(FrameNotFoundError, match='did you mean "wrist"'):
        arm.attach_sensor(Record("cam3", "wrst", T))
    assert arm.layout is new  # the refusals changed nothing


def test_sensor_records_survive_pickling_by_value(arm):
    T = Transform.from_xyz_rpy([0.1, 0, 0.2], [0, 0.3, 0], to_frame="wrist", from_frame="cam2")
    arm.attach_sensor(Record("cam2", "wrist", T, note=4.5))
    copy = pickle.loads(pickle.dumps(arm))
    assert copy.sensors["cam2"] == arm.sensors["cam2"] and copy.sensors["cam2"].max_range == 4.5
    np.testing.assert_array_equal(copy.fk()["cam2"].matrix, arm.fk()["cam2"].matrix)
    layout = pickle.loads(pickle.dumps(arm.layout))
    assert layout.frame_names == arm.layout.frame_names
    np.testing.assert_array_equal(layout.frame_placement, arm.layout.frame_placement)


def test_each_thread_has_its_own_pinocchio_data(panda):
    mine = panda.layout.pinocchio_data()
    assert panda.layout.pinocchio_data() is mine
    seen = []
    t = threading.Thread(target=lambda: seen.append(panda.layout.pinocchio_data()))
    t.start()
    t.join()
    assert seen[0] is not mine and isinstance(seen[0], pin.Data)


# ------------------------------------------------------------------- joint-type table
def test_the_joint_type_table():
    assert SUPPORTED_JOINT_TYPES == ("fixed", "revolute", "continuous", "prismatic", "planar")
    assert [(t.nq, t.nv, t.wraps) for t in JOINT_TYPES.values()] == [
        (0, 0, False),
        (1, 1, False),
        (2, 1, True),
        (1, 1, False),
        (4, 3, True),  # Pinocchio's JointModelPlanar: q (x, y, cos, sin), v (vx, vy, wz)
    ]
    assert SHORTNAME_KIND["JointModelPlanar"] == PLANAR
    assert SHORTNAME_KIND["JointModelRUBY"] == RY and SHORTNAME_KIND["JointModelPZ"] == PZ
    assert SHORTNAME_KIND["JointModelRevoluteUnaligned"] == RU
    assert SHORTNAME_KIND["JointModelPrismaticUnaligned"] == PU
    assert SHORTNAME_KIND["JointModelFreeFlyer"] == FREE
    assert [AXIS_OF_KIND[k] for k in (RX, RY, RZ, PX, PY, PZ)] == [0, 1, 2, 0, 1, 2]


def test_every_registry_joint_is_in_the_table_with_pinocchios_sizes():
    seen = set()
    for name in registry():
        try:
            robot = load(name)
        except URDFError:  # the two documented failures (test_model)
            continue
        for slot in robot.layout.joints.values():
            jm = robot.layout.model.joints[slot.pin_id]
            short = jm.shortname()
            assert short in JOINT_TYPES[slot.type].pinocchio_models, (name, slot.name, short)
            assert (jm.nq, jm.nv) == (JOINT_TYPES[slot.type].nq, JOINT_TYPES[slot.type].nv)
            seen.add(short)
        if robot.layout.floating_base:
            assert robot.layout.model.joints[1].shortname() in SHORTNAME_KIND
    assert {"JointModelRZ", "JointModelRUBZ", "JointModelPY"} <= seen
