"""sedtrack: measure and model two spheres settling through a viscous liquid.

The experiment side of the toolkit (paper §3, §5): scenes, video, tracking,
estimators, fits, reports and the command line.  The theory lives in the
sibling package :mod:`sedtrack.model`, which never imports this one.
"""

__version__ = "0.1.0"
