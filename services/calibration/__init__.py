"""The calibration service: the Kinect-to-robot transform from LED markers on the robot."""
