"""Zone files watched during a flight (`fly --watch`): what changed, read once it changed.

A file counts as changed when its modification time, size or inode differ from the last look:
an editor that rewrites in place changes the first two, an atomic replacement (write a temporary
file, rename it over the watched name, as most tools save) changes the inode even within one
timestamp tick. A file that disappears is not a change (its zones stay announced); one that
cannot be read as a zone file (`world.nofly.read_zones`: GeoJSON, QGC .plan geofence, KML) is a
`ZoneUpdate` with the reason, and the zones it held before stay in force.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from ..errors import InputError
from ..world.nofly import Zone, read_zones


@dataclass(frozen=True)
class ZoneUpdate:
    """One watched file's new content: its zones (WGS84), or `error` (one line naming the file,
    the field and the reason) when it could not be read."""

    path: Path
    zones: tuple[Zone, ...] = ()
    error: str | None = None
    signature: tuple[int, int, int] | None = None  # (mtime ns, size, inode) when it was read
    seen_s: float = 0.0  # time.perf_counter() when the change was seen (the replan latency starts there)

    def unchanged(self) -> bool:
        """The file is still as it was read (a second reader, e.g. into the planning frame, saw the same)."""
        return signature_of(self.path) == self.signature


def signature_of(path: Path) -> tuple[int, int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size, st.st_ino


class ZoneWatch:
    """Polls zone files (`poll`); the flight object calls it between telemetry messages."""

    def __init__(self, paths: Sequence[str | os.PathLike]) -> None:
        self.paths = tuple(Path(p) for p in paths)
        self._seen: dict[Path, tuple[int, int, int] | None] = {p: None for p in self.paths}

    def forget(self, path: Path) -> None:
        """Read `path` again at the next poll, changed or not."""
        self._seen[path] = None

    def poll(self) -> list[ZoneUpdate]:
        """The files that changed since the last poll (the first poll: those that exist), read."""
        updates = []
        for path in self.paths:
            signature = signature_of(path)
            if signature is None or signature == self._seen[path]:
                continue
            self._seen[path] = signature
            seen = time.perf_counter()
            try:
                zones = tuple(read_zones(path))
            except InputError as exc:
                updates.append(ZoneUpdate(path, error=str(exc), seen_s=seen))
                continue
            if signature_of(path) != signature:  # replaced while it was read: read it again next time
                self._seen[path] = None
                continue
            updates.append(ZoneUpdate(path, zones, signature=signature, seen_s=seen))
        return updates
