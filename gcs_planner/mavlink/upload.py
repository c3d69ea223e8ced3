"""The one upload routine: a mission, its fence and rally points sent as a pair, the vehicle's
previous pair put back when a later list fails.

Each list's transfer is atomic on the vehicle, but a mission and its fence are flown together:
a vehicle holding the new mission with the old fence (or the reverse) is the one outcome an
upload must never leave. So with more than one list, what the vehicle holds is read first (a
link that cannot do that fails here, before anything is sent), and if a list fails after others
were replaced, those are uploaded again from the copy. Home (mission seq 0) goes up only to an
autopilot that keeps it there (ArduPilot, from the HEARTBEAT; PX4 would fly it), unless the
caller says either way. `gcs-planner upload` and `fly`, and `gcs_planner.connect(...).upload`,
all send through `upload_lists`; the mission gate runs before it, one layer up (the API), since
the link knows mission items, not hard limits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, Callable, Mapping, Sequence

from ..errors import InputError, LinkError, VerificationFailed
from ..mission.items import (MISSION_TYPE_ALL, MISSION_TYPE_FENCE, MISSION_TYPE_MISSION, MISSION_TYPE_NAMES,
                             MISSION_TYPE_RALLY, Mission, MissionItem)
from ..progress import progress
from .link import ListLeftUnknown

Lists = Mapping[int, tuple[MissionItem, ...]]  # MAV_MISSION_TYPE -> the items of that list, in upload order


class MissionType(IntEnum):
    """MAV_MISSION_TYPE: which list of the vehicle an operation addresses; its `label` is the name
    the CLI and the messages use (`clear --type fence`)."""

    MISSION = MISSION_TYPE_MISSION
    FENCE = MISSION_TYPE_FENCE
    RALLY = MISSION_TYPE_RALLY
    ALL = MISSION_TYPE_ALL

    @property
    def label(self) -> str:
        return MISSION_TYPE_NAMES[self.value]

    @classmethod
    def parse(cls, name: str | int | MissionType) -> MissionType:
        """A member from its label ("fence") or value; InputError naming `mission_type` otherwise."""
        for member in cls:
            if name == member.label or (isinstance(name, int) and not isinstance(name, bool) and name == member.value):
                return member
        raise InputError(None, "mission_type", f"unknown value {name!r}; expected one of "
                         f"{', '.join(m.label for m in cls)}")


@dataclass(frozen=True)
class UploadOptions:
    """How the lists go up. `skip_home`: True never sends mission seq 0, False always does, None
    (default) asks the HEARTBEAT (sent to ArduPilot, which overwrites it; not to PX4). `verify`
    reads every list back right after its ACK and compares it with what that autopilot stores
    (`VerificationFailed` otherwise). `timeout_s`: each operation's deadline (None: scales with
    the list). `quiet`: no progress bars (they show only on a terminal anyway).

    `set_current`: after the lists went up and were read back, the mission item (numbered with
    home at seq 0, as planned) to make the one the vehicle flies to, confirmed by MISSION_CURRENT:
    an in-flight upload's switch onto its new route (docs/flight.md, "Replanning in flight"). A
    callable is asked only then, when what the vehicle is flying is known (it may have moved on
    during the upload); it raises a `LinkError` when no item may be made current. It needs
    `verify`: a vehicle is never pointed into a mission nobody read back."""

    verify: bool = False
    skip_home: bool | None = None
    timeout_s: float | None = None
    quiet: bool = True
    set_current: int | Callable[[], int] | None = None

    def __post_init__(self) -> None:
        if self.set_current is not None and not self.verify:
            raise InputError(None, "set_current", "needs verify: the mission is read back before the vehicle is switched to it")


@dataclass(frozen=True)
class UploadResult:
    """What went up: the lists as sent (home left out where it was), whether home was among them,
    whether they were read back, and the vehicle they went to."""

    lists: Lists
    home_sent: bool
    verified: bool
    target_system: int
    target_component: int
    current: int | None = None  # the mission item made current afterwards (vehicle numbering), if any
    phases_s: dict[str, float] = field(default_factory=dict)  # wall seconds: "upload", "verify", "set current"

    @property
    def counts(self) -> dict[str, int]:
        """Items sent per list, by name: {"mission": 17, "fence": 4}."""
        return {MISSION_TYPE_NAMES[t]: len(items) for t, items in self.lists.items()}


def mission_lists(mission: Mission, *, fence: Sequence[MissionItem] | None = None,
                  skip_home: bool | None = None) -> dict[int, tuple[MissionItem, ...]]:
    """The lists an upload of `mission` sends: the mission (without seq 0 when `skip_home` is
    True), the fence (`fence` replaces the mission's own, e.g. a scenario's threats), the rally
    points; an empty fence or rally list is not sent (the vehicle's own stays)."""
    route = mission.items[1:] if skip_home else mission.items
    fence_items = mission.fence if fence is None else tuple(fence)
    lists = {MISSION_TYPE_MISSION: tuple(route), MISSION_TYPE_FENCE: fence_items, MISSION_TYPE_RALLY: mission.rally}
    return {t: items for t, items in lists.items() if items or t == MISSION_TYPE_MISSION}


def _upload_with_progress(link: Any, items: tuple[MissionItem, ...], mission_type: int,
                          timeout: float | None, quiet: bool) -> None:
    with progress(total=len(items), desc=f"upload {MISSION_TYPE_NAMES[mission_type]}", quiet=quiet) as bar:
        link.upload(items, mission_type, timeout=timeout, on_item=lambda seq: bar.update(seq + 1 - bar.n))


def _restore(link: Any, previous: Lists, lists: list[int], failed: int, timeout: float | None) -> str:
    """After list `failed` could not be sent: put back `lists` (those already replaced, and
    `failed` itself when its upload may have left it mixed), so the vehicle holds its previous
    mission and fence as a pair again; a sentence saying what it now holds."""
    name = MISSION_TYPE_NAMES
    replaced = ", ".join(name[t] for t in lists)
    try:
        for mission_type in lists:
            link.upload(previous[mission_type], mission_type, timeout=timeout)
    except (LinkError, KeyboardInterrupt) as exc:
        why = str(exc) or "interrupted"
        if failed in lists:
            return (f"restoring the previous {replaced} failed too ({why}): what the vehicle holds is unknown; read it "
                    f"with `gcs-planner download` and upload again before flying")
        return (f"the vehicle holds the new {replaced} with its previous {name[failed]}: restoring the previous "
                f"{replaced} failed too ({why})")
    if failed in lists:
        return f"restored the vehicle's previous {replaced}, so it holds its previous lists as before"
    return f"restored the vehicle's previous {replaced}, so it holds its previous {replaced} and {name[failed]} as before"


def upload_lists(link: Any, lists: Lists, options: UploadOptions = UploadOptions()) -> UploadResult:
    """Upload every list on an open `MissionLink` and, with `options.verify`, read each back.

    A failure (a `LinkError`, or Ctrl-C) after one list was replaced puts the vehicle's previous
    lists back and is re-raised with a note (`exc.__notes__`) saying what the vehicle now holds.
    """
    home_sent = not options.skip_home
    if options.skip_home is None and not link.wants_home_item:  # PX4 would fly seq 0 as a waypoint
        lists, home_sent = {**lists, MISSION_TYPE_MISSION: lists[MISSION_TYPE_MISSION][1:]}, False
    timeout = options.timeout_s
    differences = {}
    previous = {t: tuple(link.download(t, timeout=timeout)) for t in lists} if len(lists) > 1 else {}
    done: list[int] = []
    phases = {"upload": 0.0, "verify": 0.0}
    for mission_type, items in lists.items():
        t0 = time.perf_counter()
        try:
            _upload_with_progress(link, items, mission_type, timeout, options.quiet)
        except (LinkError, KeyboardInterrupt) as exc:  # Ctrl-C between the lists leaves a mixed pair too
            # ArduPilot writes items as they arrive: a list that failed part-way may be a mixture
            # of old and new, so it is put back too when its previous copy was read
            mixed = isinstance(exc, ListLeftUnknown) and mission_type in previous
            if done or mixed:
                failed = MISSION_TYPE_NAMES[mission_type]
                after = f" after the {', '.join(MISSION_TYPE_NAMES[t] for t in done)}" if done else ""
                left = f" and may have left the vehicle's {failed} mixed" if mixed else ""
                exc.add_note(f"the {failed} upload failed{after}{left}; "
                             f"{_restore(link, previous, [*done, mission_type] if mixed else done, mission_type, timeout)}")
            raise
        done.append(mission_type)
        t1 = time.perf_counter()
        phases["upload"] += t1 - t0
        if options.verify:  # read back right after our own ACK: see docs/mavlink.md, "Verification"
            diffs = link.verify(items, mission_type, timeout=timeout, skip_home=home_sent)
            if diffs:
                differences[MISSION_TYPE_NAMES[mission_type]] = diffs
        phases["verify"] += time.perf_counter() - t1
    if differences:
        first_type, diffs = next(iter(differences.items()))
        total = sum(len(d) for d in differences.values())
        raise VerificationFailed(f"verification failed: the vehicle's {first_type} differs in {total} places, first: {diffs[0]}")
    current = None
    if options.set_current is not None:
        t2 = time.perf_counter()
        wanted = options.set_current() if callable(options.set_current) else options.set_current
        current = wanted - (0 if home_sent else 1)  # PX4 was sent no home: its seq 0 is our item 1
        link.set_current(current, timeout=timeout)
        phases["set current"] = time.perf_counter() - t2
    return UploadResult(dict(lists), home_sent, options.verify, link.target_system, link.target_component, current,
                        phases)
