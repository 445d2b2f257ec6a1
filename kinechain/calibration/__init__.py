"""Hand-eye calibration: the camera's mount from robot configurations and what the camera
saw, with its covariance; whether a stored calibration still explains fresh samples; and
whether detection errors follow a stale lookup or a drifted calibration.

* :func:`~kinechain.calibration.hand_eye.calibrate_hand_eye` with
  :class:`~kinechain.calibration.samples.HandEyeSamples` and
  :class:`~kinechain.calibration.samples.CalibrationOptions`, returning a
  :class:`~kinechain.calibration.result.HandEyeCalibration`.
* :func:`~kinechain.calibration.check.check_calibration`.
* :func:`~kinechain.calibration.diagnosis.diagnose_detections`.
"""
