"""A failure of an experiment folder: results that would not be measurements.

Raised where a step finds that what it would write is no measurement (tracking that
found no sphere, a sphere lost in most frames, a video that contradicts
``experiment.toml``), caught per folder by ``sedtrack track`` and ``sedtrack run``
(:mod:`sedtrack.pipeline.batch`), which report the folder failed with the reason and
go on with the others.  ``stage`` says where it went wrong, so that the message
blames ``experiment.toml`` only when the file is the cause.
"""

from __future__ import annotations

#: Where a failure arises: the folder's files (the video, experiment.toml), finding the
#: spheres, telling them apart, fitting them, the geometry the views give.
STAGES = ("file", "detection", "identity", "fit", "geometry")


class ExperimentFailure(ValueError):
    """An experiment folder whose results would not be measurements.

    Parameters
    ----------
    stage : one of :data:`STAGES`.
    reason : what went wrong, one sentence.
    where : the file, camera or sphere it concerns ("" if the folder as a whole).
    """

    def __init__(self, stage: str, reason: str, where: str = ""):
        if stage not in STAGES:
            raise ValueError(f"stage = {stage!r}: must be one of {STAGES}")
        self.stage, self.reason, self.where = stage, reason, where
        super().__init__(f"{stage}: {where}: {reason}" if where else f"{stage}: {reason}")
