"""Synthetic experiments: scene files, the motion truth from the theory, rendering of
dual-camera video with the effects a scene names, and the committed samples.

``sedtrack simulate`` is :func:`sedtrack.scenes.simulate.simulate`; the scene file format
is :mod:`sedtrack.scenes.scene` (docs/files.md).
"""
