"""Error types that map one-to-one onto the CLI's exit codes.

The CLI catches these and prints their one-line message; anything else is a bug and keeps its
traceback. Exit codes: 1 a hard-limit check failed, 2 bad input, 3 link or vehicle failure,
4 a compute service (a Dask scheduler) could not be reached.

Link failures come as subclasses of `LinkError`, so callers and tests match a type (as MAVSDK
callers match a result enum) rather than a message prefix.
"""

from __future__ import annotations


class PlannerError(Exception):
    """Base class: an expected failure with a one-line message and an exit code."""

    exit_code = 2


class InputError(PlannerError):
    """Bad user input: names the file, the field and the reason, so the user can fix it.

    Core code names the scenario field or the parameter (`seed`, `connection`); the CLI
    renames parameters to its flags when it prints the message.
    """

    exit_code = 2

    def __init__(self, file: object, field: str | None, reason: str):
        self.file = str(file) if file is not None else None
        self.field = field
        self.reason = reason
        parts = [p for p in (self.file, self.field) if p]
        super().__init__(f"{': '.join(parts)}: {reason}" if parts else reason)


class BadConnectionString(InputError):
    """A connection string pymavlink cannot open as written (a typo, not an absent vehicle)."""

    def __init__(self, reason: str):
        super().__init__(None, "connection", reason)


class CheckFailed(PlannerError):
    """A path breaks a hard limit (turn, climb, altitude band, threat or terrain clearance)."""

    exit_code = 1


class GoalUnreachable(CheckFailed):
    """No route can exist: the keep-outs (threat disks of R + D, no-fly polygons grown by D) cut
    `end` ("route.goal" or "route.start") off from the other end inside the search area (found
    before planning, `world.reachability`). `threats` and `polygons` index the zones that close
    the ring, `edge` whether the search box's edge or an inclusion fence closes part of it."""

    def __init__(self, end: str, threats: tuple[int, ...], polygons: tuple[int, ...], edge: bool):
        self.end, self.threats, self.polygons, self.edge = end, threats, polygons, edge
        other = "route.start" if end == "route.goal" else "route.goal"
        parts = []
        if threats:
            shown = ", ".join(str(k) for k in threats[:12]) + (f" and {len(threats) - 12} more" if len(threats) > 12 else "")
            parts.append(f"threat{'s' if len(threats) > 1 else ''} {shown} (radius + drone size)")
        if polygons:
            parts.append(f"no-fly polygon{'s' if len(polygons) > 1 else ''} {', '.join(str(k) for k in polygons)} (+ drone size)")
        if edge:
            parts.append("the search area's edge or an inclusion fence")
        super().__init__(f"{end} is unreachable from {other}: {' with '.join(parts) or 'the keep-outs'} close a ring "
                         f"around it; no route exists, nothing was planned")


class LinkError(PlannerError):
    """The MAVLink link or the vehicle failed: timeout, NACK, lost connection, bad signature."""

    exit_code = 3


class ConnectionFailed(LinkError):
    """The link could not be opened, or the peer closed it (a missing device, a refused port)."""


class LinkTimeout(LinkError):
    """The vehicle did not answer in time: no HEARTBEAT, or no reply after every retry."""


class SigningFailure(LinkError):
    """The vehicle's packets failed MAVLink 2 signature checks, or it ignored our signed ones."""


class VehicleRejected(LinkError):
    """The vehicle answered with a refusal; `result` is its MAV_MISSION_RESULT or MAV_RESULT code."""

    def __init__(self, message: str, result: int, result_name: str):
        super().__init__(message)
        self.result = result
        self.result_name = result_name


class VerificationFailed(LinkError):
    """The mission read back from the vehicle differs from the one sent."""


class SchedulerUnreachable(PlannerError):
    """A Dask scheduler given for a campaign could not be reached: not a vehicle's fault."""

    exit_code = 4
