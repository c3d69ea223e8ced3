"""Atomic output: a reader never sees a half-written file, and a failed run leaves none behind.

Three rules for every file we write (issue 21):

* only a regular file (or nothing) is ever replaced: `/dev/null`, a FIFO, a socket or a folder
  standing where a file goes is refused, never swapped for a regular file (we may run as root);
* temporary names are made with O_EXCL (`tempfile`), so they never collide with, or delete, a
  file of the user's, whatever it is called;
* a failed write names the file it was writing (a full disk says which file did not fit), and
  leaves no temporary file or staging folder behind.
"""

from __future__ import annotations

import errno as errno_codes
import os
import shutil
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from .errors import InputError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_output_file(path: str | os.PathLike) -> Path:
    """The path as a Path, refused unless it is absent or a regular file (a symlink is followed:
    one to /dev/null is a device too). Called before the work that would produce the file."""
    target = Path(path)
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target
    except OSError as exc:
        raise InputError(target, None, f"cannot write here: {exc.strerror}") from None
    if stat.S_ISDIR(mode):
        raise InputError(target, None, "is a folder; give a file name")
    if not stat.S_ISREG(mode):
        kind = "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a FIFO or socket"
        raise InputError(target, None, f"is {kind}, not a regular file: refused (it would be replaced by a file)")
    return target


def _named(exc: OSError, path: Path) -> OSError:
    """The error naming `path` when it names no file (ENOSPC on write() carries none)."""
    if exc.filename is not None:
        return exc
    return OSError(exc.errno, exc.strerror or os.strerror(exc.errno or errno_codes.EIO), str(path))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write to a temporary file in the same directory, fsync, then rename over the target.

    The file gets the permissions a plain open() would give it (0666 less the umask), not
    mkstemp's private 0600, so other users and tools can read what we write.
    """
    target = check_output_file(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        check_output_file(target)  # nothing stood up in its place meanwhile
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise _named(exc, target) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


@contextmanager
def scratch_beside(target: str | os.PathLike, text: str) -> Iterator[Path]:
    """A uniquely named temporary copy of `text` beside `target` (same folder: relative paths in
    it resolve as they will), removed afterwards. The target is checked first (a device is
    refused before anything is written). The name is made with O_EXCL: it never replaces or
    deletes a file of the user's (`init mine.toml` used to delete `.mine.toml.check.toml`)."""
    target = check_output_file(target)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".check" + (target.suffix or ".tmp"),
                                dir=target.parent)
    scratch = Path(name)
    try:
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
        except OSError as exc:
            raise _named(exc, target) from None
        yield scratch
    finally:
        scratch.unlink(missing_ok=True)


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


def _check_replaceable(staging: Path, target: Path, names: list[str]) -> None:
    """Every entry about to move into `target` may replace what stands there (nothing, a regular
    file for a file, a folder for a folder): checked for all before the first moves, so a bad
    one moves none."""
    for name in names:
        place = target / name
        if place.is_symlink() or not place.exists():  # a link is replaced itself, never followed
            continue
        if (staging / name).is_dir():
            if not place.is_dir():
                raise InputError(place, None, "a file stands where the output's folder goes; nothing was replaced")
            continue
        if place.is_dir():
            raise InputError(place, None, "a folder stands where the plan's file goes; nothing was replaced "
                             "(move it away, or give another --out)")
        check_output_file(place)


def _commit(staging: Path, target: Path) -> None:
    """Move every staged file into `target`, all of them or none: the old files are set aside in
    the staging folder first and put back if any move fails."""
    names = sorted(p.name for p in staging.iterdir())
    _check_replaceable(staging, target, names)
    target.mkdir(parents=True, exist_ok=True)
    old = Path(tempfile.mkdtemp(prefix=".old.", dir=staging))
    set_aside: list[str] = []
    moved: list[str] = []
    try:
        for name in names:
            if os.path.lexists(target / name):
                os.replace(target / name, old / name)
                set_aside.append(name)
            os.replace(staging / name, target / name)
            moved.append(name)
    except BaseException:
        for name in moved:
            try:
                os.replace(target / name, staging / name)
            except OSError:
                pass
        for name in set_aside:
            try:
                os.replace(old / name, target / name)
            except OSError:
                pass
        raise


@contextmanager
def atomic_directory(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a staging directory; on success its files are moved into `path`, on error none are.

    Files already in `path` that the run does not write are left alone (a plan folder's
    `flight/`, say); the run's own files replace their old versions all together or not at all
    (`_commit`), and a write that fails inside the staging folder names the file's final place.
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
        try:
            yield staging
        except OSError as exc:
            raise _in_target(exc, staging, target) from None
        if target.exists():
            _commit(staging, target)
        else:  # a new folder: the staging folder becomes it, whole, in one rename
            os.chmod(staging, 0o777 & ~_umask())
            os.rename(staging, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if staging.exists():  # something still wrote into it while it was removed: once more
            shutil.rmtree(staging, ignore_errors=True)


def _in_target(exc: OSError, staging: Path, target: Path) -> OSError:
    """An error about a staged file, naming where the file was going (the user never sees the
    staging folder)."""
    if exc.filename is None:
        return exc
    try:
        rel = Path(exc.filename).resolve().relative_to(staging.resolve())
    except ValueError:
        return exc
    return OSError(exc.errno, exc.strerror, str(target / rel))
