"""The source document's worked example: a wrist camera's detection in the base frame.

Run: python examples/worked_example.py
"""

import numpy as np

from kinechain import Transform

T_base_wrist = Transform(np.eye(3), [0.0, 0.0, 1.0], to_frame="base", from_frame="wrist")
T_wrist_camera = Transform(np.eye(3), [0.5, 0.0, 0.25], to_frame="wrist", from_frame="camera")
T_base_camera = T_base_wrist @ T_wrist_camera  # the inner "wrist" cancels

p_camera = np.array([0.30, 0.10, 0.20])  # [m], in the camera frame
p_base = T_base_camera.apply(p_camera, frame="camera")
p_round_trip = T_base_camera.inverse().apply(p_base, frame="base")

print("base point:", p_base.round(3).tolist())
print("round trip:", p_round_trip.round(3).tolist())
print(f"round-trip error: {T_base_camera.round_trip_error(p_camera):.1e} m")
try:
    T_wrist_camera @ T_base_wrist
except Exception as exc:
    print(f"wrong order refused: {type(exc).__name__}")
