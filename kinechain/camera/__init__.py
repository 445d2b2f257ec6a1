"""kinechain.camera: the camera model, on the ground alone.

Modules, one concept each: ``cameras`` (the one camera interface, ``CameraIntrinsics``:
projection, back-projection, their Jacobians, the frustum border) on ``lens`` (distortion
models), ``undistort``, ``calibration``, ``camera_info`` (ROS CameraInfo / OpenCV files),
``pixels`` (pixel and depth inputs), ``camera_results``; ``optical`` (a camera's frame is its
optical frame: the convention, ``R_BODY_OPTICAL``); ``sensor`` (the ``Sensor`` record,
validated once when made); ``arrays`` (read-only results, row lists, warnings at the
caller's line).
"""
