"""The registry's table: every robot kinechain names, as keyword rows (data, no code).

``EXAMPLE_ROBOT_DATA``: example-robot-data robots that its own Python loaders name (``panda``,
``ur5``, ``talos``, ...), paths relative to its ``robots/`` folder; every other URDF it ships
is named by :func:`kinechain.robot.registry.registry` from its file stem. ``KINECHAIN``:
kinechain's own robots, paths relative to ``robots/``.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["RobotDescription", "EXAMPLE_ROBOT_DATA", "KINECHAIN_ROBOTS", "DEFAULT_ROBOT"]


@dataclass(frozen=True, kw_only=True)
class RobotDescription:
    """One row of the table.

    Attributes:
        name: short unique registry name.
        path: the URDF, relative to its data folder.
        floating_base: whether the robot normally has a free-flyer root joint.
        description: one line.
    """

    name: str
    path: str
    floating_base: bool
    description: str


# fmt: off
EXAMPLE_ROBOT_DATA: tuple[RobotDescription, ...] = (
    RobotDescription(name="a1", floating_base=True, path="a1_description/urdf/a1.urdf",
                     description="Unitree A1 quadruped"),
    RobotDescription(name="alex_nub_hands", floating_base=False,
                     path="alex_description/urdf/alex_nub_hands.urdf",
                     description="Alex humanoid upper body, nub hands"),
    RobotDescription(name="alex_psyonic_hands", floating_base=False,
                     path="alex_description/urdf/alex_psyonic_hands.urdf",
                     description="Alex humanoid upper body, Psyonic hands"),
    RobotDescription(name="alex_sake_hands", floating_base=False,
                     path="alex_description/urdf/alex_sake_hands.urdf",
                     description="Alex humanoid upper body, Sake hands"),
    RobotDescription(name="allegro_left_hand", floating_base=False,
                     path="allegro_hand_description/urdf/allegro_left_hand.urdf",
                     description="Allegro left hand, 16 DOF"),
    RobotDescription(name="allegro_right_hand", floating_base=False,
                     path="allegro_hand_description/urdf/allegro_right_hand.urdf",
                     description="Allegro right hand, 16 DOF"),
    RobotDescription(name="anymal", floating_base=True,
                     path="anymal_b_simple_description/robots/anymal.urdf",
                     description="ANYbotics ANYmal B quadruped"),
    RobotDescription(name="anymal_c", floating_base=True,
                     path="anymal_c_simple_description/urdf/anymal.urdf",
                     description="ANYbotics ANYmal C quadruped"),
    RobotDescription(name="anymal_kinova", floating_base=True,
                     path="anymal_b_simple_description/robots/anymal-kinova.urdf",
                     description="ANYmal B with a Kinova arm"),
    RobotDescription(name="asr_twodof", floating_base=False,
                     path="asr_twodof_description/urdf/TwoDofs.urdf",
                     description="ASR two-DOF arm"),
    RobotDescription(name="b1", floating_base=True, path="b1_description/urdf/b1.urdf",
                     description="Unitree B1 quadruped"),
    RobotDescription(name="b1_z1", floating_base=True, path="b1_description/urdf/b1-z1.urdf",
                     description="Unitree B1 quadruped with a Z1 arm"),
    RobotDescription(name="baxter", floating_base=False, path="baxter_description/urdf/baxter.urdf",
                     description="Rethink Baxter dual-arm robot"),
    RobotDescription(name="bolt", floating_base=True, path="bolt_description/robots/bolt.urdf",
                     description="ODRI Bolt biped"),
    RobotDescription(name="borinot", floating_base=True,
                     path="borinot_description/urdf/borinot_flying_arm_2.urdf",
                     description="Borinot aerial manipulator"),
    RobotDescription(name="double_pendulum", floating_base=False,
                     path="double_pendulum_description/urdf/double_pendulum.urdf",
                     description="Double pendulum, revolute joints"),
    RobotDescription(name="double_pendulum_continuous", floating_base=False,
                     path="double_pendulum_description/urdf/double_pendulum_continuous.urdf",
                     description="Double pendulum, continuous joints"),
    RobotDescription(name="double_pendulum_simple", floating_base=False,
                     path="double_pendulum_description/urdf/double_pendulum_simple.urdf",
                     description="Double pendulum, simple geometry"),
    RobotDescription(name="finger_edu", floating_base=False,
                     path="finger_edu_description/robots/finger_edu.urdf",
                     description="ODRI finger, 3 DOF"),
    RobotDescription(name="g1", floating_base=True,
                     path="g1_description/urdf/g1_29dof_rev_1_0.urdf",
                     description="Unitree G1 humanoid, 29 DOF"),
    RobotDescription(name="go1", floating_base=True, path="go1_description/urdf/go1.urdf",
                     description="Unitree Go1 quadruped"),
    RobotDescription(name="go2", floating_base=True, path="go2_description/urdf/go2.urdf",
                     description="Unitree Go2 quadruped"),
    RobotDescription(name="hector", floating_base=True,
                     path="hector_description/robots/quadrotor_base.urdf",
                     description="Hector quadrotor"),
    RobotDescription(name="hextilt", floating_base=True,
                     path="hextilt_description/urdf/hextilt_flying_arm_5.urdf",
                     description="Hextilt aerial manipulator"),
    RobotDescription(name="human", floating_base=True, path="human_description/robots/human.urdf",
                     description="Human body model"),
    RobotDescription(name="hyq", floating_base=True,
                     path="hyq_description/robots/hyq_no_sensors.urdf",
                     description="IIT HyQ quadruped"),
    RobotDescription(name="icub", floating_base=True, path="icub_description/robots/icub.urdf",
                     description="IIT iCub humanoid"),
    RobotDescription(name="icub_reduced", floating_base=True,
                     path="icub_description/robots/icub_reduced.urdf",
                     description="IIT iCub humanoid, reduced"),
    RobotDescription(name="iris", floating_base=True,
                     path="iris_description/robots/iris_simple.urdf",
                     description="3DR Iris quadrotor"),
    RobotDescription(name="kinova", floating_base=False,
                     path="kinova_description/robots/kinova.urdf",
                     description="Kinova Jaco arm"),
    RobotDescription(name="laikago", floating_base=True,
                     path="laikago_description/urdf/laikago.urdf",
                     description="Unitree Laikago quadruped"),
    RobotDescription(name="panda", floating_base=False, path="panda_description/urdf/panda.urdf",
                     description="Franka Emika Panda arm with gripper"),
    RobotDescription(name="panda_collision", floating_base=False,
                     path="panda_description/urdf/panda_collision.urdf",
                     description="Franka Panda, collision-geometry URDF"),
    RobotDescription(name="pr2", floating_base=True, path="pr2_description/urdf/pr2.urdf",
                     description="Willow Garage PR2"),
    RobotDescription(name="quadruped", floating_base=True,
                     path="quadruped_description/urdf/quadruped.urdf",
                     description="Generic quadruped"),
    RobotDescription(name="romeo", floating_base=True, path="romeo_description/urdf/romeo.urdf",
                     description="Aldebaran Romeo humanoid"),
    RobotDescription(name="simple_humanoid", floating_base=True,
                     path="simple_humanoid_description/urdf/simple_humanoid.urdf",
                     description="Simple humanoid"),
    RobotDescription(name="simple_humanoid_classical", floating_base=True,
                     path="simple_humanoid_description/urdf/simple_humanoid_classical.urdf",
                     description="Simple humanoid, classical"),
    RobotDescription(name="solo8", floating_base=True, path="solo_description/robots/solo.urdf",
                     description="ODRI Solo 8 quadruped"),
    RobotDescription(name="solo12", floating_base=True, path="solo_description/robots/solo12.urdf",
                     description="ODRI Solo 12 quadruped"),
    RobotDescription(name="talos", floating_base=True, path="talos_data/robots/talos_reduced.urdf",
                     description="PAL Talos humanoid, reduced"),
    RobotDescription(name="talos_arm", floating_base=False,
                     path="talos_data/robots/talos_left_arm.urdf",
                     description="PAL Talos left arm"),
    RobotDescription(name="talos_box", floating_base=True,
                     path="talos_data/robots/talos_reduced_box.urdf",
                     description="PAL Talos humanoid, reduced, box geometry"),
    RobotDescription(name="talos_full", floating_base=True,
                     path="talos_data/robots/talos_full_v2.urdf",
                     description="PAL Talos humanoid, full"),
    RobotDescription(name="talos_full_box", floating_base=True,
                     path="talos_data/robots/talos_full_v2_box.urdf",
                     description="PAL Talos humanoid, full, box geometry"),
    RobotDescription(name="tiago", floating_base=False, path="tiago_description/robots/tiago.urdf",
                     description="PAL TIAGo mobile manipulator"),
    RobotDescription(name="tiago_dual", floating_base=False,
                     path="tiago_description/robots/tiago_dual.urdf",
                     description="PAL TIAGo dual-arm"),
    RobotDescription(name="tiago_no_hand", floating_base=False,
                     path="tiago_description/robots/tiago_no_hand.urdf",
                     description="PAL TIAGo without hand"),
    RobotDescription(name="tiago_pro", floating_base=False,
                     path="tiago_pro_description/robots/tiago_pro.urdf",
                     description="PAL TIAGo Pro"),
    RobotDescription(name="ur3", floating_base=False, path="ur_description/urdf/ur3_robot.urdf",
                     description="Universal Robots UR3"),
    RobotDescription(name="ur3_gripper", floating_base=False,
                     path="ur_description/urdf/ur3_gripper.urdf",
                     description="Universal Robots UR3 with gripper"),
    RobotDescription(name="ur3_limited", floating_base=False,
                     path="ur_description/urdf/ur3_joint_limited_robot.urdf",
                     description="Universal Robots UR3, joint-limited"),
    RobotDescription(name="ur5", floating_base=False, path="ur_description/urdf/ur5_robot.urdf",
                     description="Universal Robots UR5"),
    RobotDescription(name="ur5_gripper", floating_base=False,
                     path="ur_description/urdf/ur5_gripper.urdf",
                     description="Universal Robots UR5 with gripper"),
    RobotDescription(name="ur5_limited", floating_base=False,
                     path="ur_description/urdf/ur5_joint_limited_robot.urdf",
                     description="Universal Robots UR5, joint-limited"),
    RobotDescription(name="ur10", floating_base=False, path="ur_description/urdf/ur10_robot.urdf",
                     description="Universal Robots UR10"),
    RobotDescription(name="ur10_limited", floating_base=False,
                     path="ur_description/urdf/ur10_joint_limited_robot.urdf",
                     description="Universal Robots UR10, joint-limited"),
    RobotDescription(name="z1", floating_base=False, path="z1_description/urdf/z1.urdf",
                     description="Unitree Z1 arm"),
)

KINECHAIN_ROBOTS: tuple[RobotDescription, ...] = (
    RobotDescription(name="worked_example_arm", floating_base=False, path="worked_example_arm.urdf",
                     description="The source document's worked example: base -> wrist -> "
                     "camera, identity rotations"),
    RobotDescription(name="three_link_arm", floating_base=False, path="three_link_arm.urdf",
                     description="The source document's exercise: world -> shoulder -> elbow "
                     "-> gripper"),
    RobotDescription(name="ur5_camera", floating_base=False, path="ur5_camera.urdf",
                     description="UR5 with a wrist camera mount (the tour's default robot)"),
    RobotDescription(name="parallel_gripper", floating_base=False, path="parallel_gripper.urdf",
                     description="Gripper whose mimic joints have nonzero multipliers and "
                     "offsets (prismatic, revolute, continuous)"),
    RobotDescription(name="mj_arm7", floating_base=False, path="mj_arm7.xml",
                     description="kinechain's MJCF arm: 7 revolute joints on a mobile base "
                     "sliding along x, a parallel gripper, a wrist RGB-D camera (the MuJoCo "
                     "pick example)"),
)
# fmt: on

#: The robot `kinechain tour` uses.
DEFAULT_ROBOT = "ur5_camera"
