"""Writing files so that a reader never sees half of one (concurrent workers, interrupted runs),
and reading a run's JSON back with an error that names the file."""

from __future__ import annotations

import json
import os
import re
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

TEMPORARY_SUFFIX = ".tmp"
"""`atomic_path`'s temporary files are `.NAME.XXXXXXXX.tmp`, beside the file NAME they become
(its first `NAME_IN_TEMPORARY` characters; XXXXXXXX is `tempfile`'s random part)."""
NAME_IN_TEMPORARY = 40
_TEMPORARY = re.compile(r"\..+\.[a-z0-9_]{8}" + re.escape(TEMPORARY_SUFFIX))


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside `path` to write to; renamed onto `path` when the block ends.

    If the block raises, `path` keeps what it had and the temporary file is removed. The
    temporary file reaches the disk before the rename and the rename before the block returns,
    so a machine that goes down (not only a killed process) leaves the old file or the new one,
    never an empty one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    prefix = f".{path.name[:NAME_IN_TEMPORARY]}."  # capped: a long name must not pass the system's limit
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=prefix, suffix=TEMPORARY_SUFFIX)
    os.close(handle)
    try:
        yield Path(temporary)
        os.chmod(temporary, 0o666 & ~_umask())  # as open() would make it: mkstemp's is private
        _sync(temporary, os.O_RDWR | getattr(os, "O_BINARY", 0))  # Windows syncs a handle open for writing only
        os.replace(temporary, path)
        if os.name != "nt":  # where a folder can be opened and synced
            _sync(path.parent, os.O_RDONLY)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def remove_stale_temporaries(folder: str | os.PathLike, older_than: float | None = None) -> list[Path]:
    """Removes the temporary files `atomic_path` left in `folder` (not below it) when its
    process was killed mid-write (a checkpoint's can be hundreds of MB); the removed paths.
    Without `older_than`, only for a folder no other process is writing to: a live write's file
    would go too. With it, only files not modified for `older_than` seconds: for a folder that
    others write small files to (`OUT/.reused-results/`, whose writes take milliseconds)."""
    found = Path(folder).glob(f".*{TEMPORARY_SUFFIX}")  # nothing where the folder is not there
    stale = [path for path in found if _TEMPORARY.fullmatch(path.name) and path.is_file()]
    if older_than is not None:
        now = time.time()
        stale = [path for path in stale if now - _modified(path) > older_than]
    for path in stale:
        path.unlink(missing_ok=True)
    return stale


def _modified(path: Path) -> float:
    """`path`'s modification time; now where another process removed it meanwhile."""
    try:
        return path.stat().st_mtime
    except FileNotFoundError:
        return time.time()


def _sync(path: str | os.PathLike, flags: int) -> None:
    """Flushes a file's data, or a folder's entries, to the disk; where the system or the file
    system cannot (a file the umask left unwritable, a folder some file systems do not sync),
    the write goes on as an atomic rename alone."""
    try:
        handle = os.open(path, flags)
    except OSError:
        return
    try:
        os.fsync(handle)
    except OSError:
        pass
    finally:
        os.close(handle)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class BrokenFile(ValueError):
    """A file of a run or board that cannot be read as it should be: what is wrong, and where."""


def read_json(path: str | os.PathLike, needs: frozenset[str] | set[str] = frozenset()) -> Any:
    """The JSON object in `path`; a BrokenFile naming the path if it is not JSON, or lacks a
    key of `needs`."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise BrokenFile(f"{path} is not readable JSON ({error})") from error
    missing = sorted(set(needs) - set(data)) if isinstance(data, dict) else sorted(needs)
    if missing:
        raise BrokenFile(f"{path} lacks {missing}")
    return data
