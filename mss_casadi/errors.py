"""Exceptions for user mistakes.

A :class:`ConfigError` means a value supplied by the user is out of range or
malformed. Its message names the value, the allowed range and the fix; the
command line prints it without a traceback and exits with status 2.
"""

__all__ = ["ConfigError"]


class ConfigError(ValueError):
    """A user-supplied value is invalid (message says which, the range, the fix)."""
