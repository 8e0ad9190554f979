"""The library's one voice: progress notes and cost estimates go to the ``beancal`` logger, never to print.

A notebook sees them once it configures logging (``logging.basicConfig(level=logging.INFO)``); the ``beancal``
command shows them on stderr (``to_stderr``). Warnings reach stderr either way (logging's last resort).
"""
from __future__ import annotations

import logging
import sys

logger = logging.getLogger("beancal")


class _CurrentStderr(logging.StreamHandler):
    """A handler that writes to whatever sys.stderr is when a record arrives (so captured or redirected stderr,
    as in tests, sees it), with the bare message."""

    def __init__(self):
        super().__init__()
        self.setFormatter(logging.Formatter("%(message)s"))

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, _value):  # StreamHandler.__init__ sets it; the current stderr is always used instead
        pass


def to_stderr(level: int = logging.INFO) -> None:
    """Show the library's notes on stderr (the command-line interface calls this once)."""
    if not any(isinstance(h, _CurrentStderr) for h in logger.handlers):
        logger.addHandler(_CurrentStderr())
    logger.setLevel(level)
    logger.propagate = False
