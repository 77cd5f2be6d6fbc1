"""Errors raised by the scenes package. Bad input subclasses :class:`stability.InputError`
(the command line exits 2); the others are internal failures (exit 3)."""

from stability.errors import InputError


class ScenesError(Exception):
    """Base class of the scenes package's errors."""


class SceneConfigError(ScenesError, InputError):
    """A scene file field is unknown, of the wrong type or impossible.

    The message names the file, the key path (``ladder.rung_spacing``), the value and what was
    expected.
    """


class RobotFileError(ScenesError, InputError):
    """A robot file (TOML) or its URDF is malformed or names links/joints the URDF lacks."""


class UnknownFrameError(ScenesError, InputError, KeyError):
    """A frame, link, joint or geometry name is not in the robot model; lists close names."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class StanceError(ScenesError, InputError):
    """A stance names an unknown limb or a hold the scene does not have."""


class ContactExtractionError(ScenesError):
    """A limb assigned to a hold is not touching it in the given configuration."""


class ConfigurationError(ScenesError, InputError):
    """A configuration vector or joint-value mapping has the wrong shape or names."""
