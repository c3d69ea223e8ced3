"""Error types that map one-to-one onto the CLI's exit codes.

The CLI catches these and prints their one-line message; anything else is a bug and keeps its
traceback. Exit codes: 1 a hard-limit check failed, 2 bad input, 3 link or vehicle failure.
"""

from __future__ import annotations


class PlannerError(Exception):
    """Base class: an expected failure with a one-line message and an exit code."""

    exit_code = 2


class InputError(PlannerError):
    """Bad user input: names the file, the field and the reason, so the user can fix it."""

    exit_code = 2

    def __init__(self, file: object, field: str | None, reason: str):
        self.file = str(file) if file is not None else None
        self.field = field
        self.reason = reason
        parts = [p for p in (self.file, self.field) if p]
        super().__init__(f"{': '.join(parts)}: {reason}" if parts else reason)


class CheckFailed(PlannerError):
    """A path breaks a hard limit (turn, climb, altitude band, threat or terrain clearance)."""

    exit_code = 1


class LinkError(PlannerError):
    """The MAVLink link or the vehicle failed: timeout, NACK, lost connection, bad signature."""

    exit_code = 3
