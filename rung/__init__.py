"""rung: motion planning for humanoid robots climbing ladders.

The distribution ships the top-level packages ``stability`` (the contact wrench space
estimator, usable alone), ``scenes``, ``ik``, ``planner``, ``sim`` and ``web``; this package
holds what they share: the error base class and the ``rung`` command line.
"""

from rung.errors import RungError

__all__ = ["RungError", "__version__"]

__version__ = "0.1.0"
