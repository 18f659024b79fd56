"""What C++ libraries print: captured, so that the user reads one line from hcp-bench instead.

urdfdom (inside Pinocchio) writes its parse errors straight to the process's stderr, file
descriptor 2, before Python sees the exception; `captured_stderr` catches that output so the
caller can put its useful part into the error it raises.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Sends file descriptor 2 to a temporary file inside the block; the list it yields holds
    the captured lines (stripped, without blank ones) once the block has ended."""
    lines: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as capture:
        os.dup2(capture.fileno(), 2)
        try:
            yield lines
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            text = capture.read().decode(errors="replace")
            lines.extend(line.strip() for line in text.splitlines() if line.strip())
