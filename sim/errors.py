"""Errors raised by the simulation package."""

from rung.errors import RungError


class SimError(RungError):
    """Base class of the sim package's errors."""


class SimInputError(SimError, ValueError):
    """A simulation input (settings, pose file, experiment name) is invalid."""
