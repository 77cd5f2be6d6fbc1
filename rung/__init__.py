"""rung: motion planning for humanoid robots climbing ladders.

The distribution ships the top-level packages ``stability`` (the contact wrench space
estimator, usable alone), ``scenes``, ``ik``, ``planner``, ``sim`` and ``web``; this package
holds the ``rung`` command line (``rung.cli``) and its benchmark scripts (``rung.bench``).
Nothing below it imports it: each layer's errors live in that layer, and bad input of any
layer is a :class:`stability.InputError`.
"""

__all__ = ["__version__"]

__version__ = "0.1.0"
