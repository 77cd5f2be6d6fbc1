"""Errors raised by the simulation package."""

from stability.errors import InputError


class SimError(Exception):
    """Base class of the sim package's errors; those that are not :class:`SimInputError` are
    internal failures (the engine or an experiment failed on valid input)."""


class SimInputError(SimError, InputError):
    """A simulation input (settings, pose file, experiment name) is invalid."""


class PoseFileError(SimInputError):
    """A pose file is unreadable or malformed, or its values are outside the robot's joint
    limits; the message names the file and the field."""
