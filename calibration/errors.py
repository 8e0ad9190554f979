"""The two ways a workflow can stop: bad input (the user's to fix) and a failure (the method's or the engine's).

``InputError`` is a ValueError raised while inputs are checked, before anything is simulated: its message names the
field, the value and what is allowed, and the command exits 2. ``CalibrationFailure`` is raised when a method
cannot go on with what the runs gave (every ascent run failed, too few levels to fit a curve, ...): the command
prints it and exits 1. A single run that fails is neither: it stays a failed observation with its reason.
"""
from __future__ import annotations


class InputError(ValueError):
    """Bad input: names the field, the value and what is allowed."""


class CalibrationFailure(RuntimeError):
    """The method cannot go on with what the runs gave; the message says what happened and what to try."""
