"""What goes wrong, by whose fault: the user's request (exit 2) or the run itself (exit 1).
Problems with a map are MapError (mapfile.py), also exit 2."""

from __future__ import annotations

EXIT_USAGE = 2


class UsageError(Exception):
    """A problem with what the user asked for (exit 2)."""


class RunError(Exception):
    """The run itself broke (exit 1)."""
