"""Refuse unless forced, written once: what `plan`, `check`'s callers and every upload do with a
path or mission that breaks a hard limit.

A broken hard limit stops the write or the send (`HardLimitsBroken`, a `CheckFailed`: exit 1),
naming every violation; the caller may insist (`force=True`, the CLI's `--force`), and then
gets the violations back to warn with. The sentence names the override the way its reader
spells it: `force=True` in Python, `--force` on the command line (`message`).
"""

from __future__ import annotations

from typing import Sequence

from ..checks.violation import Violation
from ..errors import CheckFailed


class HardLimitsBroken(CheckFailed):
    """A path or mission broke hard limits and was not forced: nothing was written or sent."""

    def __init__(self, subject: str, consequence: str, action: str, violations: Sequence[Violation],
                 reason: str | None = None):
        self.subject = subject  # "planned path", "the mission", "missions/x.plan: mission"
        self.consequence = consequence  # "no files written", "nothing sent"
        self.action = action  # what forcing does: "writes them anyway", "sends it anyway"
        self.violations = tuple(violations)
        self.reason = reason  # a sentence that says more than the listing: "no flyable route found in 0.5 s: ..."
        super().__init__(self.message("force=True"))

    def message(self, override: str) -> str:
        """The sentence, with the override spelled `override` ("force=True", "--force")."""
        if self.reason is not None:
            return f"{self.reason}; {self.consequence} ({override} {self.action})"
        return (f"{self.subject} breaks {len(self.violations)} hard limit(s), {self.consequence} "
                f"({override} {self.action}): {listing(self.violations)}")


def listing(violations: Sequence[Violation]) -> str:
    """Every violation's sentence, in order, joined by "; "."""
    return "; ".join(v.message for v in violations)


def refuse_unless_forced(violations: Sequence[Violation], *, force: bool, subject: str, consequence: str,
                         action: str, reason: str | None = None) -> None:
    """HardLimitsBroken when there are violations and `force` is false; otherwise nothing.

    >>> from gcs_planner.checks.violation import Kind, Ref, Scope, Violation
    >>> turn = Violation(Kind.TURN, Ref(Scope.PATH, waypoint=3), 61.0, 45.0)
    >>> refuse_unless_forced([turn], force=True, subject="the mission", consequence="nothing sent",
    ...                      action="sends it anyway")
    >>> refuse_unless_forced([turn], force=False, subject="the mission", consequence="nothing sent",
    ...                      action="sends it anyway")
    Traceback (most recent call last):
    ...
    gcs_planner.api.gate.HardLimitsBroken: the mission breaks 1 hard limit(s), nothing sent (force=True sends it anyway): turn of 61.0 deg at waypoint 3 exceeds 45 deg
    """
    if violations and not force:
        raise HardLimitsBroken(subject, consequence, action, violations, reason)
