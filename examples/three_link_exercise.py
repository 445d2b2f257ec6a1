"""The source document's exercise: world -> shoulder -> elbow -> gripper.

Run: python examples/three_link_exercise.py
"""

import math

import numpy as np

from kinechain import Transform

T_world_shoulder = Transform(np.eye(3), [0, 0, 1.0], to_frame="world", from_frame="shoulder")
T_shoulder_elbow = Transform.from_xyz_rpy(
    [0.4, 0, 0], [0, 0, math.radians(45)], to_frame="shoulder", from_frame="elbow"
)
T_elbow_gripper = Transform(np.eye(3), [0.3, 0, 0], to_frame="elbow", from_frame="gripper")

T_world_gripper = T_world_shoulder @ T_shoulder_elbow @ T_elbow_gripper
print("gripper in world:", T_world_gripper.translation.round(4).tolist())
identity = T_world_gripper.matrix @ T_world_gripper.inverse().matrix
print(f"||T T^-1 - I||_F = {np.linalg.norm(identity - np.eye(4)):.1e}")

# What breaks in the wrong order: the 45 degree rotation turns the shoulder offset too.
wrong = T_elbow_gripper.matrix @ T_shoulder_elbow.matrix @ T_world_shoulder.matrix
print("wrong order would put it at:", wrong[:3, 3].round(4).tolist())
