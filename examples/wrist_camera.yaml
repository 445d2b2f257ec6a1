# A calibrated 640x480 camera in ROS's calibration format (camera_calibration_parsers,
# as written by `ros2 run camera_calibration cameracalibrator`): a wide lens with the
# plumb_bob distortion model, coefficients k1, k2, p1, p2, k3.
image_width: 640
image_height: 480
camera_name: wrist_camera
camera_matrix:
  rows: 3
  cols: 3
  data: [612.4, 0.0, 318.7, 0.0, 614.1, 243.2, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.28, 0.07, 0.0008, -0.0005, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [540.2, 0.0, 316.9, 0.0, 0.0, 571.8, 241.6, 0.0, 0.0, 0.0, 1.0, 0.0]
