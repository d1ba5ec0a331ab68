"""Error types of the Python layer.

User errors (bad values in a file or on the command line) are ``ConfigError``: the command line prints
them as one line and exits with code 2, with no traceback.
"""


class DiscforceError(Exception):
    """Base class of every error that discforce raises on purpose."""


class ConfigError(DiscforceError, ValueError):
    """A user-supplied value is invalid. The message names the field, the value and the allowed range."""

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r}: {allowed}")


class ModelDomainError(DiscforceError, ValueError):
    """Inputs valid one by one lie outside a method's domain together (e.g. a planar wedge with
    rake + delta + phi >= 180 deg); the message says which method applies instead."""
