"""Atomic output: a reader never sees a half-written file, and a failed run leaves none behind."""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from .errors import InputError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write to a temporary file in the same directory, fsync, then rename over the target.

    The file gets the permissions a plain open() would give it (0666 less the umask), not
    mkstemp's private 0600, so other users and tools can read what we write.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def check_output_folder(path: str | os.PathLike) -> Path:
    """The folder as a Path, refused early (before planning) if a file stands where it should go
    or it could not be written: the folder itself if it exists, else its nearest existing parent."""
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise InputError(target, None, "output folder is an existing file")
    existing = next((p for p in (target, *target.absolute().parents) if p.exists()), None)
    if existing is not None and not os.access(existing, os.W_OK | os.X_OK):
        where = "" if existing == target else f" ({existing} is not writable)"
        raise InputError(target, None, f"cannot write the output folder here{where}: permission denied or a read-only file system")
    return target


@contextmanager
def atomic_directory(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a staging directory; on success its files are moved into `path`, on error none are.

    Files already in `path` that the run does not write are left alone; each produced file
    replaces its old version by rename, so a reader sees either the old or the new file.
    """
    target = check_output_folder(path)
    # stage beside the files' final place: inside an existing folder (its parent may be
    # read-only), else beside the folder to be created; either way one file system, so renames
    if target.is_dir():
        staging = Path(tempfile.mkdtemp(prefix=".staging.", dir=target))
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        yield staging
        target.mkdir(parents=True, exist_ok=True)
        for item in sorted(staging.iterdir()):
            os.replace(item, target / item.name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
