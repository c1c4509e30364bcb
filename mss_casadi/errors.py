"""Exceptions for user mistakes, and the signal of a run that outlived its time limit.

A :class:`ConfigError` means a value supplied by the user is out of range or
malformed. Its message names the value, the allowed range and the fix; the
command line prints it without a traceback and exits with status 2.

:class:`RunTimeLimit` is raised into a campaign run that outlives its time limit
(:mod:`mss_casadi.campaign.executor`); it is a ``BaseException`` so that a law's
``except Exception`` does not swallow it.
"""

__all__ = ["ConfigError", "RunTimeLimit"]


class ConfigError(ValueError):
    """A user-supplied value is invalid (message says which, the range, the fix)."""


class RunTimeLimit(BaseException):
    """A campaign run outlived its time limit (raised into it by the executor's alarm)."""
