"""Calibration: camera intrinsics and lens distortion from views of a target, each camera's
pose in the world frame through the vessel, refraction at flat walls, free surfaces and
glass cylinders, and spheres' centres in the world with error bars (docs/calibration.md)."""
