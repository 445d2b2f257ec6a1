# lengths of the demo arm [m]
upper_arm: 0.3
base_height: 0.1
