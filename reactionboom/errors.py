"""Exceptions of reactionboom.

Every error a user can cause by bad input is a :class:`ReactionBoomError`; the command line prints
its message on one line and exits with status 2.  Each subclass also derives from the built-in
exception a Python user would expect (``ValueError``), as python-control does.
"""

from __future__ import annotations


class ReactionBoomError(Exception):
    """Base class of the errors raised for bad input to reactionboom."""


class ParameterError(ReactionBoomError, ValueError):
    """A physical parameter is missing, of the wrong kind, or out of its accepted range."""


class ConfigError(ParameterError):
    """A configuration file could not be read: malformed TOML, unknown key, wrong unit or value."""


class UnitError(ParameterError):
    """A quantity string could not be parsed or has the wrong physical dimension."""


def check_finite(name: str, value, *, positive: bool = False, nonnegative: bool = False) -> float:
    """Return ``value`` as a float after checking it is a finite real number.

    Parameters
    ----------
    name : str
        How the value is named in the error message (for example ``"boom.length"``).
    value : object
        The value to check.
    positive, nonnegative : bool
        Also require ``value > 0`` (or ``value >= 0``).
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        try:
            import numpy as np

            if isinstance(value, np.floating | np.integer):
                value = float(value)
            else:
                raise TypeError
        except TypeError:
            raise ParameterError(
                f"{name} must be a real number, got {value!r} ({type(value).__name__})"
            ) from None
    value = float(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    if positive and not value > 0:
        raise ParameterError(f"{name} must be positive, got {value!r}")
    if nonnegative and not value >= 0:
        raise ParameterError(f"{name} must be zero or positive, got {value!r}")
    return value
