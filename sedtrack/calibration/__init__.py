"""Calibration: camera intrinsics and lens distortion, the world frame, refraction through
the vessel, and spheres' 3-D centres with error bars from their images (placeholder)."""
