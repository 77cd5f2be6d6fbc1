"""The one base error of rung; each package defines its own subclass."""


class RungError(Exception):
    """Base class of every error rung raises on purpose.

    Messages name the offending input, its value or shape, and what was expected.
    """
