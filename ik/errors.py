"""Errors of the stance IK. Failures to find a pose are not errors: they come back as a
:class:`ik.StanceSolution` whose ``reason`` says what went wrong."""

from __future__ import annotations

from stability.errors import InputError


class IKError(Exception):
    """Base class of the errors ``ik`` raises."""


class IKInputError(IKError, InputError):
    """An option, seed or stance given to the IK is invalid; the message names it."""


class IKSolverError(IKError):
    """placo failed (e.g. an infeasible QP); the message names the stance and the step.
    An internal failure, not bad input."""
