"""Text worth keeping between processes (rendered URDFs), stored on disk under a hash of its key.

The cache lives in `$HCP_BENCH_CACHE`, else `$XDG_CACHE_HOME/hcp_bench`, else
`~/.cache/hcp_bench`; `HCP_BENCH_CACHE=off` turns it off. An entry's file name is the SHA-256
of its key, so a key must name everything the text depends on. Writes are atomic, so
concurrent workers share one cache; a cache that cannot be read or written is skipped, never
an error.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

from hcp_bench.files import atomic_path

OFF = "off"


def cache_dir() -> Path | None:
    """Where cached text lives; None when `HCP_BENCH_CACHE=off`."""
    configured = os.environ.get("HCP_BENCH_CACHE")
    if configured == OFF:
        return None
    if configured:
        return Path(configured)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "hcp_bench"


def cached_text(kind: str, key: str, compute: Callable[[], str]) -> str:
    """The text stored for `key` in the `kind` folder, or `compute()` stored there first."""
    folder = cache_dir()
    if folder is None:
        return compute()
    path = folder / kind / f"{hashlib.sha256(key.encode()).hexdigest()}.txt"
    try:
        return path.read_text()
    except OSError:
        pass
    text = compute()
    try:
        with atomic_path(path) as temporary:
            temporary.write_text(text)
    except OSError:
        pass
    return text


__all__ = ["OFF", "cache_dir", "cached_text"]
